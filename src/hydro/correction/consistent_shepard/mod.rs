//! Consistent Shepard interpolation (Reinhardt, Krake, Eberhardt &
//! Weiskopf 2019, ACM TOG 38, 189). The Shepard factor of
//! [`super::shepard`] is computed with uncorrected volumes, but the
//! corrected density then changes them: S_a = Σ_b V⁰_b W_ab, while the
//! volumes in use are V⁰_b S_b. The consistent factor is computed with the
//! corrected volumes themselves,
//!
//!   S_a = Σ_b V⁰_b S_b W_ab,   ρ̃_a = ρ_a / S_a,
//!
//! an eigenproblem λ S = W D S with D = diag(V⁰) (λ = 1 at exact
//! consistency), which the paper solves by the power method. Here
//! (`driver::stages::shepard`, the iterations in [`lanczos`]):
//!
//! 1. S⁽¹⁾ = M0 with the summation volumes V⁰ = m/ρ (plain Shepard);
//! 2. the Krylov space of A = W D from S⁽¹⁾, one product A x =
//!    Σ_b V⁰_b x_b W_ab (one kernel sum over the neighbours) per step,
//!    orthonormalised in the volume inner product ⟨x, y⟩ = Σ_a V⁰_a x_a y_a
//!    (Lanczos 1950; Saad, Numerical Methods for Large Eigenvalue Problems,
//!    2nd ed. 2011, §6.3–6.6, with full reorthogonalisation), and the Ritz
//!    vector S⁽ᵏ⁾ of the dominant eigenvalue of the small Hessenberg
//!    matrix H_k, with its image A S⁽ᵏ⁾ from the Arnoldi relation (no extra
//!    pass): the corrected partition of unity r_a = (A S⁽ᵏ⁾)_a / S⁽ᵏ⁾_a and
//!    its mass-weighted mean λ over the particles;
//! 3. converged when max_a |r_a / λ − 1| ≤ `sph.shepard_tolerance`
//!    (default 1e-6), or stop after `sph.shepard_iterations` (default 30)
//!    products; S is then scaled so that its mass-weighted mean is that of
//!    S⁽¹⁾.
//!
//! The normalisation keeps the density at the plain Shepard scale (the
//! eigenproblem fixes S only up to a constant); the partition of unity of
//! the corrected kernel W/S with the corrected volumes is r_a, which
//! converges to the constant λ: its scatter σ(M0) is what the iteration
//! drives down. High-frequency noise of the volumes dies in one product
//! (the kernel is a low-pass filter); the smooth modes have eigenvalues
//! just below λ₁, a gap δ that closes with the box's longest wavelength,
//! so the power method's error falls as (1 − δ)ᵏ, in practice about as
//! 1/k, while Krylov's falls as a Chebyshev polynomial on the unwanted
//! spectrum, (1 − √(2δ))ᵏ (Saad §6.6, the Kaniel–Paige–Saad bounds). The gather kernel
//! W(r_ab, H_a) is not exactly symmetric, so the basis is orthogonalised
//! against every earlier vector (Arnoldi, with Gram–Schmidt twice) and
//! the Ritz pair is that of the Hessenberg H_k itself (Rayleigh quotient
//! iteration from the pair of its symmetric part, [`ritz`]); the Ritz
//! pair of the symmetric part alone converges to the wrong vector
//! (measured: σ(M0) 7e-4 at n = 64, a hundred times worse than power).
//!
//! Measured on the 4096-particle glass (Wendland C4; σ(M0) uncorrected
//! 3.06e-3, 1.04e-3, 5.59e-4 at n = 64, 128, 256), products to reach 1 %
//! of the uncorrected σ(M0), and the ratio at the default stop:
//!
//! | n   | power: to 1 % | power: ratio at 30 | Lanczos: to 1 % | Lanczos: stop (tol 1e-6) |
//! |-----|---------------|--------------------|-----------------|--------------------------|
//! | 64  | 11            | 408×               | 6               | 21 products, 18100×      |
//! | 128 | 20            | 208×               | 8               | 17 products, 6670×       |
//! | 256 | 23            | 196×               | 8               | 13 products, 2500×       |
//!
//! On the 16384-particle glass: power reaches 1 % in 22 products at n = 64
//! and not within 30 at n = 128, 256 (117×, 31×, 14.5× at 30); Lanczos in 12,
//! 16, 14 products, and 13600×, 5060×, 2530× at its stop (30, 25, 20).
//!
//! The fixed point is known: with the summation density ρ_a =
//! Σ_b m_b W(r_ab, H_a) and V⁰ = m/ρ, S = ρ solves S = A S exactly
//! (Σ_b (m_b/ρ_b) ρ_b W_ab = ρ_a), and it is positive, hence the Perron
//! vector. The converged ρ̃ = ρ/S is uniform: σ(M0) → 0 by construction,
//! and a flow loses its density structure (the reduced Sod tube at t = 0
//! is flat to 4.8e-8; Sod L1 at t = 0.2: 0.255, against 0.069 with 30
//! power steps and 0.021 uncorrected; docs/corrections.md).
//!
//! Global sums (dot products, means) are fixed-point sums
//! ([`crate::comm::Comm::exact_sums`]), and the small eigenproblem is
//! solved in the same arithmetic on every rank: the factors have the same
//! bits on any number of ranks.
//!
//! When some particles are inactive (individual time steps), their
//! volumes enter every product as constants: A is affine, not linear, and
//! the Krylov space does not apply. That step uses the normalised power
//! method of the paper, S⁽ᵏ⁺¹⁾ = c A S⁽ᵏ⁾ ([`power`]), with the same stop.
//! Each product is one kernel sum; repeated smoothing also smears shocks
//! and contacts (the Sod L1 error grows; see docs/corrections.md).

mod jacobi;
mod lanczos;
mod ritz;

pub use lanczos::{lanczos, power, Problem, Space, MAX_BASIS};

use super::{
    plain_gradient, shepard_interpolant, Correction, CorrectionKind, Interpolant, Neighbourhood,
    Pair,
};

/// Shepard factors computed with the corrected volumes.
#[derive(Debug, Clone, Copy, Default)]
pub struct ConsistentShepard;

impl Correction for ConsistentShepard {
    const KIND: CorrectionKind = CorrectionKind::ConsistentShepard;
    const WIDTH: usize = 0;
    const NEEDS_W: bool = false;
    const CONSERVATIVE: bool = true;
    const SHEPARD: bool = true;

    fn build(_nb: &Neighbourhood, _out: &mut [f64]) -> f64 {
        1.0
    }

    #[inline(always)]
    fn gradient(_data: &[f64], pair: &Pair) -> crate::math::Vec3 {
        plain_gradient(pair)
    }

    fn interpolate(nb: &Neighbourhood, _data: &[f64], f: &[f64], fa: f64) -> Interpolant {
        shepard_interpolant(nb, f, fa)
    }
}
