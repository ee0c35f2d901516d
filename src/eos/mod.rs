//! Equations of state (`[eos]`): pressure and sound speed from density and
//! specific internal energy.
//!
//! * `ideal`: P = (γ − 1) ρ u, c² = γ P / ρ. The only kind with an energy
//!   equation.
//! * `isothermal`: P = c0² ρ, c = c0.
//! * `barotropic`: P = c0² ρ [1 + (ρ/ρ_crit)^(γ−1)] (the protostellar-collapse
//!   form of Boss & Bodenheimer 1979, Bate et al. 1995), c² = dP/dρ.
//! * `piecewise`: the polytrope of star-formation codes (e.g. Bate et al.
//!   2003; Machida et al. 2008): isothermal below ρ1, then γ = 7/5 up to ρ2,
//!   11/10 up to ρ3, 5/3 above; P continuous, c² = dP/dρ.
//! * `polytropic`: P = K ρ^γ, c² = γ P / ρ (the relaxation of polytropic
//!   stars, and barotropic runs of them).
//!
//! For the four barotropic kinds u is not integrated: it is the
//! compression energy per unit mass, u(ρ) = ∫_{ρ_ref}^{ρ} P/ρ'² dρ', whose
//! change along a particle's path is exactly the P dV work, so that
//! e_kin + e_int is the conserved energy. ρ_ref is `rho_crit` (1 when a kind
//! has none); any other reference only shifts e_int by a constant.

mod params;

pub use params::{EosKind, EosParams};

/// A resolved equation of state.
#[derive(Debug, Clone, PartialEq)]
pub enum Eos {
    /// P = (γ − 1) ρ u.
    Ideal {
        /// Adiabatic index γ.
        gamma: f64,
    },
    /// P = c0² ρ.
    Isothermal {
        /// Sound speed.
        c0: f64,
        /// Reference density of the compression energy.
        rho_ref: f64,
    },
    /// P = c0² ρ [1 + (ρ/ρ_crit)^(γ−1)].
    Barotropic {
        /// Isothermal sound speed.
        c0: f64,
        /// Density where the gas turns adiabatic.
        rho_crit: f64,
        /// Adiabatic index above ρ_crit.
        gamma: f64,
    },
    /// Isothermal, then polytropic segments P = K_i ρ^γ_i.
    Piecewise {
        /// Isothermal sound speed below the first threshold.
        c0: f64,
        /// Segment i covers ρ ≥ thresholds[i−1]; segment 0 is isothermal.
        thresholds: Vec<f64>,
        /// γ of each segment (γ_0 = 1).
        gammas: Vec<f64>,
        /// K_i, fixed by continuity of P.
        ks: Vec<f64>,
        /// u at the start of each segment (u = 0 at ρ = thresholds[0]).
        u0: Vec<f64>,
    },
    /// P = K ρ^γ.
    Polytropic {
        /// The polytropic constant K.
        k: f64,
        /// The index γ.
        gamma: f64,
    },
}

impl Eos {
    /// Whether u is integrated (only the ideal gas).
    pub fn has_energy_equation(&self) -> bool {
        matches!(self, Eos::Ideal { .. })
    }

    /// Pressure and sound speed of gas at density `rho` with specific
    /// internal energy `u` (ignored by the barotropic kinds).
    #[inline]
    pub fn pressure_and_sound_speed(&self, rho: f64, u: f64) -> (f64, f64) {
        match self {
            Eos::Ideal { gamma } => {
                let p = (gamma - 1.0) * rho * u.max(0.0);
                (p, (gamma * p / rho).sqrt())
            }
            Eos::Isothermal { c0, .. } => (c0 * c0 * rho, *c0),
            Eos::Barotropic {
                c0,
                rho_crit,
                gamma,
            } => {
                let x = (rho / rho_crit).powf(gamma - 1.0);
                let c2 = c0 * c0 * (1.0 + gamma * x);
                (c0 * c0 * rho * (1.0 + x), c2.sqrt())
            }
            Eos::Piecewise {
                thresholds,
                gammas,
                ks,
                ..
            } => {
                let i = thresholds.partition_point(|&t| t <= rho);
                let p = ks[i] * rho.powf(gammas[i]);
                (p, (gammas[i] * p / rho).sqrt())
            }
            Eos::Polytropic { k, gamma } => {
                let p = k * rho.powf(*gamma);
                (p, (gamma * p / rho).sqrt())
            }
        }
    }

    /// The compression energy u(ρ) of the barotropic kinds (None for the
    /// ideal gas, whose u is a state variable).
    pub fn compression_energy(&self, rho: f64) -> Option<f64> {
        match self {
            Eos::Ideal { .. } => None,
            Eos::Isothermal { c0, rho_ref } => Some(c0 * c0 * (rho / rho_ref).ln()),
            Eos::Barotropic {
                c0,
                rho_crit,
                gamma,
            } => {
                let x = (rho / rho_crit).powf(gamma - 1.0);
                Some(c0 * c0 * ((rho / rho_crit).ln() + (x - 1.0) / (gamma - 1.0)))
            }
            Eos::Piecewise {
                thresholds,
                gammas,
                ks,
                u0,
                c0,
            } => {
                let i = thresholds.partition_point(|&t| t <= rho);
                if i == 0 {
                    return Some(c0 * c0 * (rho / thresholds[0]).ln());
                }
                let (g, k, r0) = (gammas[i], ks[i], thresholds[i - 1]);
                let seg = k / (g - 1.0) * (rho.powf(g - 1.0) - r0.powf(g - 1.0));
                Some(u0[i] + seg)
            }
            // ∫_0^ρ K ρ'^(γ−2) dρ' = P / ((γ − 1) ρ): the ideal gas's u.
            Eos::Polytropic { k, gamma } => Some(k * rho.powf(gamma - 1.0) / (gamma - 1.0)),
        }
    }
}

impl Eos {
    /// The state of a run of particles from their densities: with a
    /// barotropic kind u = the compression energy, then P and c, exactly as
    /// [`Eos::compression_energy`] and [`Eos::pressure_and_sound_speed`]
    /// give them particle by particle (the same expressions, so the same
    /// bits). The kind is matched once for the run, and the barotropic
    /// form takes its (ρ/ρ_crit)^(γ−1) once for u, P and c.
    pub fn states(
        &self,
        rho: &[f64],
        u: &mut [f64],
        pressure: &mut [f64],
        sound_speed: &mut [f64],
    ) {
        let n = rho.len();
        let (u, pressure, sound_speed) = (&mut u[..n], &mut pressure[..n], &mut sound_speed[..n]);
        match self {
            Eos::Barotropic {
                c0,
                rho_crit,
                gamma,
            } => {
                for i in 0..n {
                    let r = rho[i] / rho_crit;
                    let x = r.powf(gamma - 1.0);
                    u[i] = c0 * c0 * (r.ln() + (x - 1.0) / (gamma - 1.0));
                    pressure[i] = c0 * c0 * rho[i] * (1.0 + x);
                    sound_speed[i] = (c0 * c0 * (1.0 + gamma * x)).sqrt();
                }
            }
            Eos::Isothermal { c0, rho_ref } => {
                for i in 0..n {
                    u[i] = c0 * c0 * (rho[i] / rho_ref).ln();
                    pressure[i] = c0 * c0 * rho[i];
                    sound_speed[i] = *c0;
                }
            }
            Eos::Ideal { .. } => {
                for i in 0..n {
                    (pressure[i], sound_speed[i]) = self.pressure_and_sound_speed(rho[i], u[i]);
                }
            }
            Eos::Piecewise { .. } | Eos::Polytropic { .. } => {
                for i in 0..n {
                    if let Some(e) = self.compression_energy(rho[i]) {
                        u[i] = e;
                    }
                    (pressure[i], sound_speed[i]) = self.pressure_and_sound_speed(rho[i], u[i]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
