//! Individual time steps: walks, cuts and direct sums over an active
//! subset of the targets, and their timing.

use super::*;

/// Individual time steps: with one particle in ten active, the group walk
/// (what `tree_field` is on one rank: the local tree walked for the local
/// groups) gives the active particles fields as accurate as the walk for
/// every particle, and the inactive ones exactly nothing.
#[test]
fn active_subset_is_as_accurate_as_the_full_walk() {
    let case = plummer();
    let tree = Octree::build(&case.pos, &case.mass, &case.eps);
    let mag: Vec<f64> = case.acc.iter().map(|a| norm(*a)).collect();
    let mask = random_mask(case.pos.len(), 0.1, 31);
    let on: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    assert!(on.len() > 400 && on.len() < 600, "{} active", on.len());
    for (opening, old, p99, max) in [
        (
            Opening::Relative { tolerance: 0.0025 },
            Some(&mag[..]),
            2e-3,
            2e-2,
        ),
        (Opening::Geometric { theta: 0.5 }, None, 3e-3, 1e-2),
    ] {
        let full = field_grouped::<WendlandC4>(&tree, &[&tree], opening, old, 1.0, None);
        let sub = field_grouped::<WendlandC4>(&tree, &[&tree], opening, old, 1.0, Some(&mask));
        let e_full = errors_at(case, "all active, at the 10%", &full.acc, &on);
        let e_sub = errors_at(case, "10% active", &sub.acc, &on);
        assert!(e_sub[2] < p99, "{opening:?}: p99 {:e}", e_sub[2]);
        assert!(e_sub[3] < max, "{opening:?}: max {:e}", e_sub[3]);
        // The groups differ (32 active particles span a larger box, with
        // other smallest |a_old|), so the errors differ particle by
        // particle; at the same percentile they are alike (p99 of ~500).
        assert!(
            e_sub[2] < 1.5 * e_full[2],
            "{opening:?}: p99 {:e} vs {:e} for the full walk",
            e_sub[2],
            e_full[2]
        );
        for &i in &on {
            assert!(sub.interactions[i] > 0);
            let e = ((sub.potential[i] - case.pot[i]) / case.pot[i]).abs();
            assert!(e < 1e-2, "{opening:?}: potential error {e:e}");
        }
        for i in (0..mask.len()).filter(|&i| !mask[i]) {
            assert_eq!(sub.acc[i], [0.0; 3]);
            assert_eq!(sub.potential[i], 0.0);
            assert_eq!(sub.interactions[i], 0);
        }
    }
}

/// The groups of a masked cut hold every active particle once, at most a
/// group's worth each unless a leaf, and no inactive one; every flag set
/// is the cut without flags, box for box.
#[test]
fn masked_cut_covers_the_active_particles_once() {
    let case = plummer();
    let tree = Octree::build(&case.pos, &case.mass, &case.eps);
    let mag: Vec<f64> = case.acc.iter().map(|a| norm(*a)).collect();
    let mask = random_mask(case.pos.len(), 0.1, 5);
    let cut = target_box::cut_boxes(&tree, Some(&mag), Some(&mask), GROUP_SIZE as u32);
    let index = tree.original_indices();
    let mut seen = vec![0u32; mask.len()];
    for (b, range) in &cut.groups {
        let members = &cut.members[range.clone()];
        assert!(!members.is_empty());
        // (Leaves here hold at most DEFAULT_LEAF_SIZE < GROUP_SIZE.)
        assert!(members.len() <= GROUP_SIZE, "{}", members.len());
        let mut a_min = f64::INFINITY;
        for &j in members {
            let (j, i) = (j as usize, index[j as usize]);
            assert!(mask[i]);
            seen[i] += 1;
            let x = tree.positions()[j];
            assert!((0..3).all(|k| b.lo[k] <= x[k] && x[k] <= b.hi[k]));
            assert!(tree.softenings()[j] <= b.eps_max);
            a_min = a_min.min(mag[i]);
        }
        assert_eq!(b.a_min, Some(a_min));
    }
    for i in 0..mask.len() {
        assert_eq!(seen[i], mask[i] as u32, "particle {i}");
    }
    let all = vec![true; mask.len()];
    assert_eq!(
        essential::target_boxes(&tree, Some(&mag), Some(&all)),
        essential::target_boxes(&tree, Some(&mag), None)
    );
    let every = field_grouped::<WendlandC4>(&tree, &[&tree], geometric(0.5), None, 1.0, Some(&all));
    let none = field_grouped::<WendlandC4>(&tree, &[&tree], geometric(0.5), None, 1.0, None);
    assert_eq!(every.acc, none.acc);
    assert_eq!(every.potential, none.potential);
    assert_eq!(every.interactions, none.interactions);
}

/// Direct summation at listed targets is the full sum's, bit for bit.
#[test]
fn masked_direct_summation_is_bit_identical() {
    let case = plummer();
    let mask = random_mask(case.pos.len(), 0.1, 17);
    let on: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    let (acc, pot) = direct_sum_at::<WendlandC4>(&case.pos, &case.mass, &case.eps, &on, 1.0);
    for (k, &i) in on.iter().enumerate() {
        assert_eq!(acc[k].map(f64::to_bits), case.acc[i].map(f64::to_bits));
        assert_eq!(pot[k].to_bits(), case.pot[i].to_bits());
    }
    let (acc, pot) = direct_sum_at::<WendlandC4>(&case.pos, &case.mass, &case.eps, &[], 1.0);
    assert!(acc.is_empty() && pot.is_empty());
}

/// No active particle: no boxes, nothing exported for them, and a field
/// of zeros, without panicking.
#[test]
fn no_active_particle_gives_zeros() {
    let case = plummer();
    let tree = Octree::build(&case.pos, &case.mass, &case.eps);
    let mag: Vec<f64> = case.acc.iter().map(|a| norm(*a)).collect();
    let none = vec![false; case.pos.len()];
    for old in [None, Some(&mag[..])] {
        let boxes = essential::target_boxes(&tree, old, Some(&none));
        assert!(boxes.is_empty());
        assert!(
            essential::import(&essential::export(&tree, &boxes, geometric(0.5), 1.0)).is_empty()
        );
        let opening = Opening::Relative { tolerance: 0.0025 };
        let f = field_grouped::<WendlandC4>(&tree, &[&tree], opening, old, 1.0, Some(&none));
        assert_eq!(f.acc.len(), case.pos.len());
        assert!(f.acc.iter().all(|a| *a == [0.0; 3]));
        assert!(f.potential.iter().all(|&p| p == 0.0));
        assert!(f.interactions.iter().all(|&c| c == 0));
    }
    // An empty tree, with and without flags.
    let empty = Octree::build(&[], &[], &[]);
    assert!(essential::target_boxes(&empty, None, Some(&[])).is_empty());
    let f = field_grouped::<WendlandC4>(&empty, &[&tree], geometric(0.5), None, 1.0, Some(&[]));
    assert!(f.acc.is_empty());
}

/// Time of the one-rank tree field (build + group walk, what `tree_field`
/// does on one rank) on a 100k Plummer sphere with 100%, 10% and 1% of the
/// particles active, picked at random or as the innermost ones (as block
/// time steps would): `cargo test --release --lib active_subset_timing --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn active_subset_timing() {
    use std::time::Instant;
    let n = 100_000;
    let (pos, _) = crate::problems::plummer(n, 1);
    let mass = vec![1.0 / n as f64; n];
    let eps = vec![0.01 * 55.0 / 16.0; n];
    let tree = Octree::build(&pos, &mass, &eps);
    let first = field_grouped::<WendlandC4>(&tree, &[&tree], geometric(0.5), None, 1.0, None);
    let mag: Vec<f64> = first.acc.iter().map(|a| norm(*a)).collect();
    let opening = Opening::Relative { tolerance: 0.0025 };
    let threads = rayon::current_num_threads();
    let mut radii: Vec<f64> = pos.iter().map(|x| norm(*x)).collect();
    radii.sort_by(f64::total_cmp);
    for (p, kind) in [
        (1.0, "all"),
        (0.1, "random"),
        (0.1, "inner"),
        (0.01, "random"),
        (0.01, "inner"),
    ] {
        let mask = match kind {
            "inner" => {
                let r_max = radii[(p * n as f64) as usize];
                pos.iter().map(|x| norm(*x) < r_max).collect()
            }
            _ => random_mask(n, p, 3),
        };
        let active = (p < 1.0).then_some(&mask[..]);
        let targets = active.map_or(n, |a| a.iter().filter(|&&x| x).count());
        let mut best = [f64::INFINITY; 2];
        let mut inter = 0u64;
        for _ in 0..3 {
            let t = Instant::now();
            let tree = Octree::build(&pos, &mass, &eps);
            let build = t.elapsed().as_secs_f64();
            let f = field_grouped::<WendlandC4>(&tree, &[&tree], opening, Some(&mag), 1.0, active);
            let total = t.elapsed().as_secs_f64();
            best = [best[0].min(build), best[1].min(total)];
            inter = f.interactions.iter().map(|&c| c as u64).sum();
        }
        println!(
            "tree field N = {n}, {targets:>6} active ({:>5.1}%, {kind:>6}), {threads} thread(s): \
             {:.4} s (build {:.4} s, walk {:.4} s), {} interactions per target",
            100.0 * targets as f64 / n as f64,
            best[1],
            best[0],
            best[1] - best[0],
            inter / targets as u64
        );
    }
}
