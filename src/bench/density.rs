//! The density benchmark: the h solve (density by summation, every
//! iteration) and the partition-of-unity pass at several n, reported as
//! kernel evaluations inside the support per second per core; also the
//! share of the M0 pass spent on the shared neighbour queries (query and
//! packing), and what sorting each group's candidates by particle ID would
//! add to the whole (the canonical index order used instead costs nothing).

use super::BenchArgs;
use crate::hydro::density::{first_guess, solve_density, DensityParams};
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::kernel::{Kernel, WendlandC4};
use crate::neighbours::{Candidates, NeighbourTree};
use crate::problems::{generate, Generator, IcParams};
use crate::space::{build_groups, sort_order};
use crate::space::{Boundary, Open, Periodic, SimBox};
use crate::Result;
use rayon::prelude::*;
use std::time::Instant;

pub(super) fn run(args: &BenchArgs, threads: usize) -> Result<()> {
    let generator = match args.distribution.as_str() {
        "random" => Generator::Random,
        "halton" => Generator::Halton,
        "lattice" => Generator::Lattice,
        d => return Err(format!("--distribution {d}: expected random, halton or lattice").into()),
    };
    let ic = IcParams {
        generator,
        n_particles: Some(args.n_particles),
        seed: 1,
        box_size: None,
        boundary: None,
        file: None,
        wrap: false,
        density: 1.0,
        internal_energy: 0.0,
        left: None,
        right: None,
        blast_energy: None,
        ambient_pressure: None,
        cloud_mass_g: None,
        cloud_radius_cm: None,
        angular_velocity_rad_s: None,
        perturbation_amplitude: None,
        cloud: None,
        relax_steps: None,
        positions: None,
        pressure: None,
        amplitude: None,
        wavelength: None,
    };
    let (mut parts, mut sim_box) = generate(
        &ic,
        args.n_particles,
        &crate::problems::GasContext {
            gamma: 5.0 / 3.0,
            n_neighbours: 64.0,
            kernel: crate::kernel::KernelKind::WendlandC4,
            g_const: 1.0,
        },
    )?;
    if args.open {
        sim_box = SimBox::bounding(&parts.pos);
    }
    let (keys, order) = sort_order(&parts.pos, &parts.id, &sim_box);
    parts.permute(&order);
    let groups = build_groups(&keys, &parts.pos, args.group_size);
    let tree = NeighbourTree::build(&groups, &sim_box);
    println!(
        "density benchmark: N = {}, {} {}, Wendland C4, group size {}, {threads} thread(s)",
        parts.len(),
        args.distribution,
        if args.open {
            "open box"
        } else {
            "periodic box"
        },
        args.group_size
    );
    println!(
        "{:>6} {:>9} {:>8} {:>11} {:>11} {:>11} {:>8} {:>8} {:>9} {:>10}",
        "n",
        "solve s",
        "M0 s",
        "evals/s/c",
        "cand/s/c",
        "useful %",
        "iters",
        "scans",
        "query %",
        "ID-sort %"
    );
    for &n in &args.neighbours {
        let h_max = if args.open {
            2.0 * sim_box.diagonal()
        } else {
            0.5 * (1.0 - 1e-12)
        };
        let params = DensityParams {
            n_target: n,
            tolerance: 1e-6,
            h_max,
        };
        parts.h = first_guess(&keys, &sim_box, n, h_max);
        let bench = |parts: &mut crate::particles::Particles| -> Result<_> {
            if args.open {
                one::<WendlandC4, _>(&Open, parts, &groups, &tree, &params)
            } else {
                let b = Periodic { size: sim_box.size };
                one::<WendlandC4, _>(&b, parts, &groups, &tree, &params)
            }
        };
        let r = bench(&mut parts)?;
        let cores = threads as f64;
        println!(
            "{:>6} {:>9.3} {:>8.3} {:>11.3e} {:>11.3e} {:>10.1}% {:>8.2} {:>8.2} {:>8.1}% {:>9.1}%",
            n,
            r.solve_s,
            r.pou_s,
            r.evals as f64 / (r.solve_s + r.pou_s) / cores,
            r.candidates as f64 / r.solve_s / cores,
            100.0 * r.evals_solve as f64 / r.candidates as f64,
            r.iterations,
            r.scans,
            100.0 * r.query_s / r.pou_s.max(1e-12),
            100.0 * r.sort_s.max(0.0) / (r.solve_s + r.pou_s),
        );
    }
    Ok(())
}

struct Timing {
    solve_s: f64,
    pou_s: f64,
    query_s: f64,
    sort_s: f64,
    evals: u64,
    evals_solve: u64,
    candidates: u64,
    iterations: f64,
    scans: f64,
}

fn one<K: Kernel, B: Boundary>(
    bnd: &B,
    parts: &mut crate::particles::Particles,
    groups: &[crate::space::Group],
    tree: &NeighbourTree,
    params: &DensityParams,
) -> Result<Timing> {
    let t = Instant::now();
    let rep = solve_density::<K, B>(bnd, parts, groups, tree, params, &())?;
    let solve_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let all = vec![true; parts.len()];
    let (_, _, pou_pairs) =
        partition_of_unity::<K, B, false, false>(bnd, parts, groups, &all, tree, &());
    let pou_s = t.elapsed().as_secs_f64();
    // The M0 pass makes one query per group: time the queries alone.
    let volume: Vec<f64> = parts
        .mass
        .iter()
        .zip(&parts.rho)
        .map(|(m, r)| m / r)
        .collect();
    let t = Instant::now();
    let total: usize = groups
        .par_iter()
        .map_init(Candidates::default, |c, g| {
            let h = parts.h[g.range()].iter().copied().fold(0.0, f64::max);
            c.gather(tree, g.centre, g.extent + h, &parts.pos, &volume);
            c.len()
        })
        .sum();
    let query_s = t.elapsed().as_secs_f64();
    assert!(total > 0);
    // What an ID-ordered sum would add: sorting each group's candidates by
    // particle ID (the index order used instead is canonical for free).
    let t = Instant::now();
    let sorted: usize = groups
        .par_iter()
        .map_init(
            || (Candidates::default(), Vec::new()),
            |(c, by_id): &mut (Candidates, Vec<(u64, u32)>), g| {
                let h = parts.h[g.range()].iter().copied().fold(0.0, f64::max);
                c.gather(tree, g.centre, g.extent + h, &parts.pos, &volume);
                by_id.clear();
                by_id.extend(c.index.iter().map(|&i| (parts.id[i as usize], i)));
                by_id.sort_unstable();
                by_id.len()
            },
        )
        .sum();
    let sort_s = t.elapsed().as_secs_f64() - query_s;
    assert_eq!(sorted, total);
    Ok(Timing {
        solve_s,
        pou_s,
        query_s,
        sort_s,
        evals: rep.pair_interactions + pou_pairs,
        evals_solve: rep.pair_interactions,
        candidates: rep.candidates,
        iterations: rep.total_iterations as f64 / parts.len() as f64,
        scans: rep.near_lists as f64 / parts.len() as f64,
    })
}
