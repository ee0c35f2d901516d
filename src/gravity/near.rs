//! The softened pairs of the group walk ([`super::group_walk`]) as a dense
//! pass: the pairs of one target inside either softening, gathered into
//! structures of arrays, their pair factors (g, φ) of Price & Monaghan
//! (2007, MNRAS 374, 1347, eqs. 9–10, the mean over the two softenings;
//! `crate::kernel::Softening::pair`) computed without branches (both sides
//! of every test evaluated, the result picked by a bit mask), then added in
//! list order. Each value is the expression of `Softening::pair`, so the
//! sums have its bits.

use crate::kernel::softening::{SofteningTable, TABLE_INTERVALS, TABLE_ROW};
use crate::kernel::{Kernel, Softening};
use crate::math::Vec3;

/// One target's softened pairs (structure of arrays), reused across
/// targets.
#[derive(Default)]
pub(super) struct Near {
    /// List positions of the pairs inside a softening, and of the target
    /// itself, in list order (filled by the Newtonian pass).
    pub list: Vec<u32>,
    /// Pairs held (the first `n` entries of the arrays below).
    n: usize,
    /// Separation target − source.
    d: [Vec<f64>; 3],
    /// |d|² as written, |d| once [`Near::add_to`] takes the root.
    r: Vec<f64>,
    /// The source's softening and mass.
    eps: Vec<f64>,
    m: Vec<f64>,
    g: Vec<f64>,
    p: Vec<f64>,
}

/// `yes` where `c`, else `no`, without a branch.
#[inline(always)]
fn pick(c: bool, yes: f64, no: f64) -> f64 {
    let m = (c as u64).wrapping_neg();
    f64::from_bits((yes.to_bits() & m) | (no.to_bits() & !m))
}

impl Near {
    /// Starts a target's pairs, with room for `room` of them.
    #[inline(always)]
    pub fn clear(&mut self, room: usize) {
        self.n = 0;
        if self.r.len() < room {
            for d in &mut self.d {
                d.resize(room, 0.0);
            }
            for v in [&mut self.r, &mut self.eps, &mut self.m] {
                v.resize(room, 0.0);
            }
        }
    }

    /// Writes a pair in the next place: separation `d` (target − source),
    /// source softening and mass. It is kept only when `keep` (without a
    /// branch: a pair not kept is overwritten by the next one). At most
    /// the `room` of [`Near::clear`] pairs may be written.
    #[inline(always)]
    pub fn push(&mut self, d: Vec3, eps: f64, m: f64, keep: bool) {
        let k = self.n;
        for c in 0..3 {
            self.d[c][k] = d[c];
        }
        self.r[k] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        self.eps[k] = eps;
        self.m[k] = m;
        self.n += keep as usize;
    }

    /// The pairs' field at a target of softening `eps` (a/G, φ/G), added
    /// to `acc`, `phi` in the order the pairs were pushed.
    #[inline(always)]
    pub fn add_to<K: Kernel>(
        &mut self,
        soft: Softening<K>,
        eps: f64,
        acc: &mut Vec3,
        phi: &mut f64,
    ) {
        let n = self.n;
        // The roots in one pass, which the compiler vectorises (a root is
        // correctly rounded in any width).
        for r in &mut self.r[..n] {
            *r = r.sqrt();
        }
        let t = soft.table();
        self.g.resize(n, 0.0);
        self.p.resize(n, 0.0);
        let (r, eps_b) = (&self.r[..n], &self.eps[..n]);
        let (g, p) = (&mut self.g[..n], &mut self.p[..n]);
        #[cfg(target_arch = "x86_64")]
        if crate::simd::use_avx2() {
            // SAFETY: `use_avx2` is true only when the CPU has AVX2.
            unsafe { factors_avx2(t, eps, r, eps_b, g, p) };
        } else {
            factors(t, eps, r, eps_b, g, p);
        }
        #[cfg(not(target_arch = "x86_64"))]
        factors(t, eps, r, eps_b, g, p);
        for k in 0..n {
            let mg = self.m[k] * g[k];
            for c in 0..3 {
                acc[c] -= mg * self.d[c][k];
            }
            *phi += self.m[k] * p[k];
        }
    }
}

/// The pair factors (g, φ) of `Softening::pair` at separations `r` from
/// a target of softening `eps` to sources of softenings `eps_b`, with both
/// branches of each test evaluated and the result picked.
#[inline(always)]
fn factors(t: &SofteningTable, eps: f64, r: &[f64], eps_b: &[f64], g: &mut [f64], p: &mut [f64]) {
    for k in 0..r.len() {
        let (r, b) = (r[k], eps_b[k]);
        let inv = 1.0 / r;
        let newton = 1.0 / (r * r * r);
        let (qa, qb) = (r / eps, r / b);
        let fa = pick(r >= eps, newton, t.force_shape(qa) / (eps * eps * eps));
        let fb = pick(r >= b, newton, t.force_shape(qb) / (b * b * b));
        let pa = pick(r >= eps, -1.0 / r, t.potential_shape(qa) / eps);
        let pb = pick(r >= b, -1.0 / r, t.potential_shape(qb) / b);
        let outside = (r >= eps) & (r >= b);
        g[k] = pick(outside, inv * inv * inv, 0.5 * (fa + fb));
        p[k] = pick(outside, -inv, 0.5 * (pa + pb));
    }
}

/// [`factors`] four pairs at a time in AVX2 vectors, the table read by
/// gathers: every operation is the scalar one lane by lane, in the same
/// order, so the factors have [`factors`]' bits; the last `len % 4` pairs
/// go through [`factors`].
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn factors_avx2(
    t: &SofteningTable,
    eps: f64,
    r: &[f64],
    eps_b: &[f64],
    g: &mut [f64],
    p: &mut [f64],
) {
    use std::arch::x86_64::*;
    let n = r.len();
    let full = n - n % 4;
    let rows = t.flat_rows().as_ptr();
    let set = |x: f64| _mm256_set1_pd(x);
    let (one, minus_one, half, e) = (set(1.0), set(-1.0), set(0.5), set(eps));
    let e3 = set(eps * eps * eps);
    let sign = set(-0.0);
    let pick = |c: __m256d, yes: __m256d, no: __m256d| _mm256_blendv_pd(no, yes, c);
    for k in (0..full).step_by(4) {
        // SAFETY: k + 4 <= n, the length of every slice here.
        let (r, b) = unsafe {
            (
                _mm256_loadu_pd(r.as_ptr().add(k)),
                _mm256_loadu_pd(eps_b.as_ptr().add(k)),
            )
        };
        let inv = _mm256_div_pd(one, r);
        let newton = _mm256_div_pd(one, _mm256_mul_pd(_mm256_mul_pd(r, r), r));
        let (qa, qb) = (_mm256_div_pd(r, e), _mm256_div_pd(r, b));
        // SAFETY: `shapes` reads rows i and i + 1 with i <= TABLE_INTERVALS - 1.
        let ((ga, pa), (gb, pb)) = unsafe { (shapes(rows, qa), shapes(rows, qb)) };
        let b3 = _mm256_mul_pd(_mm256_mul_pd(b, b), b);
        let (in_a, in_b) = (
            _mm256_cmp_pd::<_CMP_GE_OQ>(r, e),
            _mm256_cmp_pd::<_CMP_GE_OQ>(r, b),
        );
        let newton_phi = _mm256_div_pd(minus_one, r);
        let fa = pick(in_a, newton, _mm256_div_pd(ga, e3));
        let fb = pick(in_b, newton, _mm256_div_pd(gb, b3));
        let pa = pick(in_a, newton_phi, _mm256_div_pd(pa, e));
        let pb = pick(in_b, newton_phi, _mm256_div_pd(pb, b));
        let outside = _mm256_and_pd(in_a, in_b);
        let gk = pick(
            outside,
            _mm256_mul_pd(_mm256_mul_pd(inv, inv), inv),
            _mm256_mul_pd(half, _mm256_add_pd(fa, fb)),
        );
        let pk = pick(
            outside,
            _mm256_xor_pd(inv, sign),
            _mm256_mul_pd(half, _mm256_add_pd(pa, pb)),
        );
        // SAFETY: as for the loads.
        unsafe {
            _mm256_storeu_pd(g.as_mut_ptr().add(k), gk);
            _mm256_storeu_pd(p.as_mut_ptr().add(k), pk);
        }
    }
    factors(
        t,
        eps,
        &r[full..],
        &eps_b[full..],
        &mut g[full..],
        &mut p[full..],
    );
}

/// G(q) and Φ(q) of four lanes, interpolated as
/// `SofteningTable::interpolate` does (cubic Hermite on the table's rows,
/// the same operations in the same order).
///
/// # Safety
/// The CPU must have AVX2; `rows` is [`SofteningTable::flat_rows`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn shapes(
    rows: *const f64,
    q: std::arch::x86_64::__m256d,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let n = TABLE_INTERVALS;
    let t = _mm256_mul_pd(q, _mm256_set1_pd(n as f64));
    // (t as usize).min(n − 1) for t >= 0: the truncation of min(t, n − 1).
    let i = _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(_mm256_min_pd(
        t,
        _mm256_set1_pd((n - 1) as f64),
    ));
    let s = _mm256_sub_pd(t, i);
    let at = _mm_mullo_epi32(_mm256_cvttpd_epi32(i), _mm_set1_epi32(TABLE_ROW as i32));
    // SAFETY: rows i and i + 1 exist (i <= n − 1, the table has n + 1).
    let col = |c: usize| unsafe { _mm256_i32gather_pd::<8>(rows.add(c), at) };
    let h = _mm256_set1_pd(1.0 / n as f64);
    let (one, two, three) = (
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(2.0),
        _mm256_set1_pd(3.0),
    );
    let s1 = _mm256_sub_pd(one, s);
    let h00 = _mm256_mul_pd(
        _mm256_mul_pd(_mm256_add_pd(one, _mm256_mul_pd(two, s)), s1),
        s1,
    );
    let h10 = _mm256_mul_pd(_mm256_mul_pd(s, s1), s1);
    let h01 = _mm256_mul_pd(
        _mm256_mul_pd(s, s),
        _mm256_sub_pd(three, _mm256_mul_pd(two, s)),
    );
    let minus_s = _mm256_xor_pd(s, _mm256_set1_pd(-0.0));
    let h11 = _mm256_mul_pd(_mm256_mul_pd(minus_s, s), s1);
    let (h10, h11) = (_mm256_mul_pd(h10, h), _mm256_mul_pd(h11, h));
    let value = |c: usize| {
        let a = _mm256_add_pd(_mm256_mul_pd(h00, col(c)), _mm256_mul_pd(h10, col(c + 1)));
        let a = _mm256_add_pd(a, _mm256_mul_pd(h01, col(TABLE_ROW + c)));
        _mm256_add_pd(a, _mm256_mul_pd(h11, col(TABLE_ROW + c + 1)))
    };
    (value(0), value(2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC4;

    /// Each pair's contribution is `Softening::pair`'s to the bit: inside
    /// both softenings, inside one, outside both, and on the boundaries.
    #[test]
    fn pairs_are_softening_pair_to_the_bit() {
        let soft = Softening::<WendlandC4>::new();
        let mut near = Near::default();
        for (r, eps_a, eps_b) in [
            (0.01, 0.1, 0.2),
            (0.15, 0.1, 0.2),
            (0.15, 0.2, 0.1),
            (0.3, 0.1, 0.2),
            (0.1, 0.1, 0.2),
            (0.2, 0.1, 0.2),
            (0.2, 0.2, 0.2),
            (1e-7, 0.05, 0.05),
        ] {
            let (g, p) = soft.pair(r, eps_a, eps_b);
            near.clear(1);
            near.push([r, 0.0, 0.0], eps_b, 1.5, true);
            let (mut acc, mut phi) = ([0.0; 3], 0.0);
            near.add_to(soft, eps_a, &mut acc, &mut phi);
            let want = (0.0 - (1.5 * g) * r, 0.0 + 1.5 * p);
            assert_eq!(
                (acc[0].to_bits(), phi.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "r {r}, eps {eps_a}, {eps_b}"
            );
        }
    }

    /// A pair written with `keep` false leaves nothing behind: the next
    /// pair takes its place, and the sum is that of the kept pairs alone.
    #[test]
    fn a_pair_not_kept_is_overwritten() {
        let soft = Softening::<WendlandC4>::new();
        let sum = |pairs: &[(f64, bool)]| {
            let mut near = Near::default();
            near.clear(pairs.len());
            for &(r, keep) in pairs {
                near.push([r, 0.5 * r, 0.0], 0.2, 1.5, keep);
            }
            let (mut acc, mut phi) = ([0.0; 3], 0.0);
            near.add_to(soft, 0.1, &mut acc, &mut phi);
            (acc, phi)
        };
        let kept = sum(&[(0.05, true), (0.12, true)]);
        assert_eq!(
            sum(&[(0.0, false), (0.05, true), (0.3, false), (0.12, true)]),
            kept
        );
        assert_eq!(sum(&[(0.05, true), (0.12, true), (0.01, false)]), kept);
        assert_ne!(sum(&[(0.05, true), (0.12, true), (0.01, true)]), kept);
    }

    /// The AVX2 factors are the scalar ones to the bit, lane by lane and in
    /// the scalar tail: inside one, both or neither softening, on the
    /// boundaries, at q = 0 and near the table's last interval.
    #[test]
    fn vector_factors_are_the_scalar_ones_to_the_bit() {
        #[cfg(target_arch = "x86_64")]
        {
            if !crate::simd::use_avx2() {
                eprintln!("skipped: this CPU has no AVX2");
                return;
            }
            let t = Softening::<WendlandC4>::new().table();
            let mut rng = crate::problems::Rng::new(17);
            let eps = 0.1;
            for n in [1usize, 3, 4, 5, 8, 37, 1001] {
                let mut r: Vec<f64> = (0..n).map(|_| 0.25 * rng.uniform() + 1e-9).collect();
                let mut b: Vec<f64> = (0..n).map(|_| 0.2 * rng.uniform() + 1e-3).collect();
                // Boundaries: r = ε, r = ε_b, q just below 1, tiny r.
                let edge = [(eps, 0.05), (0.07, 0.07), (0.0999999999, 0.3), (1e-12, 0.2)];
                for (k, &(rr, bb)) in edge.iter().enumerate().take(n) {
                    r[k] = rr;
                    b[k] = bb;
                }
                let (mut g0, mut p0) = (vec![0.0; n], vec![0.0; n]);
                let (mut g1, mut p1) = (vec![0.0; n], vec![0.0; n]);
                factors(t, eps, &r, &b, &mut g0, &mut p0);
                // SAFETY: AVX2 is present (checked above).
                unsafe { factors_avx2(t, eps, &r, &b, &mut g1, &mut p1) };
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&g0), bits(&g1), "g, {n} pairs");
                assert_eq!(bits(&p0), bits(&p1), "φ, {n} pairs");
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        eprintln!("skipped: the AVX2 factors exist on x86-64 only");
    }
}
