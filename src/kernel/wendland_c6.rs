//! Wendland C6 in 3D: W = 1365/(64π H³) (1−q)⁸ (1 + 8q + 25q² + 32q³)
//! (Wendland 1995; Dehnen & Aly 2012, Table 1).

use super::Kernel;
use std::f64::consts::PI;

/// Wendland C6 kernel.
#[derive(Debug, Clone, Copy, Default)]
pub struct WendlandC6;

impl Kernel for WendlandC6 {
    const NAME: &'static str = "wendland_c6";
    const SIGMA: f64 = 1365.0 / (64.0 * PI);

    #[inline(always)]
    fn f(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        let t4 = t2 * t2;
        t4 * t4 * (1.0 + q * (8.0 + q * (25.0 + q * 32.0)))
    }

    /// f' = −22 q (1−q)⁷ (1 + 7q + 16q²).
    #[inline(always)]
    fn df_over_q(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        let t4 = t2 * t2;
        -22.0 * t4 * t2 * t * (1.0 + q * (7.0 + q * 16.0))
    }

    /// f'' = −22 (1−q)⁶ (1 + 6q − 15q² − 160q³).
    #[inline(always)]
    fn d2f(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        -22.0 * t2 * t2 * t2 * (1.0 + q * (6.0 - q * (15.0 + 160.0 * q)))
    }
}
