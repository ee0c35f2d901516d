//! `[initial_conditions]` of a scene: the keys and their types. What each
//! generator needs of them is checked in `check.rs`.

use super::boss_bodenheimer::{
    Cloud, CloudCgs, BB_AMPLITUDE, BB_ANGULAR_VELOCITY, BB_MASS_G, BB_RADIUS_CM,
};
use crate::math::Vec3;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The IC generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Generator {
    /// Seeded uniform random positions.
    Random,
    /// Cubic lattice.
    Lattice,
    /// Halton low-discrepancy set, bases 2, 3, 5.
    Halton,
    /// Plummer sphere, G = M = a = 1, in equilibrium, truncated at 10 a.
    Plummer,
    /// An HDF5 file in the snapshot layout (`file`).
    File,
    /// A shock tube: two cubic lattices of equal-mass particles, the `left`
    /// state on 0 ≤ x < Lx/2 and the `right` one on Lx/2 ≤ x < Lx (in a
    /// periodic box a mirrored tube sits at the edge).
    ShockTube,
    /// A glass: `random` positions relaxed with SPH pressure forces
    /// (isothermal gas) and velocity damping for `relax_steps` steps, so
    /// that the particles settle into a disordered but regular arrangement.
    Glass,
    /// A Sedov–Taylor blast: a cubic lattice (or, with `positions =
    /// "glass"`, a glass) of density `density` and pressure
    /// `ambient_pressure`, with `blast_energy` deposited with kernel weights
    /// on the particles nearest the box centre.
    Sedov,
    /// The Evrard (1988) collapse: a gas sphere of M = R = 1 at rest with
    /// ρ ∝ 1/r and uniform u = `internal_energy`, in an open box.
    Evrard,
    /// An n = 1 polytrope (γ = 2) of M = R = 1 at rest, in hydrostatic
    /// equilibrium (u from the profile), in an open box.
    Polytrope,
    /// The rotating uniform cloud of Boss & Bodenheimer (1979) as Burkert &
    /// Bodenheimer (1993) set it up: mass `cloud_mass_g`, radius
    /// `cloud_radius_cm`, solid-body rotation `angular_velocity_rad_s`
    /// about z, and the m = 2 perturbation 1 + A cos 2φ
    /// (`perturbation_amplitude`) in the particle masses; point-symmetric
    /// (x, −x) pairs, so `n_particles` must be even. See
    /// `problems::boss_bodenheimer`.
    BossBodenheimer,
    /// The Gresho–Chan (1990) vortex of Springel (2010, §8.4) in a
    /// periodic box with Lx = Ly = 1 (any Lz), on a cubic lattice (or,
    /// with `positions = "glass"`, a glass) of density `density`; u from
    /// the pressure profile and γ. See `problems::gresho`.
    Gresho,
    /// A linear sound wave along x in a periodic box: a cubic lattice (or a
    /// glass) of density `density` and pressure `pressure` (default 0.6),
    /// displaced so that δρ/ρ = `amplitude` sin(2π x / `wavelength`),
    /// travelling towards +x. See `problems::sound_wave`.
    SoundWave,
}

impl Generator {
    /// An isolated sphere in an open box (`plummer`, `evrard`,
    /// `polytrope`, `boss_bodenheimer`): never periodic.
    pub fn isolated_sphere(self) -> bool {
        matches!(
            self,
            Generator::Plummer
                | Generator::Evrard
                | Generator::Polytrope
                | Generator::BossBodenheimer
        )
    }
}

/// Where the `sedov`, `gresho` and `sound_wave` generators put its particles before the blast.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Positions {
    /// A cubic lattice.
    #[default]
    Lattice,
    /// A glass: `random` positions relaxed as `generator = "glass"` does
    /// (`relax_steps`, default 120), in the whole periodic box.
    Glass,
}

/// One side of a shock tube.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeState {
    /// Density.
    pub density: f64,
    /// Pressure.
    pub pressure: f64,
}

/// Periodic or open boundaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// Periodic box `[0, L)`.
    #[default]
    Periodic,
    /// Open (vacuum) boundaries.
    Open,
}

/// A box edge: one number for a cube, or three.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BoxSize {
    /// A cube.
    Cube(f64),
    /// Edges Lx, Ly, Lz.
    Edges([f64; 3]),
}

impl Default for BoxSize {
    fn default() -> Self {
        BoxSize::Cube(1.0)
    }
}

impl BoxSize {
    /// The three edges; each must be positive and finite.
    pub fn edges(self) -> Result<Vec3> {
        let e = match self {
            BoxSize::Cube(l) => [l; 3],
            BoxSize::Edges(e) => e,
        };
        if e.iter().all(|&l| l.is_finite() && l > 0.0) {
            Ok(e)
        } else {
            Err(Error::key_value(
                "initial_conditions.box_size",
                format!("{e:?}"),
                "edges must be positive finite numbers",
            ))
        }
    }
}

/// `[initial_conditions]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IcParams {
    /// "random", "lattice", "halton", "glass", "plummer", "evrard",
    /// "polytrope", "boss_bodenheimer", "shock_tube", "sedov", "gresho",
    /// "sound_wave" or "file".
    pub generator: Generator,
    /// Number of particles (generators: required; file ICs: if given, must
    /// match the file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_particles: Option<u64>,
    /// Seed of the random generator and the Halton rotation (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Box edge(s). Generators default to the unit cube; a file ICs' default
    /// is its header's `BoxSize`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub box_size: Option<BoxSize>,
    /// "periodic" or "open". Box generators default to periodic, the
    /// spheres (plummer, evrard, polytrope) to open and refuse periodic;
    /// file ICs to the boundary recorded in the file, else periodic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary: Option<BoundaryKind>,
    /// The IC file (`generator = "file"`): relative paths are looked up in
    /// the current directory, then beside the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// `generator = "file"` in a periodic box: wrap particles that lie
    /// outside `[0, L]` into the box (default false: such a file is
    /// refused, with the count and an example ID, since a particle outside
    /// the box usually means the wrong box size). x = L counts as inside
    /// (the same point as 0) and is always wrapped to 0.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub wrap: bool,
    /// Mean density of a generated box (default 1): masses are
    /// density × volume / N. (The spheres have unit mass.)
    #[serde(default = "default_density")]
    pub density: f64,
    /// Specific internal energy of generated particles (default 0). Not read
    /// by `polytrope`, `shock_tube`, `sedov`, `gresho` and `sound_wave`,
    /// which set u themselves.
    #[serde(default)]
    pub internal_energy: f64,
    /// `shock_tube`: the state on the left half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<TubeState>,
    /// `shock_tube`: the state on the right half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<TubeState>,
    /// `glass`, and `sedov`, `gresho` and `sound_wave` with `positions =
    /// "glass"`: relaxation steps
    /// (default 120); `polytrope`: damped steps into hydrostatic
    /// equilibrium (default none: the analytic profile).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax_steps: Option<u64>,
    /// `sedov`, `gresho`, `sound_wave`: "lattice" (default) or "glass", the
    /// positions before the blast, the vortex or the wave is put on them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Positions>,
    /// `sedov`: the blast energy (code units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blast_energy: Option<f64>,
    /// `sedov`: the pressure of the ambient gas (code units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient_pressure: Option<f64>,
    /// `sound_wave`: the background pressure P0 (default 0.6: c = 1 for
    /// ρ0 = 1 and γ = 5/3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
    /// `sound_wave`: the relative density amplitude A (default 1e-4;
    /// |A| < 0.1, a linear wave).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// `sound_wave`: the wavelength λ (default Lx; must divide Lx).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelength: Option<f64>,
    /// `boss_bodenheimer`: the cloud mass in g (default 1.989e33, 1 M_sun).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cloud_mass_g: Option<f64>,
    /// `boss_bodenheimer`: the cloud radius in cm (default 5e16).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cloud_radius_cm: Option<f64>,
    /// `boss_bodenheimer`: the angular velocity Ω of the solid-body
    /// rotation about z, in rad/s (default 7.2e-13).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular_velocity_rad_s: Option<f64>,
    /// `boss_bodenheimer`: the amplitude A of the m = 2 perturbation
    /// ρ0 (1 + A cos 2φ), carried by the particle masses (default 0.1;
    /// |A| < 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbation_amplitude: Option<f64>,
    /// `boss_bodenheimer`: the cloud in code units, set by the run plan
    /// (`scene::resolve_plan`) from the cgs keys, the units and the
    /// equation of state; not a scene key. Without it the generator uses
    /// the units of the cloud itself (M = R = 1) and u = `internal_energy`.
    #[serde(skip)]
    pub cloud: Option<Cloud>,
}

fn default_seed() -> u64 {
    1
}

fn default_density() -> f64 {
    1.0
}

impl IcParams {
    /// True when the run has periodic boundaries.
    pub fn periodic(&self) -> bool {
        match (self.boundary, self.generator) {
            (Some(b), _) => b == BoundaryKind::Periodic,
            (None, g) if g.isolated_sphere() => false,
            (None, _) => true,
        }
    }
}

impl Generator {
    /// A generator that takes `positions` (`sedov`, `gresho`,
    /// `sound_wave`).
    pub fn takes_positions(self) -> bool {
        matches!(
            self,
            Generator::Sedov | Generator::Gresho | Generator::SoundWave
        )
    }

    /// The name in scene files.
    pub fn name(self) -> &'static str {
        serde_plain(self)
    }
}

pub(super) fn serde_plain(g: Generator) -> &'static str {
    match g {
        Generator::Random => "random",
        Generator::Lattice => "lattice",
        Generator::Halton => "halton",
        Generator::Plummer => "plummer",
        Generator::File => "file",
        Generator::ShockTube => "shock_tube",
        Generator::Sedov => "sedov",
        Generator::Glass => "glass",
        Generator::Evrard => "evrard",
        Generator::Polytrope => "polytrope",
        Generator::BossBodenheimer => "boss_bodenheimer",
        Generator::Gresho => "gresho",
        Generator::SoundWave => "sound_wave",
    }
}

impl CloudCgs {
    /// The cloud of `[initial_conditions]` (defaults for absent keys).
    pub fn of(ic: &IcParams) -> CloudCgs {
        CloudCgs {
            mass_g: ic.cloud_mass_g.unwrap_or(BB_MASS_G),
            radius_cm: ic.cloud_radius_cm.unwrap_or(BB_RADIUS_CM),
            omega_rad_s: ic.angular_velocity_rad_s.unwrap_or(BB_ANGULAR_VELOCITY),
            amplitude: ic.perturbation_amplitude.unwrap_or(BB_AMPLITUDE),
        }
    }
}
