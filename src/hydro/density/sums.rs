//! The pair sums of the density loop over a shared candidate set.

use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::neighbours::{Boundary, Candidates};

/// Per-thread buffers of the two-phase pair loop.
#[derive(Debug, Default, Clone)]
pub struct PairScratch {
    /// Squared distances of all candidates.
    pub all: Vec<f64>,
    /// Squared distances of the candidates inside the support.
    pub r2: Vec<f64>,
    /// Their weights.
    pub w: Vec<f64>,
    /// Their displacements x_b − x_a (only filled by loops that need them).
    pub dx: Vec<Vec3>,
}

/// The sums that fix ρ(H) and its derivative, in units of σ / H³:
/// ρ = σ/H³ · s0, and H ∂ρ/∂H = −σ/H³ · (3 s0 + s2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DensitySums {
    /// Σ_b m_b f(q_ab).
    pub s0: f64,
    /// Σ_b m_b q_ab f'(q_ab) (≤ 0).
    pub s2: f64,
    /// Number of b with r_ab < H, self included.
    pub count: u32,
}

/// Phase 1 of every pair loop: the candidates inside the support of a
/// particle at `xa`, as squared separations and weights in candidate order.
/// The separations are computed in one dense (vectorised) loop; the
/// selection then stores unconditionally and advances its cursor by the
/// comparison, so neither loop has a branch to mispredict.
#[inline]
pub fn select_inside<B: Boundary>(
    bnd: &B,
    xa: Vec3,
    h: f64,
    c: &Candidates,
    out: &mut PairScratch,
) -> usize {
    let n = c.len();
    out.all.resize(n, 0.0);
    out.r2.resize(n + 1, 0.0);
    out.w.resize(n + 1, 0.0);
    let all = &mut out.all[..n];
    let (xs, ys, zs) = (&c.x[..n], &c.y[..n], &c.z[..n]);
    for j in 0..n {
        let dx = bnd.separation(xs[j] - xa[0], 0);
        let dy = bnd.separation(ys[j] - xa[1], 1);
        let dz = bnd.separation(zs[j] - xa[2], 2);
        all[j] = dx * dx + dy * dy + dz * dz;
    }
    let h2 = h * h;
    let (r2s, ws, cw) = (&mut out.r2[..], &mut out.w[..], &c.w[..n]);
    let mut k = 0;
    for j in 0..n {
        let r2 = all[j];
        r2s[k] = r2;
        ws[k] = cw[j];
        k += (r2 < h2) as usize;
    }
    k
}

/// ρ-sums of a particle at `xa` with support `h` over candidates whose
/// weights are masses. Phase 2 runs the kernel on the selected pairs only,
/// a dense loop the compiler vectorises.
#[inline]
pub fn density_sums<K: Kernel, B: Boundary>(
    bnd: &B,
    xa: Vec3,
    h: f64,
    c: &Candidates,
    scratch: &mut PairScratch,
) -> DensitySums {
    let k = select_inside(bnd, xa, h, c, scratch);
    let inv_h2 = 1.0 / (h * h);
    let (r2s, ws) = (&scratch.r2[..k], &scratch.w[..k]);
    // Four independent accumulators in a fixed lane pattern: vectorisable,
    // and the order of the additions is still a function of the candidate
    // order alone.
    let mut s0 = [0.0; LANES];
    let mut s2 = [0.0; LANES];
    let chunks = k / LANES;
    for c in 0..chunks {
        for l in 0..LANES {
            let j = c * LANES + l;
            let q2 = r2s[j] * inv_h2;
            let q = q2.sqrt();
            s0[l] += ws[j] * K::f(q);
            s2[l] += ws[j] * q2 * K::df_over_q(q);
        }
    }
    for j in chunks * LANES..k {
        let q2 = r2s[j] * inv_h2;
        let q = q2.sqrt();
        s0[0] += ws[j] * K::f(q);
        s2[0] += ws[j] * q2 * K::df_over_q(q);
    }
    DensitySums {
        s0: lane_sum(s0),
        s2: lane_sum(s2),
        count: k as u32,
    }
}

/// Accumulator lanes of the dense pair loops.
pub const LANES: usize = 4;

/// Sum of the lanes in a fixed order.
#[inline(always)]
pub fn lane_sum(a: [f64; LANES]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}
