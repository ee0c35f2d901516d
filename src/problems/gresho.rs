//! The Gresho–Chan (1990) vortex: a rotating ring in a uniform-density
//! gas whose pressure gradient balances the centrifugal force exactly, as
//! set up by Springel (2010, MNRAS 401, 791, §8.4, eqs. 83–84) and Hopkins
//! (2015, MNRAS 450, 53, §4.1.3). In the cylindrical radius r about the
//! box's centre axis (x, y) = (1/2, 1/2):
//!
//!   v_φ = 5r (r < 0.2),  2 − 5r (0.2 ≤ r < 0.4),  0 (r ≥ 0.4);
//!   P = 5 + 12.5 r² (r < 0.2),
//!       9 + 12.5 r² − 20 r + 4 ln(5r) (0.2 ≤ r < 0.4),
//!       3 + 4 ln 2 (r ≥ 0.4),
//!
//! so that dP/dr = ρ v_φ²/r with ρ = 1. The lengths are those of the unit
//! box: the generator requires Lx = Ly = 1 (any Lz, the vortex a column
//! along z). With a `density` ρ0 ≠ 1 the equilibrium needs P scaled by ρ0;
//! the generator sets P = ρ0 P(r), i.e. u = P(r) / (γ − 1), the same
//! specific internal energy whatever ρ0.

use crate::math::Vec3;
use crate::particles::Particles;

/// v_φ(r) of the Gresho–Chan vortex (Springel 2010, eq. 83).
pub fn gresho_velocity(r: f64) -> f64 {
    if r < 0.2 {
        5.0 * r
    } else if r < 0.4 {
        2.0 - 5.0 * r
    } else {
        0.0
    }
}

/// P(r) of the Gresho–Chan vortex for ρ = 1 (Springel 2010, eq. 84).
pub fn gresho_pressure(r: f64) -> f64 {
    if r < 0.2 {
        5.0 + 12.5 * r * r
    } else if r < 0.4 {
        9.0 + 12.5 * r * r - 20.0 * r + 4.0 * (5.0 * r).ln()
    } else {
        3.0 + 4.0 * std::f64::consts::LN_2
    }
}

/// The vortex's velocity v_φ (−sin φ, cos φ, 0) at `x`, about the axis
/// (x, y) = (1/2, 1/2).
pub fn gresho_velocity_at(x: Vec3) -> Vec3 {
    let (dx, dy) = (x[0] - 0.5, x[1] - 0.5);
    let r = dx.hypot(dy);
    if r == 0.0 {
        return [0.0; 3];
    }
    let v = gresho_velocity(r) / r;
    [-v * dy, v * dx, 0.0]
}

/// Sets the vortex's velocities and internal energies u = P(r) / (γ − 1)
/// (the pressure ρ0 P(r) at density ρ0) at the particles' positions.
pub fn apply_gresho(p: &mut Particles, gamma: f64) {
    for i in 0..p.len() {
        let x = p.pos[i];
        let r = (x[0] - 0.5).hypot(x[1] - 0.5);
        p.vel[i] = gresho_velocity_at(x);
        p.u[i] = gresho_pressure(r) / (gamma - 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_is_continuous_at_the_ring_edges() {
        // The exact values: P(0.2) = 5.5 from both sides, P(0.4) = 3 + 4 ln 2.
        let inner = 9.0 + 12.5 * 0.04 - 4.0 + 4.0 * 1.0f64.ln();
        assert!((inner - 5.5).abs() < 1e-15);
        let eps = 1e-12;
        assert!((gresho_pressure(0.2 - eps) - 5.5).abs() < 1e-10);
        assert!((gresho_pressure(0.2) - 5.5).abs() < 1e-14);
        let outer = 3.0 + 4.0 * 2.0f64.ln();
        assert!((gresho_pressure(0.4 - eps) - outer).abs() < 1e-10);
        assert_eq!(gresho_pressure(0.4), outer);
        // v_φ is continuous too: 1 at r = 0.2, 0 at r = 0.4.
        assert!((gresho_velocity(0.2 - eps) - 1.0).abs() < 1e-10);
        assert!((gresho_velocity(0.2) - 1.0).abs() < 1e-15);
        assert!(gresho_velocity(0.4 - eps).abs() < 1e-10);
    }

    #[test]
    fn pressure_gradient_balances_the_centrifugal_force() {
        // dP/dr = ρ v_φ²/r (ρ = 1) by central differences, away from the
        // kinks at 0.2 and 0.4; the error is O(δ²) P''' plus rounding.
        let d = 1e-5;
        let mut worst: f64 = 0.0;
        for k in 1..60 {
            let r = 0.01 * k as f64 - 0.005;
            if (r - 0.2).abs() < 2.0 * d || (r - 0.4).abs() < 2.0 * d {
                continue;
            }
            let dpdr = (gresho_pressure(r + d) - gresho_pressure(r - d)) / (2.0 * d);
            let v = gresho_velocity(r);
            worst = worst.max((dpdr - v * v / r).abs());
        }
        // Measured 1.5e-8 (rounding of P ~ 5 over 2δ).
        assert!(worst < 5e-8, "{worst}");
    }

    #[test]
    fn velocity_is_azimuthal_with_the_profile() {
        let v = gresho_velocity_at([0.6, 0.5, 0.3]);
        assert_eq!(v[0], 0.0);
        assert!((v[1] - 0.5).abs() < 1e-15);
        assert_eq!(gresho_velocity_at([0.5, 0.5, 0.1]), [0.0; 3]);
    }
}
