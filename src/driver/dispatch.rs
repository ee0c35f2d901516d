//! One `match` from the plan's enums to a monomorphised simulation.

use super::{initial_particles, InitialState, RunOptions, RunSummary, Simulation};
use crate::comm::Comm;
use crate::io::checkpoint::Checkpoint;
use crate::io::folder::{prepare_output_folder, MadeFolder};
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::neighbours::{Boundary, Open, Periodic};
use crate::scene::RunPlan;

/// Where a run starts: its initial conditions, or a checkpoint (this
/// rank's share of either).
#[allow(clippy::large_enum_variant)] // one per run, moved twice
enum Start {
    /// The scene's initial conditions.
    Fresh(InitialState),
    /// A checkpoint of the scene's run (`consph run --restart`).
    Checkpoint(Checkpoint),
}

/// Runs a plan to the end, from its initial conditions or from the
/// checkpoint `resume`. The output folder is made (and checked) first; a
/// run that fails leaves no folder of its own making that holds nothing.
pub fn run(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    resume: Option<Checkpoint>,
) -> Result<RunSummary, String> {
    if plan.loaded.scene.output.force_fields && plan.hydro.is_none() {
        return Err(format!(
            "{}: output.force_fields = true needs [hydro]: without hydrodynamics there is no \
             force loop whose fields could be written",
            plan.loaded.path.display()
        ));
    }
    let mut made = MadeFolder::default();
    comm.root_ok(|| {
        prepare_output_folder(&opts.out_dir)
            .map(|m| made = m)
            .map_err(|e| e.to_string())
    })?;
    let result = run_in_folder(plan, comm, opts, resume);
    if result.is_err() && comm.is_root() {
        made.remove_if_empty(&opts.out_dir);
    }
    result
}

fn run_in_folder(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    resume: Option<Checkpoint>,
) -> Result<RunSummary, String> {
    let start = match resume {
        Some(cp) => Start::Checkpoint(cp),
        None => Start::Fresh(initial_particles(plan, comm)?),
    };
    let b = match &start {
        Start::Fresh(init) => init.sim_box,
        Start::Checkpoint(cp) => cp.state.sim_box,
    };
    if b.periodic {
        let bnd = Periodic { size: b.size };
        by_kernel(plan, comm, opts, start, bnd)
    } else {
        by_kernel(plan, comm, opts, start, Open)
    }
}

fn by_kernel<B: Boundary>(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    start: Start,
    bnd: B,
) -> Result<RunSummary, String> {
    match plan.loaded.scene.sph.kernel {
        KernelKind::WendlandC2 => go::<WendlandC2, B>(plan, comm, opts, start, bnd),
        KernelKind::WendlandC4 => go::<WendlandC4, B>(plan, comm, opts, start, bnd),
        KernelKind::WendlandC6 => go::<WendlandC6, B>(plan, comm, opts, start, bnd),
        KernelKind::CubicSpline => go::<CubicSpline, B>(plan, comm, opts, start, bnd),
    }
}

fn go<K: Kernel, B: Boundary>(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    start: Start,
    bnd: B,
) -> Result<RunSummary, String> {
    match start {
        Start::Fresh(init) => Simulation::<K, B>::new(plan, comm, opts, init, bnd).run(),
        Start::Checkpoint(cp) => Simulation::<K, B>::resume(plan, comm, opts, cp, bnd),
    }
}

/// Relaxes a `random` set into a glass (`generator = "glass"`): damped SPH
/// steps of an isothermal gas with the scene's kernel and neighbour number.
pub fn relax_glass(
    plan: &RunPlan,
    comm: &Comm,
    init: InitialState,
) -> Result<InitialState, String> {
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
) -> Result<crate::particles::Particles, String> {
    use super::simulation::{relaxation_plan, RELAX_STEPS};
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
pub fn relax_sedov_glass(
    plan: &RunPlan,
    comm: &Comm,
    init: InitialState,
) -> Result<InitialState, String> {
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
        ));
    }
    crate::problems::apply_blast(&mut parts, &w, total, energy);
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
) -> Result<InitialState, String> {
    use super::simulation::star_relaxation_plan;
    let rplan = star_relaxation_plan(plan, k, gamma)?;
    let star = relaxed(&rplan, comm, init, Open, steps)?;
    let u: Vec<f64> = star
        .rho
        .iter()
        .map(|&rho| k * rho.powf(gamma - 1.0) / (gamma - 1.0))
        .collect();
    let parts = fresh_set(star, u);
    let sim_box = super::global_bounding(comm, &parts);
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
) -> Result<crate::particles::Particles, String> {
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

/// `consph interpolate`: the accuracy of the scene's correction on its
/// initial particles (one rank).
pub fn interpolate(plan: &RunPlan, comm: &Comm) -> Result<super::InterpolationReport, String> {
    if comm.size() > 1 {
        return Err(format!(
            "consph interpolate runs on one rank ({} given): it measures one particle set",
            comm.size()
        ));
    }
    let init = initial_particles(plan, comm)?;
    let opts = RunOptions {
        out_dir: std::path::PathBuf::new(),
        verbose: false,
    };
    let b = init.sim_box;
    macro_rules! go {
        ($K:ty, $bnd:expr) => {{
            let mut sim = Simulation::<$K, _>::new(plan, comm, &opts, init, $bnd);
            crate::with_correction!(plan.loaded.scene.sph.correction, C => sim.interpolation::<C>())
        }};
    }
    macro_rules! by_boundary {
        ($K:ty) => {
            if b.periodic {
                go!($K, Periodic { size: b.size })
            } else {
                go!($K, Open)
            }
        };
    }
    match plan.loaded.scene.sph.kernel {
        KernelKind::WendlandC2 => by_boundary!(WendlandC2),
        KernelKind::WendlandC4 => by_boundary!(WendlandC4),
        KernelKind::WendlandC6 => by_boundary!(WendlandC6),
        KernelKind::CubicSpline => by_boundary!(CubicSpline),
    }
}
