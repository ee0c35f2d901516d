//! The iterations for the consistent Shepard factors S = A S / λ, with
//! A S = Σ_b V⁰_b S_b W_ab (one kernel sum over the neighbours, a "pair
//! pass", per product), over the rank's own particles: the Lanczos method
//! in the volume inner product, and the normalised power method it
//! replaced (still used when some particles are inactive, where the
//! product is affine; see the module doc of [`super`]).
//!
//! Lanczos (Lanczos 1950, J. Res. Nat. Bur. Standards 45, 255; Saad,
//! Numerical Methods for Large Eigenvalue Problems, 2nd ed. 2011: §6.2
//! Arnoldi, §6.3 Hermitian Lanczos, here with full reorthogonalisation by
//! classical Gram–Schmidt applied twice): with the inner
//! product ⟨x, y⟩ = Σ_a V⁰_a x_a y_a, A = W D is self-adjoint when
//! W_ab = W_ba (D = diag V⁰), so the Krylov space span{S⁽¹⁾, A S⁽¹⁾, …}
//! yields the dominant eigenvector by Rayleigh–Ritz at the rate of a
//! Chebyshev polynomial on the unwanted spectrum, (1 − √(2δ))ᵏ instead
//! of the power method's (1 − δ)ᵏ for a gap δ = 1 − λ₂/λ₁ (Saad §6.6,
//! the Kaniel–Paige–Saad bounds). The gather kernel W(r_ab, H_a) is symmetric only up to
//! the variation of H; the basis is orthogonalised against every earlier
//! vector (so the small matrix H_k is Hessenberg, not exactly tridiagonal)
//! and the Ritz pair is that of H_k itself, started from the top pair of
//! its symmetric part ([`super::ritz`]), while the residual
//! is that of the exact relation A Q_k = Q_{k+1} H̄_k: the stopping test
//! measures the true r_a = (A S)_a / S_a whatever the asymmetry.

use super::ritz::dominant_eigenpair;

/// The operations of an iteration on the rank's own particles.
pub trait Space {
    /// The kernel sum (A x)_a = Σ_b V⁰_b x_b W_ab of the rank's particles
    /// (one pair pass; the ghosts' x from their owners).
    fn apply(&mut self, x: &[f64]) -> Vec<f64>;
    /// The global sums, over all ranks, of each list of this rank's terms,
    /// with the same bits however the terms are split among ranks.
    fn sums(&self, terms: &[Vec<f64>]) -> Vec<f64>;
    /// The global maximum.
    fn max(&self, x: f64) -> f64;
}

/// What the iteration is asked for: the volumes V⁰ (the inner product),
/// the masses (the mean λ), the step cap and the tolerance on
/// max_a |r_a / λ − 1|.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// V⁰_a = m_a / ρ_a of the rank's particles.
    pub volume: &'a [f64],
    /// m_a.
    pub mass: &'a [f64],
    /// Most products A x after the first factor (`sph.shepard_iterations`).
    pub cap: u32,
    /// The stopping tolerance (`sph.shepard_tolerance`).
    pub tolerance: f64,
}

impl Problem<'_> {
    /// The mass-weighted global mean of x.
    fn mass_mean<S: Space>(&self, sp: &S, x: &[f64]) -> f64 {
        let num: Vec<f64> = self.mass.iter().zip(x).map(|(m, v)| m * v).collect();
        let s = sp.sums(&[num, self.mass.to_vec()]);
        s[0] / s[1].max(f64::MIN_POSITIVE)
    }

    /// ⟨x, y⟩ of every x in `xs` with y, in one reduction.
    fn dots<S: Space>(&self, sp: &S, xs: &[Vec<f64>], y: &[f64]) -> Vec<f64> {
        let terms: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| (0..y.len()).map(|i| self.volume[i] * x[i] * y[i]).collect())
            .collect();
        sp.sums(&terms)
    }

    /// max_a |r_a / λ − 1| of r = m / s, λ the mass mean of r.
    fn worst<S: Space>(&self, sp: &S, m: &[f64], s: &[f64]) -> f64 {
        let r: Vec<f64> = m.iter().zip(s).map(|(m, s)| m / s).collect();
        let lambda = self.mass_mean(sp, &r);
        let w = r
            .iter()
            .map(|r| (r / lambda - 1.0).abs())
            .fold(0.0, f64::max);
        sp.max(w)
    }
}

/// The Krylov basis is restarted from the Ritz vector after this many
/// vectors, bounding the memory at this many fields.
pub const MAX_BASIS: usize = 40;

/// Lanczos from the plain factor `s1`: the Ritz vector S (unnormalised)
/// and the products used, stopping when max_a |r_a/λ − 1| ≤ tolerance or
/// after `cap` products. A must be linear (every particle active).
pub fn lanczos<S: Space>(sp: &mut S, pb: &Problem<'_>, s1: &[f64]) -> (Vec<f64>, u32) {
    restarted_lanczos(sp, pb, s1, MAX_BASIS)
}

/// [`lanczos`] with the basis restarted after `max_basis` vectors.
fn restarted_lanczos<S: Space>(
    sp: &mut S,
    pb: &Problem<'_>,
    s1: &[f64],
    max_basis: usize,
) -> (Vec<f64>, u32) {
    let n = s1.len();
    let norm = |x: &[f64], sp: &S| pb.dots(sp, &[x.to_vec()], x)[0].sqrt();
    let mut start = s1.to_vec();
    // The image A start, when known (after a restart).
    let mut image: Option<Vec<f64>> = None;
    let mut steps = 0u32;
    loop {
        let nrm = norm(&start, sp);
        let mut q: Vec<Vec<f64>> = vec![start.iter().map(|x| x / nrm).collect()];
        let mut h: Vec<Vec<f64>> = Vec::new(); // h[j]: column j of H̄, length j + 2
        loop {
            let j = q.len() - 1;
            let mut w = match image.take() {
                Some(aw) => aw.iter().map(|x| x / nrm).collect(),
                None => {
                    steps += 1;
                    sp.apply(&q[j])
                }
            };
            // Classical Gram–Schmidt, twice ("CGS2": one pass loses orthogonality).
            let mut col = vec![0.0; j + 2];
            for _ in 0..2 {
                let c = pb.dots(sp, &q, &w);
                for (i, qi) in q.iter().enumerate() {
                    for k in 0..n {
                        w[k] -= c[i] * qi[k];
                    }
                    col[i] += c[i];
                }
            }
            col[j + 1] = norm(&w, sp);
            let beta = col[j + 1];
            h.push(col);
            // The Ritz pair: the dominant eigenpair of H_k (k = j + 1).
            let hk: Vec<Vec<f64>> = (0..=j)
                .map(|r| {
                    (0..=j)
                        .map(|c| if r <= c + 1 { h[c][r] } else { 0.0 })
                        .collect()
                })
                .collect();
            let (_, y) = dominant_eigenpair(&hk);
            // S = Q_k y; A S = Q_k (H_k y) + y_j h_{j+1,j} q_{j+1} = … + y_j w.
            let mut s = vec![0.0; n];
            let mut a_s: Vec<f64> = w.iter().map(|x| y[j] * x).collect();
            for (i, qi) in q.iter().enumerate() {
                let hy: f64 = (i.saturating_sub(1)..=j).map(|c| h[c][i] * y[c]).sum();
                for k in 0..n {
                    s[k] += y[i] * qi[k];
                    a_s[k] += hy * qi[k];
                }
            }
            let done = pb.worst(sp, &a_s, &s) <= pb.tolerance || steps >= pb.cap;
            if done || beta == 0.0 {
                return (s, steps);
            }
            if q.len() >= max_basis {
                start = s;
                image = Some(a_s);
                break;
            }
            q.push(w.iter().map(|x| x / beta).collect());
        }
    }
}

/// The normalised power method from `s1`: S⁽ᵏ⁺¹⁾ = c A S⁽ᵏ⁾, c holding the
/// mass mean of S at that of `s1`; the last S and the products used. For
/// an affine A too (inactive neighbours).
pub fn power<S: Space>(sp: &mut S, pb: &Problem<'_>, s1: &[f64]) -> (Vec<f64>, u32) {
    let anchor = pb.mass_mean(sp, s1);
    let mut s = s1.to_vec();
    let mut steps = 0;
    loop {
        let m = sp.apply(&s);
        steps += 1;
        if pb.worst(sp, &m, &s) <= pb.tolerance || steps >= pb.cap {
            return (s, steps);
        }
        let c = anchor / pb.mass_mean(sp, &m);
        s = m.iter().map(|x| c * x).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// One rank: a periodic ring of particles, jittered, with a Gaussian
    /// kernel of fixed width (W_ab = W_ba, positive definite), masses 1/n
    /// and the summation volumes, whose eigenvector is known: S = ρ.
    struct Ring {
        x: Vec<f64>,
        volume: Vec<f64>,
        rho: Vec<f64>,
        width: f64,
        passes: u32,
    }

    impl Ring {
        fn new(n: usize, width: f64) -> Ring {
            // A deterministic jitter (a Weyl sequence) of the lattice.
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 + 0.3 * ((i as f64 * 0.618_034).fract() - 0.5)) / n as f64)
                .collect();
            let mut ring = Ring {
                x,
                volume: vec![0.0; n],
                rho: vec![0.0; n],
                width,
                passes: 0,
            };
            // Masses 1/n, the summation density and V⁰ = m/ρ.
            ring.rho = (0..n)
                .map(|a| (0..n).map(|b| ring.w(a, b) / n as f64).sum())
                .collect();
            ring.volume = ring.rho.iter().map(|r| 1.0 / (n as f64 * r)).collect();
            ring
        }

        fn w(&self, a: usize, b: usize) -> f64 {
            let d = (self.x[a] - self.x[b]).abs();
            let d = d.min(1.0 - d) / self.width;
            (-d * d).exp() / (PI.sqrt() * self.width)
        }
    }

    impl Space for Ring {
        fn apply(&mut self, s: &[f64]) -> Vec<f64> {
            self.passes += 1;
            (0..s.len())
                .map(|a| {
                    (0..s.len())
                        .map(|b| self.volume[b] * s[b] * self.w(a, b))
                        .sum()
                })
                .collect()
        }
        fn sums(&self, terms: &[Vec<f64>]) -> Vec<f64> {
            terms.iter().map(|t| t.iter().sum()).collect()
        }
        fn max(&self, x: f64) -> f64 {
            x
        }
    }

    /// Basis size 0: the power method.
    /// The iterate, its products, its residual max |r/λ − 1| and its
    /// distance to the exact eigenvector ρ, max |S ρ̄ / (ρ S̄) − 1|.
    fn solve(basis: usize, cap: u32, tolerance: f64) -> (Vec<f64>, u32, f64, f64) {
        let mut ring = Ring::new(200, 0.04);
        let mass = vec![1.0; 200];
        let volume = ring.volume.clone();
        let pb = Problem {
            volume: &volume,
            mass: &mass,
            cap,
            tolerance,
        };
        let s1 = ring.apply(&vec![1.0; 200]);
        ring.passes = 0;
        let (s, steps) = match basis {
            0 => power(&mut ring, &pb, &s1),
            b => restarted_lanczos(&mut ring, &pb, &s1, b),
        };
        assert_eq!(ring.passes, steps);
        // The residual of the eigenproblem, by an independent product.
        let m = ring.apply(&s);
        let r: Vec<f64> = m.iter().zip(&s).map(|(m, s)| m / s).collect();
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        let worst = r.iter().map(|r| (r / mean - 1.0).abs()).fold(0.0, f64::max);
        // S_a = ρ_a solves S = A S exactly: Σ_b (m_b/ρ_b) ρ_b W_ab = ρ_a.
        let ratio: Vec<f64> = s.iter().zip(&ring.rho).map(|(s, r)| s / r).collect();
        let rm = ratio.iter().sum::<f64>() / ratio.len() as f64;
        let dist = ratio
            .iter()
            .map(|q| (q / rm - 1.0).abs())
            .fold(0.0, f64::max);
        (s, steps, worst, dist)
    }

    #[test]
    fn lanczos_meets_the_tolerance_in_fewer_products_than_the_power_method() {
        let (s, steps, worst, dist) = solve(MAX_BASIS, 200, 1e-10);
        // Measured: 24 products (one basis), residual 8.6e-11, 1.4e-9 from
        // the exact eigenvector ρ.
        assert!(worst <= 1e-10, "{worst:e}");
        assert!(steps <= 48, "{steps}");
        assert!(dist < 4.5e-9, "{dist:e}");
        // The Perron vector has one sign (the Ritz vector's is free).
        assert!(s.iter().all(|&v| v * s[0] > 0.0), "one sign");
        let (_, p_steps, p_worst, p_dist) = solve(0, 200, 1e-10);
        // Measured: the power method is still at a residual of 1.7e-8,
        // 1.07e-6 from ρ, after 200 products.
        assert!(p_steps == 200, "{p_steps}");
        assert!(
            p_worst > 5.6e-9 && p_dist > 3.6e-7,
            "{p_worst:e} {p_dist:e}"
        );
    }

    #[test]
    fn lanczos_restarts_without_losing_the_iterate() {
        // A basis of 5 vectors, restarted from the Ritz vector (and its
        // known image, at no product) until the tolerance is met.
        let (_, steps, worst, dist) = solve(5, 300, 1e-10);
        // Measured: 84 products, residual 7.7e-11, 1.6e-9 from ρ.
        assert!(worst <= 1e-10, "{worst:e} after {steps}");
        assert!(steps < 250, "{steps}");
        assert!(dist < 5e-9, "{dist:e}");
    }
}
