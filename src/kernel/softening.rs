//! Gravitational softening with an SPH kernel (Price & Monaghan 2007,
//! MNRAS 374, 1347, eqs. 7–10 and their appendix).
//!
//! A point mass M is spread over the kernel, ρ(r) = M W(r, ε), with the
//! softening length ε equal to the kernel's support radius H. Gauss's law then
//! gives the force of the mass enclosed within r, and the field is exactly
//! Newtonian for r ≥ ε. With q = r/ε and the enclosed-mass fraction
//!
//! m(q) = 4π σ ∫₀^q f(s) s² ds,   m(1) = 1 (the kernel normalisation),
//!
//! the acceleration of a unit test mass at separation d (source → target) is
//! a = −G M g(r, ε) d with
//!
//! * g(r, ε) = m(q) / r³ = G(q) / ε³,  G(q) = m(q)/q³ finite at q = 0,
//! * g = 1/r³ for r ≥ ε;
//!
//! and the potential is G M φ(r, ε) with φ = Φ(q)/ε,
//!
//! Φ(q) = −m(q)/q − 4π σ ∫_q^1 f(s) s ds,   φ = −1/r for r ≥ ε,
//!
//! so that −∂φ/∂r = g r (Price & Monaghan 2007, eqs. 8–10). Its derivative
//! with respect to the softening length, the ∂φ/∂h of their grad-h ("ζ")
//! correction for adaptive softening, is
//!
//! ∂φ/∂ε = −(Φ + q Φ')/ε² = D(q)/ε²,   D(q) = 4π σ ∫_q^1 f(s) s ds ≥ 0,
//!
//! and zero for r ≥ ε.
//!
//! The three shapes G, Φ, D are computed once per kernel, by Gauss–Legendre
//! quadrature that is exact for the polynomial pieces of every kernel in
//! `crate::kernel` (the table nodes include the cubic spline's break at
//! q = ½), and stored on a uniform grid of [`TABLE_INTERVALS`] intervals
//! together with their exact derivatives (G' = (4πσ f − 3G)/q, Φ' = q G,
//! D' = −4πσ f q). Cubic Hermite interpolation makes each shape C¹; G and Φ
//! are accurate to better than 1e-10 relative (about 1e-13 in practice), D
//! to 1e-10 of its central value D(0) (it vanishes at q = 1), tested against
//! the quadrature for every kernel.
//!
//! Hot loops hold a [`Softening`] (a `Copy` handle to the kernel's table,
//! fetched once); the free functions [`force_factor`], [`potential`],
//! [`dphi_deps`] look the table up on every call and are for tests and setup.

use super::Kernel;
use std::any::TypeId;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::marker::PhantomData;
use std::sync::{Mutex, OnceLock};

/// Intervals of the lookup table on q ∈ [0, 1]; a power of two so that
/// q = ½ (the cubic spline's break) is a node.
pub const TABLE_INTERVALS: usize = 2048;

/// Gauss–Legendre points per table interval: exact for polynomials of
/// degree ≤ 15, above the degree of f(s) s² for every kernel here.
const QUADRATURE_POINTS: usize = 8;

/// Per node: G, G', Φ, Φ', D, D'.
type Row = [f64; TABLE_ROW];

/// Values per table row ([`SofteningTable::flat_rows`]).
pub const TABLE_ROW: usize = 6;

/// The tabulated shapes of one kernel.
#[derive(Debug)]
pub struct SofteningTable {
    rows: Vec<Row>,
    /// Φ(0): the central potential of a unit mass with ε = 1.
    phi0: f64,
    /// m(1) as integrated, which the kernel normalisation makes 1.
    mass_at_support: f64,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton iteration on Pₙ).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            // Recurrence (k+1) P_{k+1} = (2k+1) z P_k − k P_{k−1}.
            let (mut p0, mut p1) = (1.0, z);
            for k in 1..n {
                let p2 = ((2 * k + 1) as f64 * z * p1 - k as f64 * p0) / (k + 1) as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// ∫_a^b F(s) ds by `QUADRATURE_POINTS`-point Gauss–Legendre.
fn integrate(a: f64, b: f64, nodes: &(Vec<f64>, Vec<f64>), f: impl Fn(f64) -> f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    nodes
        .0
        .iter()
        .zip(&nodes.1)
        .map(|(x, w)| w * f(mid + half * x))
        .sum::<f64>()
        * half
}

impl SofteningTable {
    /// Integrates and tabulates the shapes of kernel `K`.
    pub fn build<K: Kernel>() -> SofteningTable {
        let n = TABLE_INTERVALS;
        let dq = 1.0 / n as f64;
        let gl = gauss_legendre(QUADRATURE_POINTS);
        let c = 4.0 * PI * K::SIGMA;
        // Cumulative m(q_i) from the centre and D(q_i) from the support.
        let mut m = vec![0.0; n + 1];
        let mut d = vec![0.0; n + 1];
        for i in 0..n {
            let (a, b) = (i as f64 * dq, (i + 1) as f64 * dq);
            m[i + 1] = m[i] + c * integrate(a, b, &gl, |s| K::f(s) * s * s);
        }
        for i in (0..n).rev() {
            let (a, b) = (i as f64 * dq, (i + 1) as f64 * dq);
            d[i] = d[i + 1] + c * integrate(a, b, &gl, |s| K::f(s) * s);
        }
        let rows = (0..=n)
            .map(|i| {
                let q = i as f64 * dq;
                let f = K::f(q.min(1.0));
                let (g, dg) = if i == 0 {
                    // G(0) = 4πσ f(0)/3; G'(0) = 0 since f'(0) = 0.
                    (c * f / 3.0, 0.0)
                } else {
                    let g = m[i] / (q * q * q);
                    (g, (c * f - 3.0 * g) / q)
                };
                let phi = -q * q * g - d[i];
                [g, dg, phi, q * g, d[i], -c * f * q]
            })
            .collect();
        SofteningTable {
            rows,
            phi0: -d[0],
            mass_at_support: m[n],
        }
    }

    /// Cubic Hermite interpolation of column `col` (value; derivative in
    /// `col + 1`) at q ∈ [0, 1].
    #[inline(always)]
    fn interpolate(&self, q: f64, col: usize) -> f64 {
        let n = TABLE_INTERVALS;
        let t = q * n as f64;
        let i = (t as usize).min(n - 1);
        let s = t - i as f64;
        let (r0, r1) = (&self.rows[i], &self.rows[i + 1]);
        let h = 1.0 / n as f64;
        let s1 = 1.0 - s;
        let h00 = (1.0 + 2.0 * s) * s1 * s1;
        let h10 = s * s1 * s1;
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = -s * s * s1;
        h00 * r0[col] + h10 * h * r0[col + 1] + h01 * r1[col] + h11 * h * r1[col + 1]
    }

    /// The table's rows, flat: row i (q = i / [`TABLE_INTERVALS`]) holds
    /// G, G', Φ, Φ', D, D' at [`TABLE_ROW`] × i + 0..6 (for vector code
    /// that interpolates as [`SofteningTable::force_shape`] does).
    pub fn flat_rows(&self) -> &[f64] {
        self.rows.as_flattened()
    }

    /// G(q) = m(q)/q³.
    #[inline(always)]
    pub fn force_shape(&self, q: f64) -> f64 {
        self.interpolate(q, 0)
    }

    /// Φ(q), the potential of a unit mass with ε = 1.
    #[inline(always)]
    pub fn potential_shape(&self, q: f64) -> f64 {
        self.interpolate(q, 2)
    }

    /// D(q) = 4πσ ∫_q^1 f(s) s ds.
    #[inline(always)]
    pub fn deps_shape(&self, q: f64) -> f64 {
        self.interpolate(q, 4)
    }

    /// The enclosed-mass fraction m(q) = q³ G(q).
    pub fn enclosed_mass(&self, q: f64) -> f64 {
        if q >= 1.0 {
            return self.mass_at_support;
        }
        q * q * q * self.force_shape(q)
    }
}

/// One leaked table per kernel type, built on first use.
fn table_of<K: Kernel>() -> &'static SofteningTable {
    static TABLES: OnceLock<Mutex<HashMap<TypeId, &'static SofteningTable>>> = OnceLock::new();
    let map = TABLES.get_or_init(|| Mutex::new(HashMap::new()));
    let mut map = map.lock().unwrap_or_else(|e| e.into_inner());
    map.entry(TypeId::of::<K>())
        .or_insert_with(|| Box::leak(Box::new(SofteningTable::build::<K>())))
}

/// Kernel softening for kernel `K`: a `Copy` handle to its table, to fetch
/// once outside a loop.
#[derive(Debug)]
pub struct Softening<K> {
    table: &'static SofteningTable,
    _kernel: PhantomData<K>,
}

impl<K> Clone for Softening<K> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<K> Copy for Softening<K> {}

impl<K: Kernel> Default for Softening<K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<K: Kernel> Softening<K> {
    /// The handle of kernel `K` (builds the table on the first call).
    pub fn new() -> Self {
        Softening {
            table: table_of::<K>(),
            _kernel: PhantomData,
        }
    }

    /// The underlying table.
    pub fn table(&self) -> &'static SofteningTable {
        self.table
    }

    /// g(r, ε): a = −G M g d (d from source to target); g = 1/r³ for r ≥ ε,
    /// G(q)/ε³ inside (Price & Monaghan 2007, eq. 9).
    #[inline(always)]
    pub fn force_factor(&self, r: f64, eps: f64) -> f64 {
        if r >= eps {
            1.0 / (r * r * r)
        } else {
            self.table.force_shape(r / eps) / (eps * eps * eps)
        }
    }

    /// φ(r, ε): the potential is G M φ; −1/r for r ≥ ε, Φ(q)/ε inside
    /// (Price & Monaghan 2007, eq. 10).
    #[inline(always)]
    pub fn potential(&self, r: f64, eps: f64) -> f64 {
        if r >= eps {
            -1.0 / r
        } else {
            self.table.potential_shape(r / eps) / eps
        }
    }

    /// ∂φ/∂ε (r, ε) = D(q)/ε², zero for r ≥ ε: the kernel of the grad-h
    /// correction for adaptive softening (Price & Monaghan 2007, the ∂φ/∂h
    /// in their ζ term).
    #[inline(always)]
    pub fn dphi_deps(&self, r: f64, eps: f64) -> f64 {
        if r >= eps {
            0.0
        } else {
            self.table.deps_shape(r / eps) / (eps * eps)
        }
    }

    /// The pair factors (g, φ) of two particles with softenings ε_a, ε_b:
    /// the means ½[g(r, ε_a) + g(r, ε_b)] and ½[φ(r, ε_a) + φ(r, ε_b)]
    /// (Price & Monaghan 2007), symmetric in a and b to the last bit.
    #[inline(always)]
    pub fn pair(&self, r: f64, eps_a: f64, eps_b: f64) -> (f64, f64) {
        if r >= eps_a && r >= eps_b {
            let inv = 1.0 / r;
            (inv * inv * inv, -inv)
        } else {
            (
                0.5 * (self.force_factor(r, eps_a) + self.force_factor(r, eps_b)),
                0.5 * (self.potential(r, eps_a) + self.potential(r, eps_b)),
            )
        }
    }

    /// The Plummer softening length with the same central potential,
    /// φ_Plummer(0) = −1/ε_P (Dehnen 2001, MNRAS 324, 273): ε_P = −ε/Φ(0).
    /// For Wendland C4, Φ(0) = −(495/8)/18 = −55/16, so ε_P = (16/55) ε
    /// ≈ 0.2909 ε (ε ≈ 3.4375 ε_P).
    pub fn plummer_equivalent(&self, eps: f64) -> f64 {
        -eps / self.table.phi0
    }
}

/// g(r, ε) for kernel `K`; see [`Softening::force_factor`].
pub fn force_factor<K: Kernel>(r: f64, eps: f64) -> f64 {
    Softening::<K>::new().force_factor(r, eps)
}

/// φ(r, ε) for kernel `K`; see [`Softening::potential`].
pub fn potential<K: Kernel>(r: f64, eps: f64) -> f64 {
    Softening::<K>::new().potential(r, eps)
}

/// ∂φ/∂ε (r, ε) for kernel `K`; see [`Softening::dphi_deps`].
pub fn dphi_deps<K: Kernel>(r: f64, eps: f64) -> f64 {
    Softening::<K>::new().dphi_deps(r, eps)
}

/// ε_P for kernel `K`; see [`Softening::plummer_equivalent`].
pub fn plummer_equivalent<K: Kernel>(eps: f64) -> f64 {
    Softening::<K>::new().plummer_equivalent(eps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, WendlandC2, WendlandC4, WendlandC6};

    /// ∫_a^b by Gauss–Legendre on sub-intervals split at ½ (exact for the
    /// kernels' polynomial pieces): the reference the table is checked on.
    fn exact(a: f64, b: f64, f: impl Fn(f64) -> f64 + Copy) -> f64 {
        let gl = gauss_legendre(12);
        if a < 0.5 && b > 0.5 {
            integrate(a, 0.5, &gl, f) + integrate(0.5, b, &gl, f)
        } else {
            integrate(a, b, &gl, f)
        }
    }

    fn check_kernel<K: Kernel>() {
        let s = Softening::<K>::new();
        let c = 4.0 * PI * K::SIGMA;
        // Normalisation: m(1) = 4πσ ∫ f q² dq = 1.
        assert!((s.table().enclosed_mass(1.0) - 1.0).abs() < 1e-13);
        let mut worst: f64 = 0.0;
        for k in 1..=997 {
            let q = k as f64 / 998.0 + 1.3e-4 * (k % 7) as f64 / 7.0;
            let q = q.min(0.9999);
            let m = c * exact(0.0, q, |x| K::f(x) * x * x);
            let d = c * exact(q, 1.0, |x| K::f(x) * x);
            let (g, phi) = (m / (q * q * q), -m / q - d);
            let t = s.table();
            // D(q) vanishes at q = 1 like a power of (1 − q); its error is
            // measured against its central value D(0) = −Φ(0).
            let e = [
                ((t.force_shape(q) - g) / g).abs(),
                ((t.potential_shape(q) - phi) / phi).abs(),
                ((t.deps_shape(q) - d) / t.deps_shape(0.0)).abs(),
            ];
            worst = worst.max(e[0]).max(e[1]).max(e[2]);
        }
        println!("softening table {}: worst error {worst:.1e}", K::NAME);
        assert!(worst < 1e-10, "{}: table error {worst:e}", K::NAME);
    }

    #[test]
    fn table_matches_quadrature_for_every_kernel() {
        check_kernel::<WendlandC2>();
        check_kernel::<WendlandC4>();
        check_kernel::<WendlandC6>();
        check_kernel::<CubicSpline>();
    }

    #[test]
    fn newtonian_beyond_softening() {
        for &(r, eps) in &[(1.0, 1.0), (1.5, 1.0), (7.0, 0.3), (1e-3, 1e-4)] {
            assert_eq!(force_factor::<WendlandC4>(r, eps), 1.0 / (r * r * r));
            assert_eq!(potential::<WendlandC4>(r, eps), -1.0 / r);
            assert_eq!(dphi_deps::<WendlandC4>(r, eps), 0.0);
        }
    }

    #[test]
    fn continuous_at_softening_length() {
        let eps = 0.7;
        let (below, at) = (eps * (1.0 - 1e-12), eps);
        let s = Softening::<WendlandC4>::new();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(s.force_factor(below, eps), s.force_factor(at, eps)) < 1e-10);
        assert!(rel(s.potential(below, eps), s.potential(at, eps)) < 1e-10);
        assert!(s.dphi_deps(below, eps).abs() < 1e-10);
    }

    #[test]
    fn finite_at_centre() {
        let s = Softening::<WendlandC4>::new();
        let g0 = 4.0 * PI / 3.0 * WendlandC4::SIGMA * WendlandC4::f(0.0);
        assert!((s.force_factor(0.0, 1.0) - g0).abs() < 1e-12 * g0);
        assert!((s.potential(0.0, 1.0) + 55.0 / 16.0).abs() < 1e-12);
    }

    #[test]
    fn force_is_minus_potential_gradient() {
        let s = Softening::<WendlandC4>::new();
        let eps = 1.3;
        for k in 1..200 {
            let r = eps * k as f64 / 200.0;
            let h = 1e-5 * eps;
            let dphi = (s.potential(r + h, eps) - s.potential(r - h, eps)) / (2.0 * h);
            let gr = s.force_factor(r, eps) * r;
            assert!(
                (dphi - gr).abs() < 1e-7 * gr.max(1.0),
                "r = {r}: {dphi} vs {gr}"
            );
        }
    }

    #[test]
    fn dphi_deps_matches_finite_difference() {
        let s = Softening::<WendlandC4>::new();
        for k in 0..200 {
            let eps = 0.8;
            let r = eps * k as f64 / 200.0;
            let h = 1e-5 * eps;
            let fd = (s.potential(r, eps + h) - s.potential(r, eps - h)) / (2.0 * h);
            let an = s.dphi_deps(r, eps);
            assert!(
                (fd - an).abs() < 1e-7 * an.abs().max(1.0),
                "r = {r}: {fd} vs {an}"
            );
        }
    }

    #[test]
    fn plummer_equivalent_of_wendland_c4() {
        let ep = plummer_equivalent::<WendlandC4>(1.0);
        assert!((ep - 16.0 / 55.0).abs() < 1e-12, "{ep}");
    }
}
