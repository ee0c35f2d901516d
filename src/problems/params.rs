//! `[initial_conditions]` of a scene.

use super::boss_bodenheimer::{check_pair_count, Cloud, CloudCgs};
use crate::math::Vec3;
use crate::units::Units;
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

/// Where the `sedov` generator puts its particles before the blast.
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
    /// "polytrope", "boss_bodenheimer", "shock_tube", "sedov" or "file".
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
    /// by `polytrope`, `shock_tube` and `sedov`, which set u themselves.
    #[serde(default)]
    pub internal_energy: f64,
    /// `shock_tube`: the state on the left half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<TubeState>,
    /// `shock_tube`: the state on the right half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<TubeState>,
    /// `glass` and `sedov` with `positions = "glass"`: relaxation steps
    /// (default 120); `polytrope`: damped steps into hydrostatic
    /// equilibrium (default none: the analytic profile).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax_steps: Option<u64>,
    /// `sedov`: "lattice" (default) or "glass", the positions before the
    /// blast is deposited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Positions>,
    /// `sedov`: the blast energy (code units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blast_energy: Option<f64>,
    /// `sedov`: the pressure of the ambient gas (code units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient_pressure: Option<f64>,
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
    /// The total mass of the generated particles in code units of `units`,
    /// when the scene fixes it (None for IC files).
    pub fn total_mass(&self, units: &Units) -> Option<f64> {
        let volume = || {
            let e = self.box_size.unwrap_or_default().edges().ok()?;
            Some(e[0] * e[1] * e[2])
        };
        match self.generator {
            Generator::File => None,
            Generator::Plummer | Generator::Evrard | Generator::Polytrope => Some(1.0),
            Generator::BossBodenheimer => Some(CloudCgs::of(self).mass_g / units.mass_g),
            Generator::ShockTube => {
                let (l, r) = (self.left?, self.right?);
                Some(0.5 * (l.density + r.density) * volume()?)
            }
            Generator::Random
            | Generator::Lattice
            | Generator::Halton
            | Generator::Glass
            | Generator::Sedov => Some(self.density * volume()?),
        }
    }

    /// True when the run has periodic boundaries.
    pub fn periodic(&self) -> bool {
        match (self.boundary, self.generator) {
            (Some(b), _) => b == BoundaryKind::Periodic,
            (None, g) if g.isolated_sphere() => false,
            (None, _) => true,
        }
    }

    /// Checks the values a generator needs.
    pub fn validate(&self) -> Result<()> {
        if self.generator == Generator::File {
            if self.file.is_none() {
                return Err("initial_conditions.generator = \"file\" needs \
                            initial_conditions.file = \"PATH.hdf5\""
                    .into());
            }
            return Ok(());
        }
        if self.file.is_some() {
            return Err("initial_conditions.file is only read with generator = \"file\"".into());
        }
        if self.wrap {
            return Err(
                "initial_conditions.wrap is only read with generator = \"file\" (a generator \
                 places its particles in the box)"
                    .into(),
            );
        }
        if self.generator.isolated_sphere() && self.boundary == Some(BoundaryKind::Periodic) {
            let g = serde_plain(self.generator);
            return Err(format!(
                "initial_conditions.boundary = \"periodic\": generator = \"{g}\" makes an \
                 isolated sphere; use boundary = \"open\" (the default for {g})"
            )
            .into());
        }
        match self.n_particles {
            None => {
                return Err(format!(
                    "initial_conditions.n_particles is required by generator = \"{}\"",
                    serde_plain(self.generator)
                )
                .into())
            }
            Some(0) => return Err("initial_conditions.n_particles = 0: need at least one".into()),
            Some(n) if n > u32::MAX as u64 => {
                return Err(Error::key_value(
                    "initial_conditions.n_particles",
                    n,
                    format!("at most {} per run", u32::MAX),
                ))
            }
            _ => {}
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(Error::key_value(
                "initial_conditions.density",
                self.density,
                "must be positive and finite",
            ));
        }
        if !(self.internal_energy.is_finite() && self.internal_energy >= 0.0) {
            return Err(Error::key_value(
                "initial_conditions.internal_energy",
                self.internal_energy,
                "must be ≥ 0 and finite",
            ));
        }
        self.box_size.unwrap_or_default().edges()?;
        let need = |ok: bool, key: &str, what: &str| {
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "initial_conditions.{key}: {what} (generator = \"{}\")",
                    serde_plain(self.generator)
                ))
            }
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        match self.generator {
            Generator::ShockTube => {
                for (key, st) in [("left", self.left), ("right", self.right)] {
                    need(
                        st.is_some_and(|s| positive(s.density) && positive(s.pressure)),
                        key,
                        "needs { density = …, pressure = … }, both positive",
                    )?;
                }
            }
            Generator::Polytrope => {
                need(
                    self.relax_steps.is_none_or(|n| (1..=100_000).contains(&n)),
                    "relax_steps",
                    "must lie in [1, 100000]",
                )?;
            }
            Generator::Glass => {
                need(
                    self.periodic(),
                    "boundary",
                    "a glass is relaxed in a periodic box",
                )?;
                need(
                    self.relax_steps.is_none_or(|n| (1..=100_000).contains(&n)),
                    "relax_steps",
                    "must lie in [1, 100000]",
                )?;
            }
            Generator::Sedov => {
                need(
                    self.blast_energy.is_some_and(positive),
                    "blast_energy",
                    "needs a positive blast energy",
                )?;
                need(
                    self.ambient_pressure.is_some_and(positive),
                    "ambient_pressure",
                    "needs a positive ambient pressure",
                )?;
                need(
                    self.relax_steps.is_none() || self.positions == Some(Positions::Glass),
                    "relax_steps",
                    "relaxes a glass: only read with positions = \"glass\"",
                )?;
                need(
                    self.relax_steps.is_none_or(|n| (1..=100_000).contains(&n)),
                    "relax_steps",
                    "must lie in [1, 100000]",
                )?;
                need(
                    self.positions != Some(Positions::Glass) || self.periodic(),
                    "boundary",
                    "a glass is relaxed in a periodic box",
                )?;
            }
            Generator::BossBodenheimer => {
                check_pair_count(self.n_particles.expect("checked above") as usize)?;
                let bad = |key: &str, x: f64, what: &str| -> Result<()> {
                    Err(Error::key_value(
                        format!("initial_conditions.{key}"),
                        x,
                        format!("{what} (generator = \"boss_bodenheimer\")"),
                    ))
                };
                for (key, v) in [
                    ("cloud_mass_g", self.cloud_mass_g),
                    ("cloud_radius_cm", self.cloud_radius_cm),
                ] {
                    if let Some(x) = v.filter(|&x| !positive(x)) {
                        return bad(key, x, "must be positive and finite");
                    }
                }
                if let Some(w) = self.angular_velocity_rad_s.filter(|w| !w.is_finite()) {
                    return bad(
                        "angular_velocity_rad_s",
                        w,
                        "must be finite (rad/s about z; negative turns the other way)",
                    );
                }
                if let Some(a) = self
                    .perturbation_amplitude
                    .filter(|&a| !(a > -1.0 && a < 1.0))
                {
                    return bad(
                        "perturbation_amplitude",
                        a,
                        "must lie in (−1, 1), so that every mass ∝ 1 + A cos 2φ is positive",
                    );
                }
            }
            _ => {}
        }
        for (key, set) in [
            ("left", self.left.is_some()),
            ("right", self.right.is_some()),
            ("blast_energy", self.blast_energy.is_some()),
            ("ambient_pressure", self.ambient_pressure.is_some()),
            ("relax_steps", self.relax_steps.is_some()),
            ("positions", self.positions.is_some()),
            ("cloud_mass_g", self.cloud_mass_g.is_some()),
            ("cloud_radius_cm", self.cloud_radius_cm.is_some()),
            (
                "angular_velocity_rad_s",
                self.angular_velocity_rad_s.is_some(),
            ),
            (
                "perturbation_amplitude",
                self.perturbation_amplitude.is_some(),
            ),
        ] {
            let mine = match key {
                "left" | "right" => Generator::ShockTube,
                "cloud_mass_g"
                | "cloud_radius_cm"
                | "angular_velocity_rad_s"
                | "perturbation_amplitude" => Generator::BossBodenheimer,
                "relax_steps"
                    if matches!(self.generator, Generator::Polytrope | Generator::Sedov) =>
                {
                    self.generator
                }
                "relax_steps" => Generator::Glass,
                _ => Generator::Sedov,
            };
            if set && self.generator != mine {
                let also = match key {
                    "relax_steps" => ", \"polytrope\" or \"sedov\"",
                    _ => "",
                };
                return Err(format!(
                    "initial_conditions.{key} is only read with generator = \"{}\"{also}",
                    serde_plain(mine)
                )
                .into());
            }
        }
        Ok(())
    }
}

impl Generator {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        serde_plain(self)
    }
}

fn serde_plain(g: Generator) -> &'static str {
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ic(text: &str) -> IcParams {
        toml::from_str(text).expect("parses")
    }

    #[test]
    fn spheres_are_open_by_default() {
        for g in ["plummer", "evrard", "polytrope", "boss_bodenheimer"] {
            let p = ic(&format!("generator = \"{g}\"\nn_particles = 100"));
            assert!(!p.periodic(), "{g}");
            p.validate().expect(g);
            let open = ic(&format!(
                "generator = \"{g}\"\nn_particles = 100\nboundary = \"open\""
            ));
            open.validate().expect(g);
        }
        assert!(ic("generator = \"lattice\"\nn_particles = 8").periodic());
    }

    #[test]
    fn periodic_sphere_refused() {
        for g in ["plummer", "evrard", "polytrope", "boss_bodenheimer"] {
            let err = ic(&format!(
                "generator = \"{g}\"\nn_particles = 100\nboundary = \"periodic\""
            ))
            .validate()
            .unwrap_err();
            assert!(
                err.to_string()
                    .starts_with("initial_conditions.boundary = \"periodic\"")
                    && err
                        .to_string()
                        .contains(&format!("generator = \"{g}\" makes an isolated sphere"))
                    && err.to_string().contains("boundary = \"open\""),
                "{err}"
            );
        }
    }

    #[test]
    fn sphere_generators_refuse_other_generators_keys() {
        let err = ic("generator = \"evrard\"\nn_particles = 100\nblast_energy = 1.0")
            .validate()
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("only read with generator = \"sedov\""),
            "{err}"
        );
        let err = ic("generator = \"evrard\"\nn_particles = 100\nrelax_steps = 5")
            .validate()
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("only read with generator = \"glass\""),
            "{err}"
        );
        let err = ic("generator = \"polytrope\"\nn_particles = 100\n\
                      left = { density = 1.0, pressure = 1.0 }")
        .validate()
        .unwrap_err();
        assert!(
            err.to_string()
                .contains("only read with generator = \"shock_tube\""),
            "{err}"
        );
        let err = ic("generator = \"polytrope\"").validate().unwrap_err();
        assert!(
            err.to_string()
                .contains("n_particles is required by generator = \"polytrope\""),
            "{err}"
        );
    }

    #[test]
    fn sedov_positions_and_relax_steps() {
        let sedov = |extra: &str| {
            ic(&format!(
                "generator = \"sedov\"\nn_particles = 100\nblast_energy = 1.0\n\
                 ambient_pressure = 1e-5\n{extra}"
            ))
        };
        sedov("").validate().unwrap();
        sedov("positions = \"lattice\"").validate().unwrap();
        sedov("positions = \"glass\"\nrelax_steps = 50")
            .validate()
            .unwrap();
        let err = sedov("relax_steps = 50").validate().unwrap_err();
        assert!(
            err.to_string()
                .contains("only read with positions = \"glass\""),
            "{err}"
        );
        let err = sedov("positions = \"glass\"\nrelax_steps = 0")
            .validate()
            .unwrap_err();
        assert!(err.to_string().contains("[1, 100000]"), "{err}");
        let err = sedov("positions = \"glass\"\nboundary = \"open\"")
            .validate()
            .unwrap_err();
        assert!(err.to_string().contains("periodic box"), "{err}");
        let err = ic("generator = \"lattice\"\nn_particles = 8\npositions = \"glass\"")
            .validate()
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("only read with generator = \"sedov\""),
            "{err}"
        );
    }

    #[test]
    fn boss_bodenheimer_keys_are_checked_and_its_own() {
        let bb = |extra: &str| {
            ic(&format!(
                "generator = \"boss_bodenheimer\"\nn_particles = 100\n{extra}"
            ))
        };
        bb(
            "cloud_mass_g = 2e33\ncloud_radius_cm = 1e17\nangular_velocity_rad_s = -1e-13\n\
            perturbation_amplitude = 0.5",
        )
        .validate()
        .unwrap();
        for (extra, key) in [
            ("cloud_mass_g = 0.0", "cloud_mass_g = 0"),
            (
                "cloud_radius_cm = -5e16",
                "cloud_radius_cm = -50000000000000000",
            ),
            (
                "angular_velocity_rad_s = nan",
                "angular_velocity_rad_s = NaN",
            ),
            ("perturbation_amplitude = 1.0", "perturbation_amplitude = 1"),
        ] {
            let err = bb(extra).validate().unwrap_err();
            assert!(
                err.to_string()
                    .starts_with(&format!("initial_conditions.{key}")),
                "{extra}: {err}"
            );
        }
        let err = ic("generator = \"boss_bodenheimer\"\nn_particles = 101")
            .validate()
            .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("initial_conditions.n_particles = 101")
                && err.to_string().contains("must be even")
                && err.to_string().contains("use 100 or 102"),
            "{err}"
        );
        for key in [
            "cloud_mass_g",
            "cloud_radius_cm",
            "angular_velocity_rad_s",
            "perturbation_amplitude",
        ] {
            let err = ic(&format!(
                "generator = \"evrard\"\nn_particles = 100\n{key} = 0.1"
            ))
            .validate()
            .unwrap_err();
            assert!(
                err.to_string().contains(&format!(
                    "{key} is only read with generator = \"boss_bodenheimer\""
                )),
                "{err}"
            );
        }
    }

    #[test]
    fn total_mass_of_the_generators() {
        let units = crate::units::UnitsParams::default().resolve().unwrap();
        let m = |t: &str| ic(t).total_mass(&units);
        assert_eq!(m("generator = \"evrard\"\nn_particles = 10"), Some(1.0));
        assert_eq!(
            m("generator = \"lattice\"\nn_particles = 8\ndensity = 2.0\nbox_size = [1.0, 2.0, 3.0]"),
            Some(12.0)
        );
        assert_eq!(
            m("generator = \"boss_bodenheimer\"\nn_particles = 10\ncloud_mass_g = 3.0"),
            Some(3.0)
        );
        assert_eq!(m("generator = \"file\"\nfile = \"x.hdf5\""), None);
    }
}
