//! The switches stage (gas with no correction, [`RunPlan::fused_moments`]):
//! ∇·v, |∇×v| and, with adaptive softening, ζ of the active particles from
//! the velocity sums the h solve took at their final H
//! ([`crate::hydro::density::velocity_sums`]; the density stage leaves them
//! raw in `div_v`, `zeta` and the scratch's `curl`, with no array of
//! their own), then the Balsara factors
//! (Balsara 1995; 1 when the switch is off), refreshed on the ghosts with
//! ζ. With a correction the partition-of-unity pass does this
//! (`partition.rs`); M0, G and M1 come with the forces here.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::hydro::density::VelocitySums;
use crate::hydro::force::ViscosityParams;
use crate::hydro::switches::balsara;
use crate::kernel::Kernel;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// The switches with kernel `K`; ζ too with `ZETA`.
struct SwitchStage<K, const ZETA: bool> {
    visc: ViscosityParams,
    _kernel: PhantomData<K>,
}

/// The stage of a scene whose h solve sums the velocity gradients.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    if !plan.fused_moments() {
        return None;
    }
    let visc = plan.hydro.as_ref()?.viscosity.clone();
    Some(match plan.adaptive_softening() {
        false => Box::new(SwitchStage::<K, false> {
            visc,
            _kernel: PhantomData,
        }),
        true => Box::new(SwitchStage::<K, true> {
            visc,
            _kernel: PhantomData,
        }),
    })
}

impl<K: Kernel, B: Boundary, const ZETA: bool> Stage<K, B> for SwitchStage<K, ZETA> {
    fn id(&self) -> StageId {
        StageId::Switches
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let own = st.halo.local.clone();
        let tick = st.clock.tick;
        let p = &mut st.parts;
        let curl = &mut st.scratch.curl;
        for (k, i) in own.enumerate() {
            if p.tick_end[i] != tick {
                continue;
            }
            let sums = VelocitySums {
                div: p.div_v[i],
                curl: curl[k],
                zeta: if ZETA { p.zeta[i] } else { 0.0 },
            };
            let g = sums.finish::<K>(p.h[i], p.omega[i], p.rho[i]);
            p.div_v[i] = g.div_v;
            curl[k] = g.curl_v;
            if ZETA {
                p.zeta[i] = g.zeta;
            }
        }
        viscosity_switch(cx, st, &self.visc, ZETA);
        Ok(())
    }
}

/// The Balsara factor of this rank's active particles from ∇·v and |∇×v|,
/// then the ghosts' copies (and of ζ, with adaptive softening).
pub(super) fn viscosity_switch<B>(
    cx: &Ctx<'_, B>,
    st: &mut State,
    visc: &ViscosityParams,
    zeta: bool,
) {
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
