//! Initial particles: generated or read, validated, wrapped into a
//! periodic box. Every rank builds the same set (the decomposition issue
//! distributes it).

use crate::comm::Comm;
use crate::io::ic::read_ic;
use crate::math::wrap_into_box;
use crate::neighbours::SimBox;
use crate::particles::{check_fields, Particles};
use crate::problems::{generate, BoundaryKind, Generator};
use crate::scene::RunPlan;

/// Particles and their box.
pub struct InitialState {
    /// The particles.
    pub parts: Particles,
    /// The box.
    pub sim_box: SimBox,
}

/// Builds the initial particles of a plan, on every rank; a failure on any
/// rank stops all of them with one message.
pub fn initial_particles(plan: &RunPlan, comm: &Comm) -> Result<InitialState, String> {
    let local = build(plan);
    let status = comm.all_ok(local.as_ref().map(|_| ()).map_err(|e| e.clone()));
    status?;
    local
}

fn build(plan: &RunPlan) -> Result<InitialState, String> {
    let ic = &plan.loaded.scene.initial_conditions;
    let (mut parts, sim_box) = if ic.generator == Generator::File {
        let path = plan.ic_file.as_ref().expect("resolved IC file");
        let f = read_ic(path)?;
        check_fields(&f.parts).map_err(|e| format!("{}: {e}", path.display()))?;
        let periodic = match ic.boundary {
            Some(b) => b == BoundaryKind::Periodic,
            None => f.periodic.unwrap_or(true),
        };
        let sim_box = if periodic {
            let size = match (ic.box_size, f.box_size) {
                (Some(b), _) => b.edges()?,
                (None, Some(b)) => b,
                (None, None) => {
                    return Err(format!(
                        "{}: a periodic box needs Header/BoxSize or \
                         initial_conditions.box_size",
                        path.display()
                    ))
                }
            };
            SimBox {
                lo: [0.0; 3],
                size,
                periodic: true,
            }
        } else {
            SimBox::bounding(&f.parts.pos)
        };
        (f.parts, sim_box)
    } else {
        let (p, b) = generate(ic, plan.n_particles)?;
        check_fields(&p)?;
        (p, b)
    };
    if sim_box.periodic {
        for x in parts.pos.iter_mut() {
            for d in 0..3 {
                x[d] = wrap_into_box(x[d], sim_box.size[d]);
            }
        }
    }
    Ok(InitialState { parts, sim_box })
}
