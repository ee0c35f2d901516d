//! The checks of `[initial_conditions]`: the values each generator needs
//! (one `error:` line naming the key), and the total mass a scene fixes.

use super::boss_bodenheimer::{check_pair_count, CloudCgs};
use super::params::{serde_plain, BoundaryKind, Generator, IcParams, Positions};
use crate::units::Units;
use crate::Result;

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
            | Generator::Sedov
            | Generator::Gresho
            | Generator::SoundWave => Some(self.density * volume()?),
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
                return Err(format!(
                    "initial_conditions.n_particles = {n}: at most {} per run",
                    u32::MAX
                )
                .into())
            }
            _ => {}
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(format!(
                "initial_conditions.density = {}: must be positive and finite",
                self.density
            )
            .into());
        }
        if !(self.internal_energy.is_finite() && self.internal_energy >= 0.0) {
            return Err(format!(
                "initial_conditions.internal_energy = {}: must be ≥ 0 and finite",
                self.internal_energy
            )
            .into());
        }
        self.box_size.unwrap_or_default().edges()?;
        let need = |ok: bool, key: &str, what: &str| -> Result<()> {
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "initial_conditions.{key}: {what} (generator = \"{}\")",
                    serde_plain(self.generator)
                )
                .into())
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
            Generator::Gresho | Generator::SoundWave => self.check_flow()?,
            Generator::BossBodenheimer => {
                check_pair_count(self.n_particles.expect("checked above") as usize)?;
                let bad = |key: &str, x: f64, what: &str| -> Result<()> {
                    Err(format!(
                        "initial_conditions.{key} = {x}: {what} (generator = \"boss_bodenheimer\")"
                    )
                    .into())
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
            ("pressure", self.pressure.is_some()),
            ("amplitude", self.amplitude.is_some()),
            ("wavelength", self.wavelength.is_some()),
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
                "pressure" | "amplitude" | "wavelength" => Generator::SoundWave,
                "relax_steps" | "positions" if self.generator.takes_positions() => self.generator,
                "relax_steps" if self.generator == Generator::Polytrope => self.generator,
                "relax_steps" => Generator::Glass,
                _ => Generator::Sedov,
            };
            if set && self.generator != mine {
                let also = match key {
                    "relax_steps" => ", \"polytrope\", \"sedov\", \"gresho\" or \"sound_wave\"",
                    "positions" => ", \"gresho\" or \"sound_wave\"",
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

impl IcParams {
    /// The checks of `gresho` and `sound_wave`: a periodic box, `positions`
    /// and `relax_steps` as `sedov` takes them; Lx = Ly = 1 for the vortex;
    /// a positive background, a linear amplitude |A| < 0.1 and a
    /// wavelength that divides Lx for the wave.
    fn check_flow(&self) -> Result<()> {
        let g = serde_plain(self.generator);
        let bad = |key: &str, what: String| -> Result<()> {
            Err(format!("initial_conditions.{key} {what} (generator = \"{g}\")").into())
        };
        if !self.periodic() {
            return bad(
                "boundary",
                "= \"open\": the flow needs boundary = \"periodic\" (the default)".into(),
            );
        }
        if self.relax_steps.is_some() && self.positions != Some(Positions::Glass) {
            return bad(
                "relax_steps",
                "is set: it relaxes a glass, only read with positions = \"glass\"".into(),
            );
        }
        if self
            .relax_steps
            .is_some_and(|n| !(1..=100_000).contains(&n))
        {
            return bad(
                "relax_steps",
                format!(
                    "= {}: must lie in [1, 100000]",
                    self.relax_steps.unwrap_or(0)
                ),
            );
        }
        let e = self.box_size.unwrap_or_default().edges()?;
        if self.generator == Generator::Gresho {
            if e[0] != 1.0 || e[1] != 1.0 {
                return bad(
                    "box_size",
                    format!(
                        "= {e:?}: the vortex's profile is in units of the box, which needs \
                         Lx = Ly = 1 (any Lz), e.g. [1.0, 1.0, {}]",
                        e[2]
                    ),
                );
            }
            return Ok(());
        }
        if let Some(p) = self.pressure.filter(|p| !(p.is_finite() && *p > 0.0)) {
            return bad("pressure", format!("= {p}: must be positive and finite"));
        }
        if let Some(a) = self.amplitude.filter(|a| a.is_nan() || a.abs() >= 0.1) {
            return bad(
                "amplitude",
                format!("= {a}: a linear wave needs |A| < 0.1 (e.g. 1e-4)"),
            );
        }
        if let Some(l) = self.wavelength {
            let waves = e[0] / l;
            if !(l.is_finite() && l > 0.0 && (waves - waves.round()).abs() < 1e-9) {
                return bad(
                    "wavelength",
                    format!(
                        "= {l}: must divide Lx = {} (Lx / λ a whole number, e.g. {})",
                        e[0], e[0]
                    ),
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ic(text: &str) -> IcParams {
        toml::from_str(text).expect("parses")
    }

    /// `p` is refused with a message that says `wanted`.
    fn refused(p: IcParams, wanted: &str) {
        let err = p.validate().unwrap_err().to_string();
        assert!(err.contains(wanted), "{err}");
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
        for (text, wanted) in [
            (
                "generator = \"evrard\"\nn_particles = 100\nblast_energy = 1.0",
                "only read with generator = \"sedov\"",
            ),
            (
                "generator = \"evrard\"\nn_particles = 100\nrelax_steps = 5",
                "only read with generator = \"glass\"",
            ),
            (
                "generator = \"polytrope\"\nn_particles = 100\n\
                 left = { density = 1.0, pressure = 1.0 }",
                "only read with generator = \"shock_tube\"",
            ),
            (
                "generator = \"polytrope\"",
                "n_particles is required by generator = \"polytrope\"",
            ),
        ] {
            refused(ic(text), wanted);
        }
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
        refused(
            sedov("relax_steps = 50"),
            "only read with positions = \"glass\"",
        );
        refused(
            sedov("positions = \"glass\"\nrelax_steps = 0"),
            "[1, 100000]",
        );
        refused(
            sedov("positions = \"glass\"\nboundary = \"open\""),
            "periodic box",
        );
        refused(
            ic("generator = \"lattice\"\nn_particles = 8\npositions = \"glass\""),
            "only read with generator = \"sedov\"",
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
            refused(
                ic(&format!(
                    "generator = \"evrard\"\nn_particles = 100\n{key} = 0.1"
                )),
                &format!("{key} is only read with generator = \"boss_bodenheimer\""),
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

    #[test]
    fn flow_generators_keys_are_checked_and_their_own() {
        let g = |extra: &str| {
            ic(&format!(
                "generator = \"gresho\"\nn_particles = 1024\nbox_size = [1.0, 1.0, 0.25]\n{extra}"
            ))
        };
        let w = |extra: &str| {
            ic(&format!(
                "generator = \"sound_wave\"\nn_particles = 4000\n\
                 box_size = [1.0, 0.25, 0.25]\n{extra}"
            ))
        };
        g("").validate().unwrap();
        g("positions = \"glass\"\nrelax_steps = 10")
            .validate()
            .unwrap();
        w("").validate().unwrap();
        w("pressure = 2.0\namplitude = -0.05\nwavelength = 0.25\npositions = \"glass\"")
            .validate()
            .unwrap();
        for (p, wanted) in [
            (g("boundary = \"open\""), "boundary = \"open\""),
            (w("boundary = \"open\""), "boundary = \"open\""),
            (
                ic("generator = \"gresho\"\nn_particles = 8\nbox_size = [2.0, 2.0, 1.0]"),
                "initial_conditions.box_size = [2.0, 2.0, 1.0]",
            ),
            (g("relax_steps = 5"), "only read with positions = \"glass\""),
            (
                g("positions = \"glass\"\nrelax_steps = 0"),
                "relax_steps = 0: must lie",
            ),
            (w("amplitude = 0.1"), "initial_conditions.amplitude = 0.1"),
            (w("amplitude = nan"), "initial_conditions.amplitude = NaN"),
            (w("pressure = 0.0"), "initial_conditions.pressure = 0"),
            (w("wavelength = 0.3"), "initial_conditions.wavelength = 0.3"),
            (w("wavelength = 2.0"), "must divide Lx = 1"),
            (
                g("amplitude = 1e-4"),
                "amplitude is only read with generator = \"sound_wave\"",
            ),
            (
                ic("generator = \"lattice\"\nn_particles = 8\npressure = 1.0"),
                "pressure is only read with generator = \"sound_wave\"",
            ),
        ] {
            refused(p, wanted);
        }
        let units = crate::units::UnitsParams::default().resolve().unwrap();
        assert_eq!(w("density = 2.0").total_mass(&units), Some(0.125));
    }
}
