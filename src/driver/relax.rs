//! The glass generator's relaxation: the particles of a `random` set feel
//! SPH pressure forces of an isothermal gas (c0 = 1 in units of the box per
//! unit time, α = 1 viscosity) and lose a fraction of their velocity every
//! step, until they settle into a glass: disordered, without the
//! clumps and voids of Poisson noise, and without a lattice's preferred
//! directions (e.g. White 1996; Price 2012, §5.3 on the initial
//! conditions of SPH tests).

use super::blocks;
use super::simulation::Simulation;
use super::stages::global_bounding;
use super::stages::{advance, KickStage};
use super::state::InitialState;
use super::RunOptions;
use crate::comm::Comm;
use crate::eos::Eos;
use crate::hydro::correction::CorrectionKind;
use crate::hydro::force::ViscosityParams;
use crate::kernel::Kernel;
use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::particles::Particles;
use crate::scene::{HydroPlan, RunPlan};
use crate::space::Periodic;
use crate::space::{Boundary, Open};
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
    p.sinks = None;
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
    p.sinks = None;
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

/// Relaxes a `random` set into a glass (`generator = "glass"`): damped SPH
/// steps of an isothermal gas with the scene's kernel and neighbour number.
pub fn relax_glass(plan: &RunPlan, comm: &Comm, init: InitialState) -> Result<InitialState> {
    let sim_box = init.sim_box;
    let glass = periodic_glass(plan, comm, init)?;
    let u = vec![plan.loaded.scene.initial_conditions.internal_energy; glass.len()];
    let parts = fresh_set(glass, u);
    Ok(InitialState { parts, sim_box })
}

/// `init` relaxed into a glass in its periodic box (`relaxation_plan`,
/// `initial_conditions.relax_steps` damped steps).
fn periodic_glass(
    plan: &RunPlan,
    comm: &Comm,
    init: InitialState,
) -> Result<crate::particles::Particles> {
    let steps = plan
        .loaded
        .scene
        .initial_conditions
        .relax_steps
        .unwrap_or(RELAX_STEPS);
    let bnd = Periodic {
        size: init.sim_box.size,
    };
    relaxed(&relaxation_plan(plan), comm, init, bnd, steps)
}

/// A fresh set at rest with internal energies `u` from the IDs, positions
/// and masses of a relaxed one, with its H as a first guess: nothing else
/// of the relaxation (half-step fields, sound speeds, bins) reaches the
/// run, whose first step would otherwise span the whole run.
fn fresh_set(relaxed: crate::particles::Particles, u: Vec<f64>) -> crate::particles::Particles {
    let n = relaxed.len();
    let mut parts = crate::particles::Particles::new(
        relaxed.id,
        relaxed.pos,
        vec![[0.0; 3]; n],
        relaxed.mass,
        u,
    );
    parts.h = relaxed.h;
    parts
}

/// The Sedov blast on a glass (`generator = "sedov"`, `positions =
/// "glass"`): the `random` set relaxed as `relax_glass` does, then the
/// ambient u and the blast's energy, deposited with the kernel weights of
/// the lattice start. The weights' sum is taken in ID order over every
/// rank's weighted particles, so that any number of ranks deposits the
/// same bits.
pub fn relax_sedov_glass(plan: &RunPlan, comm: &Comm, init: InitialState) -> Result<InitialState> {
    let ic = &plan.loaded.scene.initial_conditions;
    let sim_box = init.sim_box;
    let glass = periodic_glass(plan, comm, init)?;
    let (p0, energy) = (
        ic.ambient_pressure.expect("validated"),
        ic.blast_energy.expect("validated"),
    );
    let u = vec![p0 / ((plan.gamma() - 1.0) * ic.density); glass.len()];
    let mut parts = fresh_set(glass, u);
    let m = ic.density * sim_box.volume() / plan.n_particles as f64;
    let w = crate::problems::blast_weights_of(
        plan.loaded.scene.sph.kernel,
        &parts,
        sim_box.size,
        ic.density,
        m,
        plan.n_neighbours,
    );
    let mine: Vec<usize> = (0..w.len()).filter(|&i| w[i] > 0.0).collect();
    let ids: Vec<u64> = mine.iter().map(|&i| parts.id[i]).collect();
    let ws: Vec<f64> = mine.iter().map(|&i| w[i]).collect();
    let all_ids: Vec<u64> = comm.all_gather_u64(&ids).concat();
    let all_w = comm.all_gather_f64(&ws);
    let mut pairs: Vec<(u64, f64)> = all_ids.into_iter().zip(all_w).collect();
    pairs.sort_by_key(|&(id, _)| id);
    let total: f64 = pairs.iter().map(|&(_, w)| w).sum();
    if total.is_nan() || total <= 0.0 {
        return Err(format!(
            "{}: no particle of the glass lies within the blast's support; raise \
             initial_conditions.n_particles or sph.neighbours.n",
            plan.loaded.path.display()
        )
        .into());
    }
    crate::problems::apply_blast(&mut parts, &w, total, energy);
    Ok(InitialState { parts, sim_box })
}

/// The vortex or the sound wave on a glass (`generator = "gresho"` or
/// `"sound_wave"`, `positions = "glass"`): the `random` set relaxed as
/// `relax_glass` does, then the flow put on it particle by particle
/// (`problems::apply_flow`), the same on any number of ranks.
pub fn relax_flow_glass(plan: &RunPlan, comm: &Comm, init: InitialState) -> Result<InitialState> {
    let ic = &plan.loaded.scene.initial_conditions;
    let sim_box = init.sim_box;
    let glass = periodic_glass(plan, comm, init)?;
    let u = vec![0.0; glass.len()];
    let mut parts = fresh_set(glass, u);
    crate::problems::apply_flow(ic, &mut parts, sim_box.size, plan.gamma());
    Ok(InitialState { parts, sim_box })
}

/// Relaxes a polytropic star (`generator = "polytrope"`) into hydrostatic
/// equilibrium: damped steps of the scene's gravity and SPH with P = K ρ^γ,
/// so that the SPH density, not only the analytic one, balances gravity.
/// u = K ρ^(γ−1) / (γ − 1) of the relaxed densities, so that an ideal gas
/// started from it has the same pressure.
pub fn relax_star(
    plan: &RunPlan,
    comm: &Comm,
    init: InitialState,
    k: f64,
    gamma: f64,
    steps: u64,
) -> Result<InitialState> {
    let rplan = star_relaxation_plan(plan, k, gamma)?;
    let star = relaxed(&rplan, comm, init, Open, steps)?;
    let u: Vec<f64> = star
        .rho
        .iter()
        .map(|&rho| k * rho.powf(gamma - 1.0) / (gamma - 1.0))
        .collect();
    let parts = fresh_set(star, u);
    let sim_box = global_bounding(comm, &parts);
    Ok(InitialState { parts, sim_box })
}

/// `steps` damped steps of `rplan` from `init`; this rank's particles at
/// rest.
fn relaxed<B: Boundary>(
    rplan: &RunPlan,
    comm: &Comm,
    init: InitialState,
    bnd: B,
    steps: u64,
) -> Result<crate::particles::Particles> {
    let opts = RunOptions {
        out_dir: std::path::PathBuf::new(),
        verbose: false,
    };
    match rplan.loaded.scene.sph.kernel {
        KernelKind::WendlandC2 => {
            Simulation::<WendlandC2, B>::new(rplan, comm, &opts, init, bnd).relax(steps)
        }
        KernelKind::WendlandC4 => {
            Simulation::<WendlandC4, B>::new(rplan, comm, &opts, init, bnd).relax(steps)
        }
        KernelKind::WendlandC6 => {
            Simulation::<WendlandC6, B>::new(rplan, comm, &opts, init, bnd).relax(steps)
        }
        KernelKind::CubicSpline => {
            Simulation::<CubicSpline, B>::new(rplan, comm, &opts, init, bnd).relax(steps)
        }
    }
}
