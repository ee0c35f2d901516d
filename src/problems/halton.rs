//! The Halton low-discrepancy sequence in bases 2, 3, 5 (Halton 1960),
//! shifted by a seeded Cranley–Patterson rotation (Cranley & Patterson
//! 1976), which keeps the set low-discrepancy on the torus of a periodic
//! box. For such quasi-ordered sets σ(M0) falls close to n^{-1} (Zhu,
//! Hernquist & Li 2015, Fig. 2).

use super::Rng;
use crate::math::Vec3;

/// The radical inverse of `i` in `base`: the digits of i mirrored about the
/// radix point.
pub fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut x = 0.0;
    while i > 0 {
        x += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    x
}

/// `n` Halton points (indices 1 … n) in `[0, size)`, rotated by a shift
/// drawn from `seed`; seed 0 gives the plain sequence.
pub fn halton_positions(n: usize, size: Vec3, seed: u64) -> Vec<Vec3> {
    let shift = if seed == 0 {
        [0.0; 3]
    } else {
        let mut rng = Rng::new(seed);
        [rng.uniform(), rng.uniform(), rng.uniform()]
    };
    let bases = [2, 3, 5];
    (1..=n as u64)
        .map(|i| {
            let mut p = [0.0; 3];
            for d in 0..3 {
                let t = radical_inverse(i, bases[d]) + shift[d];
                let t = if t >= 1.0 { t - 1.0 } else { t };
                p[d] = (t * size[d]).min(size[d] * (1.0 - f64::EPSILON));
            }
            p
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_base_2() {
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(2, 2), 0.25);
        assert_eq!(radical_inverse(3, 2), 0.75);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
    }

    #[test]
    fn halton_fills_octants_evenly() {
        let pos = halton_positions(8000, [1.0; 3], 7);
        let mut counts = [0usize; 8];
        for p in &pos {
            let o =
                (p[0] >= 0.5) as usize * 4 + (p[1] >= 0.5) as usize * 2 + (p[2] >= 0.5) as usize;
            counts[o] += 1;
        }
        for c in counts {
            assert!((c as i64 - 1000).abs() < 20, "octant count {c}");
        }
    }
}
