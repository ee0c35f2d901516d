//! Uniform random (Poisson) positions: the most disordered distribution,
//! for which σ(M0) falls as n^{-1/2} (Zhu, Hernquist & Li 2015, §3).

use super::Rng;
use crate::math::Vec3;

/// `n` seeded uniform positions in `[0, size)`.
pub fn random_positions(n: usize, size: Vec3, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let mut p = [0.0; 3];
            for d in 0..3 {
                // Guard the (rounding-only) case u · L == L.
                p[d] = (rng.uniform() * size[d]).min(size[d] * (1.0 - f64::EPSILON));
            }
            p
        })
        .collect()
}
