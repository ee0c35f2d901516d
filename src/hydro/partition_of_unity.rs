//! The partition-of-unity pass (docs/design.md §3). With hydrodynamics and
//! no correction the force loop carries these sums instead
//! ([`crate::hydro::force`]) and the h solve the velocity gradients; this
//! pass serves the corrected schemes, whose operators need M0 before the
//! forces, and the density-only scene.
//!
//! With V_b = m_b / ρ_b:
//! * M0_a = Σ_b V_b W(r_ab, H_a), self term included — 1 for an exact
//!   partition of unity (the zeroth-order consistency condition; Liu & Liu
//!   2006, eq. 14; Zhu, Hernquist & Li 2015, eq. 7);
//! * G_a = H_a |Σ_b V_b ∇_a W_ab| — 0 when the gradient of a constant is
//!   reproduced;
//! * M1_a = |Σ_b V_b (x_b − x_a) W_ab| / H_a — 0 at first-order consistency.
//!
//! With hydrodynamics the same pass gives the velocity divergence and curl
//! for the viscosity switches, and with adaptive softening ζ
//! ([`crate::hydro::density::velocity_sums`]), over the same near lists.

use crate::hydro::density::{add_block, lane_sum, select_within, PairScratch, BLOCK, LANES};
use crate::hydro::density::{velocity_sums, VelocitySums};
use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::norm;
use crate::neighbours::{Candidates, NeighbourTree};
use crate::particles::Particles;
use crate::progress::Progress;
use crate::space::Group;
use crate::space::{Boundary, Open};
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
    /// Distance to the nearest other particle inside H (H when there is
    /// none); in units of (m_a/ρ_a)^{1/3} once stored ([`store_moments`]).
    pub min_sep: f64,
}

/// The moments of a particle at `xa` with support `h` over its near list
/// `scratch` (selected within `h`, with displacements), whose weights are
/// volumes m_b / ρ_b.
#[inline(always)]
pub fn moments<K: Kernel>(h: f64, scratch: &PairScratch) -> Moments {
    let k = scratch.len;
    let h2 = h * h;
    let inv_h2 = 1.0 / h2;
    let (r2s, ws) = (&scratch.r2[..k], &scratch.w[..k]);
    let [dx, dy, dz] = &scratch.dx;
    let (dx, dy, dz) = (&dx[..k], &dy[..k], &dz[..k]);
    // Seven sums in fixed lanes (see `density_sums`): M0, the gradient and
    // the first moment. ∇_a W_ab ∝ f'(q)/q (x_a − x_b) = −f'(q)/q · d. A
    // block's terms in one loop over its entries, then into the lanes
    // ([`add_block`]); g −= t is g += (−t), the same bits.
    let min_r2 = nearest_r2(r2s, h2);
    let full = k / LANES * LANES;
    let mut acc = [[0.0; LANES]; 7];
    let mut t = [[0.0; BLOCK]; 7];
    for start in (0..k).step_by(BLOCK) {
        let n = BLOCK.min(k - start);
        let e = start..start + n;
        let (r2b, wb) = (&r2s[e.clone()], &ws[e.clone()]);
        let (xb, yb, zb) = (&dx[e.clone()], &dy[e.clone()], &dz[e]);
        let [t0, t1, t2, t3, t4, t5, t6] = &mut t;
        for i in 0..n {
            let q = (r2b[i] * inv_h2).sqrt().min(1.0);
            let f = wb[i] * K::f(q);
            let df = wb[i] * K::df_over_q(q);
            t0[i] = f;
            (t1[i], t2[i], t3[i]) = (-(df * xb[i]), -(df * yb[i]), -(df * zb[i]));
            (t4[i], t5[i], t6[i]) = (f * xb[i], f * yb[i], f * zb[i]);
        }
        add_block(&mut acc, &t, start, n, full);
    }
    let [m0, g0, g1, g2, m10, m11, m12] = acc;
    let (g, m1) = ([g0, g1, g2], [m10, m11, m12]);
    let grad = [lane_sum(g[0]), lane_sum(g[1]), lane_sum(g[2])];
    let first = [lane_sum(m1[0]), lane_sum(m1[1]), lane_sum(m1[2])];
    let sigma_h3 = K::SIGMA / (h2 * h);
    Moments {
        m0: sigma_h3 * lane_sum(m0),
        // H |σ/H⁵ Σ …| = σ/H⁴ |Σ …|
        grad: sigma_h3 / h * norm(grad),
        m1: sigma_h3 / h * norm(first),
        count: k as u32,
        min_sep: min_r2.sqrt(),
    }
}

/// The least of `h2` and the positive entries of `r2s`. A minimum is the
/// same number in any order, so the scan runs in [`LANES`] lanes (a plain
/// `fold(h2, f64::min)` is one chain of NaN-aware minima, a few cycles per
/// entry); the separations are finite, where `<` and `f64::min` agree.
#[inline(always)]
fn nearest_r2(r2s: &[f64], h2: f64) -> f64 {
    let least = |a: f64, b: f64| if b < a { b } else { a };
    let mut lo = [h2; LANES];
    let chunks = r2s.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            lo[l] = least(lo[l], if c[l] > 0.0 { c[l] } else { h2 });
        }
    }
    for &r2 in rest {
        lo[0] = least(lo[0], if r2 > 0.0 { r2 } else { h2 });
    }
    lo.into_iter().fold(h2, least)
}

/// Stores the moments `m` of particle `i` (M0, M1, G, the nearest
/// separation in units of (m_a/ρ_a)^{1/3}) and adds its kernel
/// evaluations to `parts.work`.
pub fn store_moments(parts: &mut Particles, i: usize, m: &Moments) {
    parts.m0[i] = m.m0;
    parts.m1[i] = m.m1;
    parts.grad_m0[i] = m.grad;
    parts.work[i] += m.count as u64;
    parts.min_sep[i] = m.min_sep / (parts.mass[i] / parts.rho[i]).cbrt();
}

/// What one member gives: its moments, and with velocities its raw
/// velocity sums.
type MemberOut = (Moments, VelocitySums);

/// The moments of one group's members, from one shared query.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn group_moments<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    p: &Particles,
    volume: &[f64],
    g: &Group,
    active: &[bool],
    tree: &NeighbourTree,
    cand: &mut Candidates,
    scratch: &mut PairScratch,
    soft: Softening<K>,
) -> Vec<MemberOut> {
    if !g.range().any(|i| active[i]) {
        return vec![MemberOut::default(); g.range().len()];
    }
    let h_max = g.flagged_h_max(active, &p.h);
    cand.gather(tree, g.centre, g.extent + h_max, &p.pos, volume);
    // A plain loop, so that `moments` inlines into the caller's AVX2 build
    // (an iterator adapter's closure would stay in the baseline build).
    let mut out = Vec::with_capacity(g.range().len());
    for i in g.range() {
        if !active[i] {
            out.push(MemberOut::default());
            continue;
        }
        let (x, h) = (p.pos[i], p.h[i]);
        match bnd.contains_ball(x, h) {
            true => select_within(&Open, x, h, cand, scratch, true),
            false => select_within(bnd, x, h, cand, scratch, true),
        };
        let v = match VEL {
            true => velocity_sums::<K, ZETA>(p.vel[i], h, cand, scratch, &p.vel, &p.mass, soft),
            false => VelocitySums::default(),
        };
        out.push((moments::<K>(h, scratch), v));
    }
    out
}

/// The moments of the members of `groups` (in group order) that are
/// `active` (indexed like the store; with individual time steps only the
/// particles at the end of their step; the others get zero moments and
/// keep their stored ones), with M0, M1, G and the nearest separation also
/// stored in `parts` and the kernel evaluations added to `parts.work`;
/// needs final H and ρ of all particles. With `VEL`, also ∇·v (stored in
/// `parts.div_v`) and |∇×v| (returned, in group order; empty without
/// `VEL`); needs Ω and the velocities then. With `ZETA` (and `VEL`), ζ of
/// adaptive softening (stored in `parts.zeta`). Returns the kernel
/// evaluations done too.
pub fn partition_of_unity<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    active: &[bool],
    tree: &NeighbourTree,
    progress: &impl Progress,
) -> (Vec<Moments>, Vec<f64>, u64) {
    assert!(VEL || !ZETA, "ζ needs the masses of the velocity pass");
    let soft = Softening::<K>::new();
    let p: &Particles = parts;
    let volume: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
    let per_group: Vec<Vec<MemberOut>> = groups
        .par_iter()
        .map_init(
            || (Candidates::default(), PairScratch::default()),
            |(cand, scratch), g| {
                // Compiled for AVX2 when the CPU has it (no FMA: same bits).
                let m = crate::simd::best(
                    #[inline(always)]
                    || {
                        group_moments::<K, B, VEL, ZETA>(
                            bnd, p, &volume, g, active, tree, cand, scratch, soft,
                        )
                    },
                );
                progress.advance(g.range().len() as u64);
                m
            },
        )
        .collect();
    let mut all = Vec::with_capacity(per_group.iter().map(Vec::len).sum());
    let mut curl = Vec::new();
    let members = groups.iter().flat_map(|g| g.range());
    for (i, (m, v)) in members.zip(per_group.into_iter().flatten()) {
        if !active[i] {
            all.push(m);
            curl.push(0.0);
            continue;
        }
        store_moments(parts, i, &m);
        let m = Moments {
            min_sep: parts.min_sep[i],
            ..m
        };
        if VEL {
            let grads = v.finish::<K>(parts.h[i], parts.omega[i], parts.rho[i]);
            parts.div_v[i] = grads.div_v;
            curl.push(grads.curl_v);
            if ZETA {
                parts.zeta[i] = grads.zeta;
            }
        }
        all.push(m);
    }
    if !VEL {
        curl.clear();
    }
    let pairs = all.iter().map(|m| m.count as u64).sum();
    (all, curl, pairs)
}

#[cfg(test)]
mod tests {
    use super::nearest_r2;

    #[test]
    fn the_nearest_separation_is_the_folded_minimum() {
        // Lengths across the lanes' chunks and remainder, with zeros (the
        // particle itself) anywhere and the bound above or below them all.
        for n in 0..13 {
            for zero in [None, Some(0), Some(n / 2)] {
                let mut r2: Vec<f64> = (0..n).map(|j| 0.5 + ((j * 7) % 5) as f64 * 0.1).collect();
                if let Some(z) = zero.filter(|&z| z < n) {
                    r2[z] = 0.0;
                }
                for h2 in [0.55, 0.75, 2.0] {
                    let want = r2.iter().copied().filter(|&x| x > 0.0).fold(h2, f64::min);
                    assert_eq!(nearest_r2(&r2, h2), want, "n {n} h2 {h2}");
                }
            }
        }
    }
}
