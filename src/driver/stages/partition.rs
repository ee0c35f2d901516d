//! The partition-of-unity stage (a density-only scene, or gas with a
//! correction; with none the force loop and the h solve carry its sums,
//! `switches.rs`): M0, its gradient G and first moment M1 of the active
//! particles (stored in the particles), with M0 of a Shepard scheme for
//! the kernel W/S; with gas the same pass gives ∇·v and |∇×v| (and ζ with
//! adaptive softening), and the Balsara factors follow (Balsara 1995; 1
//! when the switch is off), refreshed on the ghosts. The statistics over
//! every rank's particles go into the step's figures.

use super::shepard::shepard_m0;
use super::switches::viscosity_switch;
use super::Stage;
use crate::diagnostics::{pou_stats, StageId};
use crate::driver::{Ctx, State};
use crate::hydro::force::ViscosityParams;
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::kernel::Kernel;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// The pass with kernel `K`; with `VEL` the velocity gradients, with
/// `ZETA` also ζ (adaptive softening).
pub struct PartitionStage<K, const VEL: bool, const ZETA: bool> {
    /// The viscosity of a scene with gas.
    visc: Option<ViscosityParams>,
    _kernel: PhantomData<K>,
}

/// The stage of a scene with densities.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    if !plan.needs_density() || plan.fused_moments() {
        return None;
    }
    let visc = plan.hydro.as_ref().map(|h| h.viscosity.clone());
    Some(match (visc.is_some(), plan.adaptive_softening()) {
        (false, _) => Box::new(PartitionStage::<K, false, false>::new(None)),
        (true, false) => Box::new(PartitionStage::<K, true, false>::new(visc)),
        (true, true) => Box::new(PartitionStage::<K, true, true>::new(visc)),
    })
}

impl<K: Kernel, const VEL: bool, const ZETA: bool> PartitionStage<K, VEL, ZETA> {
    /// The pass, with the viscosity of a scene with gas.
    pub fn new(visc: Option<ViscosityParams>) -> Self {
        PartitionStage {
            visc,
            _kernel: PhantomData,
        }
    }
}

impl<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool> Stage<K, B>
    for PartitionStage<K, VEL, ZETA>
{
    fn id(&self) -> StageId {
        StageId::PartitionOfUnity
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let tree = st.scratch.tree.take().expect("a gather tree");
        let own = st.halo.local.clone();
        let active = st.active();
        let groups = st.active_groups(&active);
        let bar = cx.stage_bar("partition of unity", own.len());
        let (_, curl_v, pairs) = partition_of_unity::<K, B, VEL, ZETA>(
            &cx.bnd,
            &mut st.parts,
            &groups,
            &active,
            &tree,
            &bar,
        );
        bar.finish_and_clear();
        st.scratch.tree = Some(tree);
        st.scratch.computed.work += pairs;
        if VEL {
            let curl = &mut st.scratch.curl;
            *curl = vec![0.0; own.len()];
            let members = groups.iter().flat_map(|g| g.range());
            for (i, c) in members.zip(curl_v) {
                curl[i - own.start] = c;
            }
        }
        shepard_m0(st);
        if let Some(visc) = &self.visc {
            viscosity_switch(cx, st, visc, ZETA);
        }
        st.scratch.computed.pou = pou_stats(cx.comm, &st.parts, own);
        Ok(())
    }
}
