//! The unit system of a run (`[units]`), physical constants, and G in code
//! units.
//!
//! A scene gives its units either as `system = "code"` (dimensionless, G = 1;
//! recorded as 1 cm, 1 g and the time unit 1/√G_cgs s so that G = 1 holds in
//! cgs too) or as `length_cm`, `mass_g` and `time_s`. When exactly two of the
//! three are given, the third is chosen so that G = 1 in code units.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Newton's constant in cgs (CODATA 2018), cm³ g⁻¹ s⁻².
pub const G_CGS: f64 = 6.674_30e-8;
/// Solar mass in g (IAU 2015 nominal).
pub const MSUN_G: f64 = 1.988_409_87e33;
/// Parsec in cm.
pub const PARSEC_CM: f64 = 3.085_677_581_491_367e18;

/// Named unit systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum UnitSystem {
    /// Dimensionless code units with G = 1.
    #[default]
    Code,
    /// Units given by `length_cm`, `mass_g`, `time_s`.
    Custom,
}

/// `[units]` of a scene. Absent: `system = "code"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct UnitsParams {
    /// "code" (default when no unit is given) or "custom" (implied when any
    /// of the three units is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub system: Option<UnitSystem>,
    /// Code length unit in cm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_cm: Option<f64>,
    /// Code mass unit in g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_g: Option<f64>,
    /// Code time unit in s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_s: Option<f64>,
}

/// The resolved unit system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// Code length unit in cm.
    pub length_cm: f64,
    /// Code mass unit in g.
    pub mass_g: f64,
    /// Code time unit in s.
    pub time_s: f64,
    /// Newton's constant in code units.
    pub g: f64,
}

impl Units {
    /// Code velocity unit in cm/s.
    pub fn velocity_cm_s(&self) -> f64 {
        self.length_cm / self.time_s
    }
    /// Code density unit in g/cm³.
    pub fn density_cgs(&self) -> f64 {
        self.mass_g / self.length_cm.powi(3)
    }
    /// Code specific energy unit in erg/g.
    pub fn specific_energy_cgs(&self) -> f64 {
        self.velocity_cm_s().powi(2)
    }
    /// Code pressure unit in dyn/cm².
    pub fn pressure_cgs(&self) -> f64 {
        self.density_cgs() * self.specific_energy_cgs()
    }
}

impl UnitsParams {
    /// Resolves the unit system; the error names the key at fault.
    pub fn resolve(&self) -> Result<Units> {
        let given = [self.length_cm, self.mass_g, self.time_s];
        let n_given = given.iter().filter(|x| x.is_some()).count();
        for (key, v) in ["length_cm", "mass_g", "time_s"].iter().zip(given) {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::key_value(
                        format!("units.{key}"),
                        v,
                        "a unit must be a positive finite number",
                    ));
                }
            }
        }
        let system = self.system.unwrap_or(if n_given == 0 {
            UnitSystem::Code
        } else {
            UnitSystem::Custom
        });
        match system {
            UnitSystem::Code => {
                if n_given > 0 {
                    return Err("units.system = \"code\" cannot be combined with \
                                length_cm, mass_g or time_s; drop `system` or the units"
                        .into());
                }
                Ok(Units {
                    length_cm: 1.0,
                    mass_g: 1.0,
                    time_s: 1.0 / G_CGS.sqrt(),
                    g: 1.0,
                })
            }
            UnitSystem::Custom => {
                let (l, m, t) = match (self.length_cm, self.mass_g, self.time_s) {
                    (Some(l), Some(m), Some(t)) => (l, m, t),
                    (Some(l), Some(m), None) => (l, m, (l.powi(3) / (G_CGS * m)).sqrt()),
                    (Some(l), None, Some(t)) => (l, l.powi(3) / (G_CGS * t * t), t),
                    (None, Some(m), Some(t)) => ((G_CGS * m * t * t).cbrt(), m, t),
                    _ => {
                        return Err("[units] needs at least two of length_cm, mass_g, \
                                    time_s (the third then follows from G = 1), or \
                                    system = \"code\""
                            .into())
                    }
                };
                Ok(Units {
                    length_cm: l,
                    mass_g: m,
                    time_s: t,
                    g: G_CGS * m * t * t / l.powi(3),
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_units_have_unit_g() {
        let u = UnitsParams::default().resolve().unwrap();
        assert_eq!(u.g, 1.0);
        let g_from_cgs = G_CGS * u.mass_g * u.time_s.powi(2) / u.length_cm.powi(3);
        assert!((g_from_cgs - 1.0).abs() < 1e-12);
    }

    #[test]
    fn two_units_fix_the_third_by_unit_g() {
        let p = UnitsParams {
            length_cm: Some(PARSEC_CM),
            mass_g: Some(MSUN_G),
            ..Default::default()
        };
        let u = p.resolve().unwrap();
        assert!((u.g - 1.0).abs() < 1e-12);
    }

    #[test]
    fn three_units_give_g() {
        let p = UnitsParams {
            length_cm: Some(1e16),
            mass_g: Some(MSUN_G),
            time_s: Some(1e12),
            ..Default::default()
        };
        let u = p.resolve().unwrap();
        let expect = G_CGS * MSUN_G * 1e24 / 1e48;
        assert!((u.g / expect - 1.0).abs() < 1e-14);
    }

    #[test]
    fn bad_units_are_refused() {
        let p = UnitsParams {
            length_cm: Some(-1.0),
            mass_g: Some(1.0),
            ..Default::default()
        };
        assert!(p
            .resolve()
            .unwrap_err()
            .to_string()
            .contains("units.length_cm"));
        let p = UnitsParams {
            length_cm: Some(1.0),
            ..Default::default()
        };
        assert!(p.resolve().is_err());
    }
}
