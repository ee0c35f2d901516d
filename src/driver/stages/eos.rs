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
        for i in st.halo.local.clone() {
            if let Some(u) = self.0.compression_energy(p.rho[i]) {
                p.u[i] = u;
            }
            let (pr, c) = self.0.pressure_and_sound_speed(p.rho[i], p.u[i]);
            p.pressure[i] = pr;
            p.sound_speed[i] = c;
        }
        Ok(())
    }
}
