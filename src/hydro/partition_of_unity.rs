//! The partition-of-unity pass (docs/design.md §3), for scenes whose force loop
//! does not carry it (the density-only scene).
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
//! for the viscosity switches (Price 2012, eqs. 116–117, with the grad-h
//! factor): ∇·v_a = −1/(Ω_a ρ_a) Σ_b m_b v_ab · ∇_a W_ab(H_a), and ∇×v_a
//! likewise with v_ab × ∇_a W_ab.
//!
//! With adaptive gravitational softening (ε = H) it also sums the ζ term of
//! Price & Monaghan (2007, eq. 27), written for the support radius H
//! (∂H/∂ρ = −H/(3ρ)) with ∂φ/∂ε = D(q)/ε² ([`crate::kernel::softening`]):
//! ζ_a = −1/(3 ρ_a H_a) Σ_{b≠a} m_b D(r_ab / H_a).

use crate::hydro::density::{lane_sum, select_within, PairScratch, LANES};
use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::{norm, Vec3};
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
    /// Σ_b m_b f'(q)/q v_ab · (x_b − x_a), in units of σ/H⁵ from
    /// [`moments`]; ∇·v after [`partition_of_unity`] with velocities.
    pub div_sum: f64,
    /// Distance to the nearest other particle inside H (H when there is
    /// none); in units of (m_a/ρ_a)^{1/3} after [`partition_of_unity`].
    pub min_sep: f64,
    /// |Σ_b m_b f'(q)/q v_ab × (x_b − x_a)|, in units of σ/H⁵ from
    /// [`moments`]; |∇×v| after [`partition_of_unity`] with velocities.
    pub curl_sum: f64,
    /// Σ_{b≠a} m_b D(q) with `ZETA` (the softening's ∂φ/∂ε shape).
    pub zeta_sum: f64,
}

/// The moments of a particle at `xa` with support `h` over candidates whose
/// weights are volumes m_b / ρ_b; with `ZETA` (which needs `VEL`, for the
/// masses) also the softening sum of ζ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn moments<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    xa: Vec3,
    va: Vec3,
    h: f64,
    c: &Candidates,
    scratch: &mut PairScratch,
    soft: Softening<K>,
) -> Moments {
    let k = select_within(bnd, xa, h, c, scratch, true);
    let h2 = h * h;
    let inv_h2 = 1.0 / h2;
    let (r2s, ws) = (&scratch.r2[..k], &scratch.w[..k]);
    let [dx, dy, dz] = &scratch.dx;
    let (dx, dy, dz) = (&dx[..k], &dy[..k], &dz[..k]);
    // Seven sums in fixed lanes (see `density_sums`): M0, the gradient and
    // the first moment. ∇_a W_ab ∝ f'(q)/q (x_a − x_b) = −f'(q)/q · d.
    let mut m0 = [0.0; LANES];
    let mut g = [[0.0; LANES]; 3];
    let mut m1 = [[0.0; LANES]; 3];
    let mut div = [0.0; LANES];
    let mut curl = [[0.0; LANES]; 3];
    let mut zeta = [0.0; LANES];
    let slots = scratch.slots();
    let min_r2 = r2s
        .iter()
        .copied()
        .filter(|&r2| r2 > 0.0)
        .fold(h2, f64::min);
    // Lane j mod LANES, and lane 0 for the tail past the last full chunk
    // (the order of `density_sums`), in chunks of LANES with the lane a
    // constant of the unrolled body, so that the accumulators stay in
    // registers (a lane picked at run time kept them in memory).
    let full = k / LANES * LANES;
    let [vx, vy, vz, mb] = &c.vel_mass;
    // The term of pair j in lane l (a macro, not a closure: a closure
    // would not inline into the AVX2 build).
    macro_rules! term {
        ($l:expr, $j:expr) => {{
            let (l, j): (usize, usize) = ($l, $j);
            let q = (r2s[j] * inv_h2).sqrt().min(1.0);
            let dfq = K::df_over_q(q);
            let f = ws[j] * K::f(q);
            let df = ws[j] * dfq;
            if VEL {
                let s = slots[j] as usize;
                let (ux, uy, uz) = (va[0] - vx[s], va[1] - vy[s], va[2] - vz[s]);
                let md = mb[s] * dfq;
                div[l] += md * (ux * dx[j] + uy * dy[j] + uz * dz[j]);
                curl[0][l] += md * (uy * dz[j] - uz * dy[j]);
                curl[1][l] += md * (uz * dx[j] - ux * dz[j]);
                curl[2][l] += md * (ux * dy[j] - uy * dx[j]);
                if ZETA && r2s[j] > 0.0 {
                    zeta[l] += mb[s] * soft.table().deps_shape(q);
                }
            }
            m0[l] += f;
            g[0][l] -= df * dx[j];
            g[1][l] -= df * dy[j];
            g[2][l] -= df * dz[j];
            m1[0][l] += f * dx[j];
            m1[1][l] += f * dy[j];
            m1[2][l] += f * dz[j];
        }};
    }
    for chunk in (0..full).step_by(LANES) {
        for l in 0..LANES {
            term!(l, chunk + l);
        }
    }
    for j in full..k {
        term!(0, j);
    }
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
        div_sum: lane_sum(div),
        curl_sum: norm([lane_sum(curl[0]), lane_sum(curl[1]), lane_sum(curl[2])]),
        zeta_sum: lane_sum(zeta),
    }
}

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
) -> Vec<Moments> {
    if !g.range().any(|i| active[i]) {
        return vec![Moments::default(); g.range().len()];
    }
    let h_max = g.flagged_h_max(active, &p.h);
    cand.gather(tree, g.centre, g.extent + h_max, &p.pos, volume);
    if VEL {
        cand.fill_velocities(&p.vel, &p.mass);
    }
    // A plain loop, so that `moments` inlines into the caller's AVX2 build
    // (an iterator adapter's closure would stay in the baseline build).
    let mut out = Vec::with_capacity(g.range().len());
    for i in g.range() {
        if !active[i] {
            out.push(Moments::default());
            continue;
        }
        let (x, v, h) = (p.pos[i], p.vel[i], p.h[i]);
        out.push(if bnd.contains_ball(x, h) {
            moments::<K, Open, VEL, ZETA>(&Open, x, v, h, cand, scratch, soft)
        } else {
            moments::<K, B, VEL, ZETA>(bnd, x, v, h, cand, scratch, soft)
        });
    }
    out
}

/// The moments of the members of `groups` (in group order) that are
/// `active` (indexed like the store; with individual time steps only the
/// particles at the end of their step; the others get zero moments and
/// keep their stored ones), with M0, M1, G and the nearest separation also
/// stored in `parts` and the kernel evaluations added to `parts.work`;
/// needs final H and ρ of all particles. With `VEL`, also ∇·v (stored in
/// `parts.div_v`) and |∇×v| (returned in the moments' `curl_sum`, converted);
/// needs Ω and the velocities then. With `ZETA` (and `VEL`), ζ of adaptive
/// softening (stored in `parts.zeta`). Returns the kernel evaluations done
/// too.
pub fn partition_of_unity<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    active: &[bool],
    tree: &NeighbourTree,
    progress: &impl Progress,
) -> (Vec<Moments>, u64) {
    assert!(VEL || !ZETA, "ζ needs the masses of the velocity pass");
    let soft = Softening::<K>::new();
    let p: &Particles = parts;
    let volume: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
    let per_group: Vec<Vec<Moments>> = groups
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
    let mut per_group = per_group;
    for (g, m) in groups.iter().zip(per_group.iter_mut()) {
        for (i, mi) in g.range().zip(m.iter_mut()) {
            if !active[i] {
                continue;
            }
            parts.m0[i] = mi.m0;
            parts.m1[i] = mi.m1;
            parts.grad_m0[i] = mi.grad;
            parts.work[i] += mi.count as u64;
            mi.min_sep /= (parts.mass[i] / parts.rho[i]).cbrt();
            parts.min_sep[i] = mi.min_sep;
            if VEL {
                let h = parts.h[i];
                let scale = K::SIGMA / (h.powi(5) * parts.omega[i] * parts.rho[i]);
                mi.div_sum *= scale;
                mi.curl_sum *= scale;
                parts.div_v[i] = mi.div_sum;
            }
            if ZETA {
                parts.zeta[i] = -mi.zeta_sum / (3.0 * parts.rho[i] * parts.h[i]);
            }
        }
    }
    let all: Vec<Moments> = per_group.into_iter().flatten().collect();
    let pairs = all.iter().map(|m| m.count as u64).sum();
    (all, pairs)
}
