//! M4 cubic spline (Monaghan & Lattanzio 1985) written with support radius
//! H = 2h: W = 8/(π H³) {1 − 6q² + 6q³ (q < ½); 2(1−q)³ (½ ≤ q < 1)}.
//! For comparison only: it is prone to the pairing instability at the large
//! neighbour numbers consph is built for (Dehnen & Aly 2012).

use super::Kernel;
use std::f64::consts::PI;

/// Cubic spline kernel.
#[derive(Debug, Clone, Copy, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic_spline";
    const SIGMA: f64 = 8.0 / PI;

    #[inline(always)]
    fn f(q: f64) -> f64 {
        let t = 1.0 - q;
        let outer = 2.0 * t * t * t;
        let inner = 1.0 - 6.0 * q * q + 6.0 * q * q * q;
        if q < 0.5 {
            inner
        } else {
            outer
        }
    }

    /// f' = −12q + 18q² (q < ½); −6(1−q)² (q ≥ ½).
    #[inline(always)]
    fn df_over_q(q: f64) -> f64 {
        let t = 1.0 - q;
        let inner = -12.0 + 18.0 * q;
        // q ≥ ½ on this branch, so the division is safe; max() keeps the
        // unselected lane finite at q = 0.
        let outer = -6.0 * t * t / q.max(0.5);
        if q < 0.5 {
            inner
        } else {
            outer
        }
    }

    /// f'' = −12 + 36q (q < ½); 12(1−q) (q ≥ ½).
    #[inline(always)]
    fn d2f(q: f64) -> f64 {
        if q < 0.5 {
            -12.0 + 36.0 * q
        } else {
            12.0 * (1.0 - q)
        }
    }
}
