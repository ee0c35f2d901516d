//! `[sph]`: the kernel, the neighbour number, the h solve and the
//! consistency correction.

use super::neighbour_number::NeighbourParams;
use crate::hydro::correction::{CorrectionKind, CorrectionParams};
use crate::kernel::KernelKind;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// `[sph]` of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphParams {
    /// "wendland_c4" (default), "wendland_c2", "wendland_c6", "cubic_spline".
    #[serde(default)]
    pub kernel: KernelKind,
    /// Relative tolerance of the h solve on the neighbour number,
    /// |n_eff / n − 1| ≤ h_tolerance (default 1e-6).
    #[serde(default = "default_h_tolerance")]
    pub h_tolerance: f64,
    /// Largest number of particles in a group sharing one neighbour query
    /// (default 24, the fastest here at n = 256–1024). A tuning knob: results
    /// do not depend on it.
    #[serde(default = "default_group_size")]
    pub group_size: usize,
    /// `[sph.neighbours]`.
    #[serde(default)]
    pub neighbours: NeighbourParams,
    /// The consistency correction (`hydro::correction`): "none" (default),
    /// "shepard", "consistent_shepard", "cspm", "fpm", "iad", "iad0",
    /// "msph", "kgf".
    #[serde(default)]
    pub correction: CorrectionKind,
    /// A particle whose correction matrix has a condition estimate above
    /// this falls back to the uncorrected gradient (default 1e3; 1e5 for
    /// MSPH's 10×10 system).
    #[serde(default)]
    pub correction_max_condition: Option<f64>,
    /// Cap on the products (Lanczos or power steps) of consistent Shepard
    /// (default 30).
    #[serde(default = "default_shepard_iterations")]
    pub shepard_iterations: u32,
    /// Convergence test of consistent Shepard: max |r_a / λ − 1| of the
    /// corrected partition of unity (default 1e-6).
    #[serde(default = "default_shepard_tolerance")]
    pub shepard_tolerance: f64,
}

fn default_shepard_iterations() -> u32 {
    CorrectionParams::default().shepard_iterations
}

fn default_shepard_tolerance() -> f64 {
    CorrectionParams::default().shepard_tolerance
}

fn default_h_tolerance() -> f64 {
    1e-6
}

fn default_group_size() -> usize {
    24
}

impl Default for SphParams {
    fn default() -> Self {
        SphParams {
            kernel: KernelKind::default(),
            h_tolerance: default_h_tolerance(),
            group_size: default_group_size(),
            neighbours: NeighbourParams::default(),
            correction: CorrectionKind::default(),
            correction_max_condition: None,
            shepard_iterations: default_shepard_iterations(),
            shepard_tolerance: default_shepard_tolerance(),
        }
    }
}

impl SphParams {
    /// The resolved correction.
    pub fn correction(&self) -> CorrectionParams {
        CorrectionParams {
            kind: self.correction,
            max_condition: self
                .correction_max_condition
                .unwrap_or(self.correction.default_max_condition()),
            shepard_iterations: self.shepard_iterations,
            shepard_tolerance: self.shepard_tolerance,
        }
    }

    /// Checks the values that do not depend on the particles.
    pub fn validate(&self) -> Result<()> {
        if let Some(k) = self.correction_max_condition {
            if !(k >= 1.0 && k.is_finite()) {
                return Err(Error::key_value(
                    "sph.correction_max_condition",
                    k,
                    "must be a finite number ≥ 1 \
                     (κ₁ of any matrix is at least 1)",
                ));
            }
        }
        if !(1..=1000).contains(&self.shepard_iterations) {
            return Err(Error::key_value(
                "sph.shepard_iterations",
                self.shepard_iterations,
                "must lie in [1, 1000]",
            ));
        }
        if !(self.shepard_tolerance > 0.0 && self.shepard_tolerance <= 0.1) {
            return Err(Error::key_value(
                "sph.shepard_tolerance",
                self.shepard_tolerance,
                "must lie in (0, 0.1]",
            ));
        }
        if !(self.h_tolerance >= 1e-12 && self.h_tolerance <= 0.1) {
            return Err(Error::key_value(
                "sph.h_tolerance",
                self.h_tolerance,
                "must lie in [1e-12, 0.1] (n_eff is only known to \
                 rounding, ~1e-13, and a looser tolerance is no solve at all)",
            ));
        }
        if !(1..=4096).contains(&self.group_size) {
            return Err(Error::key_value(
                "sph.group_size",
                self.group_size,
                "must lie in [1, 4096]",
            ));
        }
        Ok(())
    }
}

/// How the thermal energy is evolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// The specific internal energy u, with du/dt from the P dV work and
    /// the dissipation terms (Springel & Hernquist 2002, eq. 8 in u form;
    /// Price 2012, §3.5). Chosen over entropy A = P/ρ^γ because the same
    /// variable serves every equation of state (a barotropic gas has no
    /// entropy equation, its u is the compression energy), and the
    /// conductivity term acts on u directly.
    #[default]
    InternalEnergy,
}

/// `[hydro]`: present turns hydrodynamic forces on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct HydroParams {
    /// "internal_energy" (the only one; see [`Formulation`]).
    #[serde(default)]
    pub formulation: Formulation,
}
