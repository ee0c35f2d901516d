//! The run plan: a validated scene with every choice resolved (units, N,
//! the neighbour number, the active pipeline), printed by `consph check`
//! and at the start of a run.

use super::LoadedScene;
use crate::eos::Eos;
use crate::gravity::GravityParams;
use crate::hydro::correction::CorrectionKind;
use crate::hydro::force::ViscosityParams;
use crate::io::{flatten_params, ParamValue};
use crate::neighbours::SimBox;
use crate::problems::{CloudCgs, Generator};
use crate::units::{Units, UnitsParams};
use crate::{Error, Result};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A stage of a step; each has a timer (`wall_<name>` in diagnostics.csv).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Ballistic drift (scenes with `time.end > 0`).
    Drift,
    /// Hilbert keys, key ranges, migration, key order, particle groups.
    Domain,
    /// Ghosts of remote particles within reach, and their refresh.
    Halo,
    /// The k-d tree over the particles.
    Tree,
    /// Smoothing-length solve and density.
    Density,
    /// The partition-of-unity pass (density-only scenes).
    PartitionOfUnity,
    /// Equation of state: pressures and sound speeds.
    Eos,
    /// The consistency correction (`sph.correction`).
    Correction,
    /// Hydrodynamic forces (pressure, viscosity, conduction).
    Force,
    /// Self-gravity: the tree (or direct summation) across ranks.
    Gravity,
    /// The kicks of the kick–drift–kick leapfrog, and the time step.
    Kick,
    /// Snapshots and diagnostics.
    Io,
}

impl Stage {
    /// Timer name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Drift => "drift",
            Stage::Domain => "domain",
            Stage::Halo => "halo",
            Stage::Tree => "tree",
            Stage::Density => "density",
            Stage::PartitionOfUnity => "pou",
            Stage::Eos => "eos",
            Stage::Correction => "correction",
            Stage::Force => "force",
            Stage::Gravity => "gravity",
            Stage::Kick => "kick",
            Stage::Io => "io",
        }
    }

    /// What the stage does, for the pipeline listing.
    pub fn describe(self) -> &'static str {
        match self {
            Stage::Drift => "to the next end of a step: x ← x + v_½ dt (wrapped in a periodic box); v, u, ρ, H predicted between kicks",
            Stage::Domain => {
                "Hilbert keys, work-balanced key ranges, migration, key order, compact groups"
            }
            Stage::Halo => {
                "ghosts of remote particles within reach (widened when H outgrows it); H, ρ, Ω refreshed"
            }
            Stage::Tree => "k-d tree (kiddo) over the groups' centres, periodic images",
            Stage::Density => "per-particle h solve (Newton–bisection) and density by summation",
            Stage::PartitionOfUnity => "M0, its gradient G and first moment M1 per particle",
            Stage::Eos => "pressure and sound speed per particle; ghosts refreshed",
            Stage::Correction => {
                "sph.correction: Shepard factors after the density (ρ ← ρ/S), or each \
                 particle's corrected-gradient matrix after the M0 pass (fallbacks counted)"
            }
            Stage::Force => {
                "pressure (grad-h) + viscosity (+ conduction) over r < max(H_a, H_b), du/dt"
            }
            Stage::Gravity => {
                "octree with quadrupoles, essential trees from every rank, softened walk; \
                 a, φ and the acceleration step"
            }
            Stage::Kick => "half kicks at each particle's step ends; bins from the Courant, acceleration and energy criteria and the limiter",
            Stage::Io => "HDF5 snapshot and diagnostics.csv row",
        }
    }
}

/// A resolved run.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// The scene as loaded.
    pub loaded: LoadedScene,
    /// Scene name.
    pub name: String,
    /// Units.
    pub units: Units,
    /// Total particle number.
    pub n_particles: u64,
    /// The neighbour number n.
    pub n_neighbours: f64,
    /// The IC file, for `generator = "file"`, resolved.
    pub ic_file: Option<PathBuf>,
    /// Stages in step order.
    pub pipeline: Vec<Stage>,
    /// The resolved scene as dotted keys (`/Parameters`).
    pub params: Vec<(String, ParamValue)>,
    /// Hydrodynamics, when `[hydro]` is present.
    pub hydro: Option<HydroPlan>,
    /// Self-gravity, when `[gravity]` is present.
    pub gravity: Option<GravityPlan>,
}

/// The self-gravity of a run.
#[derive(Debug, Clone)]
pub struct GravityPlan {
    /// `[gravity]` as validated.
    pub params: GravityParams,
    /// G in code units.
    pub g_const: f64,
}

impl RunPlan {
    /// True when some force moves the particles (hydrodynamics or
    /// gravity): then the leapfrog runs and the force criteria set the step.
    pub fn has_forces(&self) -> bool {
        self.hydro.is_some() || self.gravity.is_some()
    }

    /// True with self-gravity softened by ε = H.
    pub fn adaptive_softening(&self) -> bool {
        self.gravity
            .as_ref()
            .is_some_and(|g| g.params.softening == crate::gravity::SofteningKind::Adaptive)
    }

    /// True when the density loop runs: with gas, or when the softening
    /// is ε = H. A gravity-only scene with fixed softening has no use for
    /// densities.
    pub fn needs_density(&self) -> bool {
        self.hydro.is_some() || self.gravity.is_none()
    }
}

/// The hydrodynamics of a run.
#[derive(Debug, Clone)]
pub struct HydroPlan {
    /// The equation of state.
    pub eos: Eos,
    /// Artificial viscosity and conductivity (α = 0 when `[viscosity]` is
    /// absent).
    pub viscosity: ViscosityParams,
}

impl RunPlan {
    /// The adiabatic index generators use to turn pressures into u.
    pub fn gamma(&self) -> f64 {
        self.loaded
            .scene
            .eos
            .as_ref()
            .map_or(5.0 / 3.0, |e| e.gamma)
    }
}

/// Locates a message that starts with a dotted key.
fn located(loaded: &LoadedScene, e: Error) -> Error {
    match e {
        Error::Key { ref key, .. } => loaded.at(key, &e.to_string()),
        Error::Msg(msg) => {
            let key = msg.split([' ', ':']).next().unwrap_or("");
            if key.contains('.') {
                loaded.at(key, &msg)
            } else {
                Error::file(&loaded.path, msg)
            }
        }
        e => e,
    }
}

/// True when the run's units are chosen from the cloud of a
/// `boss_bodenheimer` scene: length R, mass M, G = 1, because the scene
/// has no `[units]` of its own.
pub fn units_from_cloud(scene: &super::Scene) -> bool {
    scene.initial_conditions.generator == Generator::BossBodenheimer
        && scene.units == UnitsParams::default()
}

/// Validates a loaded scene and resolves every choice.
pub fn resolve_plan(loaded: LoadedScene) -> Result<RunPlan> {
    let s = &loaded.scene;
    let loc = |e: Error| located(&loaded, e);
    let units = if units_from_cloud(s) {
        s.initial_conditions.validate().map_err(loc)?;
        CloudCgs::of(&s.initial_conditions).units().resolve()
    } else {
        s.units.resolve()
    }
    .map_err(loc)?;
    s.initial_conditions.validate().map_err(loc)?;
    s.sph.validate().map_err(loc)?;
    s.output.validate().map_err(loc)?;
    s.domain.validate().map_err(|e| loc(e.into()))?;
    let hydro = match &s.hydro {
        Some(_) => {
            let eos = s.eos.clone().unwrap_or_default().resolve().map_err(loc)?;
            let viscosity = match &s.viscosity {
                Some(v) => {
                    v.validate().map_err(loc)?;
                    v.clone()
                }
                None => ViscosityParams {
                    alpha: 0.0,
                    alpha_min: 0.0,
                    ..ViscosityParams::default()
                },
            };
            Some(HydroPlan { eos, viscosity })
        }
        None => {
            for (key, set) in [
                ("eos", s.eos.is_some()),
                ("viscosity", s.viscosity.is_some()),
            ] {
                if set {
                    return Err(Error::file(
                        &loaded.path,
                        format!("[{key}] is only read with hydrodynamics; add a [hydro] section"),
                    ));
                }
            }
            None
        }
    };
    let gravity = match &s.gravity {
        Some(g) => {
            g.validate(hydro.is_some()).map_err(|e| loc(e.into()))?;
            let ic = &s.initial_conditions;
            if ic.generator != Generator::File && ic.periodic() {
                return Err(loc(
                    "gravity: self-gravity in a periodic box is not supported (it needs Ewald \
                     summation, which consph does not have); use an open box \
                     (initial_conditions.boundary = \"open\") or drop [gravity]"
                        .into(),
                ));
            }
            Some(GravityPlan {
                params: g.clone(),
                g_const: units.g,
            })
        }
        None => None,
    };
    s.time
        .validate(hydro.is_some() || gravity.is_some())
        .map_err(loc)?;
    let ic = &s.initial_conditions;
    let ic_file = match (&ic.generator, &ic.file) {
        (Generator::File, Some(f)) => Some(find_ic_file(f, &loaded.path).map_err(loc)?),
        _ => None,
    };
    let n_particles = match &ic_file {
        Some(f) => {
            let in_file = crate::io::ic::count_particles(f)?;
            match ic.n_particles {
                Some(n) if n != in_file => {
                    return Err(loc(format!(
                        "initial_conditions.n_particles = {n}, but {} holds {in_file} \
                         particles; drop the key or make it match \
                         (--set initial_conditions.n_particles={in_file})",
                        f.display()
                    )
                    .into()))
                }
                _ => in_file,
            }
        }
        None => ic.n_particles.expect("validated"),
    };
    let kernel = s.sph.kernel;
    let n = s
        .sph
        .neighbours
        .resolve(kernel, n_particles)
        .map_err(|e| loc(e.into()))?;
    check_n_fits(n, n_particles, ic).map_err(loc)?;
    let name = s.scene.name.clone().unwrap_or_else(|| {
        loaded
            .path
            .file_stem()
            .map(|x| x.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    let mut resolved = s.clone();
    resolved.scene.name = Some(name.clone());
    resolved.sph.neighbours.n = Some(n);
    // The cloud of boss_bodenheimer: its cgs keys with the defaults filled
    // in (and the units chosen from it) go to /Parameters; the generator
    // reads it in code units.
    let cloud = (ic.generator == Generator::BossBodenheimer).then(|| {
        let cgs = CloudCgs::of(ic);
        let r = &mut resolved.initial_conditions;
        r.cloud_mass_g = Some(cgs.mass_g);
        r.cloud_radius_cm = Some(cgs.radius_cm);
        r.angular_velocity_rad_s = Some(cgs.omega_rad_s);
        r.perturbation_amplitude = Some(cgs.amplitude);
        if units_from_cloud(s) {
            resolved.units = cgs.units();
        }
        cgs.resolve(&units, hydro.as_ref().map(|h| &h.eos), ic.internal_energy)
    });
    let table = toml::Table::try_from(&resolved).map_err(|e| format!("internal: {e}"))?;
    let params = flatten_params(&table);
    let mut pipeline = vec![];
    let stepping = s.time.end > 0.0;
    let forces = hydro.is_some() || gravity.is_some();
    if stepping && forces {
        pipeline.push(Stage::Kick);
    }
    if stepping {
        pipeline.push(Stage::Drift);
    }
    pipeline.push(Stage::Domain);
    // Gravity with fixed softening and no gas needs no densities.
    if hydro.is_some() || gravity.is_none() {
        pipeline.extend([Stage::Halo, Stage::Tree, Stage::Density]);
        let correction = s.sph.correction;
        if correction.shepard() {
            pipeline.push(Stage::Correction);
        }
        if hydro.is_some() {
            pipeline.push(Stage::Eos);
        }
        pipeline.push(Stage::PartitionOfUnity);
        if hydro.is_some() && !correction.shepard() && correction != CorrectionKind::None {
            pipeline.push(Stage::Correction);
        }
    }
    if hydro.is_some() {
        pipeline.push(Stage::Force);
    }
    if gravity.is_some() {
        pipeline.push(Stage::Gravity);
    }
    pipeline.push(Stage::Io);
    let mut loaded = loaded;
    loaded.scene.initial_conditions.cloud = cloud;
    Ok(RunPlan {
        name,
        units,
        n_particles,
        n_neighbours: n,
        ic_file,
        pipeline,
        params,
        hydro,
        gravity,
        loaded,
    })
}

/// Refuses neighbour numbers the particles cannot supply: more than N in
/// an open box, or more than a ball of radius L/2 holds on average in a
/// periodic one (the minimum image must be unique).
fn check_n_fits(n: f64, n_total: u64, ic: &crate::problems::IcParams) -> Result<()> {
    if n >= n_total as f64 {
        return Err(Error::key_value(
            "sph.neighbours.n",
            n,
            format!(
                "the run has only N = {n_total} particles; n must be well below N (use more \
                 particles or fewer neighbours)"
            ),
        ));
    }
    if ic.periodic() && ic.generator != Generator::File {
        let size = ic.box_size.unwrap_or_default().edges()?;
        let b = SimBox {
            lo: [0.0; 3],
            size,
            periodic: true,
        };
        let half = 0.5 * b.min_edge();
        let n_fit = 4.0 * PI / 3.0 * half.powi(3) / b.volume() * n_total as f64;
        if n > n_fit {
            return Err(Error::key_value(
                "sph.neighbours.n",
                n,
                format!(
                    "in this periodic box a kernel can reach at most half the smallest edge, \
                     which holds about {n_fit:.0} of the N = {n_total} particles; use n ≤ {:.0} \
                     or more particles",
                    n_fit.floor()
                ),
            ));
        }
    }
    Ok(())
}

/// An IC path: as given when it exists (relative to the current folder),
/// else beside the scene file.
fn find_ic_file(file: &str, scene_path: &Path) -> Result<PathBuf> {
    let p = PathBuf::from(file);
    if p.exists() || p.is_absolute() {
        return Ok(p);
    }
    let beside = scene_path.parent().unwrap_or(Path::new(".")).join(&p);
    if beside.exists() {
        return Ok(beside);
    }
    Err(Error::key_value(
        "initial_conditions.file",
        format!("\"{file}\""),
        format!(
            "no such file (looked in the current folder and at {})",
            beside.display()
        ),
    ))
}

impl RunPlan {
    /// The text `consph check` prints: parameters, pipeline, cost estimate.
    pub fn describe(&self, ranks: usize, threads: usize) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "scene      {} ({})",
            self.name,
            self.loaded.path.display()
        );
        let desc = &self.loaded.scene.scene.description;
        if !desc.is_empty() {
            let _ = writeln!(s, "           {desc}");
        }
        let _ = writeln!(
            s,
            "particles  N = {}   neighbours n = {:.2}   kernel {}",
            self.n_particles,
            self.n_neighbours,
            self.loaded.scene.sph.kernel.name()
        );
        let u = &self.units;
        let _ = writeln!(
            s,
            "units      length {:.6e} cm, mass {:.6e} g, time {:.6e} s, G = {:.6e}",
            u.length_cm, u.mass_g, u.time_s, u.g
        );
        if units_from_cloud(&self.loaded.scene) {
            let _ = writeln!(
                s,
                "           chosen from the cloud: length R, mass M, G = 1 (a [units] section \
                 chooses others)"
            );
        }
        if let Some(c) = self.cloud_lines() {
            s.push_str(&c);
        }
        let _ = writeln!(s, "ranks      {ranks} × {threads} thread(s)");
        let time = &self.loaded.scene.time;
        let steps = match time.max_dt {
            Some(dt) if time.end > 0.0 => (time.end / dt).ceil().max(1.0),
            _ => 0.0,
        };
        if let Some(h) = &self.hydro {
            let _ = writeln!(
                s,
                "pipeline (hydrodynamics to t = {}, {:?}, {})",
                time.end,
                h.eos,
                if h.eos.has_energy_equation() {
                    "with an energy equation"
                } else {
                    "no energy equation"
                }
            );
        } else if self.gravity.is_some() {
            let _ = writeln!(
                s,
                "pipeline (self-gravity only, to t = {}: no density loop)",
                time.end
            );
        } else if steps > 0.0 {
            let _ = writeln!(
                s,
                "pipeline (no forces: {steps:.0} step(s) of ballistic drift to t = {})",
                time.end
            );
        } else {
            let _ = writeln!(s, "pipeline (density only: no forces, no time integration)");
        }
        for st in &self.pipeline {
            let _ = writeln!(s, "  {:<8} {}", st.name(), st.describe());
        }
        let c = self.loaded.scene.sph.correction();
        if c.kind != CorrectionKind::None {
            let _ = writeln!(
                s,
                "correction {} ({}; fallback above κ₁ = {:.0e}{})",
                c.kind.name(),
                if c.kind.conservative() {
                    "conservative pair forces"
                } else {
                    "exact for linear P, not momentum-conserving"
                },
                c.max_condition,
                match c.kind {
                    CorrectionKind::ConsistentShepard => format!(
                        "; ≤ {} power steps to max |r/λ − 1| ≤ {:e}",
                        c.shepard_iterations, c.shepard_tolerance
                    ),
                    _ => String::new(),
                }
            );
        }
        // Density: ~5 h iterations over ~3–5 n candidates each; M0: one pass.
        // Later steps start from the last H: ~2 iterations.
        let nn = self.n_particles as f64 * self.n_neighbours;
        let memory = self.n_particles as f64 * 400.0 / 1e6;
        if let Some(g) = &self.gravity {
            let kernel = self.loaded.scene.sph.kernel;
            let eps = match g.params.softening_length {
                Some(e) => format!(
                    "fixed ε = {e} (Plummer-equivalent {:.4})",
                    plummer_equivalent_of(kernel, e)
                ),
                None => "adaptive ε = H".into(),
            };
            let opening = match g.params.opening_criterion() {
                crate::gravity::Opening::Geometric { theta } => format!("geometric θ = {theta}"),
                crate::gravity::Opening::Relative { tolerance } => {
                    format!("relative α = {tolerance}")
                }
            };
            let _ = writeln!(
                s,
                "gravity    {:?} solver, {opening}, {eps}, G = {:.6e}",
                g.params.solver, g.g_const
            );
        }
        if let Some(j) = super::JeansCheck::of(self) {
            s.push_str(&j.describe(self));
        }
        if self.has_forces() && time.end > 0.0 {
            let how = match (time.stepping, time.limiter) {
                (crate::integrate::Stepping::Global, _) => {
                    "one global step, the smallest any particle needs".to_string()
                }
                (_, true) if self.hydro.is_some() => format!(
                    "individual, {} power-of-two bins, limiter: at most {}× a neighbour's step",
                    crate::integrate::bins::BINS,
                    time.limiter_factor
                ),
                _ => format!(
                    "individual, {} power-of-two bins, no limiter",
                    crate::integrate::bins::BINS
                ),
            };
            let _ = writeln!(s, "time steps {how}; Courant factor {}", time.courant);
        }
        if self.hydro.is_some() {
            // Per step: ~2 h iterations, the gradient pass, the force loop
            // (about 2 n pairs with r < max(H_a, H_b)).
            let _ = writeln!(
                s,
                "cost       ≈ {:.2e} kernel evaluations per step (steps set by the Courant \
                 condition); ≈ {memory:.0} MB of particle data",
                nn * 5.0
            );
        } else {
            let _ = writeln!(
                s,
                "cost       ≈ {:.2e} kernel evaluations; ≈ {memory:.0} MB of particle data",
                nn * (6.0 + 3.0 * steps)
            );
        }
        let _ = writeln!(s, "parameters");
        for (k, v) in &self.params {
            let _ = writeln!(s, "  {k} = {v}");
        }
        s
    }
}

impl RunPlan {
    /// The short header a run prints at its start.
    pub fn summary(&self, ranks: usize, threads: usize) -> String {
        let stages: Vec<&str> = self.pipeline.iter().map(|s| s.name()).collect();
        let mut s = format!(
            "consph {}: N = {}, n = {:.2} ({}), {} rank(s) × {} thread(s)\n  pipeline: {}\n",
            self.name,
            self.n_particles,
            self.n_neighbours,
            self.loaded.scene.sph.kernel.name(),
            ranks,
            threads,
            stages.join(" → ")
        );
        if units_from_cloud(&self.loaded.scene) {
            let u = &self.units;
            let _ = writeln!(
                s,
                "  units chosen from the cloud: length R = {:.6e} cm, mass M = {:.6e} g, \
                 time {:.6e} s (G = 1)",
                u.length_cm, u.mass_g, u.time_s
            );
        }
        if let Some(j) = super::JeansCheck::of(self) {
            for line in j.describe(self).lines() {
                if let Some(w) = line.strip_prefix("warning") {
                    let _ = writeln!(s, "  warning: {}", w.trim_start());
                }
            }
        }
        s
    }

    /// The `cloud` lines of `consph check` for a `boss_bodenheimer` scene:
    /// M, R, ρ0, Ω, t_ff in code units and cgs, and the energy ratios
    /// α = 5 c0² R / (2 G M) and β = Ω² R³ / (3 G M) when the equation of
    /// state has an isothermal sound speed.
    fn cloud_lines(&self) -> Option<String> {
        let c = self.loaded.scene.initial_conditions.cloud?;
        let u = &self.units;
        let mut s = String::new();
        let t_ff = c.free_fall_time(u.g);
        let _ = writeln!(
            s,
            "cloud      M = {:.6} ({:.4e} g), R = {:.6} ({:.4e} cm), ρ0 = 3M/(4πR³) = {:.6} \
             ({:.4e} g/cm³)",
            c.mass,
            c.mass * u.mass_g,
            c.radius,
            c.radius * u.length_cm,
            c.density(),
            c.density() * u.density_cgs()
        );
        let _ = writeln!(
            s,
            "           Ω = {:.6} ({:.4e} rad/s) about z, t_ff = √(3π/(32 G ρ0)) = {:.6} \
             ({:.4e} s), Ω t_ff = {:.4}",
            c.omega,
            c.omega / u.time_s,
            t_ff,
            t_ff * u.time_s,
            c.omega * t_ff
        );
        let c0 = self.hydro.as_ref().and_then(|h| match h.eos {
            Eos::Isothermal { c0, .. } | Eos::Barotropic { c0, .. } | Eos::Piecewise { c0, .. } => {
                Some(c0)
            }
            _ => None,
        });
        let alpha = c0.map_or(String::new(), |c0| {
            format!(
                ", α = E_th/|E_grav| = 5 c0² R/(2 G M) = {:.4}",
                5.0 * c0 * c0 * c.radius / (2.0 * u.g * c.mass)
            )
        });
        let _ = writeln!(
            s,
            "           m = 2 perturbation 1 + {} cos 2φ in the particle masses; \
             β = E_rot/|E_grav| = Ω² R³/(3 G M) = {:.4}{alpha}",
            c.amplitude,
            c.omega * c.omega * c.radius.powi(3) / (3.0 * u.g * c.mass)
        );
        Some(s)
    }
}

/// The Plummer-equivalent length of softening length `eps` with `kernel`.
fn plummer_equivalent_of(kernel: crate::kernel::KernelKind, eps: f64) -> f64 {
    use crate::gravity::plummer_equivalent;
    use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
    match kernel {
        KernelKind::WendlandC2 => plummer_equivalent::<WendlandC2>(eps),
        KernelKind::WendlandC4 => plummer_equivalent::<WendlandC4>(eps),
        KernelKind::WendlandC6 => plummer_equivalent::<WendlandC6>(eps),
        KernelKind::CubicSpline => plummer_equivalent::<CubicSpline>(eps),
    }
}
