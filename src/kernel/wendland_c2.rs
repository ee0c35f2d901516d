//! Wendland C2 in 3D: W = 21/(2π H³) (1−q)⁴ (1+4q)
//! (Wendland 1995; Dehnen & Aly 2012, Table 1).

use super::Kernel;
use std::f64::consts::PI;

/// Wendland C2 kernel.
#[derive(Debug, Clone, Copy, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland_c2";
    const SIGMA: f64 = 21.0 / (2.0 * PI);

    #[inline(always)]
    fn f(q: f64) -> f64 {
        let t = 1.0 - q;
        let t2 = t * t;
        t2 * t2 * (1.0 + 4.0 * q)
    }

    /// f' = −20 q (1−q)³.
    #[inline(always)]
    fn df_over_q(q: f64) -> f64 {
        let t = 1.0 - q;
        -20.0 * t * t * t
    }

    /// f'' = −20 (1−q)² (1 − 4q).
    #[inline(always)]
    fn d2f(q: f64) -> f64 {
        let t = 1.0 - q;
        -20.0 * t * t * (1.0 - 4.0 * q)
    }
}
