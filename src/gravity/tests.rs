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
