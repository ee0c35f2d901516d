//! The partition-of-unity stage: M0, its gradient G and first moment M1 of
//! the active particles (stored in the particles), with M0 of a Shepard
//! scheme for the kernel W/S; with gas the same pass gives ∇·v and |∇×v|
//! (and ζ with adaptive softening), and the Balsara factors follow
//! (Balsara 1995; 1 when the switch is off), refreshed on the ghosts.
//! The statistics over every rank's particles go into the step's figures.

use super::shepard::shepard_m0;
use super::Stage;
use crate::diagnostics::{pou_stats, StageId};
use crate::driver::{Ctx, State};
use crate::hydro::force::ViscosityParams;
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::hydro::switches::balsara;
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
    if !plan.needs_density() {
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
        let (moments, pairs) = partition_of_unity::<K, B, VEL, ZETA>(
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
            for (i, m) in members.zip(&moments) {
                curl[i - own.start] = m.curl_sum;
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

/// The Balsara factor of this rank's active particles from ∇·v and |∇×v|
/// of the pass, then the ghosts' copies (and of ζ, with adaptive
/// softening).
fn viscosity_switch<B>(cx: &Ctx<'_, B>, st: &mut State, visc: &ViscosityParams, zeta: bool) {
    let own = st.halo.local.clone();
    let tick = st.clock.tick;
    let p = &mut st.parts;
    for (k, i) in own.enumerate() {
        if p.tick_end[i] != tick {
            continue;
        }
        p.balsara[i] = match visc.balsara {
            true => balsara(p.div_v[i], st.scratch.curl[k], p.sound_speed[i], p.h[i]),
            false => 1.0,
        };
    }
    match zeta {
        true => st.halo.refresh(cx.comm, &mut [&mut p.balsara, &mut p.zeta]),
        false => st.halo.refresh(cx.comm, &mut [&mut p.balsara]),
    }
}
