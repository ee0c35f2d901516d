//! Study tools outside the run: measurements on a scene's particles that a
//! run does not make, built from the driver's stages.
//!
//! * `interpolation`: `consph interpolate`, the accuracy of a correction
//!   on a scene's initial particles.

mod interpolation;

pub use interpolation::{
    append_interpolation_csv, interpolation, interpolation_csv, InterpolationReport,
    InterpolationRow,
};

use crate::comm::Comm;
use crate::driver::{initial_particles, RunOptions, Simulation};
use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::scene::RunPlan;
use crate::space::{Open, Periodic};
use crate::Result;

/// `consph interpolate`: the accuracy of the scene's correction on its
/// initial particles (one rank).
pub fn interpolate(plan: &RunPlan, comm: &Comm) -> Result<InterpolationReport> {
    if comm.size() > 1 {
        return Err(crate::Error::Msg(format!(
            "consph interpolate runs on one rank ({} given): it measures one particle set",
            comm.size()
        )));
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
            crate::with_correction!(plan.loaded.scene.sph.correction, C => interpolation::<$K, _, C>(&mut sim))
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
