//! No correction: the standard particle approximation,
//! ⟨f⟩_a = Σ_b V_b f_b W_ab and ∇f_a = Σ_b V_b (f_b − f_a) ∇_a W_ab
//! (the difference form, exact for a constant; Monaghan 1992, eq. 2.10;
//! Price 2012, eq. 77).

use super::{plain_gradient, Correction, CorrectionKind, Interpolant, Neighbourhood, Pair};

/// The uncorrected kernel.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoCorrection;

impl Correction for NoCorrection {
    const KIND: CorrectionKind = CorrectionKind::None;
    const WIDTH: usize = 0;
    const NEEDS_W: bool = false;
    const CONSERVATIVE: bool = true;

    fn build(_nb: &Neighbourhood, _out: &mut [f64]) -> f64 {
        1.0
    }

    #[inline(always)]
    fn gradient(_data: &[f64], pair: &Pair) -> crate::math::Vec3 {
        plain_gradient(pair)
    }

    fn interpolate(nb: &Neighbourhood, _data: &[f64], f: &[f64], fa: f64) -> Interpolant {
        let mut out = Interpolant::default();
        for j in 0..nb.len() {
            out.f += nb.vol[j] * f[j] * nb.w[j];
            let c = nb.vol[j] * (f[j] - fa) * -nb.dw[j];
            for k in 0..3 {
                out.grad[k] += c * nb.d[k][j];
            }
        }
        out
    }
}
