//! The equation-of-state stage (gas only): P and c of this rank's
//! particles, and u = the compression energy for a barotropic gas — all of
//! them, since the particles between their kicks have predicted ρ and u.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::eos::Eos;
use crate::kernel::Kernel;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;

/// The scene's equation of state.
struct EosStage(Eos);

/// The stage of a scene with gas.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    let h = plan.hydro.as_ref()?;
    Some(Box::new(EosStage(h.eos.clone())))
}

impl<K: Kernel, B: Boundary> Stage<K, B> for EosStage {
    fn id(&self) -> StageId {
        StageId::Eos
    }

    fn run(&mut self, _cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let p = &mut st.parts;
        let own = st.halo.local.clone();
        self.0.states(
            &p.rho[own.clone()],
            &mut p.u[own.clone()],
            &mut p.pressure[own.clone()],
            &mut p.sound_speed[own],
        );
        Ok(())
    }
}
