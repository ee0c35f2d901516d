//! `[sph.neighbours]`: the neighbour number n, fixed or scaled with the
//! total particle number (Zhu, Hernquist & Li 2015, §5: n ∝ N^0.5 for the
//! joint limit N → ∞, h → 0, n → ∞).

use crate::kernel::KernelKind;
use serde::{Deserialize, Serialize};

/// How n is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// n as given (or the kernel's default).
    #[default]
    Fixed,
    /// n = n_ref (N / n_particles_ref)^exponent, clamped to [n_min, n_max].
    Zhu,
}

/// `[sph.neighbours]` of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourParams {
    /// Fixed n (mass-weighted neighbour number within the support H).
    /// Default: 100 (C2), 200 (C4), 300 (C6), 64 (cubic spline).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<f64>,
    /// "fixed" (default) or "zhu".
    #[serde(default)]
    pub scaling: Scaling,
    /// Zhu scaling: n at `n_particles_ref`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_ref: Option<f64>,
    /// Zhu scaling: the reference particle number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_particles_ref: Option<f64>,
    /// Zhu scaling exponent (default 0.5).
    #[serde(default = "default_exponent")]
    pub exponent: f64,
    /// Zhu scaling: lower clamp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_min: Option<f64>,
    /// Zhu scaling: upper clamp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_max: Option<f64>,
}

fn default_exponent() -> f64 {
    0.5
}

impl Default for NeighbourParams {
    fn default() -> Self {
        NeighbourParams {
            n: None,
            scaling: Scaling::Fixed,
            n_ref: None,
            n_particles_ref: None,
            exponent: default_exponent(),
            n_min: None,
            n_max: None,
        }
    }
}

/// The default fixed n of a kernel: enough neighbours for a density error
/// below ~1e-3 and no pairing (Dehnen & Aly 2012, §4 and Fig. 6).
pub fn default_n(kernel: KernelKind) -> f64 {
    match kernel {
        KernelKind::WendlandC2 => 100.0,
        KernelKind::WendlandC4 => 200.0,
        KernelKind::WendlandC6 => 300.0,
        KernelKind::CubicSpline => 64.0,
    }
}

impl NeighbourParams {
    /// The n of a run with `n_total` particles; errors name the key.
    pub fn resolve(&self, kernel: KernelKind, n_total: u64) -> crate::Result<f64> {
        let n = match self.scaling {
            Scaling::Fixed => {
                if self.n_ref.is_some() || self.n_particles_ref.is_some() {
                    return Err("sph.neighbours.n_ref and n_particles_ref only apply with \
                                scaling = \"zhu\""
                        .into());
                }
                self.n.unwrap_or(default_n(kernel))
            }
            Scaling::Zhu => {
                if self.n.is_some() {
                    return Err(
                        "sph.neighbours.n is fixed, but scaling = \"zhu\" derives n \
                                from n_ref and n_particles_ref: give one or the other"
                            .into(),
                    );
                }
                let (Some(n_ref), Some(n_part_ref)) = (self.n_ref, self.n_particles_ref) else {
                    return Err("scaling = \"zhu\" needs sph.neighbours.n_ref and \
                                sph.neighbours.n_particles_ref (n = n_ref (N / \
                                n_particles_ref)^exponent)"
                        .into());
                };
                if !(n_ref > 0.0 && n_part_ref > 0.0 && self.exponent.is_finite()) {
                    return Err(
                        "sph.neighbours.n_ref and n_particles_ref must be positive, \
                                exponent finite"
                            .into(),
                    );
                }
                let mut n = n_ref * (n_total as f64 / n_part_ref).powf(self.exponent);
                if let Some(lo) = self.n_min {
                    n = n.max(lo);
                }
                if let Some(hi) = self.n_max {
                    n = n.min(hi);
                }
                n
            }
        };
        let floor = 3.0 * kernel.self_neighbours();
        if !(n.is_finite() && n >= floor) {
            return Err(format!(
                "sph.neighbours.n = {n}: below 3 × the {} kernel's self-contribution \
                 ((4π/3) H³ W(0) = {:.2}), so the particle itself would make up a third or \
                 more of its own density and the h solve is ill-posed; use n ≥ {}",
                kernel.name(),
                kernel.self_neighbours(),
                floor.ceil()
            )
            .into());
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zhu_scaling_grows_as_sqrt_n() {
        let p = NeighbourParams {
            scaling: Scaling::Zhu,
            n_ref: Some(100.0),
            n_particles_ref: Some(1e4),
            exponent: 0.5,
            ..Default::default()
        };
        let n = p.resolve(KernelKind::WendlandC4, 1_000_000).unwrap();
        assert!((n - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_neighbours_refused_with_reason() {
        let p = NeighbourParams {
            n: Some(40.0),
            ..Default::default()
        };
        let e = p.resolve(KernelKind::WendlandC4, 1000).unwrap_err();
        assert!(e.to_string().contains("self-contribution"), "{e}");
        assert!(p.resolve(KernelKind::CubicSpline, 1000).is_ok());
    }

    #[test]
    fn default_is_at_least_100_for_c4() {
        let n = NeighbourParams::default()
            .resolve(KernelKind::WendlandC4, 1000)
            .unwrap();
        assert!(n >= 100.0);
    }
}
