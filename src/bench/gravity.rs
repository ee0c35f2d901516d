//! The gravity benchmark: the octree walk against direct summation on a
//! Plummer sphere (G = M = a = 1) with fixed Wendland C4 softening, for
//! several opening criteria: percentiles of the relative acceleration error
//! |a_tree − a_direct| / |a_direct| and the tree's time relative to direct
//! summation, measured in one run.

use super::BenchArgs;
use crate::gravity::{direct_sum, field, field_grouped, Octree, Opening};
use crate::kernel::WendlandC4;
use crate::math::norm;
use crate::problems::plummer;
use crate::Result;
use std::time::Instant;

/// Softening length (the kernel's support radius) of the benchmark, in
/// units of the Plummer radius: a Plummer-equivalent 0.01 a.
const EPS: f64 = 0.01 * 55.0 / 16.0;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let k = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[k]
}

pub(super) fn run(args: &BenchArgs, threads: usize) -> Result<()> {
    let n = args.n_particles.min(50_000) as usize;
    let (pos, _) = plummer(n, 1);
    let mass = vec![1.0 / n as f64; n];
    let eps = vec![EPS; n];
    let t = Instant::now();
    let (a_ref, _) = direct_sum::<WendlandC4>(&pos, &mass, &eps, 1.0);
    let direct_s = t.elapsed().as_secs_f64();
    let a_mag: Vec<f64> = a_ref.iter().map(|a| norm(*a)).collect();
    println!(
        "gravity benchmark: Plummer sphere, N = {n} (at most 50k: direct summation is the \
         reference), Wendland C4 softening ε = {EPS:.4} (Plummer-equivalent 0.01 a), \
         {threads} thread(s); direct summation {direct_s:.3} s"
    );
    println!(
        "{:<22} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12} {:>10}",
        "opening",
        "walk",
        "p50",
        "p90",
        "p99",
        "max",
        "inter/part",
        "tree s",
        "tree/direct",
        "per core/s"
    );
    let index: Vec<usize> = (0..n).collect();
    let cases = [
        ("geometric θ = 0.7", Opening::Geometric { theta: 0.7 }),
        ("geometric θ = 0.5", Opening::Geometric { theta: 0.5 }),
        ("geometric θ = 0.3", Opening::Geometric { theta: 0.3 }),
        ("relative α = 0.005", Opening::Relative { tolerance: 0.005 }),
        (
            "relative α = 0.0025",
            Opening::Relative { tolerance: 0.0025 },
        ),
        ("relative α = 0.001", Opening::Relative { tolerance: 0.001 }),
    ];
    for (name, opening) in cases {
        let old = matches!(opening, Opening::Relative { .. }).then_some(&a_mag[..]);
        for grouped in [false, true] {
            let t = Instant::now();
            let tree = Octree::build(&pos, &mass, &eps);
            let f = match grouped {
                true => field_grouped::<WendlandC4>(&tree, &[&tree], opening, old, 1.0, None),
                false => field::<WendlandC4>(&[&tree], &pos, &eps, Some(&index), opening, old, 1.0),
            };
            let tree_s = t.elapsed().as_secs_f64();
            let mut err: Vec<f64> = f
                .acc
                .iter()
                .zip(&a_ref)
                .map(|(x, y)| norm([x[0] - y[0], x[1] - y[1], x[2] - y[2]]) / norm(*y))
                .collect();
            err.sort_by(f64::total_cmp);
            let inter: u64 = f.interactions.iter().map(|&c| c as u64).sum();
            println!(
                "{:<22} {:>8} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10} {:>10.3} {:>12.4} {:>10.2e}",
                name,
                if grouped { "group" } else { "particle" },
                percentile(&err, 0.5),
                percentile(&err, 0.9),
                percentile(&err, 0.99),
                err[n - 1],
                inter / n as u64,
                tree_s,
                tree_s / direct_s,
                inter as f64 / tree_s / threads as f64
            );
        }
    }
    Ok(())
}
