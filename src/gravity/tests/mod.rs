//! Tree against direct summation on seeded particle sets, with the error
//! percentiles printed (`cargo test --release --lib gravity -- --nocapture`).

use super::*;
use crate::kernel::WendlandC4;
use crate::math::{norm, sub, Vec3};
use crate::problems::Rng;
use std::sync::OnceLock;

const N: usize = 5000;

/// A particle set with its direct-summation reference.
struct Case {
    pos: Vec<Vec3>,
    mass: Vec<f64>,
    eps: Vec<f64>,
    acc: Vec<Vec3>,
    pot: Vec<f64>,
}

impl Case {
    fn new(pos: Vec<Vec3>, eps_scale: f64, seed: u64) -> Case {
        let mut rng = Rng::new(seed);
        let n = pos.len();
        let mass: Vec<f64> = (0..n).map(|_| (0.5 + rng.uniform()) / n as f64).collect();
        let eps: Vec<f64> = (0..n).map(|_| eps_scale * (0.5 + rng.uniform())).collect();
        let (acc, pot) = direct_sum::<WendlandC4>(&pos, &mass, &eps, 1.0);
        Case {
            pos,
            mass,
            eps,
            acc,
            pot,
        }
    }

    fn tree(&self, opening: Opening, a_old: Option<&[f64]>) -> (Vec<Vec3>, Vec<f64>) {
        let tree = Octree::build(&self.pos, &self.mass, &self.eps);
        let index: Vec<usize> = (0..self.pos.len()).collect();
        accelerations::<WendlandC4>(
            &tree,
            &self.pos,
            &self.eps,
            Some(&index),
            opening,
            a_old,
            1.0,
        )
    }

    /// 50th, 90th, 99th percentiles and maximum of |a_tree − a_direct| / |a_direct|.
    fn errors(&self, name: &str, acc: &[Vec3]) -> [f64; 4] {
        let mut e: Vec<f64> = acc
            .iter()
            .zip(&self.acc)
            .map(|(a, b)| norm(sub(*a, *b)) / norm(*b))
            .collect();
        e.sort_by(|a, b| a.total_cmp(b));
        let at = |p: f64| e[((p * e.len() as f64) as usize).min(e.len() - 1)];
        let r = [at(0.5), at(0.9), at(0.99), e[e.len() - 1]];
        println!(
            "gravity accuracy {name}: p50 {:.2e} p90 {:.2e} p99 {:.2e} max {:.2e}",
            r[0], r[1], r[2], r[3]
        );
        r
    }
}

fn uniform() -> &'static Case {
    static CASE: OnceLock<Case> = OnceLock::new();
    CASE.get_or_init(|| {
        let mut rng = Rng::new(2024);
        let pos = (0..N)
            .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
            .collect();
        Case::new(pos, 0.01, 1)
    })
}

/// Plummer-like sphere: r = (u^(−2/3) − 1)^(−1/2), redrawn beyond r = 10.
fn plummer() -> &'static Case {
    static CASE: OnceLock<Case> = OnceLock::new();
    CASE.get_or_init(|| {
        let mut rng = Rng::new(77);
        let mut pos = Vec::with_capacity(N);
        while pos.len() < N {
            let u = rng.uniform();
            if u <= 0.0 {
                continue;
            }
            let r = (u.powf(-2.0 / 3.0) - 1.0).powf(-0.5);
            if r > 10.0 {
                continue;
            }
            let z = 2.0 * rng.uniform() - 1.0;
            let phi = 2.0 * std::f64::consts::PI * rng.uniform();
            let s = (1.0 - z * z).sqrt();
            pos.push([r * s * phi.cos(), r * s * phi.sin(), r * z]);
        }
        Case::new(pos, 0.02, 2)
    })
}

fn geometric(theta: f64) -> Opening {
    Opening::Geometric { theta }
}

#[test]
fn tree_matches_direct_at_theta_half() {
    for (name, case) in [("uniform", uniform()), ("plummer", plummer())] {
        let (acc, _) = case.tree(geometric(0.5), None);
        let e = case.errors(&format!("{name} geometric θ=0.5"), &acc);
        // Measured 3.9e-3 (uniform), 3.0e-3 (Plummer); monopole only: 1.6e-2.
        assert!(e[2] < 6e-3, "{name}: p99 {:e}", e[2]);
    }
}

#[test]
fn tree_matches_direct_at_theta_0_3() {
    for (name, case) in [("uniform", uniform()), ("plummer", plummer())] {
        let (acc, _) = case.tree(geometric(0.3), None);
        let e = case.errors(&format!("{name} geometric θ=0.3"), &acc);
        // Measured 5.8e-4 (uniform), 3.7e-4 (Plummer).
        assert!(e[2] < 1e-3, "{name}: p99 {:e}", e[2]);
    }
}

#[test]
fn relative_criterion_with_old_accelerations() {
    for (name, case) in [("uniform", uniform()), ("plummer", plummer())] {
        let a_old: Vec<f64> = case.acc.iter().map(|a| norm(*a)).collect();
        let (acc, _) = case.tree(Opening::Relative { tolerance: 0.0025 }, Some(&a_old));
        let e = case.errors(&format!("{name} relative α=0.0025"), &acc);
        // Measured 1.1e-3 (uniform), 1.3e-3 (Plummer).
        assert!(e[2] < 2.5e-3, "{name}: p99 {:e}", e[2]);
    }
}

#[test]
fn relative_without_old_accelerations_is_geometric_half() {
    let case = uniform();
    let rel = case.tree(Opening::Relative { tolerance: 0.0025 }, None);
    let geo = case.tree(geometric(0.5), None);
    assert_eq!(rel, geo);
}

#[test]
fn theta_zero_reproduces_direct_summation() {
    for case in [uniform(), plummer()] {
        let (acc, pot) = case.tree(geometric(0.0), None);
        for i in 0..acc.len() {
            let e = norm(sub(acc[i], case.acc[i])) / norm(case.acc[i]);
            assert!(e < 1e-12, "particle {i}: {e:e}");
            assert!(((pot[i] - case.pot[i]) / case.pot[i]).abs() < 1e-12);
        }
    }
}

#[test]
fn tree_potential_close_to_direct() {
    for (name, case) in [("uniform", uniform()), ("plummer", plummer())] {
        let (_, pot) = case.tree(geometric(0.5), None);
        let worst = pot
            .iter()
            .zip(&case.pot)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        println!("gravity potential {name} θ=0.5: max relative error {worst:.2e}");
        assert!(worst < 1e-3, "{name}: {worst:e}");
    }
}

#[test]
fn tree_total_force_nearly_zero() {
    for (name, case) in [("uniform", uniform()), ("plummer", plummer())] {
        let (acc, _) = case.tree(geometric(0.5), None);
        let mut total = [0.0; 3];
        let mut scale = 0.0;
        for (a, m) in acc.iter().zip(&case.mass) {
            for k in 0..3 {
                total[k] += m * a[k];
            }
            scale += m * norm(*a);
        }
        let rel = norm(total) / scale;
        println!("gravity total force {name} θ=0.5: |Σ m a| / Σ m|a| = {rel:.2e}");
        assert!(rel < 1e-3, "{name}: {rel:e}");
    }
}

#[test]
fn outside_targets_without_index_see_every_particle() {
    let case = uniform();
    let tree = Octree::build(&case.pos, &case.mass, &case.eps);
    let targets = [[3.0, 0.5, 0.5], [0.5, 0.5, 0.5]];
    let t_eps = [0.01, 0.01];
    let (acc, pot) =
        accelerations::<WendlandC4>(&tree, &targets, &t_eps, None, geometric(0.0), None, 2.0);
    let soft = Softening::<WendlandC4>::new();
    for (t, x) in targets.iter().enumerate() {
        let mut a = [0.0; 3];
        let mut p = 0.0;
        for b in 0..case.pos.len() {
            let d = sub(*x, case.pos[b]);
            let (g, ph) = soft.pair(norm(d), t_eps[t], case.eps[b]);
            for k in 0..3 {
                a[k] -= 2.0 * case.mass[b] * g * d[k];
            }
            p += 2.0 * case.mass[b] * ph;
        }
        assert!(norm(sub(a, acc[t])) < 1e-12 * norm(a));
        assert!((p - pot[t]).abs() < 1e-12 * p.abs());
    }
}

/// Splits a Plummer set in two halves by x (two "ranks") and checks that
/// the targets of one half, walking the essential tree the other half
/// exports for their boxes, get bit for bit what walking the other half's
/// whole tree gives them. With `mask`, about one in ten of the targets'
/// half is active (individual time steps): the boxes, the groups and the
/// checked targets are the active ones only, and the export shrinks.
fn essential_tree_matches_the_whole_tree(opening: Opening, with_old: bool, mask: bool) {
    let (pos, _) = crate::problems::plummer(6000, 21);
    let mut rng = Rng::new(4);
    let eps: Vec<f64> = (0..pos.len())
        .map(|_| 0.02 + 0.03 * rng.uniform())
        .collect();
    let mass = vec![1.0 / pos.len() as f64; pos.len()];
    let (a, b): (Vec<usize>, Vec<usize>) = (0..pos.len()).partition(|&i| pos[i][0] < 0.1);
    let pick = |idx: &[usize], v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let pos_a: Vec<Vec3> = a.iter().map(|&i| pos[i]).collect();
    let pos_b: Vec<Vec3> = b.iter().map(|&i| pos[i]).collect();
    let (eps_b, mass_a, eps_a) = (pick(&b, &eps), pick(&a, &mass), pick(&a, &eps));
    let tree_a = Octree::build(&pos_a, &mass_a, &eps_a);
    let old: Vec<f64> = pos_b
        .iter()
        .map(|x| 1.0 / (0.1 + norm(*x)).powi(2))
        .collect();
    let a_old = with_old.then_some(&old[..]);
    let flags = random_mask(pos_b.len(), 0.1, 9);
    let active = mask.then_some(&flags[..]);
    let tree_b = Octree::build(&pos_b, &pick(&b, &mass), &eps_b);
    let boxes = essential::target_boxes(&tree_b, a_old, active);
    // A box holds at least a walk group's worth of targets (or a leaf).
    let targets = active.map_or(pos_b.len(), |f| f.iter().filter(|&&x| x).count());
    assert!(boxes.len() > targets / 64, "{} boxes", boxes.len());
    let words = essential::export(&tree_a, &boxes, opening, 1.0);
    let imported = essential::import(&words);
    assert!(
        imported.len() < tree_a.len(),
        "the export is not the whole tree"
    );
    if mask {
        let all = essential::target_boxes(&tree_b, a_old, None);
        let full = essential::import(&essential::export(&tree_a, &all, opening, 1.0));
        assert!(
            imported.len() < full.len(),
            "{} vs {}",
            imported.len(),
            full.len()
        );
        println!(
            "{opening:?} with 10% active: exported {} particles, all active {}",
            imported.len(),
            full.len()
        );
    }
    // The per-target walk at the active targets.
    let on: Vec<usize> = (0..pos_b.len()).filter(|&i| flags[i] || !mask).collect();
    let (pos_on, eps_on) = (
        on.iter().map(|&i| pos_b[i]).collect::<Vec<Vec3>>(),
        pick(&on, &eps_b),
    );
    let old_on = a_old.map(|o| pick(&on, o));
    let (t_old, t_eps) = (old_on.as_deref(), &eps_on[..]);
    let whole = field::<WendlandC4>(&[&tree_a], &pos_on, t_eps, None, opening, t_old, 1.0);
    let essential = field::<WendlandC4>(&[&imported], &pos_on, t_eps, None, opening, t_old, 1.0);
    assert_eq!(whole.acc, essential.acc);
    assert_eq!(whole.potential, essential.potential);
    // The group walk too: every group lies inside one target box. (The
    // group walk leaves out a tree particle whose index is the target's,
    // so the other half's tree is marked foreign, as an import is.)
    let foreign = tree_a.as_foreign();
    let whole = field_grouped::<WendlandC4>(&tree_b, &[&foreign], opening, a_old, 1.0, active);
    let essential = field_grouped::<WendlandC4>(&tree_b, &[&imported], opening, a_old, 1.0, active);
    assert_eq!(whole.acc, essential.acc);
    assert_eq!(whole.potential, essential.potential);
    assert_eq!(whole.interactions, essential.interactions);
    for i in (0..pos_b.len()).filter(|&i| !flags[i] && mask) {
        assert_eq!(whole.acc[i], [0.0; 3]);
        assert_eq!(whole.interactions[i], 0);
    }
    println!(
        "{opening:?}: exported {} of {} particles and {} words",
        imported.len(),
        tree_a.len(),
        words.len()
    );
}

#[test]
fn essential_tree_geometric() {
    essential_tree_matches_the_whole_tree(Opening::Geometric { theta: 0.5 }, false, false);
}

#[test]
fn essential_tree_relative_and_first_step() {
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, true, false);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, false, false);
}

#[test]
fn essential_tree_with_active_subset() {
    essential_tree_matches_the_whole_tree(Opening::Geometric { theta: 0.5 }, false, true);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, true, true);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, false, true);
}

#[test]
fn an_outlier_does_not_pull_in_the_whole_tree() {
    // Two "ranks" split at x = 0; the second one's particle farthest from
    // the cloud is moved to 10⁴ a. Its box is tiny and far, so the export
    // to that rank barely grows (a single bounding box would take in the
    // whole cloud and export everything).
    let (pos, _) = crate::problems::plummer(8000, 8);
    let (a, b): (Vec<Vec3>, Vec<Vec3>) = pos.iter().partition(|x| x[0] < 0.0);
    let tree_a = Octree::build(&a, &vec![1e-4; a.len()], &vec![0.03; a.len()]);
    let exported = |b: &[Vec3]| {
        let tree_b = Octree::build(b, &vec![1e-4; b.len()], &vec![0.03; b.len()]);
        let boxes = essential::target_boxes(&tree_b, None, None);
        let opening = Opening::Geometric { theta: 0.5 };
        essential::import(&essential::export(&tree_a, &boxes, opening, 1.0)).len()
    };
    let before = exported(&b);
    let mut far = b.clone();
    let k = (0..far.len())
        .max_by(|&i, &j| norm(far[i]).total_cmp(&norm(far[j])))
        .unwrap();
    far[k] = [1e4, 0.0, 0.0];
    let after = exported(&far);
    println!("exported {before} -> {after} of {} particles", a.len());
    assert!(before < a.len() / 2, "{before} of {}", a.len());
    assert!(after as f64 <= 1.1 * before as f64, "{before} -> {after}");
}

#[test]
fn group_walk_is_at_least_as_accurate_as_the_particle_walk() {
    let case = plummer();
    let tree = Octree::build(&case.pos, &case.mass, &case.eps);
    let mag: Vec<f64> = case.acc.iter().map(|a| norm(*a)).collect();
    for opening in [
        Opening::Geometric { theta: 0.5 },
        Opening::Relative { tolerance: 0.0025 },
    ] {
        let old = matches!(opening, Opening::Relative { .. }).then_some(&mag[..]);
        let (per_particle, _) = case.tree(opening, old);
        let grouped = field_grouped::<WendlandC4>(&tree, &[&tree], opening, old, 1.0, None);
        let e_p = case.errors("per particle", &per_particle);
        let e_g = case.errors("grouped", &grouped.acc);
        assert!(
            e_g[2] <= e_p[2],
            "{opening:?}: p99 {} vs {}",
            e_g[2],
            e_p[2]
        );
        // The potential of the group walk matches direct summation too.
        let worst = grouped
            .potential
            .iter()
            .zip(&case.pot)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-2, "{opening:?}: potential error {worst}");
    }
}

/// Seeded flags, each set with probability `p`.
fn random_mask(n: usize, p: f64, seed: u64) -> Vec<bool> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| rng.uniform() < p).collect()
}

/// Percentiles of `errors` over the entries `on` only.
fn errors_at(case: &Case, name: &str, acc: &[Vec3], on: &[usize]) -> [f64; 4] {
    let sub = Case {
        pos: Vec::new(),
        mass: Vec::new(),
        eps: Vec::new(),
        acc: on.iter().map(|&i| case.acc[i]).collect(),
        pot: Vec::new(),
    };
    let acc: Vec<Vec3> = on.iter().map(|&i| acc[i]).collect();
    sub.errors(name, &acc)
}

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
    let cut = essential::cut_boxes(&tree, Some(&mag), Some(&mask), GROUP_SIZE as u32);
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

/// `tree_field` and `direct_field` with flags across ranks: rank r keeps
/// the particles i ≡ r (mod ranks) of a Plummer set; on rank 0 one
/// particle in ten is active, on the others none (a rank without targets
/// still takes part in every collective). The active fields match direct
/// summation, masked direct summation matches the unmasked one to the bit,
/// and inactive entries are zero. A process can initialise MPI once, and
/// the point is two ranks, so the test runs itself under `mpirun -n 2`
/// (this test binary, this test only, `CONSPH_TEST_MPI_RANKS` set in the
/// ranks, which then run [`tree_field_across_ranks_on_each_rank`]), with a
/// deadline, and checks that both ranks ran it and passed.
#[test]
fn tree_field_across_ranks_with_active_flags() {
    if std::env::var_os("CONSPH_TEST_MPI_RANKS").is_some() {
        tree_field_across_ranks_on_each_rank();
        return;
    }
    use std::io::Read;
    use std::os::unix::process::CommandExt;
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let name = "gravity::tests::tree_field_across_ranks_with_active_flags";
    let mut c = Command::new("mpirun");
    c.args(["-n", "2"])
        .arg(std::env::current_exe().expect("the test binary"))
        .args(["--exact", name, "--nocapture", "--test-threads", "1"])
        .env("CONSPH_TEST_MPI_RANKS", "2")
        .env("RAYON_NUM_THREADS", "1")
        .process_group(0)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = c
        .spawn()
        .expect("cannot start mpirun (scripts/setup installs mpich)");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let t_out = std::thread::spawn(move || {
        let mut v = String::new();
        let _ = so.read_to_string(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = String::new();
        let _ = se.read_to_string(&mut v);
        v
    });
    // Seconds alone; the margin is for a shared machine.
    let timeout = Duration::from_secs(300);
    let deadline = Instant::now() + timeout;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for mpirun") {
            break s;
        }
        if Instant::now() >= deadline {
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            panic!("mpirun -n 2 did not finish within {timeout:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (out, err) = (t_out.join().unwrap(), t_err.join().unwrap());
    assert!(status.success(), "mpirun -n 2: {status}\n{out}\n{err}");
    // Both ranks ran the body (a filter that matched nothing would pass).
    for rank in 0..2 {
        assert!(
            out.contains(&format!("rank {rank}/2: ")),
            "rank {rank}:\n{out}\n{err}"
        );
    }
    assert_eq!(out.matches("1 passed").count(), 2, "{out}");
    print!("{out}");
}

/// The body of [`tree_field_across_ranks_with_active_flags`], on each rank.
fn tree_field_across_ranks_on_each_rank() {
    let comm = crate::comm::Comm::init();
    let (rank, size) = (comm.rank(), comm.size());
    let case = plummer();
    let mine: Vec<usize> = (rank..case.pos.len()).step_by(size).collect();
    let pick = |v: &[f64]| mine.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let pos: Vec<Vec3> = mine.iter().map(|&i| case.pos[i]).collect();
    let (mass, eps) = (pick(&case.mass), pick(&case.eps));
    let a_old = pick(&case.acc.iter().map(|a| norm(*a)).collect::<Vec<f64>>());
    let mask: Vec<bool> = random_mask(pos.len(), 0.1, 13)
        .into_iter()
        .map(|x| x && rank == 0)
        .collect();
    let opening = Opening::Relative { tolerance: 0.0025 };
    let f = tree_field::<WendlandC4>(
        &comm,
        &pos,
        &mass,
        &eps,
        Some(&a_old),
        opening,
        1.0,
        Some(&mask),
    );
    let on: Vec<usize> = (0..pos.len()).filter(|&i| mask[i]).collect();
    if !on.is_empty() {
        // The field by global index, against the direct sums of the whole set.
        let mut acc = vec![[0.0; 3]; case.pos.len()];
        for &i in &on {
            acc[mine[i]] = f.acc[i];
        }
        let at: Vec<usize> = on.iter().map(|&i| mine[i]).collect();
        let name = format!("tree_field rank {rank}/{size}, 10% active");
        let e = errors_at(case, &name, &acc, &at);
        // Measured on rank 0 of 2: p99 8.16e-4, max 9.12e-4.
        assert!(e[2] < 2e-3 && e[3] < 3e-3, "{e:?}");
    }
    let d_all = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, None);
    let d = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, Some(&mask));
    for i in 0..pos.len() {
        let (fa, fp, fi) = (f.acc[i], f.potential[i], f.interactions[i]);
        if mask[i] {
            assert_eq!(d.acc[i].map(f64::to_bits), d_all.acc[i].map(f64::to_bits));
            assert_eq!(d.potential[i].to_bits(), d_all.potential[i].to_bits());
            assert_eq!(d.interactions[i], d_all.interactions[i]);
            assert!(fi > 0);
        } else {
            assert_eq!((fa, fp, fi), ([0.0; 3], 0.0, 0));
            assert_eq!(
                (d.acc[i], d.potential[i], d.interactions[i]),
                ([0.0; 3], 0.0, 0)
            );
        }
    }
    // No target anywhere.
    let none = vec![false; pos.len()];
    let f = tree_field::<WendlandC4>(&comm, &pos, &mass, &eps, None, opening, 1.0, Some(&none));
    assert!(f.acc.iter().all(|a| *a == [0.0; 3]) && f.interactions.iter().all(|&c| c == 0));
    let d = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, Some(&none));
    assert!(d.acc.iter().all(|a| *a == [0.0; 3]) && d.potential.iter().all(|&p| p == 0.0));
    println!("rank {rank}/{size}: {} active of {}", on.len(), pos.len());
}
