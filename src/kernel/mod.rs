//! SPH kernels in 3D with compact support radius `H` (docs/design.md §3).
//!
//! Every kernel is written as W(r, H) = σ / H³ · f(q) with q = r / H ≤ 1 and
//! f(q) = 0 for q ≥ 1. The pair loops work with the shape f and two derived
//! shapes, so that one code path serves value, radial gradient and the
//! derivative with respect to H:
//!
//! * `f(q)`            — the shape itself,
//! * `df_over_q(q)`    — f'(q) / q, finite at q = 0, so that
//!   ∇_a W_ab = σ / H⁵ · df_over_q(q) · (x_a − x_b) needs no division by r,
//! * ∂W/∂H = −σ / H⁴ · (3 f + q f').
//!
//! The second derivative `d2f(q)` = f''(q) serves the second-order
//! corrections: ∂²W/∂x_i∂x_j = σ/H⁵ [(f'' − f'/q) s_i s_j / r² + f'/q δ_ij]
//! with s = x_a − x_b.
//!
//! Kernels are zero-sized types: the choice is made once, at dispatch, and
//! the loops are monomorphised.

mod cubic_spline;
mod wendland_c2;
mod wendland_c4;
mod wendland_c6;

pub mod softening;

#[cfg(test)]
mod tests;

pub use cubic_spline::CubicSpline;
pub use wendland_c2::WendlandC2;
pub use wendland_c4::WendlandC4;
pub use wendland_c6::WendlandC6;

pub use softening::Softening;

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A 3D SPH kernel with compact support radius H.
pub trait Kernel: Copy + Default + Send + Sync + 'static {
    /// Name as written in scene files.
    const NAME: &'static str;
    /// Normalisation σ in W = σ / H³ f(q).
    const SIGMA: f64;

    /// The shape f(q); must return 0 for q ≥ 1 and accept q clamped to 1.
    fn f(q: f64) -> f64;

    /// f'(q) / q, finite for all q ∈ [0, 1].
    fn df_over_q(q: f64) -> f64;

    /// f''(q), for the second-order corrections (MSPH) and their tests.
    fn d2f(q: f64) -> f64;

    /// f'(q).
    #[inline(always)]
    fn df(q: f64) -> f64 {
        q * Self::df_over_q(q)
    }

    /// W(r, H).
    #[inline(always)]
    fn w(r: f64, h: f64) -> f64 {
        let q = (r / h).min(1.0);
        Self::SIGMA / (h * h * h) * Self::f(q)
    }

    /// ∂W/∂r (r, H).
    #[inline(always)]
    fn dw_dr(r: f64, h: f64) -> f64 {
        let q = (r / h).min(1.0);
        Self::SIGMA / (h * h * h * h) * Self::df(q)
    }

    /// ∂W/∂H (r, H) = −σ / H⁴ (3 f + q f').
    #[inline(always)]
    fn dw_dh(r: f64, h: f64) -> f64 {
        let q = (r / h).min(1.0);
        -Self::SIGMA / (h * h * h * h) * (3.0 * Self::f(q) + q * Self::df(q))
    }

    /// The self-contribution to the mass-weighted neighbour number,
    /// (4π/3) H³ W(0, H) = (4π/3) σ f(0): a particle alone in its kernel
    /// already "has" this many neighbours.
    fn self_neighbours() -> f64 {
        4.0 * PI / 3.0 * Self::SIGMA * Self::f(0.0)
    }
}

/// The kernel choice of a scene (`[sph] kernel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Wendland (1995) C2.
    WendlandC2,
    /// Wendland (1995) C4, the default.
    #[default]
    WendlandC4,
    /// Wendland (1995) C6.
    WendlandC6,
    /// M4 cubic spline (Monaghan & Lattanzio 1985), for comparison only.
    CubicSpline,
}

impl KernelKind {
    /// The kernel's self-contribution (4π/3) σ f(0).
    pub fn self_neighbours(self) -> f64 {
        match self {
            KernelKind::WendlandC2 => WendlandC2::self_neighbours(),
            KernelKind::WendlandC4 => WendlandC4::self_neighbours(),
            KernelKind::WendlandC6 => WendlandC6::self_neighbours(),
            KernelKind::CubicSpline => CubicSpline::self_neighbours(),
        }
    }

    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::WendlandC2 => WendlandC2::NAME,
            KernelKind::WendlandC4 => WendlandC4::NAME,
            KernelKind::WendlandC6 => WendlandC6::NAME,
            KernelKind::CubicSpline => CubicSpline::NAME,
        }
    }

    /// All kernels, for tests and help texts.
    pub const ALL: [KernelKind; 4] = [
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::WendlandC6,
        KernelKind::CubicSpline,
    ];
}
