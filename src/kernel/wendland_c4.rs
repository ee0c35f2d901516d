//! Wendland C4 in 3D: W = 495/(32π H³) (1−q)⁶ (1 + 6q + 35q²/3)
//! (Wendland 1995; Dehnen & Aly 2012, Table 1). The default kernel.

use super::Kernel;
use std::f64::consts::PI;

/// Wendland C4 kernel.
#[derive(Debug, Clone, Copy, Default)]
pub struct WendlandC4;

impl Kernel for WendlandC4 {
    const NAME: &'static str = "wendland_c4";
    const SIGMA: f64 = 495.0 / (32.0 * PI);

    #[inline(always)]
    fn f(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        t2 * t2 * t2 * (1.0 + q * (6.0 + q * (35.0 / 3.0)))
    }

    /// f' = −(56/3) q (1−q)⁵ (1 + 5q).
    #[inline(always)]
    fn df_over_q(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        -(56.0 / 3.0) * t2 * t2 * t * (1.0 + 5.0 * q)
    }

    /// f'' = −(56/3) (1−q)⁴ (1 + 4q − 35q²).
    #[inline(always)]
    fn d2f(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        -(56.0 / 3.0) * t2 * t2 * (1.0 + q * (4.0 - 35.0 * q))
    }
}
