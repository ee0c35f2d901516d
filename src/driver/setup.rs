//! Initial particles: generated or read, validated (an IC file's IDs
//! unique over every rank's slab, its particles inside a periodic box
//! unless `initial_conditions.wrap`; u ≥ 0 for an ideal gas), wrapped into
//! a periodic box. Each rank takes one slab of the rows (an IC file is read
//! slab by slab; a generator's set is generated and cut); the domain stage
//! then sends every particle to the rank that owns its key.

use super::ic_checks::{check_inside_box, check_internal_energy, check_unique_ids};
use super::stages::global_bounding;
use super::state::InitialState;
use crate::comm::Comm;
use crate::io::ic::{read_ic_sinks, read_ic_slab, IcSink};
use crate::math::wrap_into_box;
use crate::particles::check_fields;
use crate::problems::{generate, BoundaryKind, GasContext, Generator, Positions};
use crate::scene::RunPlan;
use crate::space::SimBox;
use crate::Result;

/// Builds this rank's slab of the plan's initial particles; a failure on
/// any rank stops all of them with one message.
pub fn initial_particles(plan: &RunPlan, comm: &Comm) -> Result<InitialState> {
    let local = build(plan, comm.rank(), comm.size());
    let mut init = comm.agree(local)?;
    let ic = &plan.loaded.scene.initial_conditions;
    let source = match &plan.ic_file {
        Some(path) => {
            check_unique_ids(comm, &init.parts.id, path)?;
            if init.sim_box.periodic {
                check_inside_box(comm, &mut init.parts, &init.sim_box, ic.wrap, path)?;
            }
            path.display().to_string()
        }
        None => format!("initial_conditions.generator = \"{}\"", ic.generator.name()),
    };
    if let Some(h) = &plan.hydro {
        check_internal_energy(comm, &init.parts, &h.eos, &source)?;
    }
    if init.sim_box.periodic && plan.gravity.is_some() {
        return Err(format!(
            "{}: [gravity] with a periodic box (from the initial-conditions file): \
             self-gravity in a periodic box needs Ewald summation, which consph does not \
             have; set initial_conditions.boundary = \"open\" or drop [gravity]",
            plan.loaded.path.display()
        )
        .into());
    }
    if !init.sim_box.periodic {
        init.sim_box = global_bounding(comm, &init.parts);
    }
    match (ic.generator, ic.relax_steps) {
        (Generator::Glass, _) => init = super::relax::relax_glass(plan, comm, init)?,
        (Generator::Sedov, _) if ic.positions == Some(Positions::Glass) => {
            init = super::relax::relax_sedov_glass(plan, comm, init)?
        }
        (Generator::Gresho | Generator::SoundWave, _) if ic.positions == Some(Positions::Glass) => {
            init = super::relax::relax_flow_glass(plan, comm, init)?
        }
        (Generator::Polytrope, Some(steps)) => {
            let (k, gamma) = (crate::problems::polytrope_k(plan.units.g, 1.0), 2.0);
            init = super::relax::relax_star(plan, comm, init, k, gamma, steps)?;
        }
        _ => {}
    }
    Ok(init)
}

/// The sinks of the plan's IC file (`/PartType3`, read whole on every
/// rank; none for a generator). A file with sinks needs `[sinks]`.
pub fn initial_sinks(plan: &RunPlan) -> Result<Vec<IcSink>> {
    let Some(path) = &plan.ic_file else {
        return Ok(Vec::new());
    };
    let sinks = read_ic_sinks(path)?;
    if !sinks.is_empty() && plan.sinks.is_none() {
        return Err(crate::Error::file(
            path,
            format!(
                "/PartType3 holds {} sink particles, but the scene has no [sinks]: add a \
                 [sinks] section (and [gravity]) to evolve them, or drop them from the file",
                sinks.len()
            ),
        ));
    }
    Ok(sinks)
}

/// Rows N·rank/ranks up to N·(rank+1)/ranks of `n` rows.
fn slab(n: usize, rank: usize, ranks: usize) -> std::ops::Range<usize> {
    n * rank / ranks..n * (rank + 1) / ranks
}

fn build(plan: &RunPlan, rank: usize, ranks: usize) -> Result<InitialState> {
    let ic = &plan.loaded.scene.initial_conditions;
    let (parts, sim_box) = if ic.generator == Generator::File {
        let path = plan.ic_file.as_ref().expect("resolved IC file");
        let f = read_ic_slab(path, rank, ranks)?;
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
                    )
                    .into())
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
        let gas = GasContext {
            gamma: plan.gamma(),
            n_neighbours: plan.n_neighbours,
            kernel: plan.loaded.scene.sph.kernel,
            g_const: plan.units.g,
        };
        let (p, b) = generate(ic, plan.n_particles, &gas)?;
        check_fields(&p)?;
        // The slab in place: a copy would hold the generated set twice.
        let mut p = p;
        p.keep_range(slab(p.len(), rank, ranks));
        // A generator's own set, wrapped where it reaches past an edge (the
        // mirrored shock tube); a file's particles are checked instead
        // (`check_inside_box`).
        if b.periodic {
            for x in p.pos.iter_mut() {
                for d in 0..3 {
                    x[d] = wrap_into_box(x[d], b.size[d]);
                }
            }
        }
        (p, b)
    };
    Ok(InitialState { parts, sim_box })
}
