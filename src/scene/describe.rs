//! The text a run plan prints: `consph check`'s description (parameters,
//! the stages of a step, the Jeans check, the cost) and the header a run
//! prints at its start.

use super::{units_from_cloud, JeansCheck, RunPlan};
use crate::diagnostics::StageId;
use crate::eos::Eos;
use crate::hydro::correction::CorrectionKind;
use std::fmt::Write as _;

impl RunPlan {
    /// The text `consph check` prints: parameters, the stages of a step
    /// (`pipeline`, as `driver::pipeline` lists them), cost estimate.
    pub fn describe(&self, ranks: usize, threads: usize, pipeline: &[StageId]) -> String {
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
        if let Some(k) = &self.sinks {
            let au = 1.495978707e13 / u.length_cm;
            let _ = writeln!(
                s,
                "sinks      created above {:.4e} g/cm³ ({:.6e}); accretion radius {:.4} AU \
                 ({:.6e}), f_acc {}, none within {:.6e} of another; courant {}{}",
                k.density * u.density_cgs(),
                k.density,
                k.h_acc / au,
                k.h_acc,
                k.f_acc,
                k.exclusion,
                k.courant,
                match k.softening {
                    Some(e) => format!(", sink–sink softening {e:.6e}"),
                    None => ", sink–sink unsoftened".into(),
                }
            );
        }
        let _ = writeln!(
            s,
            "ranks      {ranks} × {threads} thread(s), pair loops at SIMD level {}",
            crate::simd::level().name()
        );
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
        for st in pipeline {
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
                        "; ≤ {} products (Lanczos; power on partial steps) to max |r/λ − 1| ≤ {:e}",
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
        if let Some(j) = JeansCheck::of(self) {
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
    /// The short header a run prints at its start, with the stages of a
    /// step (`pipeline`).
    pub fn summary(&self, ranks: usize, threads: usize, pipeline: &[StageId]) -> String {
        let stages: Vec<&str> = pipeline.iter().map(|s| s.name()).collect();
        let mut s = format!(
            "consph {}: N = {}, n = {:.2} ({}), {} rank(s) × {} thread(s), SIMD {}\n  \
             pipeline: {}\n",
            self.name,
            self.n_particles,
            self.n_neighbours,
            self.loaded.scene.sph.kernel.name(),
            ranks,
            threads,
            crate::simd::level().name(),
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
        if let Some(j) = JeansCheck::of(self) {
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
    use crate::kernel::softening::plummer_equivalent;
    use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
    match kernel {
        KernelKind::WendlandC2 => plummer_equivalent::<WendlandC2>(eps),
        KernelKind::WendlandC4 => plummer_equivalent::<WendlandC4>(eps),
        KernelKind::WendlandC6 => plummer_equivalent::<WendlandC6>(eps),
        KernelKind::CubicSpline => plummer_equivalent::<CubicSpline>(eps),
    }
}
