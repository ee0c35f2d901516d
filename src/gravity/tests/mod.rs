//! Tree against direct summation on seeded particle sets, with the error
//! percentiles printed (`cargo test --release --lib gravity -- --nocapture`).

mod across_ranks;
mod active_subset;
mod essential_tree;
mod tree_vs_direct;

use super::*;
use crate::kernel::{Softening, WendlandC4};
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
