//! `[eos]` of a scene.

use super::Eos;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The kind of equation of state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EosKind {
    /// P = (γ − 1) ρ u, with an energy equation.
    #[default]
    Ideal,
    /// P = c0² ρ.
    Isothermal,
    /// P = c0² ρ [1 + (ρ/ρ_crit)^(γ−1)].
    Barotropic,
    /// Isothermal, then γ = 7/5, 11/10, 5/3 above the thresholds.
    Piecewise,
    /// P = K ρ^γ.
    Polytropic,
}

/// `[eos]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EosParams {
    /// "ideal" (default), "isothermal", "barotropic", "piecewise" or
    /// "polytropic".
    #[serde(default)]
    pub kind: EosKind,
    /// Adiabatic index (ideal; barotropic above ρ_crit); default 5/3.
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// Isothermal sound speed (isothermal, barotropic, piecewise), code
    /// units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
    /// Critical density (barotropic), code units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_crit: Option<f64>,
    /// Threshold densities ρ1 < ρ2 < ρ3 of the piecewise form, where γ turns
    /// to 7/5, 11/10 and 5/3 (code units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thresholds: Option<Vec<f64>>,
    /// The constant K of P = K ρ^γ (polytropic), code units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
}

fn default_gamma() -> f64 {
    5.0 / 3.0
}

impl Default for EosParams {
    fn default() -> Self {
        EosParams {
            kind: EosKind::default(),
            gamma: default_gamma(),
            c0: None,
            rho_crit: None,
            thresholds: None,
            k: None,
        }
    }
}

impl EosParams {
    /// Checks the values and resolves the equation of state.
    pub fn resolve(&self) -> Result<Eos> {
        let positive = |key: &str, v: Option<f64>| -> Result<f64> {
            match v {
                Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                Some(x) => Err(Error::key_value(
                    format!("eos.{key}"),
                    x,
                    "must be a positive number",
                )),
                None => Err(format!(
                    "eos.{key} is required for eos.kind = \"{}\"",
                    self.kind_name()
                )
                .into()),
            }
        };
        if !(self.gamma.is_finite() && self.gamma > 1.0) {
            return Err(Error::key_value(
                "eos.gamma",
                self.gamma,
                "must be a number > 1 (5/3 for a monatomic gas)",
            ));
        }
        Ok(match self.kind {
            EosKind::Ideal => Eos::Ideal { gamma: self.gamma },
            EosKind::Isothermal => Eos::Isothermal {
                c0: positive("c0", self.c0)?,
                rho_ref: self.rho_crit.unwrap_or(1.0),
            },
            EosKind::Barotropic => Eos::Barotropic {
                c0: positive("c0", self.c0)?,
                rho_crit: positive("rho_crit", self.rho_crit)?,
                gamma: self.gamma,
            },
            EosKind::Piecewise => {
                let c0 = positive("c0", self.c0)?;
                let t = match &self.thresholds {
                    Some(t) if t.len() == 3 && t.iter().all(|x| x.is_finite() && *x > 0.0) => {
                        t.clone()
                    }
                    _ => {
                        return Err("eos.thresholds: the piecewise form needs three positive \
                                    densities [ρ1, ρ2, ρ3] where γ turns to 7/5, 11/10, 5/3"
                            .into())
                    }
                };
                if !(t[0] < t[1] && t[1] < t[2]) {
                    return Err(Error::key_value(
                        "eos.thresholds",
                        format!("{t:?}"),
                        "must increase (ρ1 < ρ2 < ρ3)",
                    ));
                }
                piecewise(c0, t)
            }
            EosKind::Polytropic => Eos::Polytropic {
                k: positive("k", self.k)?,
                gamma: self.gamma,
            },
        })
    }

    fn kind_name(&self) -> &'static str {
        match self.kind {
            EosKind::Ideal => "ideal",
            EosKind::Isothermal => "isothermal",
            EosKind::Barotropic => "barotropic",
            EosKind::Piecewise => "piecewise",
            EosKind::Polytropic => "polytropic",
        }
    }
}

/// K_i and the segment start energies of the piecewise form, from P
/// continuous at each threshold.
fn piecewise(c0: f64, thresholds: Vec<f64>) -> Eos {
    let gammas = vec![1.0, 7.0 / 5.0, 11.0 / 10.0, 5.0 / 3.0];
    let mut ks = vec![c0 * c0];
    let mut u0 = vec![0.0];
    for i in 1..4 {
        let r = thresholds[i - 1];
        let p = ks[i - 1] * r.powf(gammas[i - 1]);
        ks.push(p / r.powf(gammas[i]));
        // u at the segment start: the previous segment's u at ρ = r.
        let prev = if i == 1 {
            0.0
        } else {
            let (g, k, r0) = (gammas[i - 1], ks[i - 1], thresholds[i - 2]);
            u0[i - 1] + k / (g - 1.0) * (r.powf(g - 1.0) - r0.powf(g - 1.0))
        };
        u0.push(prev);
    }
    Eos::Piecewise {
        c0,
        thresholds,
        gammas,
        ks,
        u0,
    }
}
