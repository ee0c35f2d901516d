//! Initial-condition generators named by `[initial_conditions] generator`.
//!
//! The box generators (`random`, `lattice`, `halton`) fill a box `[0, L)`
//! with equal-mass particles of mean density `density`; `plummer` makes an
//! isolated Plummer sphere of unit mass in an open box, and `evrard` and
//! `polytrope` isolated gas spheres of unit mass and radius, at rest, from
//! a stretched fcc ball (`sphere`); `boss_bodenheimer` the rotating cloud
//! of Boss & Bodenheimer (1979) from a point-symmetric fcc ball
//! (`symmetric_sphere`), its m = 2 perturbation in the particle masses.
//! IDs are 1 … N.
//! `shock_tube` and `sedov` set up the hydrodynamics tests, `gresho` (the
//! Gresho–Chan vortex) and `sound_wave` (a linear sound wave) the
//! convergence study's smooth flows. `file` reads a
//! snapshot-layout HDF5 file instead (see `io::ic`).

mod boss_bodenheimer;
mod check;
mod evrard;
mod gresho;
mod halton;
mod lattice;
mod params;
mod plummer;
mod polytrope;
mod random;
mod rng;
mod sedov;
mod shock_tube;
mod sound_wave;
mod sphere;
mod symmetric_sphere;

pub use boss_bodenheimer::{
    boss_bodenheimer, cos_2phi, Cloud, CloudCgs, CloudParticles, BB_AMPLITUDE, BB_ANGULAR_VELOCITY,
    BB_MASS_G, BB_RADIUS_CM,
};
pub use evrard::{evrard, evrard_density, evrard_mass_fraction};
pub use gresho::{apply_gresho, gresho_pressure, gresho_velocity, gresho_velocity_at};
pub use halton::{halton_positions, radical_inverse};
pub use lattice::lattice_positions;
pub use params::{BoundaryKind, BoxSize, Generator, IcParams, Positions, TubeState};
pub use plummer::{plummer, plummer_mass_within, PLUMMER_R_MAX};
pub use polytrope::{
    polytrope, polytrope_density, polytrope_k, polytrope_mass_fraction,
    polytrope_radius_of_mass_fraction, polytrope_sound_crossing_time,
};
pub use random::random_positions;
pub use rng::Rng;
pub use sedov::{apply_blast, blast_weights, blast_weights_of, deposit_blast};
pub use shock_tube::shock_tube;
pub use sound_wave::{sound_wave_state, SoundWave, SOUND_WAVE_AMPLITUDE, SOUND_WAVE_PRESSURE};
pub use sphere::{lattice_sphere, stretched_sphere};
pub use symmetric_sphere::symmetric_lattice_sphere;

use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::math::Vec3;
use crate::particles::Particles;
use crate::space::SimBox;
use crate::Result;

/// What generators of gas need from the rest of the scene.
#[derive(Debug, Clone, Copy)]
pub struct GasContext {
    /// The adiabatic index (internal energies from pressures).
    pub gamma: f64,
    /// The neighbour number (the Sedov deposit's support).
    pub n_neighbours: f64,
    /// The kernel (the Sedov deposit's weights).
    pub kernel: KernelKind,
    /// Newton's constant in code units (the polytrope's K = 2 G R² / π).
    pub g_const: f64,
}

/// Particles of a generator in its box; `n` particles, seeded.
pub fn generate(ic: &IcParams, n: u64, gas: &GasContext) -> Result<(Particles, SimBox)> {
    if ic.generator == Generator::BossBodenheimer {
        // The run plan resolves the cloud into the scene's units; without a
        // plan, the cloud's own units (M = R = 1, G = 1).
        let cloud = ic.cloud.unwrap_or_else(|| {
            let cgs = CloudCgs::of(ic);
            let units = cgs.units().resolve().expect("positive cloud units");
            cgs.in_units(&units, ic.internal_energy)
        });
        let p = boss_bodenheimer(n as usize, ic.seed, &cloud)?;
        let sim_box = SimBox::bounding(&p.pos);
        let n = p.pos.len();
        let parts = Particles::new(
            (1..=n as u64).collect(),
            p.pos,
            p.vel,
            p.mass,
            vec![cloud.internal_energy; n],
        );
        return Ok((parts, sim_box));
    }
    let at_rest = |n: usize| vec![[0.0; 3]; n];
    let sphere = match ic.generator {
        Generator::Plummer => {
            let (pos, vel) = plummer(n as usize, ic.seed);
            Some((pos, vel, vec![ic.internal_energy; n as usize]))
        }
        Generator::Evrard => {
            let pos = evrard(n as usize, ic.seed);
            Some((
                pos,
                at_rest(n as usize),
                vec![ic.internal_energy; n as usize],
            ))
        }
        Generator::Polytrope => {
            let (pos, u) = polytrope(n as usize, ic.seed, gas.g_const, gas.gamma);
            Some((pos, at_rest(n as usize), u))
        }
        _ => None,
    };
    if let Some((pos, vel, u)) = sphere {
        let sim_box = SimBox::bounding(&pos);
        let n = pos.len();
        let parts = Particles::new(
            (1..=n as u64).collect(),
            pos,
            vel,
            vec![1.0 / n as f64; n],
            u,
        );
        return Ok((parts, sim_box));
    }
    let size = ic.box_size.unwrap_or_default().edges()?;
    let sim_box = SimBox {
        lo: [0.0; 3],
        size,
        periodic: ic.boundary.unwrap_or_default() == BoundaryKind::Periodic,
    };
    let pos: Vec<Vec3> = match ic.generator {
        Generator::Random | Generator::Glass => random_positions(n as usize, size, ic.seed),
        Generator::Lattice => lattice_positions(n, size)?,
        Generator::Halton => halton_positions(n as usize, size, ic.seed),
        g if g.takes_positions() && ic.positions == Some(Positions::Glass) => {
            random_positions(n as usize, size, ic.seed)
        }
        Generator::Sedov | Generator::Gresho | Generator::SoundWave => lattice_positions(n, size)?,
        Generator::ShockTube => {
            let (l, r) = (ic.left.expect("validated"), ic.right.expect("validated"));
            return Ok((shock_tube(n, size, &l, &r, gas.gamma)?, sim_box));
        }
        Generator::Plummer
        | Generator::Evrard
        | Generator::Polytrope
        | Generator::BossBodenheimer
        | Generator::File => return Err("generate: not a box generator".into()),
    };
    let n = pos.len();
    let mass = ic.density * sim_box.volume() / n as f64;
    let mut parts = Particles::new(
        (1..=n as u64).collect(),
        pos,
        vec![[0.0; 3]; n],
        vec![mass; n],
        vec![ic.internal_energy; n],
    );
    if matches!(ic.generator, Generator::Gresho | Generator::SoundWave) {
        // On a glass, the flow goes on once it is relaxed (`driver::setup`).
        if ic.positions != Some(Positions::Glass) {
            apply_flow(ic, &mut parts, size, gas.gamma);
        }
        return Ok((parts, sim_box));
    }
    if ic.generator == Generator::Sedov {
        let p0 = ic.ambient_pressure.expect("validated");
        parts.u.fill(p0 / ((gas.gamma - 1.0) * ic.density));
        if ic.positions == Some(Positions::Glass) {
            // The blast goes onto the glass, once relaxed
            // (`driver::setup`).
            return Ok((parts, sim_box));
        }
        let e = ic.blast_energy.expect("validated");
        let (d, nn) = (ic.density, gas.n_neighbours);
        match gas.kernel {
            KernelKind::WendlandC2 => deposit_blast::<WendlandC2>(&mut parts, size, d, e, nn),
            KernelKind::WendlandC4 => deposit_blast::<WendlandC4>(&mut parts, size, d, e, nn),
            KernelKind::WendlandC6 => deposit_blast::<WendlandC6>(&mut parts, size, d, e, nn),
            KernelKind::CubicSpline => deposit_blast::<CubicSpline>(&mut parts, size, d, e, nn),
        }
    }
    Ok((parts, sim_box))
}

/// Puts the flow of `gresho` or `sound_wave` on the unperturbed
/// particles `p` in the box `size` (the others are left as they are).
pub fn apply_flow(ic: &IcParams, p: &mut Particles, size: Vec3, gamma: f64) {
    match ic.generator {
        Generator::Gresho => apply_gresho(p, gamma),
        Generator::SoundWave => SoundWave::of(ic, gamma).apply(p, size),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gas() -> GasContext {
        GasContext {
            gamma: 2.0,
            n_neighbours: 64.0,
            kernel: KernelKind::WendlandC4,
            g_const: 1.0,
        }
    }

    #[test]
    fn gas_spheres_are_open_at_rest_with_unit_mass() {
        for g in ["evrard", "polytrope"] {
            let ic: IcParams = toml::from_str(&format!(
                "generator = \"{g}\"\nn_particles = 1000\ninternal_energy = 0.05"
            ))
            .unwrap();
            ic.validate().unwrap();
            let (p, b) = generate(&ic, 1000, &gas()).unwrap();
            assert!(!b.periodic);
            assert_eq!(p.id, (1..=1000).collect::<Vec<u64>>());
            assert!((p.mass.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(p.vel.iter().all(|v| *v == [0.0; 3]));
            for x in &p.pos {
                assert!(crate::math::norm(*x) <= 1.0);
                for d in 0..3 {
                    assert!(x[d] > b.lo[d] && x[d] < b.lo[d] + b.size[d]);
                }
            }
            if g == "evrard" {
                assert!(p.u.iter().all(|&u| u == 0.05));
            } else {
                let k = polytrope_k(1.0, 1.0);
                for (x, u) in p.pos.iter().zip(&p.u) {
                    let rho = polytrope_density(crate::math::norm(*x), 1.0, 1.0);
                    assert!((u / (k * rho) - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn boss_bodenheimer_in_its_own_units_without_a_plan() {
        let ic: IcParams = toml::from_str(
            "generator = \"boss_bodenheimer\"\nn_particles = 1000\ninternal_energy = 0.5",
        )
        .unwrap();
        ic.validate().unwrap();
        let (p, b) = generate(&ic, 1000, &gas()).unwrap();
        assert!(!b.periodic);
        assert_eq!(p.id, (1..=1000).collect::<Vec<u64>>());
        assert!((p.mass.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.u.iter().all(|&u| u == 0.5));
        // Ω = 7.2e-13 rad/s in the time unit √(R³/(G M)) of the cloud.
        let t = (BB_RADIUS_CM.powi(3) / (crate::units::G_CGS * BB_MASS_G)).sqrt();
        let (x, v) = (p.pos[0], p.vel[0]);
        assert!((v[1] / x[0] - BB_ANGULAR_VELOCITY * t).abs() < 1e-12);
        // The plan's cloud, when set, is used as it is.
        let cloud = Cloud {
            mass: 2.0,
            radius: 3.0,
            omega: 0.0,
            amplitude: 0.0,
            internal_energy: -1.0,
        };
        let ic = IcParams {
            cloud: Some(cloud),
            ..ic
        };
        let (p, _) = generate(&ic, 1000, &gas()).unwrap();
        assert!((p.mass.iter().sum::<f64>() - 2.0).abs() < 1e-12);
        assert!(p.pos.iter().all(|x| crate::math::norm(*x) < 3.0));
        assert!(p.vel.iter().all(|v| v.iter().all(|&c| c == 0.0)));
        assert!(p.u.iter().all(|&u| u == -1.0));
    }

    #[test]
    fn gresho_lattice_has_the_profiles_and_the_mass() {
        let ic: IcParams = toml::from_str(
            "generator = \"gresho\"\nn_particles = 4096\nbox_size = [1.0, 1.0, 0.125]\n\
             density = 2.0",
        )
        .unwrap();
        ic.validate().unwrap();
        let g = GasContext {
            gamma: 5.0 / 3.0,
            ..gas()
        };
        let (p, b) = generate(&ic, 4096, &g).unwrap();
        assert!(b.periodic && p.len() == 4096);
        // ρ V = 2 · 0.125, exactly: m = 2⁻¹⁴.
        assert_eq!(p.mass.iter().sum::<f64>(), 0.25);
        let mut inside = 0;
        for i in 0..p.len() {
            let (dx, dy) = (p.pos[i][0] - 0.5, p.pos[i][1] - 0.5);
            let r = dx.hypot(dy);
            // v_φ = (x̂ × v)_z / r, v_r = 0, v_z = 0; P = (γ − 1) u ρ0 / ρ0.
            let (vr, vphi) = (
                (dx * p.vel[i][0] + dy * p.vel[i][1]) / r,
                (dx * p.vel[i][1] - dy * p.vel[i][0]) / r,
            );
            let v_exact = if r < 0.2 {
                5.0 * r
            } else if r < 0.4 {
                2.0 - 5.0 * r
            } else {
                0.0
            };
            assert!((vphi - v_exact).abs() < 1e-15 && vr.abs() < 1e-15 && p.vel[i][2] == 0.0);
            let p_exact = if r < 0.2 {
                5.0 + 12.5 * r * r
            } else if r < 0.4 {
                9.0 + 12.5 * r * r - 20.0 * r + 4.0 * (5.0 * r).ln()
            } else {
                3.0 + 4.0 * 2.0f64.ln()
            };
            assert!((p.u[i] * (2.0 / 3.0) - p_exact).abs() < 1e-14);
            inside += usize::from(r < 0.4);
        }
        // π 0.4² of the 32 × 32 cross-section: ≈ 515 columns of 4.
        assert!((2000..2120).contains(&inside), "{inside}");
    }

    #[test]
    fn sound_wave_lattice_has_the_wave_and_the_mass() {
        let ic: IcParams = toml::from_str(
            "generator = \"sound_wave\"\nn_particles = 4000\nbox_size = [1.0, 0.25, 0.25]\n\
             amplitude = 1e-3\nwavelength = 0.5",
        )
        .unwrap();
        ic.validate().unwrap();
        let g = GasContext {
            gamma: 5.0 / 3.0,
            ..gas()
        };
        let (p, _) = generate(&ic, 4000, &g).unwrap();
        let total = p.mass.iter().sum::<f64>();
        // Rounding of 4000 terms: measured Σ − 0.0625 = −5.1e-15.
        assert!((total - 0.0625).abs() < 1.5e-14, "{}", total - 0.0625);
        let (a, k, u0) = (1e-3, 4.0 * std::f64::consts::PI, 0.6 / (2.0 / 3.0));
        for i in 0..p.len() {
            let x = p.pos[i][0];
            assert!((0.0..1.0).contains(&x));
            let s = (k * x).sin();
            // c = sqrt(5/3 · 0.6) = 1.
            assert!((p.vel[i][0] - a * s).abs() < 1e-17);
            assert!(p.vel[i][1] == 0.0 && p.vel[i][2] == 0.0);
            assert!((p.u[i] - u0 * (1.0 + (2.0 / 3.0) * a * s)).abs() < 1e-14);
            // The lattice plane x0 = (j + 1/2)/40 moved by (A/k) cos(k x0).
            let x0 = ((x * 40.0).floor() + 0.5) / 40.0;
            assert!((x - x0 - a / k * (k * x0).cos()).abs() < 1e-15);
        }
    }
}
