//! Shepard interpolation (Shepard 1968): the kernel divided by the
//! partition of unity, W̃_ab = W_ab / M0_a, which reproduces a constant
//! exactly. As a correction of the run it is the density filter of
//! Colagrossi & Landrini (2003, eq. 16): ρ̃_a = ρ_a / S_a with the Shepard
//! factor S_a = M0_a = Σ_b (m_b/ρ_b) W_ab, so that every later loop reads
//! the volumes V_a S_a. The factor is computed with the uncorrected
//! volumes; [`super::consistent_shepard`] removes that inconsistency.
//! The equations of motion keep their conservative form.

use super::{
    plain_gradient, shepard_interpolant, Correction, CorrectionKind, Interpolant, Neighbourhood,
    Pair,
};

/// Shepard-normalised volumes.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shepard;

impl Correction for Shepard {
    const KIND: CorrectionKind = CorrectionKind::Shepard;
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
