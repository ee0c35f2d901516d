//! `[viscosity]` of a scene: artificial viscosity and conductivity.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// How α evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AlphaSwitch {
    /// α fixed at `alpha`.
    #[default]
    None,
    /// Morris & Monaghan (1997): dα/dt = −(α − α_min)/τ + max(−∇·v, 0)
    /// (α_max − α), τ = H / (2 ℓ c) with ℓ = `decay`.
    MorrisMonaghan,
}

/// `[viscosity]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscosityParams {
    /// α (the maximum with a switch); default 1.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// β of the signal velocity v_sig = c_a + c_b − β w_ab, w_ab = v_ab · r̂_ab
    /// (Monaghan 1997); default 3 (Springel 2005).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// The Balsara (1995) switch against shear viscosity; default on.
    #[serde(default = "default_true")]
    pub balsara: bool,
    /// "none" (default) or "morris_monaghan".
    #[serde(default)]
    pub switch: AlphaSwitch,
    /// α_min of the switch; default 0.1.
    #[serde(default = "default_alpha_min")]
    pub alpha_min: f64,
    /// ℓ of the switch's decay time τ = H / (2 ℓ c); default 0.2 (τ ≈ 5
    /// crossing times of h = H/2).
    #[serde(default = "default_decay")]
    pub decay: f64,
    /// α_u of the artificial conductivity (Price 2008), with
    /// v_sig^u = sqrt(|P_a − P_b| / ρ̄_ab); default 0 (off).
    #[serde(default)]
    pub conductivity: f64,
}

fn default_alpha() -> f64 {
    1.0
}
fn default_beta() -> f64 {
    3.0
}
fn default_true() -> bool {
    true
}
fn default_alpha_min() -> f64 {
    0.1
}
fn default_decay() -> f64 {
    0.2
}

impl Default for ViscosityParams {
    fn default() -> Self {
        ViscosityParams {
            alpha: default_alpha(),
            beta: default_beta(),
            balsara: true,
            switch: AlphaSwitch::None,
            alpha_min: default_alpha_min(),
            decay: default_decay(),
            conductivity: 0.0,
        }
    }
}

impl ViscosityParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        let check = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(Error::key_value(
                    format!("viscosity.{key}"),
                    v,
                    format!("must lie in [{lo}, {hi}]"),
                ))
            }
        };
        check("alpha", self.alpha, 0.0, 10.0)?;
        check("beta", self.beta, 0.0, 20.0)?;
        check("alpha_min", self.alpha_min, 0.0, self.alpha)?;
        check("decay", self.decay, 1e-3, 10.0)?;
        check("conductivity", self.conductivity, 0.0, 10.0)
    }

    /// The α a particle starts with.
    pub fn alpha_start(&self) -> f64 {
        match self.switch {
            AlphaSwitch::None => self.alpha,
            AlphaSwitch::MorrisMonaghan => self.alpha_min,
        }
    }
}
