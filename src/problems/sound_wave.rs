//! A linear adiabatic sound wave travelling towards +x in a periodic box
//! (e.g. Springel 2010, MNRAS 401, 791, §8.1; Stone et al. 2008, ApJS 178,
//! 137, §8.1, the linear wave tests). Background density ρ0, pressure P0,
//! sound speed c = sqrt(γ P0 / ρ0); relative amplitude A, wave number
//! k = 2π/λ. The exact linear solution (Landau & Lifshitz, Fluid
//! Mechanics, §64):
//!
//!   δρ/ρ0 = A sin(k (x − c t)),  v_x = c δρ/ρ0,
//!   δu/u0 = (γ − 1) δρ/ρ0 (adiabatic: P ∝ ρ^γ, so u ∝ ρ^(γ−1)).
//!
//! The particles of a lattice (or glass) at x0 are moved by the Lagrangian
//! displacement ξ(x0) = (A/k) cos(k x0): by continuity
//! ρ = ρ0 / (1 + ξ'(x0)) = ρ0 / (1 − A sin(k x0)) = ρ0 (1 + A sin(k x)) +
//! O(A²), and then take v_x and u of the exact solution at t = 0 at their
//! new x.

use super::params::IcParams;
use crate::math::Vec3;
use crate::particles::Particles;
use std::f64::consts::PI;

/// The default background pressure: c = 1 for ρ0 = 1 and γ = 5/3.
pub const SOUND_WAVE_PRESSURE: f64 = 0.6;

/// The default relative amplitude.
pub const SOUND_WAVE_AMPLITUDE: f64 = 1e-4;

/// The wave: background, amplitude and wavelength (γ from `[eos]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoundWave {
    /// Background density ρ0.
    pub density: f64,
    /// Background pressure P0.
    pub pressure: f64,
    /// Relative density amplitude A.
    pub amplitude: f64,
    /// Wavelength λ (divides Lx).
    pub wavelength: f64,
    /// Adiabatic index γ.
    pub gamma: f64,
}

impl SoundWave {
    /// The wave of `[initial_conditions]` (defaults for absent keys; the
    /// wavelength's default is Lx), with adiabatic index `gamma`.
    pub fn of(ic: &IcParams, gamma: f64) -> SoundWave {
        let lx = ic
            .box_size
            .unwrap_or_default()
            .edges()
            .map_or(1.0, |e| e[0]);
        SoundWave {
            density: ic.density,
            pressure: ic.pressure.unwrap_or(SOUND_WAVE_PRESSURE),
            amplitude: ic.amplitude.unwrap_or(SOUND_WAVE_AMPLITUDE),
            wavelength: ic.wavelength.unwrap_or(lx),
            gamma,
        }
    }

    /// The sound speed c = sqrt(γ P0 / ρ0).
    pub fn sound_speed(&self) -> f64 {
        (self.gamma * self.pressure / self.density).sqrt()
    }

    /// The wave number k = 2π/λ.
    pub fn wave_number(&self) -> f64 {
        2.0 * PI / self.wavelength
    }

    /// The exact linear solution (δρ/ρ0, v_x) at `x` and time `t`:
    /// A sin(k (x − c t)) and c A sin(k (x − c t)).
    pub fn state(&self, x: f64, t: f64) -> (f64, f64) {
        let c = self.sound_speed();
        let d = self.amplitude * (self.wave_number() * (x - c * t)).sin();
        (d, c * d)
    }

    /// The background specific internal energy u0 = P0 / ((γ − 1) ρ0).
    pub fn background_internal_energy(&self) -> f64 {
        self.pressure / ((self.gamma - 1.0) * self.density)
    }

    /// The displaced position x0 + (A/k) cos(k x0), wrapped into [0, Lx).
    pub fn displaced(&self, x0: f64, lx: f64) -> f64 {
        let k = self.wave_number();
        let x = x0 + self.amplitude / k * (k * x0).cos();
        let w = x.rem_euclid(lx);
        if w >= lx {
            0.0
        } else {
            w
        }
    }

    /// Moves the particles of the unperturbed set by ξ and sets v_x and u
    /// of the wave at t = 0 at their new positions (v_y = v_z = 0).
    pub fn apply(&self, p: &mut Particles, size: Vec3) {
        let u0 = self.background_internal_energy();
        for i in 0..p.len() {
            let x = self.displaced(p.pos[i][0], size[0]);
            p.pos[i][0] = x;
            let (d, v) = self.state(x, 0.0);
            p.vel[i] = [v, 0.0, 0.0];
            p.u[i] = u0 * (1.0 + (self.gamma - 1.0) * d);
        }
    }
}

/// The exact (δρ/ρ0, v_x) of `wave` at `x` and time `t`.
pub fn sound_wave_state(wave: &SoundWave, x: f64, t: f64) -> (f64, f64) {
    wave.state(x, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(a: f64) -> SoundWave {
        SoundWave {
            density: 1.0,
            pressure: 0.6,
            amplitude: a,
            wavelength: 1.0,
            gamma: 5.0 / 3.0,
        }
    }

    #[test]
    fn unit_sound_speed_and_a_travelling_wave() {
        let w = wave(1e-4);
        assert!((w.sound_speed() - 1.0).abs() < 1e-15);
        // After one period the wave is back; after a quarter it has moved
        // by λ/4: sin(k (x − 1/4)) = −cos(k x).
        for x in [0.1, 0.37, 0.9] {
            let (d0, v0) = w.state(x, 0.0);
            let (d1, v1) = w.state(x, 1.0);
            assert!((d0 - d1).abs() < 1e-18 && (v0 - v1).abs() < 1e-18);
            let (dq, _) = w.state(x, 0.25);
            assert!((dq + 1e-4 * (2.0 * PI * x).cos()).abs() < 1e-18);
        }
    }

    #[test]
    fn displacement_gives_the_density_to_second_order() {
        // ρ/ρ0 = 1 / (1 + ξ'(x0)), ξ' = −A sin(k x0) analytically; against
        // 1 + A sin(k x) at the displaced x the difference is O(A²).
        for a in [1e-4, 1e-3] {
            let w = wave(a);
            let k = w.wave_number();
            let mut worst: f64 = 0.0;
            for j in 0..200 {
                let x0 = (j as f64 + 0.5) / 200.0;
                let rho = 1.0 / (1.0 - a * (k * x0).sin());
                let x = x0 + a / k * (k * x0).cos();
                worst = worst.max((rho - 1.0 - w.state(x, 0.0).0).abs());
            }
            // Measured 1.0e-8 (A = 1e-4) and 1.0e-6 (A = 1e-3): A².
            assert!(worst < 3.0 * a * a, "{a}: {worst}");
        }
    }

    #[test]
    fn binned_number_density_of_the_displaced_lattice() {
        // 4000 lattice points along x, displaced with A = 1e-2, counted in
        // 20 bins: each count/200 is 1 + A sin(k x) averaged over the bin
        // (sinc factor) to O(A²), up to ±1 particle from the bin edges.
        let (a, n, bins) = (1e-2, 4000usize, 20usize);
        let w = wave(a);
        let mut count = vec![0usize; bins];
        for j in 0..n {
            let x = w.displaced((j as f64 + 0.5) / n as f64, 1.0);
            count[((x * bins as f64) as usize).min(bins - 1)] += 1;
        }
        let dx = 1.0 / bins as f64;
        let k = w.wave_number();
        let mut worst: f64 = 0.0;
        for (b, &c) in count.iter().enumerate() {
            let (lo, hi) = (b as f64 * dx, (b + 1) as f64 * dx);
            let mean = 1.0 + a * ((k * lo).cos() - (k * hi).cos()) / (k * dx);
            worst = worst.max((c as f64 / (n / bins) as f64 - mean).abs());
        }
        // Measured 2.0e-3 (counts 198 … 202 of 200: the bin edges cut
        // whole particles); the mode itself is 1e-2, and the wrong sign of
        // ξ would miss by 2e-2.
        assert!(worst < 6e-3, "{worst}");
    }

    #[test]
    fn displaced_positions_stay_in_the_box() {
        let w = wave(0.05);
        for j in 0..1000 {
            let x = w.displaced((j as f64 + 0.5) / 1000.0, 1.0);
            assert!((0.0..1.0).contains(&x), "{x}");
        }
    }
}
