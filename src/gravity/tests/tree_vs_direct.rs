//! The walk against direct summation: accuracy at several opening
//! angles and criteria, the potential, momentum, and the grouped walk.

use super::*;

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
