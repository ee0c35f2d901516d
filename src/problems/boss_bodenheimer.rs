//! The rotating-cloud collapse of Boss & Bodenheimer (1979, ApJ 234, 289),
//! in the variant of Burkert & Bodenheimer (1993, MNRAS 264, 798, §2) that
//! SPH codes use as the "standard isothermal test case" (Bate & Burkert
//! 1997, MNRAS 288, 1060; Kitsionas & Whitworth 2002): a uniform sphere
//!
//!   M = 1 M_sun = 1.989e33 g,  R = 5e16 cm,
//!   ρ0 = 3M / (4π R³) = 3.80e-18 g cm⁻³ (the papers round to 3.82e-18),
//!   Ω = 7.2e-13 rad s⁻¹ in solid-body rotation about z, v = Ω ẑ × x,
//!   ρ = ρ0 [1 + A cos 2φ], A = 0.1 (the m = 2 perturbation),
//!
//! of isothermal gas with c0 = 1.66e4 cm s⁻¹ (α = E_th/|E_grav| =
//! 5 c0² R / (2 G M) = 0.26, β = E_rot/|E_grav| = Ω² R³ / (3 G M) = 0.16),
//! that turns adiabatic (γ = 5/3) above ρ_crit = 5e-14 g cm⁻³ through the
//! barotropic equation of state P = c0² ρ [1 + (ρ/ρ_crit)^(γ−1)] (`eos`,
//! kind "barotropic"). The free-fall time is t_ff = √(3π / (32 G ρ0)) =
//! 1.08e12 s; the cloud collapses to a bar that fragments into a binary
//! near 1.2–1.3 t_ff.
//!
//! The scene gives M, R and Ω in cgs (`initial_conditions.cloud_mass_g`,
//! `cloud_radius_cm`, `angular_velocity_rad_s`) and A as
//! `perturbation_amplitude`; without a `[units]` section the run plan
//! chooses the code units from the cloud (length R, mass M, G = 1, so time
//! √(R³ / (G M)) = 9.70e11 s: M = R = 1, ρ0 = 3/(4π), t_ff = π/√8 =
//! 1.1107), and with one it converts these values into the scene's units.
//!
//! How the particles carry it:
//!
//! * Positions: the uniform sphere of the point-symmetric fcc ball of
//!   [`symmetric_lattice_sphere`](super::symmetric_sphere): n/2 kept points
//!   and their twins. Every particle at x has a twin at exactly −x (bit for
//!   bit) with velocity exactly −v; the rows and IDs alternate, so IDs
//!   2k − 1 and 2k (k = 1 … n/2) are twins. n must be even.
//! * The m = 2 perturbation is carried by the particle MASSES, not by the
//!   positions: the positions sample the uniform density, and
//!   m_i = M (1 + A cos 2φ_i) / Σ_j (1 + A cos 2φ_j), with cos 2φ =
//!   (x² − y²)/(x² + y²) (0 on the z axis), so the SPH density is
//!   ρ0 (1 + A cos 2φ) smoothed over a kernel, the total mass is M, and the
//!   twins (equal x², y²) have equal masses. Moving the particles instead
//!   would distort the lattice.
//! * Velocities: v = Ω ẑ × x = Ω (−y, x, 0), odd in x, so the twins' are
//!   opposite and the total momentum vanishes; L_z = Ω Σ m (x² + y²) =
//!   (2/5) M R² Ω up to the discreteness of the ball (the mass-weighted
//!   cos 2φ averages out of Σ m (x² + y²)).
//! * The specific internal energy: the equation of state's compression
//!   energy u(ρ0) for the barotropic kinds (the driver recomputes u from the
//!   SPH density at every step anyway, `Eos::compression_energy`; for the
//!   barotropic kind it is c0² [ln(ρ/ρ_crit) + ((ρ/ρ_crit)^(γ−1) − 1)/(γ−1)],
//!   negative below ρ_crit), else `initial_conditions.internal_energy`.

use super::symmetric_sphere::symmetric_lattice_sphere;
use crate::eos::Eos;
use crate::math::Vec3;
use crate::units::{Units, UnitsParams};
use crate::{Error, Result};
use std::f64::consts::PI;

/// Default cloud mass, g (1 M_sun as Burkert & Bodenheimer 1993 write it).
pub const BB_MASS_G: f64 = 1.989e33;
/// Default cloud radius, cm.
pub const BB_RADIUS_CM: f64 = 5e16;
/// Default angular velocity about z, rad/s.
pub const BB_ANGULAR_VELOCITY: f64 = 7.2e-13;
/// Default amplitude A of the m = 2 perturbation.
pub const BB_AMPLITUDE: f64 = 0.1;

/// The cloud as the scene gives it, in cgs, with the defaults filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudCgs {
    /// Mass, g.
    pub mass_g: f64,
    /// Radius, cm.
    pub radius_cm: f64,
    /// Angular velocity about z, rad/s.
    pub omega_rad_s: f64,
    /// Amplitude A of the m = 2 perturbation (dimensionless).
    pub amplitude: f64,
}

impl CloudCgs {
    /// The mean density 3M / (4π R³), g/cm³.
    pub fn density_cgs(&self) -> f64 {
        3.0 * self.mass_g / (4.0 * PI * self.radius_cm.powi(3))
    }

    /// The units the run plan chooses from the cloud when the scene has no
    /// `[units]`: length R, mass M, and the time unit √(R³ / (G M)) of
    /// G = 1.
    pub fn units(&self) -> UnitsParams {
        UnitsParams {
            length_cm: Some(self.radius_cm),
            mass_g: Some(self.mass_g),
            ..UnitsParams::default()
        }
    }

    /// The cloud in code units of `units`, with specific internal energy
    /// `u` (code units).
    pub fn in_units(&self, units: &Units, u: f64) -> Cloud {
        Cloud {
            mass: self.mass_g / units.mass_g,
            radius: self.radius_cm / units.length_cm,
            omega: self.omega_rad_s * units.time_s,
            amplitude: self.amplitude,
            internal_energy: u,
        }
    }

    /// The cloud in code units of `units`, its u from `eos` (the
    /// compression energy at ρ0 of the barotropic kinds) or, for an ideal
    /// gas or without hydrodynamics, `internal_energy`.
    pub fn resolve(&self, units: &Units, eos: Option<&Eos>, internal_energy: f64) -> Cloud {
        let rho0 = self.in_units(units, 0.0).density();
        let u = eos
            .and_then(|e| e.compression_energy(rho0))
            .unwrap_or(internal_energy);
        self.in_units(units, u)
    }
}

/// The cloud in code units, as the generator uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cloud {
    /// Mass M.
    pub mass: f64,
    /// Radius R.
    pub radius: f64,
    /// Angular velocity Ω about z.
    pub omega: f64,
    /// Amplitude A of the m = 2 mass perturbation.
    pub amplitude: f64,
    /// Specific internal energy of every particle.
    pub internal_energy: f64,
}

impl Cloud {
    /// The mean density ρ0 = 3M / (4π R³).
    pub fn density(&self) -> f64 {
        3.0 * self.mass / (4.0 * PI * self.radius.powi(3))
    }

    /// The free-fall time t_ff = √(3π / (32 G ρ0)) with Newton's constant
    /// `g`.
    pub fn free_fall_time(&self, g: f64) -> f64 {
        (3.0 * PI / (32.0 * g * self.density())).sqrt()
    }

    /// The angular momentum (2/5) M R² Ω of the uniform sphere.
    pub fn angular_momentum(&self) -> f64 {
        0.4 * self.mass * self.radius * self.radius * self.omega
    }
}

/// Positions, velocities and masses of the cloud's particles.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudParticles {
    /// Positions; rows 2k and 2k + 1 are twins, x and −x.
    pub pos: Vec<Vec3>,
    /// Velocities Ω ẑ × x; the twins' are opposite.
    pub vel: Vec<Vec3>,
    /// Masses M (1 + A cos 2φ) / Σ (1 + A cos 2φ).
    pub mass: Vec<f64>,
}

/// cos 2φ = (x² − y²)/(x² + y²) of a position (0 on the z axis): even in
/// x, bit for bit.
pub fn cos_2phi(x: Vec3) -> f64 {
    let (xx, yy) = (x[0] * x[0], x[1] * x[1]);
    if xx + yy > 0.0 {
        (xx - yy) / (xx + yy)
    } else {
        0.0
    }
}

/// Refuses an `n_particles` the point-symmetric pairs cannot make: odd,
/// or fewer than 2.
pub fn check_pair_count(n: usize) -> Result<()> {
    if n >= 2 && n.is_multiple_of(2) {
        return Ok(());
    }
    let hint = if n < 2 {
        "use at least 2".to_string()
    } else {
        format!("use {} or {}", n - 1, n + 1)
    };
    Err(Error::key_value(
        "initial_conditions.n_particles",
        n,
        format!(
            "generator = \"boss_bodenheimer\" places \
         point-symmetric pairs (x and −x), so n_particles must be even and at least 2; \
         {hint}"
        ),
    ))
}

/// The `n` particles of the cloud (`n` even), seeded, as described in the
/// module docs.
pub fn boss_bodenheimer(n: usize, seed: u64, cloud: &Cloud) -> Result<CloudParticles> {
    check_pair_count(n)?;
    let neg = |v: Vec3| [-v[0], -v[1], -v[2]];
    let mut pos = Vec::with_capacity(n);
    let mut vel = Vec::with_capacity(n);
    for (e, x) in symmetric_lattice_sphere(n / 2, seed) {
        let r = cloud.radius * x.cbrt();
        let p = [r * e[0], r * e[1], r * e[2]];
        let v = [-cloud.omega * p[1], cloud.omega * p[0], 0.0];
        pos.push(p);
        pos.push(neg(p));
        vel.push(v);
        vel.push(neg(v));
    }
    let weight: Vec<f64> = pos
        .iter()
        .map(|&p| 1.0 + cloud.amplitude * cos_2phi(p))
        .collect();
    let total: f64 = weight.iter().sum();
    let mass = weight.iter().map(|w| cloud.mass * w / total).collect();
    Ok(CloudParticles { pos, vel, mass })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::norm;

    /// The default cloud in the units chosen from it (M = R = G = 1).
    fn cloud() -> (Cloud, Units) {
        let c = CloudCgs {
            mass_g: BB_MASS_G,
            radius_cm: BB_RADIUS_CM,
            omega_rad_s: BB_ANGULAR_VELOCITY,
            amplitude: BB_AMPLITUDE,
        };
        let units = c.units().resolve().unwrap();
        (c.in_units(&units, 0.0), units)
    }

    #[test]
    fn units_from_the_cloud_make_it_unit_mass_and_radius() {
        let (c, u) = cloud();
        assert_eq!((c.mass, c.radius), (1.0, 1.0));
        assert!((u.g - 1.0).abs() < 1e-14);
        assert!((u.time_s / 9.7036e11 - 1.0).abs() < 1e-4, "{}", u.time_s);
        // Ω in code units: 7.2e-13 s⁻¹ × 9.7036e11 s.
        assert!((c.omega - 0.69866).abs() < 1e-4, "{}", c.omega);
        assert!((c.density() - 3.0 / (4.0 * PI)).abs() < 1e-15);
        assert!((c.free_fall_time(u.g) - PI / 8f64.sqrt()).abs() < 1e-12);
        // t_ff = 1.0778e12 s, ρ0 = 3.7987e-18 g/cm³.
        let t_ff_s = c.free_fall_time(u.g) * u.time_s;
        assert!((t_ff_s / 1.0778e12 - 1.0).abs() < 1e-4, "{t_ff_s}");
        let rho_cgs = c.density() * u.density_cgs();
        assert!((rho_cgs / 3.7987e-18 - 1.0).abs() < 1e-4, "{rho_cgs}");
    }

    #[test]
    fn other_units_convert_the_cgs_values() {
        let c = CloudCgs::of(&toml::from_str("generator = \"boss_bodenheimer\"").unwrap());
        let units = UnitsParams {
            length_cm: Some(1e16),
            mass_g: Some(1e33),
            ..Default::default()
        }
        .resolve()
        .unwrap();
        let code = c.in_units(&units, 0.0);
        assert!((code.mass - 1.989).abs() < 1e-12);
        assert!((code.radius - 5.0).abs() < 1e-12);
        // The free-fall time in seconds does not depend on the units.
        let t = code.free_fall_time(units.g) * units.time_s;
        assert!((t / 1.0778e12 - 1.0).abs() < 1e-4, "{t}");
    }

    #[test]
    fn u_is_the_barotropic_compression_energy_at_rho0() {
        let c = CloudCgs::of(&toml::from_str("generator = \"boss_bodenheimer\"").unwrap());
        let units = c.units().resolve().unwrap();
        let eos = Eos::Barotropic {
            c0: 0.3222,
            rho_crit: 3142.0,
            gamma: 5.0 / 3.0,
        };
        let code = c.resolve(&units, Some(&eos), 7.0);
        let want = eos.compression_energy(3.0 / (4.0 * PI)).unwrap();
        assert!((code.internal_energy - want).abs() < 1e-12 * want.abs());
        assert_eq!(c.resolve(&units, None, 7.0).internal_energy, 7.0);
        let ideal = Eos::Ideal { gamma: 5.0 / 3.0 };
        assert_eq!(c.resolve(&units, Some(&ideal), 7.0).internal_energy, 7.0);
    }

    #[test]
    fn odd_counts_are_refused_naming_the_key() {
        let (c, _) = cloud();
        for n in [0, 1, 4001] {
            let err = boss_bodenheimer(n, 1, &c).unwrap_err();
            assert!(
                err.to_string()
                    .starts_with(&format!("initial_conditions.n_particles = {n}"))
                    && err.to_string().contains("even"),
                "{err}"
            );
        }
        assert!(boss_bodenheimer(4001, 1, &c)
            .unwrap_err()
            .to_string()
            .contains("use 4000 or 4002"));
    }

    #[test]
    fn exactly_n_point_symmetric_particles_bit_for_bit() {
        let (c, _) = cloud();
        for n in [2, 10, 4000, 20_000] {
            let p = boss_bodenheimer(n, 1, &c).unwrap();
            assert_eq!((p.pos.len(), p.vel.len(), p.mass.len()), (n, n, n));
            for k in 0..n / 2 {
                let (a, b) = (2 * k, 2 * k + 1);
                for d in 0..3 {
                    assert_eq!(p.pos[b][d].to_bits(), (-p.pos[a][d]).to_bits());
                    assert_eq!(p.vel[b][d].to_bits(), (-p.vel[a][d]).to_bits());
                }
                assert_eq!(p.mass[a].to_bits(), p.mass[b].to_bits());
                assert_ne!(p.pos[a], p.pos[b]);
            }
            assert!(p.pos.iter().all(|x| norm(*x) < c.radius));
        }
    }

    #[test]
    fn mass_centre_and_momentum() {
        let (c, _) = cloud();
        let p = boss_bodenheimer(20_000, 3, &c).unwrap();
        let m: f64 = p.mass.iter().sum();
        assert!((m - c.mass).abs() < 1e-13, "M = {m}");
        assert!(p.mass.iter().all(|&m| m > 0.0));
        let scale: f64 = p.mass.iter().zip(&p.vel).map(|(m, v)| m * norm(*v)).sum();
        for d in 0..3 {
            let x: f64 = p.mass.iter().zip(&p.pos).map(|(m, x)| m * x[d]).sum();
            let mv: f64 = p.mass.iter().zip(&p.vel).map(|(m, v)| m * v[d]).sum();
            assert!(x.abs() < 1e-15, "centre of mass [{d}] = {x:e}");
            assert!(mv.abs() < 1e-15 * scale, "momentum [{d}] = {mv:e}");
        }
    }

    #[test]
    fn solid_body_rotation_and_angular_momentum() {
        let (c, _) = cloud();
        for n in [4000, 50_000] {
            let p = boss_bodenheimer(n, 1, &c).unwrap();
            for (x, v) in p.pos.iter().zip(&p.vel) {
                assert_eq!(*v, [-c.omega * x[1], c.omega * x[0], 0.0]);
            }
            let lz: f64 = (0..n)
                .map(|i| p.mass[i] * (p.pos[i][0] * p.vel[i][1] - p.pos[i][1] * p.vel[i][0]))
                .sum();
            let err = lz / c.angular_momentum() - 1.0;
            eprintln!("n = {n}: L_z / ((2/5) M R² Ω) − 1 = {err:.3e}");
            assert!(err.abs() < 5e-3, "n = {n}: L_z relative error {err:e}");
        }
    }

    #[test]
    fn m2_modulation_of_the_masses() {
        // Least squares of m/m̄ − 1 = a cos 2φ + b sin 2φ.
        let (c, _) = cloud();
        for (amplitude, seed) in [(0.1, 1), (0.1, 2), (0.25, 1), (0.0, 1)] {
            let c = Cloud { amplitude, ..c };
            let n = 20_000;
            let p = boss_bodenheimer(n, seed, &c).unwrap();
            let mean = c.mass / n as f64;
            let (mut scc, mut sss, mut scs, mut yc, mut ys) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (x, m) in p.pos.iter().zip(&p.mass) {
                let phi = x[1].atan2(x[0]);
                let (co, si) = ((2.0 * phi).cos(), (2.0 * phi).sin());
                let y = m / mean - 1.0;
                scc += co * co;
                sss += si * si;
                scs += co * si;
                yc += y * co;
                ys += y * si;
            }
            let det = scc * sss - scs * scs;
            let a = (yc * sss - ys * scs) / det;
            let b = (ys * scc - yc * scs) / det;
            eprintln!("A = {amplitude}, seed {seed}: measured a = {a:.5}, b = {b:.2e}");
            assert!((a - amplitude).abs() < 0.01 * amplitude.max(0.1), "a = {a}");
            assert!(b.abs() < 1e-3, "b = {b}");
        }
    }

    #[test]
    fn seeded_and_reproducible() {
        let (c, _) = cloud();
        let p = |s| boss_bodenheimer(1000, s, &c).unwrap();
        assert_eq!(p(4), p(4));
        assert_ne!(p(4), p(5));
    }
}
