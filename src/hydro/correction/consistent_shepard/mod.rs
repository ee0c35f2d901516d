//! Consistent Shepard interpolation (Reinhardt, Krake, Eberhardt &
//! Weiskopf 2019, ACM TOG 38, 189). The Shepard factor of
//! [`super::shepard`] is computed with uncorrected volumes, but the
//! corrected density then changes them: S_a = Σ_b V⁰_b W_ab, while the
//! volumes in use are V⁰_b S_b. The consistent factor is computed with the
//! corrected volumes themselves,
//!
//!   S_a = Σ_b V⁰_b S_b W_ab,   ρ̃_a = ρ_a / S_a,
//!
//! an eigenproblem S = D W S with D = diag(V⁰), which the paper solves by
//! the power method. Here (`driver::shepard_stage`):
//!
//! 1. S⁽¹⁾ = M0 with the summation volumes V⁰ = m/ρ (plain Shepard);
//! 2. M⁽ᵏ⁾_a = Σ_b V⁰_b S⁽ᵏ⁾_b W_ab, the corrected partition of unity
//!    r_a = M⁽ᵏ⁾_a / S⁽ᵏ⁾_a and its mass-weighted mean λ over the particles;
//! 3. converged when max_a |r_a / λ − 1| ≤ `sph.shepard_tolerance`
//!    (default 1e-6), or stop after `sph.shepard_iterations` (default 30)
//!    power steps; else S⁽ᵏ⁺¹⁾ = c M⁽ᵏ⁾, with c such that the mass-weighted
//!    mean of S stays that of S⁽¹⁾, and repeat.
//!
//! The normalisation keeps the density at the plain Shepard scale (the
//! eigenproblem fixes S only up to a constant); the partition of unity of
//! the corrected kernel W/S with the corrected volumes is r_a, which
//! converges to the constant λ: its scatter σ(M0) is what the iteration
//! drives down. High-frequency noise of the volumes dies in one step (the
//! kernel is a low-pass filter); smooth modes decay only as the ratio of
//! the first eigenvalues, so σ(M0) falls roughly as 1/k: on a glass at
//! n = 64, 30 steps lower it ~400-fold. Each step is one kernel sum over
//! the neighbours: the scheme costs its iterations. Repeated steps smooth
//! the density over ~√k H, which also smears shocks and contacts (the Sod
//! L1 error grows; see docs/corrections.md).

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
