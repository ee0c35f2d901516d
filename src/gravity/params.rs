//! `[gravity]` of a scene: the solver, its opening criterion and the
//! softening. A scene without `[gravity]` has no self-gravity.

use super::walk::Opening;
use serde::{Deserialize, Serialize};

/// How the accelerations are summed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// The octree with monopole + quadrupole nodes (the default).
    #[default]
    Tree,
    /// O(N²) direct summation with the same softening: the reference the
    /// tree is measured against (every rank sees every particle).
    Direct,
}

/// The node-opening criterion of the tree walk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OpeningKind {
    /// l / r > θ (Barnes & Hut 1986).
    Geometric,
    /// G M l² / r⁴ > α |a_old| (Springel 2005, eq. 18); the default.
    #[default]
    Relative,
}

/// Where the softening length comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SofteningKind {
    /// ε = H of each particle, with the energy-conserving correction of
    /// Price & Monaghan (2007) in the SPH force loop.
    Adaptive,
    /// One ε (`softening_length`) for every particle.
    #[default]
    Fixed,
}

/// `[gravity]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityParams {
    /// `"tree"` (default) or `"direct"`.
    #[serde(default)]
    pub solver: SolverKind,
    /// `"relative"` (default) or `"geometric"`.
    #[serde(default)]
    pub opening: OpeningKind,
    /// θ of the geometric criterion (default 0.5).
    #[serde(default = "default_theta")]
    pub theta: f64,
    /// α of the relative criterion (default 0.0025).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// `"fixed"` (default) or `"adaptive"`.
    #[serde(default)]
    pub softening: SofteningKind,
    /// ε of fixed softening: the support radius of the kernel the point
    /// mass is spread over (Newtonian beyond it). Its Plummer-equivalent
    /// length is `plummer_equivalent` × ε (16/55 ε for Wendland C4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub softening_length: Option<f64>,
}

fn default_theta() -> f64 {
    0.5
}

fn default_tolerance() -> f64 {
    0.0025
}

impl Default for GravityParams {
    fn default() -> Self {
        GravityParams {
            solver: SolverKind::default(),
            opening: OpeningKind::default(),
            theta: default_theta(),
            tolerance: default_tolerance(),
            softening: SofteningKind::default(),
            softening_length: None,
        }
    }
}

impl GravityParams {
    /// Checks the values; `hydro` when the scene has `[hydro]`.
    pub fn validate(&self, hydro: bool) -> crate::Result<()> {
        if !(self.theta.is_finite() && self.theta > 0.0 && self.theta < 2.0) {
            return Err(format!(
                "gravity.theta = {}: must lie in (0, 2) (0.5 is the default; smaller is \
                 more accurate)",
                self.theta
            )
            .into());
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(format!(
                "gravity.tolerance = {}: must lie in (0, 1) (0.0025 is the default; smaller \
                 is more accurate)",
                self.tolerance
            )
            .into());
        }
        match (self.softening, self.softening_length) {
            (SofteningKind::Fixed, None) => Err(
                "gravity.softening_length: fixed softening needs a length (the kernel's support \
                 radius, in code units), or set gravity.softening = \"adaptive\" (ε = H)"
                    .into(),
            ),
            (SofteningKind::Fixed, Some(e)) if !(e.is_finite() && e > 0.0) => Err(format!(
                "gravity.softening_length = {e}: must be a positive length (code units)"
            )
            .into()),
            (SofteningKind::Adaptive, Some(_)) => Err(
                "gravity.softening_length is only read with softening = \"fixed\"; drop it \
                 (adaptive softening uses ε = H)"
                    .into(),
            ),
            (SofteningKind::Adaptive, None) if !hydro => Err(
                "gravity.softening = \"adaptive\" needs [hydro]: its correction term \
                 (Price & Monaghan 2007) lives in the SPH force loop; use softening = \
                 \"fixed\" with a softening_length for a scene without gas"
                    .into(),
            ),
            _ => Ok(()),
        }
    }

    /// The walk's opening criterion.
    pub fn opening_criterion(&self) -> Opening {
        match self.opening {
            OpeningKind::Geometric => Opening::Geometric { theta: self.theta },
            OpeningKind::Relative => Opening::Relative {
                tolerance: self.tolerance,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_refusals() {
        let fixed = GravityParams {
            softening_length: Some(0.05),
            ..GravityParams::default()
        };
        assert!(fixed.validate(false).is_ok());
        assert_eq!(
            fixed.opening_criterion(),
            Opening::Relative { tolerance: 0.0025 }
        );
        let e = GravityParams::default()
            .validate(true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gravity.softening_length"), "{e}");
        let adaptive = GravityParams {
            softening: SofteningKind::Adaptive,
            ..GravityParams::default()
        };
        assert!(adaptive.validate(true).is_ok());
        assert!(adaptive
            .validate(false)
            .unwrap_err()
            .to_string()
            .contains("[hydro]"));
        let bad = GravityParams {
            theta: 0.0,
            ..fixed.clone()
        };
        assert!(bad
            .validate(false)
            .unwrap_err()
            .to_string()
            .contains("gravity.theta"));
        let t: GravityParams =
            toml::from_str("opening = \"geometric\"\ntheta = 0.3\nsoftening_length = 0.1").unwrap();
        assert_eq!(t.opening_criterion(), Opening::Geometric { theta: 0.3 });
        assert!(toml::from_str::<GravityParams>("thetta = 0.3").is_err());
    }
}
