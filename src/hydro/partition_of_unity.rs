//! The partition-of-unity pass (DESIGN.md §3), for scenes whose force loop
//! does not carry it (the density-only scene).
//!
//! With V_b = m_b / ρ_b:
//! * M0_a = Σ_b V_b W(r_ab, H_a), self term included — 1 for an exact
//!   partition of unity (the zeroth-order consistency condition; Liu & Liu
//!   2006, eq. 14; Zhu, Hernquist & Li 2015, eq. 7);
//! * G_a = H_a |Σ_b V_b ∇_a W_ab| — 0 when the gradient of a constant is
//!   reproduced;
//! * M1_a = |Σ_b V_b (x_b − x_a) W_ab| / H_a — 0 at first-order consistency.

use crate::domain::Group;
use crate::hydro::density::{PairScratch, LANES};
use crate::kernel::Kernel;
use crate::math::{norm, Vec3};
use crate::neighbours::{Boundary, Candidates, NeighbourTree};
use crate::particles::Particles;
use rayon::prelude::*;

/// Per-particle moments of one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// M0.
    pub m0: f64,
    /// G.
    pub grad: f64,
    /// M1.
    pub m1: f64,
    /// Kernel evaluations inside the support.
    pub count: u32,
}

/// The moments of a particle at `xa` with support `h` over candidates whose
/// weights are volumes m_b / ρ_b.
#[inline]
pub fn moments<K: Kernel, B: Boundary>(
    bnd: &B,
    xa: Vec3,
    h: f64,
    c: &Candidates,
    scratch: &mut PairScratch,
) -> Moments {
    // Phase 1: keep the pairs inside the support, with their displacements.
    let n = c.len();
    scratch.r2.resize(n + 1, 0.0);
    scratch.w.resize(n + 1, 0.0);
    scratch.dx.resize(n + 1, [0.0; 3]);
    let h2 = h * h;
    let mut k = 0;
    for j in 0..n {
        let d = [
            bnd.separation(c.x[j] - xa[0], 0),
            bnd.separation(c.y[j] - xa[1], 1),
            bnd.separation(c.z[j] - xa[2], 2),
        ];
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        scratch.r2[k] = r2;
        scratch.w[k] = c.w[j];
        scratch.dx[k] = d;
        k += (r2 < h2) as usize;
    }
    // Phase 2: dense kernel loop in fixed lanes (see `density_sums`).
    let inv_h2 = 1.0 / h2;
    let mut acc = [[0.0f64; LANES]; 7];
    let mut add = |l: usize, j: usize| {
        let q2 = scratch.r2[j] * inv_h2;
        let q = q2.sqrt();
        let w = scratch.w[j];
        let f = w * K::f(q);
        let g = w * K::df_over_q(q);
        let d = scratch.dx[j];
        acc[0][l] += f;
        // ∇_a W_ab ∝ f'(q)/q (x_a − x_b) = −f'(q)/q · d.
        acc[1][l] -= g * d[0];
        acc[2][l] -= g * d[1];
        acc[3][l] -= g * d[2];
        acc[4][l] += f * d[0];
        acc[5][l] += f * d[1];
        acc[6][l] += f * d[2];
    };
    let chunks = k / LANES;
    for c in 0..chunks {
        for l in 0..LANES {
            add(l, c * LANES + l);
        }
    }
    for j in chunks * LANES..k {
        add(0, j);
    }
    let s: Vec<f64> = acc.iter().map(|a| (a[0] + a[1]) + (a[2] + a[3])).collect();
    let sigma_h3 = K::SIGMA / (h2 * h);
    Moments {
        m0: sigma_h3 * s[0],
        // H |σ/H⁵ Σ …| = σ/H⁴ |Σ …|
        grad: sigma_h3 / h * norm([s[1], s[2], s[3]]),
        m1: sigma_h3 / h * norm([s[4], s[5], s[6]]),
        count: k as u32,
    }
}

/// The moments of the members of `groups` (in group order), with M0 also
/// stored in `parts.m0`; needs final H and ρ of all particles. Returns the
/// kernel evaluations done too.
pub fn partition_of_unity<K: Kernel, B: Boundary>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    tree: &NeighbourTree,
) -> (Vec<Moments>, u64) {
    let p: &Particles = parts;
    let volume: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
    let per_group: Vec<Vec<Moments>> = groups
        .par_iter()
        .map_init(
            || (Candidates::default(), PairScratch::default()),
            |(cand, scratch), g| {
                let h_max = p.h[g.range()].iter().copied().fold(0.0, f64::max);
                cand.gather(tree, g.centre, g.extent + h_max, &p.pos, &volume);
                g.range()
                    .map(|i| moments::<K, B>(bnd, p.pos[i], p.h[i], cand, scratch))
                    .collect()
            },
        )
        .collect();
    for (g, m) in groups.iter().zip(&per_group) {
        for (dst, mi) in parts.m0[g.range()].iter_mut().zip(m) {
            *dst = mi.m0;
        }
    }
    let all: Vec<Moments> = per_group.into_iter().flatten().collect();
    let pairs = all.iter().map(|m| m.count as u64).sum();
    (all, pairs)
}
