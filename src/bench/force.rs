//! The force benchmark: the hydrodynamic force loop (pressure with grad-h
//! terms, viscosity with the Balsara factor, conduction) over every pair
//! with r < max(H_a, H_b), after an h solve, at several n; reported as pair
//! interactions per second per core, with the share of the candidate
//! search (the scatter tree) and the gradient pass (M0, ∇·v, ∇×v) beside
//! it. Two counts say where the loop's work goes and what pair symmetry
//! could take off it: the candidates a member scans per pair it keeps,
//! and the share of pairs whose two ends are members of one group — the
//! only pairs whose kernels and geometry one pass can give both ends
//! while each particle still adds its own terms in its canonical order.

use super::BenchArgs;
use crate::hydro::correction::NoCorrection;
use crate::hydro::density::{first_guess, solve_density, DensityParams};
use crate::hydro::force::{hydro_forces, ViscosityParams};
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::kernel::WendlandC4;
use crate::neighbours::{NeighbourTree, ScatterTree};
use crate::particles::Particles;
use crate::problems::{random_positions, Rng};
use crate::space::{build_groups, sort_order};
use crate::space::{Boundary, Group, Periodic, SimBox};
use crate::Result;
use rayon::prelude::*;
use std::time::Instant;

pub(super) fn run(args: &BenchArgs, threads: usize) -> Result<()> {
    let n = args.n_particles as usize;
    let pos = random_positions(n, [1.0; 3], 1);
    let mut rng = Rng::new(7);
    let vel = (0..n)
        .map(|_| {
            [
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            ]
        })
        .collect();
    let mut p = Particles::new(
        (1..=n as u64).collect(),
        pos,
        vel,
        vec![1.0 / n as f64; n],
        vec![1.0; n],
    );
    let sim_box = SimBox {
        lo: [0.0; 3],
        size: [1.0; 3],
        periodic: true,
    };
    let bnd = Periodic { size: [1.0; 3] };
    let (keys, order) = sort_order(&p.pos, &p.id, &sim_box);
    p.permute(&order);
    let groups = build_groups(&keys, &p.pos, args.group_size);
    let tree = NeighbourTree::build(&groups, &sim_box);
    let visc = ViscosityParams {
        conductivity: 0.5,
        ..ViscosityParams::default()
    };
    println!(
        "force benchmark: N = {n}, random, periodic box, Wendland C4, ideal gas, \
         α = 1 + Balsara + conduction, {threads} thread(s)"
    );
    println!(
        "{:>6} {:>9} {:>12} {:>10} {:>10} {:>11} {:>12} {:>10} {:>12}",
        "n",
        "force s",
        "pairs/s/c",
        "search %",
        "grad s",
        "+moments s",
        "pairs/part",
        "cand/pair",
        "same-group %"
    );
    for &nn in &args.neighbours {
        let h_max = 0.5 * (1.0 - 1e-12);
        p.h = first_guess(&keys, &sim_box, nn, h_max);
        let params = DensityParams {
            n_target: nn,
            tolerance: 1e-6,
            h_max,
        };
        solve_density::<WendlandC4, _>(&bnd, &mut p, &groups, &tree, &params, &())?;
        for i in 0..n {
            p.pressure[i] = 2.0 / 3.0 * p.rho[i] * p.u[i];
            p.sound_speed[i] = (5.0 / 3.0 * p.pressure[i] / p.rho[i]).sqrt();
            p.alpha[i] = 1.0;
        }
        let t = Instant::now();
        let all = vec![true; n];
        partition_of_unity::<WendlandC4, _, true, false>(&bnd, &mut p, &groups, &all, &tree, &());
        let grad_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let scatter = ScatterTree::build(&groups, &p.h);
        // Candidates per group, and the scans of them (each member scans
        // its group's).
        let (found, scanned): (usize, usize) = groups
            .par_iter()
            .map_init(Vec::new, |v: &mut Vec<u32>, g| {
                v.clear();
                let hm = p.h[g.range()].iter().copied().fold(0.0, f64::max);
                scatter.candidates(&bnd, g, hm, &p.pos, &p.h, v);
                (v.len(), v.len() * g.range().len())
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let search_s = t.elapsed().as_secs_f64();
        assert!(found > 0);
        // Best of three: the machine drifts and other jobs share it.
        // The loop alone, and with the moments it carries when a scene has
        // no correction (in place of the gradient pass's M0, G, M1).
        macro_rules! best_of_three {
            ($mom:expr) => {{
                let mut best = f64::INFINITY;
                let mut out = Vec::new();
                for _ in 0..3 {
                    let t = Instant::now();
                    out = hydro_forces::<WendlandC4, _, NoCorrection, $mom>(
                        &bnd,
                        &p,
                        &groups,
                        &all,
                        &scatter,
                        &visc,
                        0.0,
                        &[],
                        &(),
                    );
                    best = best.min(t.elapsed().as_secs_f64());
                }
                (best, out)
            }};
        }
        let (force_s, out) = best_of_three!(false);
        let (fused_s, _) = best_of_three!(true);
        let pairs: u64 = out.iter().map(|f| f.pairs as u64).sum();
        let same = same_group_pairs(&bnd, &p, &groups);
        println!(
            "{:>6} {:>9.3} {:>12.3e} {:>9.1}% {:>10.3} {:>11.3} {:>12.1} {:>10.2} {:>11.1}%",
            nn,
            force_s,
            pairs as f64 / force_s / threads as f64,
            100.0 * search_s / force_s,
            grad_s,
            fused_s,
            pairs as f64 / n as f64,
            scanned as f64 / pairs as f64,
            100.0 * same as f64 / pairs as f64
        );
    }
    Ok(())
}

/// The ordered pairs (a, b), a ≠ b, with r_ab < max(H_a, H_b) whose two
/// ends are members of one group, by direct count within each group.
fn same_group_pairs<B: Boundary>(bnd: &B, p: &Particles, groups: &[Group]) -> u64 {
    groups
        .par_iter()
        .map(|g| {
            let mut k = 0u64;
            for a in g.range() {
                for b in g.range() {
                    let d = [0, 1, 2].map(|d| bnd.separation(p.pos[a][d] - p.pos[b][d], d));
                    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    let h = p.h[a].max(p.h[b]);
                    k += (a != b && r2 < h * h) as u64;
                }
            }
            k
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Open;

    #[test]
    fn same_group_pairs_counts_both_ends_of_pairs_inside_a_group() {
        // Group 0: particles 0 and 1 half apart (within 0's H = 0.6, not
        // 1's), 2 beyond both. Group 1: 3 and 4 within both H; 4 and 2
        // (another group) within 4's H, which is not counted.
        let pos = vec![
            [0.0; 3],
            [0.5, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.2, 0.0, 0.0],
            [2.25, 0.0, 0.0],
        ];
        let mut p = Particles::new(
            (1..=5).collect(),
            pos,
            vec![[0.0; 3]; 5],
            vec![1.0; 5],
            vec![1.0; 5],
        );
        p.h = vec![0.6, 0.1, 0.1, 0.1, 0.4];
        let group = |start, end| Group {
            start,
            end,
            centre: [0.0; 3],
            extent: 0.0,
            half: [0.0; 3],
        };
        let groups = [group(0, 3), group(3, 5)];
        assert_eq!(same_group_pairs(&Open, &p, &groups), 4);
        // One group of all five: 0–1, 2–4 and 3–4, both ways (2 and 3
        // are 0.2 apart, beyond both H).
        assert_eq!(same_group_pairs(&Open, &p, &[group(0, 5)]), 6);
    }
}
