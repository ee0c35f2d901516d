//! The uncorrected force loop of one particle as dense kernels: select
//! once, then branch-free arithmetic over packed neighbour data.
//!
//! Four passes over the group's shared candidates (structure of arrays,
//! [`Gathered`]), each a plain loop over contiguous slices that the
//! compiler vectorises:
//!
//! 1. the squared separation of every candidate;
//! 2. the pairs, r_ab < max(H_a, H_b) and b ≠ a, compacted in candidate
//!    order (an unconditional store and a cursor advanced by the test);
//! 3. the pairs' neighbour fields packed side by side ([`PairBuf`]): the
//!    separations recomputed per pair, the eleven fields of every loop
//!    spread from the candidates' records (`simd::columns`), u and P
//!    (with conduction) gathered;
//! 4. the pair terms of the module doc of [`super`] (pressure with grad-h
//!    terms, viscosity, conduction), viscosity by selection instead of a
//!    branch, then added into the fixed lanes.
//!
//! The lane of a pair is its rank among the pairs mod [`LANES`], as in the
//! scalar loop this replaces, and every term is the same expression in the
//! same order, so the sums are the same bits: the pairs of a particle do
//! not depend on the candidate superset, the group, the rank or the thread.

use super::gathered::{gather, kernel_scales, Fields, Gathered};
use super::moments::MomentList;
use super::{ForceOut, ViscosityParams, LANES};
use crate::hydro::partition_of_unity::Moments;
use crate::kernel::Kernel;
use crate::particles::Particles;
use crate::simd::{columns, prefix, Record};
use crate::space::Separation;

/// Per-thread buffers of the dense loop: the pairs' candidate slots, their
/// packed neighbour fields and the per-pair terms.
#[derive(Debug, Default, Clone)]
pub(super) struct PairBuf {
    /// Squared separation of every candidate.
    all: Vec<f64>,
    /// Candidate slot of each pair.
    slot: Vec<u32>,
    /// x_a − x_b (minimum image) and r².
    d: [Vec<f64>; 3],
    r2: Vec<f64>,
    /// The neighbours' fields, by pair.
    f: Fields,
    /// Per pair: m_b times the acceleration factor along each axis, m_b
    /// du/dt, m_b times the viscous heating, and the signal velocity.
    acc: [Vec<f64>; 3],
    du: Vec<f64>,
    dq: Vec<f64>,
    vsig: Vec<f64>,
    /// The partition-of-unity list (with moments).
    moments: MomentList,
}

/// Grows every buffer of `bufs` to hold `n` entries ([`prefix`]).
fn grow(bufs: &mut [&mut Vec<f64>], n: usize) {
    for b in bufs {
        prefix(b, n);
    }
}

impl PairBuf {
    /// Passes 1 and 2: the pairs of the particle at `xa` with support
    /// radius² `ha2` and store index `a` among the candidates `g`.
    #[inline(always)]
    fn select<S: Separation>(&mut self, sep: S, xa: [f64; 3], ha2: f64, a: usize, g: &Gathered) {
        let n = g.idx.len();
        let sep = sep.slice(0..n);
        let (xs, ys, zs) = (&g.x[0][..n], &g.x[1][..n], &g.x[2][..n]);
        for (j, r2) in prefix(&mut self.all, n).iter_mut().enumerate() {
            let dx = sep.a_minus_b(xa[0] - xs[j], j, 0);
            let dy = sep.a_minus_b(xa[1] - ys[j], j, 1);
            let dz = sep.a_minus_b(xa[2] - zs[j], j, 2);
            *r2 = dx * dx + dy * dy + dz * dz;
        }
        // a's own slot: the candidates come in index order.
        debug_assert!(g.idx.windows(2).all(|w| w[0] < w[1]));
        let own = g.idx.binary_search(&(a as u32)).unwrap_or(usize::MAX);
        crate::simd::slots_below_either(&self.all[..n], &g.h2[..n], ha2, own, &mut self.slot);
    }

    /// Pass 3: the pairs' separations and neighbour fields, packed.
    #[inline(always)]
    fn pack<S: Separation, const COND: bool>(&mut self, sep: S, xa: [f64; 3], g: &Gathered) {
        let (k, n) = (self.slot.len(), g.idx.len());
        let sep = sep.slice(0..n);
        let [dx, dy, dz] = &mut self.d;
        grow(&mut [dx, dy, dz, &mut self.r2], k);
        // Local slices: the stores cannot alias the loads, and nothing is
        // reloaded per pair.
        let (slot, all) = (&self.slot[..k], &self.all[..n]);
        let (gx, gy, gz) = (&g.x[0][..n], &g.x[1][..n], &g.x[2][..n]);
        let (dx, dy, dz, r2) = (&mut dx[..k], &mut dy[..k], &mut dz[..k], &mut self.r2[..k]);
        for (m, &j) in slot.iter().enumerate() {
            let j = j as usize;
            dx[m] = sep.a_minus_b(xa[0] - gx[j], j, 0);
            dy[m] = sep.a_minus_b(xa[1] - gy[j], j, 1);
            dz[m] = sep.a_minus_b(xa[2] - gz[j], j, 2);
            r2[m] = all[j];
        }
        self.f.pack::<COND>(&g.f, &g.rec, slot, n);
    }
}

impl Fields {
    /// `self[m] = from[slot[m]]` for every field (u and P with `COND`),
    /// the eleven of every loop from the candidates' records `rec`.
    #[inline(always)]
    fn pack<const COND: bool>(&mut self, from: &Fields, rec: &[Record], slot: &[u32], n: usize) {
        columns(rec, slot, self.record_columns());
        if COND {
            let f = from;
            gather([&mut self.u, &mut self.p], [&f.u, &f.p], slot, n);
        }
    }
}

/// What the force loop reads of particle a.
#[derive(Debug, Clone, Copy)]
struct Own {
    v: [f64; 3],
    inv_h: f64,
    norm: f64,
    /// f P / ρ² (the work) and f (P/ρ² + G ζ/2) (the force).
    pt: f64,
    pf: f64,
    c: f64,
    rho: f64,
    alpha: f64,
    bal: f64,
    u: f64,
    p: f64,
}

/// The uncorrected force loop of particle a (the equations of the module
/// doc of [`super`]) over the candidates `g`, conduction with `COND`, a's
/// partition-of-unity moments with `MOM`. The separations are `sep`'s: the
/// boundary's per pair, or the images chosen for the group.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn particle_force<K: Kernel, S: Separation, const COND: bool, const MOM: bool>(
    sep: S,
    p: &Particles,
    pt: &[f64],
    pf: &[f64],
    a: usize,
    g: &Gathered,
    visc: &ViscosityParams,
    buf: &mut PairBuf,
) -> ForceOut {
    let xa = p.pos[a];
    let ha = p.h[a];
    // The candidates' expression, so that a pair sees the same kernel
    // values from both ends.
    let (inv_h, norm) = kernel_scales(ha, K::SIGMA);
    let own = Own {
        v: p.vel[a],
        inv_h,
        norm,
        pt: pt[a],
        pf: pf[a],
        c: p.sound_speed[a],
        rho: p.rho[a],
        alpha: p.alpha[a],
        bal: p.balsara[a],
        u: p.u[a],
        p: p.pressure[a],
    };
    buf.select(sep, xa, ha * ha, a, g);
    let moments = match MOM {
        true => buf.moments.moments::<K, S>(sep, xa, ha, &buf.all, g),
        false => Moments::default(),
    };
    buf.pack::<S, COND>(sep, xa, g);
    pair_terms::<K, COND>(&own, visc, buf);
    let k = buf.slot.len();
    let mut acc = [[0.0; LANES]; 3];
    let mut du = [0.0; LANES];
    let mut dq = [0.0; LANES];
    let mut vsig = [2.0 * own.c; LANES];
    let mut add = |l: usize, m: usize| {
        for d in 0..3 {
            acc[d][l] -= buf.acc[d][m];
        }
        du[l] += buf.du[m];
        dq[l] += buf.dq[m];
        vsig[l] = vsig[l].max(buf.vsig[m]);
    };
    let full = k / LANES * LANES;
    for c in (0..full).step_by(LANES) {
        for l in 0..LANES {
            add(l, c + l);
        }
    }
    for m in full..k {
        add(m % LANES, m);
    }
    let sum = |v: [f64; LANES]| (v[0] + v[1]) + (v[2] + v[3]);
    ForceOut {
        acc: [sum(acc[0]), sum(acc[1]), sum(acc[2])],
        du_dt: sum(du),
        du_visc: sum(dq),
        v_sig: vsig.iter().copied().fold(0.0, f64::max),
        pairs: k as u32,
        moments,
    }
}

/// Pass 4: the terms of every pair, written per pair into `buf`. An
/// approaching pair (v_ab · x_ab < 0) adds viscosity; the others get the
/// same expressions without it, chosen by selection (a receding pair's
/// viscous terms are computed and dropped), so the loop has no branch.
/// The viscous heat of a receding pair is +0, which leaves a lane sum as
/// it is (a lane starts at +0 and never becomes −0).
#[inline(always)]
fn pair_terms<K: Kernel, const COND: bool>(a: &Own, visc: &ViscosityParams, b: &mut PairBuf) {
    let k = b.slot.len();
    let [ax, ay, az] = &mut b.acc;
    grow(&mut [ax, ay, az, &mut b.du, &mut b.dq, &mut b.vsig], k);
    let (beta, alpha_u) = (visc.beta, visc.conductivity);
    // Slices of the pairs' length: no bounds checks, no aliasing, so the
    // loop vectorises.
    let [dx, dy, dz] = &b.d;
    let (dx, dy, dz, r2) = (&dx[..k], &dy[..k], &dz[..k], &b.r2[..k]);
    let [vx, vy, vz] = &b.f.v;
    let (vx, vy, vz) = (&vx[..k], &vy[..k], &vz[..k]);
    let f = &b.f;
    let (mass, pf, inv_h, norm) = (&f.m[..k], &f.pf[..k], &f.inv_h[..k], &f.norm[..k]);
    let (c, rho, alph, bal) = (&f.c[..k], &f.rho[..k], &f.alpha[..k], &f.bal[..k]);
    let (u, p) = match COND {
        true => (&f.u[..k], &f.p[..k]),
        false => (&f.u[..0], &f.p[..0]),
    };
    let [ox, oy, oz] = &mut b.acc;
    let (ox, oy, oz) = (&mut ox[..k], &mut oy[..k], &mut oz[..k]);
    let (odu, odq, ovs) = (&mut b.du[..k], &mut b.dq[..k], &mut b.vsig[..k]);
    for m in 0..k {
        let (dx, dy, dz) = (dx[m], dy[m], dz[m]);
        let r = r2[m].sqrt();
        let dwa = a.norm * K::df_over_q((r * a.inv_h).min(1.0));
        let dwb = norm[m] * K::df_over_q((r * inv_h[m]).min(1.0));
        let mb = mass[m];
        let (dvx, dvy, dvz) = (a.v[0] - vx[m], a.v[1] - vy[m], a.v[2] - vz[m]);
        let vdx = dvx * dx + dvy * dy + dvz * dz;
        let fp = a.pf * dwa + pf[m] * dwb;
        let e = a.pt * vdx * dwa;
        let dwbar = 0.5 * (dwa + dwb);
        let rho_bar = 0.5 * (a.rho + rho[m]);
        let cc = a.c + c[m];
        // Viscosity (Monaghan 1997, eqs. 4.2–4.5), used when approaching.
        let approaching = vdx < 0.0;
        let w = vdx / r;
        let vs = cc - beta * w;
        let alpha = 0.25 * (a.alpha + alph[m]) * (a.bal + bal[m]);
        let pi = -0.5 * alpha * vs * w / rho_bar;
        let q = 0.5 * pi * dwbar * vdx;
        let fp = if approaching { fp + pi * dwbar } else { fp };
        let mut e = if approaching { e + q } else { e };
        odq[m] = if approaching { mb * q } else { 0.0 };
        ovs[m] = if approaching { vs } else { cc };
        if COND {
            let vu = ((a.p - p[m]).abs() / rho_bar).sqrt();
            e += alpha_u * vu * (a.u - u[m]) / rho_bar * dwbar * r;
        }
        ox[m] = mb * fp * dx;
        oy[m] = mb * fp * dy;
        oz[m] = mb * fp * dz;
        odu[m] = mb * e;
    }
}
