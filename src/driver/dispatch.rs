//! One `match` from the plan's enums to a monomorphised simulation.

use super::{initial_particles, RunOptions, RunSummary, Simulation};
use crate::comm::Comm;
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::neighbours::{Boundary, Open, Periodic};
use crate::scene::RunPlan;

/// Runs a plan to the end.
pub fn run(plan: &RunPlan, comm: &Comm, opts: &RunOptions) -> Result<RunSummary, String> {
    let init = initial_particles(plan, comm)?;
    let b = init.sim_box;
    if b.periodic {
        let bnd = Periodic { size: b.size };
        by_kernel(plan, comm, opts, init, bnd)
    } else {
        by_kernel(plan, comm, opts, init, Open)
    }
}

fn by_kernel<B: Boundary>(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    init: super::InitialState,
    bnd: B,
) -> Result<RunSummary, String> {
    match plan.loaded.scene.sph.kernel {
        KernelKind::WendlandC2 => go::<WendlandC2, B>(plan, comm, opts, init, bnd),
        KernelKind::WendlandC4 => go::<WendlandC4, B>(plan, comm, opts, init, bnd),
        KernelKind::WendlandC6 => go::<WendlandC6, B>(plan, comm, opts, init, bnd),
        KernelKind::CubicSpline => go::<CubicSpline, B>(plan, comm, opts, init, bnd),
    }
}

fn go<K: Kernel, B: Boundary>(
    plan: &RunPlan,
    comm: &Comm,
    opts: &RunOptions,
    init: super::InitialState,
    bnd: B,
) -> Result<RunSummary, String> {
    Simulation::<K, B>::new(plan, comm, opts, init, bnd).run()
}
