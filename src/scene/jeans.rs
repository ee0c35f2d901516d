//! The Jeans-resolution check that `consph check` reports for scenes with
//! self-gravity and an equation of state with an isothermal phase that ends
//! at a critical density (`barotropic`: ρ_crit; `piecewise`: ρ1).
//!
//! Bate & Burkert (1997, MNRAS 288, 1060) showed that SPH follows the
//! fragmentation of a collapsing cloud correctly only while the Jeans mass
//! exceeds the minimum resolvable mass, which they put at about twice the
//! mass of a particle's neighbours, M_res ≈ 2 N_neigh m (their abstract and
//! §5; N_neigh ≈ 50 neighbours within the support 2h of the cubic spline).
//! An isothermal collapse lowers the Jeans mass as ρ^{-1/2} until the gas
//! turns adiabatic, so the smallest Jeans mass is the one at ρ_crit:
//!
//!   M_J = (4π/3) ρ (λ_J/2)³ = (π^{5/2} / 6) c0³ / (G^{3/2} ρ^{1/2}),
//!
//! the mass of a sphere whose diameter is the Jeans length
//! λ_J = (π c0² / (G ρ))^{1/2} (Bate & Burkert 1997, §2), with the
//! isothermal sound speed c0 of the equation of state.
//!
//! The resolvable mass is M_res = n m with the mean particle mass
//! m = M/N: n counts the mass-weighted neighbours within the support H, so
//! n m is the mass one particle's kernel holds. Bate & Burkert's 2 N_neigh m
//! with N_neigh ≈ 50 is ≈ 100 m, the same as n m at the n ≈ 85–100 of a
//! Wendland C4 collapse. A stricter convention is printed beside it for
//! information: Wendland kernels spread n neighbours over a smaller
//! resolution scale than the cubic spline. Dehnen & Aly (2012, MNRAS 425,
//! 1068, Table 1) measure a kernel's resolution by h = 2σ, σ² = ∫ x² W d³x
//! (the variance along one axis), and list H/h: 1.825742 (cubic spline),
//! 1.936492 (C2), 2.207940 (C4), 2.449490 (C6). The cubic spline with
//! the same resolution as n neighbours of kernel K has
//!
//!   n_cs = n [(H/h)_cs / (H/h)_K]³
//!
//! neighbours, and 2 n_cs m is 2 n m with the cubic spline and 1.131 n m
//! with Wendland C4. The check warns when n m > M_J(ρ_crit) and gives the
//! N that would resolve it: n may grow with N (Zhu et al. 2015 scaling,
//! clamps included), so it solves n(N) M / N ≤ M_J for the smallest N,
//! which exists when the exponent is below 1 or n is clamped by n_max.

use super::RunPlan;
use crate::eos::Eos;
use crate::kernel::KernelKind;
use crate::problems::Generator;
use crate::units::MSUN_G;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// The largest particle number the search for a resolving N tries.
const N_SEARCH_MAX: u64 = 1 << 50;

/// The ratio H/h of a kernel's support H to its resolution scale h = 2σ
/// (Dehnen & Aly 2012, Table 1, 3D).
pub fn support_over_resolution(kernel: KernelKind) -> f64 {
    match kernel {
        KernelKind::CubicSpline => 1.825742,
        KernelKind::WendlandC2 => 1.936492,
        KernelKind::WendlandC4 => 2.207940,
        KernelKind::WendlandC6 => 2.449490,
    }
}

/// The factor f of M_res = f n m: 2 [(H/h)_cs / (H/h)_K]³, twice the
/// cubic-spline neighbour number of the same resolution per neighbour.
pub fn resolvable_mass_factor(kernel: KernelKind) -> f64 {
    let r = support_over_resolution(KernelKind::CubicSpline) / support_over_resolution(kernel);
    2.0 * r.powi(3)
}

/// The Jeans mass (π^{5/2} / 6) c³ / (G^{3/2} ρ^{1/2}) of gas with sound
/// speed `c` at density `rho` (Bate & Burkert 1997).
pub fn jeans_mass(c: f64, g: f64, rho: f64) -> f64 {
    PI.powf(2.5) / 6.0 * c.powi(3) / (g.powf(1.5) * rho.sqrt())
}

/// The isothermal sound speed and the density where the isothermal phase
/// ends, of the equations of state that have both.
pub fn isothermal_phase(eos: &Eos) -> Option<(f64, f64)> {
    match eos {
        Eos::Barotropic { c0, rho_crit, .. } => Some((*c0, *rho_crit)),
        Eos::Piecewise { c0, thresholds, .. } => Some((*c0, thresholds[0])),
        _ => None,
    }
}

/// The check's numbers, in code units.
#[derive(Debug, Clone, PartialEq)]
pub struct JeansCheck {
    /// Isothermal sound speed.
    pub c0: f64,
    /// Density where the gas stops being isothermal.
    pub rho_crit: f64,
    /// The Jeans mass at `rho_crit`.
    pub m_jeans: f64,
    /// The factor f of the stricter 2 n_cs m = f n m (information).
    pub factor: f64,
    /// The mean particle mass M/N and M_res = n m, when the total mass is
    /// known before the run (not for IC files).
    pub masses: Option<(f64, f64)>,
    /// When M_res > M_J: the smallest N with M_res ≤ M_J and its n (None
    /// when no N up to 2^50 does).
    pub needed: Option<Option<(u64, f64)>>,
}

impl JeansCheck {
    /// The check of a plan with self-gravity and an equation of state with
    /// an isothermal phase; None otherwise.
    pub fn of(plan: &RunPlan) -> Option<JeansCheck> {
        let g = plan.gravity.as_ref()?.g_const;
        let (c0, rho_crit) = isothermal_phase(&plan.hydro.as_ref()?.eos)?;
        let scene = &plan.loaded.scene;
        let kernel = scene.sph.kernel;
        let factor = resolvable_mass_factor(kernel);
        let m_jeans = jeans_mass(c0, g, rho_crit);
        let total = scene.initial_conditions.total_mass(&plan.units);
        let masses = total.map(|m| {
            let m_part = m / plan.n_particles as f64;
            (m_part, plan.n_neighbours * m_part)
        });
        let needed = match (total, masses) {
            (Some(total), Some((_, m_res))) if m_res > m_jeans => {
                let resolves = |n_total: u64| match scene.sph.neighbours.resolve(kernel, n_total) {
                    Ok(n) => n * total / n_total as f64 <= m_jeans,
                    Err(_) => false,
                };
                let pairs = scene.initial_conditions.generator == Generator::BossBodenheimer;
                Some(smallest(plan.n_particles, resolves).map(|n_total| {
                    // Point-symmetric pairs need an even N.
                    let n_total = if pairs {
                        n_total + n_total % 2
                    } else {
                        n_total
                    };
                    let n = scene
                        .sph
                        .neighbours
                        .resolve(kernel, n_total)
                        .expect("resolves");
                    (n_total, n)
                }))
            }
            _ => None,
        };
        Some(JeansCheck {
            c0,
            rho_crit,
            m_jeans,
            factor,
            masses,
            needed,
        })
    }

    /// The lines `consph check` prints; `units` for the cgs values.
    pub fn describe(&self, plan: &RunPlan) -> String {
        let u = &plan.units;
        let mut s = String::new();
        let grams = |m: f64| {
            let g = m * u.mass_g;
            format!("{m:.4e} = {g:.4e} g = {:.4e} M_sun", g / MSUN_G)
        };
        let _ = writeln!(
            s,
            "jeans      M_J(ρ_crit) = (π^5/2 / 6) c0³ / (G^3/2 ρ_crit^1/2) = {} \
             (Bate & Burkert 1997)",
            grams(self.m_jeans)
        );
        let _ = writeln!(
            s,
            "           at c0 = {:.5} = {:.4e} cm/s, ρ_crit = {:.5} = {:.4e} g/cm³",
            self.c0,
            self.c0 * u.velocity_cm_s(),
            self.rho_crit,
            self.rho_crit * u.density_cgs()
        );
        let kernel = plan.loaded.scene.sph.kernel;
        let (cs, k) = (
            support_over_resolution(KernelKind::CubicSpline),
            support_over_resolution(kernel),
        );
        let _ = writeln!(
            s,
            "           resolvable mass M_res = n m; stricter, 2 n_cs m = {:.4} n m with \
             n_cs = n ({cs:.4}/{k:.4})³ = {:.2}, the cubic-spline neighbours of the {} \
             kernel's resolution h = 2σ (Dehnen & Aly 2012, Table 1)",
            self.factor,
            0.5 * self.factor * plan.n_neighbours,
            kernel.name()
        );
        let Some((m_part, m_res)) = self.masses else {
            let _ = writeln!(
                s,
                "           M_res not known before the run: the particle masses of an IC \
                 file are read then"
            );
            return s;
        };
        let _ = writeln!(
            s,
            "           M_res = {} (n = {:.2}, m = M/N = {})",
            grams(m_res),
            plan.n_neighbours,
            grams(m_part)
        );
        let ratio = m_res / self.m_jeans;
        match self.needed {
            None => {
                let _ = writeln!(
                    s,
                    "           M_res / M_J = {ratio:.3} ≤ 1: the Jeans mass at ρ_crit is \
                     resolved"
                );
            }
            Some(Some((n_total, n))) => {
                let _ = writeln!(
                    s,
                    "warning    M_res / M_J = {ratio:.3} > 1: the collapse is not resolved at \
                     ρ_crit (Bate & Burkert 1997); N ≥ {n_total} particles would resolve it \
                     (n = {n:.2} there)",
                );
            }
            Some(None) => {
                let _ = writeln!(
                    s,
                    "warning    M_res / M_J = {ratio:.3} > 1: the collapse is not resolved at \
                     ρ_crit (Bate & Burkert 1997), and no N up to {N_SEARCH_MAX} resolves it: \
                     n grows about as fast as N; lower sph.neighbours.exponent or set \
                     sph.neighbours.n_max",
                );
            }
        }
        s
    }
}

/// The smallest N > `from` with `ok(N)`, for `ok` false at `from` and
/// monotone above it (false, then true); None when `ok(2^50)` is false.
fn smallest(from: u64, ok: impl Fn(u64) -> bool) -> Option<u64> {
    let mut lo = from.max(1);
    let mut hi = lo;
    loop {
        hi = hi.saturating_mul(2).min(N_SEARCH_MAX);
        if ok(hi) {
            break;
        }
        if hi == N_SEARCH_MAX {
            return None;
        }
        lo = hi;
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, Kernel, WendlandC2, WendlandC4, WendlandC6};

    /// H/h = 1/(2σ) for H = 1 by the midpoint rule, σ² = (1/3) ∫ r² W d³r.
    fn measured<K: Kernel>() -> f64 {
        let steps = 200_000;
        let dq = 1.0 / steps as f64;
        let (mut m0, mut m2) = (0.0, 0.0);
        for i in 0..steps {
            let q = (i as f64 + 0.5) * dq;
            let w = 4.0 * PI * q * q * K::f(q) * dq;
            m0 += w;
            m2 += q * q * w;
        }
        1.0 / (2.0 * (m2 / m0 / 3.0).sqrt())
    }

    #[test]
    fn support_over_resolution_matches_the_kernels() {
        for (kind, got) in [
            (KernelKind::CubicSpline, measured::<CubicSpline>()),
            (KernelKind::WendlandC2, measured::<WendlandC2>()),
            (KernelKind::WendlandC4, measured::<WendlandC4>()),
            (KernelKind::WendlandC6, measured::<WendlandC6>()),
        ] {
            let table = support_over_resolution(kind);
            assert!(
                (got / table - 1.0).abs() < 1e-6,
                "{kind:?}: {got} vs {table}"
            );
        }
        assert_eq!(resolvable_mass_factor(KernelKind::CubicSpline), 2.0);
        let c4 = resolvable_mass_factor(KernelKind::WendlandC4);
        assert!((c4 - 1.1308).abs() < 1e-4, "{c4}");
    }

    #[test]
    fn jeans_mass_of_the_boss_bodenheimer_gas() {
        // c0 = 1.66e4 cm/s, ρ = 5e-14 g/cm³: 3.459e30 g = 1.74e-3 M_sun.
        let m = jeans_mass(1.66e4, crate::units::G_CGS, 5e-14);
        assert!((m / 3.459e30 - 1.0).abs() < 1e-3, "{m:e}");
        // Of a sphere of diameter λ_J = (π c² / (G ρ))^{1/2}.
        let (c, g, rho) = (0.7, 1.3, 2.1);
        let lambda = (PI * c * c / (g * rho)).sqrt();
        let sphere = 4.0 * PI / 3.0 * rho * (0.5 * lambda).powi(3);
        assert!((jeans_mass(c, g, rho) / sphere - 1.0).abs() < 1e-14);
    }

    #[test]
    fn smallest_n_is_found_exactly() {
        assert_eq!(smallest(10, |n| n >= 61_094), Some(61_094));
        assert_eq!(smallest(10, |n| n >= 11), Some(11));
        assert_eq!(smallest(10, |_| false), None);
    }

    fn plan(sets: &[&str]) -> RunPlan {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join("boss_bodenheimer.toml");
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        crate::scene::resolve_plan(crate::scene::load_scene(&path, &sets).unwrap()).unwrap()
    }

    #[test]
    fn boss_bodenheimer_scene_is_checked_in_the_cloud_units() {
        let p = plan(&[]);
        assert_eq!((p.units.length_cm, p.units.mass_g), (5e16, 1.989e33));
        let cloud = p.loaded.scene.initial_conditions.cloud.expect("resolved");
        assert_eq!((cloud.mass, cloud.radius), (1.0, 1.0));
        // u: the barotropic compression energy at ρ0.
        let eos = &p.hydro.as_ref().unwrap().eos;
        assert_eq!(
            Some(cloud.internal_energy),
            eos.compression_energy(cloud.density())
        );
        // The scene's end is 1.5 t_ff, its snapshots 1.0 … 1.3 t_ff.
        let t_ff = cloud.free_fall_time(p.units.g);
        assert!((p.loaded.scene.time.end / t_ff - 1.5).abs() < 1e-12);
        for (t, k) in p
            .loaded
            .scene
            .output
            .snapshot_times
            .iter()
            .zip([1.0, 1.1, 1.2, 1.3])
        {
            assert!((t / t_ff - k).abs() < 1e-12, "{t}");
        }
        // The scene's [eos] is the cgs c0 and ρ_crit in these units.
        let (c0, rho_crit) = isothermal_phase(eos).unwrap();
        assert!((c0 * p.units.velocity_cm_s() / 1.66e4 - 1.0).abs() < 1e-12);
        assert!((rho_crit * p.units.density_cgs() / 5e-14 - 1.0).abs() < 1e-12);
        let j = JeansCheck::of(&p).expect("gravity and a barotropic gas");
        assert!((j.m_jeans * p.units.mass_g / 3.459e30 - 1.0).abs() < 1e-3);
        let (m, m_res) = j.masses.unwrap();
        assert!((m - 1.0 / 50000.0).abs() < 1e-15);
        assert!((m_res / (85.0 * m) - 1.0).abs() < 1e-12);
        // n m = 0.978 M_J: resolved at the scene's N.
        assert_eq!(j.needed, None);
        assert!(
            j.describe(&p).contains("M_res / M_J = 0.978 ≤ 1"),
            "{}",
            j.describe(&p)
        );
        // 20000 particles: n = 64 (the floor), n m = 1.84 M_J; with n ∝ N^0.5
        // above the floor, N = 50000 (n m / M_J at 50000)² resolves it.
        let p = plan(&["initial_conditions.n_particles=20000"]);
        let j = JeansCheck::of(&p).unwrap();
        let (n_total, n) = j.needed.unwrap().unwrap();
        assert_eq!(n_total % 2, 0);
        let at_ref = 85.0 / 50000.0 / j.m_jeans;
        assert!((n_total as f64 / (50000.0 * at_ref.powi(2)) - 1.0).abs() < 1e-4);
        assert!((n - 85.0 * (n_total as f64 / 50000.0).sqrt()).abs() < 1e-9);
        let text = j.describe(&p);
        assert!(text.contains("warning    M_res / M_J = "), "{text}");
        assert!(text.contains(&format!("N ≥ {n_total} particles")), "{text}");
        let p = plan(&[&format!("initial_conditions.n_particles={}", n_total + 2)]);
        let j = JeansCheck::of(&p).unwrap();
        assert_eq!(j.needed, None);
        assert!(j.describe(&p).contains("resolved"));
    }

    #[test]
    fn given_units_convert_the_cloud() {
        let p = plan(&["units.length_cm=1e16", "units.mass_g=1e33"]);
        let cloud = p.loaded.scene.initial_conditions.cloud.unwrap();
        assert!((cloud.mass - 1.989).abs() < 1e-12 && (cloud.radius - 5.0).abs() < 1e-12);
        let t_ff_s = cloud.free_fall_time(p.units.g) * p.units.time_s;
        assert!((t_ff_s / 1.0778e12 - 1.0).abs() < 1e-4, "{t_ff_s}");
        assert!(!crate::scene::plan::units_from_cloud(&p.loaded.scene));
    }

    #[test]
    fn no_check_without_gravity_or_a_critical_density() {
        assert!(JeansCheck::of(&plan(&["eos.kind=\"isothermal\""])).is_none());
        let mut p = plan(&[]);
        p.gravity = None;
        assert!(JeansCheck::of(&p).is_none());
    }

    #[test]
    fn exponent_one_has_no_resolving_n() {
        // n = 100 N/50000: n m = 2e-3 > M_J = 1.74e-3 whatever N.
        let p = plan(&["sph.neighbours.exponent=1.0", "sph.neighbours.n_ref=100.0"]);
        let j = JeansCheck::of(&p).unwrap();
        assert_eq!(j.needed, Some(None));
        assert!(j.describe(&p).contains("lower sph.neighbours.exponent"));
        // A clamp lets N win again.
        let p = plan(&[
            "sph.neighbours.exponent=1.0",
            "sph.neighbours.n_ref=100.0",
            "sph.neighbours.n_max=100.0",
        ]);
        assert!(matches!(JeansCheck::of(&p).unwrap().needed, Some(Some(_))));
    }
}
