//! The glass generator's relaxation: the particles of a `random` set feel
//! SPH pressure forces of an isothermal gas (c0 = 1 in units of the box per
//! unit time, α = 1 viscosity) and lose a fraction of their velocity every
//! step, until they settle into a glass: disordered, without the
//! clumps and voids of Poisson noise, and without a lattice's preferred
//! directions (e.g. White 1996; Price 2012, §5.3 on the initial
//! conditions of SPH tests).

use super::blocks;
use super::simulation::Simulation;
use super::stages::{advance, KickStage};
use crate::eos::Eos;
use crate::hydro::correction::CorrectionKind;
use crate::hydro::force::ViscosityParams;
use crate::kernel::Kernel;
use crate::particles::Particles;
use crate::scene::{HydroPlan, RunPlan};
use crate::space::Boundary;
use crate::Result;

/// Fraction of the velocity kept after each relaxation step.
const KEEP: f64 = 0.9;

/// Default number of relaxation steps.
pub const RELAX_STEPS: u64 = 120;

/// The plan of the relaxation: the scene's kernel and neighbour number,
/// an isothermal gas, viscosity.
pub fn relaxation_plan(plan: &RunPlan) -> RunPlan {
    let mut p = plan.clone();
    p.hydro = Some(HydroPlan {
        eos: Eos::Isothermal {
            c0: 1.0,
            rho_ref: 1.0,
        },
        viscosity: ViscosityParams::default(),
    });
    p.gravity = None;
    // The glass is the uncorrected kernel's: a correction is measured on
    // it, not built into it.
    p.loaded.scene.sph.correction = CorrectionKind::None;
    p
}

/// The plan of a star's relaxation: the scene's kernel, neighbour number
/// and gravity (required), P = K ρ^γ, α = 1 viscosity.
pub fn star_relaxation_plan(plan: &RunPlan, k: f64, gamma: f64) -> Result<RunPlan> {
    if plan.gravity.is_none() {
        return Err(crate::Error::Msg(format!(
            "{}: relaxing a star needs [gravity] (it holds the star together); add it",
            plan.loaded.path.display()
        )));
    }
    let mut p = plan.clone();
    p.hydro = Some(HydroPlan {
        eos: Eos::Polytropic { k, gamma },
        viscosity: ViscosityParams::default(),
    });
    p.loaded.scene.sph.correction = CorrectionKind::None;
    Ok(p)
}

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    /// Relaxes the particles for `steps` damped steps and returns them at
    /// rest (this rank's, in key order), with their last H as a first
    /// guess for the run that uses the glass.
    pub fn relax(mut self, steps: u64) -> Result<Particles> {
        let kicks = KickStage::of(self.cx.plan);
        self.compute()?;
        for _ in 0..steps {
            // One global step each, as long as the criteria allow.
            let dt = blocks::smallest_target(&self.cx, &self.st);
            blocks::start_block(&mut self.st, dt, false);
            advance(&self.cx, &mut self.st);
            self.st.step += 1;
            self.compute()?;
            kicks.close_kicks(&mut self.st);
            let own = self.st.halo.local.clone();
            for v in &mut self.st.parts.vel[own] {
                *v = v.map(|x| x * KEEP);
            }
        }
        let mut p = self.particles();
        for i in 0..p.len() {
            p.vel[i] = [0.0; 3];
            p.acc[i] = [0.0; 3];
            p.vel_half[i] = [0.0; 3];
        }
        Ok(p)
    }
}
