//! The velocity divergence and curl of the viscosity switches, and adaptive
//! softening's ζ, as pair sums over a particle's neighbours within its H.
//!
//! ∇·v_a = −1/(Ω_a ρ_a) Σ_b m_b v_ab · ∇_a W_ab(H_a) and ∇×v_a likewise
//! with v_ab × ∇_a W_ab (Price 2012, eqs. 116–117, with the grad-h
//! factor); ζ_a = −1/(3 ρ_a H_a) Σ_{b≠a} m_b D(r_ab / H_a) (Price &
//! Monaghan 2007, eq. 27, written for the support radius H, with ∂φ/∂ε =
//! D(q)/ε², [`crate::kernel::softening`]).
//!
//! The sums need only a's own ρ, Ω and H and the neighbours' positions,
//! velocities and masses, not the neighbours' densities: the h solve takes
//! them when a particle's H has converged (with no correction), and the
//! partition-of-unity pass otherwise. Both call [`velocity_sums`] on the
//! same near list (the candidates within H in index order), so they give
//! the same bits.

use super::sums::{add_block, lane_sum, PairScratch, BLOCK, LANES};
use crate::kernel::{Kernel, Softening};
use crate::math::{norm, Vec3};
use crate::neighbours::Candidates;

/// The raw sums of one particle, before [`VelocitySums::finish`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VelocitySums {
    /// Σ_b m_b f'(q)/q v_ab · (x_b − x_a), in units of σ/H⁵.
    pub div: f64,
    /// |Σ_b m_b f'(q)/q v_ab × (x_b − x_a)|, in units of σ/H⁵.
    pub curl: f64,
    /// Σ_{b≠a} m_b D(q) (with ζ only).
    pub zeta: f64,
}

/// ∇·v, |∇×v| and ζ of one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VelocityGradients {
    /// ∇·v.
    pub div_v: f64,
    /// |∇×v|.
    pub curl_v: f64,
    /// ζ (0 without adaptive softening).
    pub zeta: f64,
}

impl VelocitySums {
    /// The gradients of a particle with support `h`, Ω `omega` and density
    /// `rho` (the density its force loop uses: after a Shepard factor).
    pub fn finish<K: Kernel>(&self, h: f64, omega: f64, rho: f64) -> VelocityGradients {
        let scale = K::SIGMA / (h.powi(5) * omega * rho);
        VelocityGradients {
            div_v: self.div * scale,
            curl_v: self.curl * scale,
            zeta: -self.zeta / (3.0 * rho * h),
        }
    }
}

/// The sums of the particle at velocity `va` with support `h` over its near
/// list `near` (selected within `h` from `c`, with displacements x_b − x_a
/// and slots), reading the neighbours' velocities and masses from the
/// store's `vel` and `mass` (no copy per candidate: a group's candidates
/// may be a large share of the store); ζ's with `ZETA`. The lanes are
/// those of the density loops: pair j in lane j mod 4, the tail past the
/// last full chunk in lane 0. The terms of a [`BLOCK`] of entries are
/// computed in one loop over independent entries (it vectorises), then
/// added into the lanes in that order ([`add_block`]). A pair at r = 0
/// (a itself) adds an exact +0 to ζ's lanes, which (starting from +0, and
/// +0 + x being x) is the same as adding nothing.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn velocity_sums<K: Kernel, const ZETA: bool>(
    va: Vec3,
    h: f64,
    c: &Candidates,
    near: &PairScratch,
    vel: &[Vec3],
    mass: &[f64],
    soft: Softening<K>,
) -> VelocitySums {
    let k = near.len;
    let inv_h2 = 1.0 / (h * h);
    let r2s = &near.r2[..k];
    let [dx, dy, dz] = &near.dx;
    let (dx, dy, dz) = (&dx[..k], &dy[..k], &dz[..k]);
    let slots = &near.slots()[..k];
    let index = &c.index[..];
    // div, then the curl's three components; ζ on its own.
    let mut acc = [[0.0; LANES]; 4];
    let mut acc_zeta = [[0.0; LANES]; 1];
    let mut t = [[0.0; BLOCK]; 4];
    let mut t_zeta = [[0.0; BLOCK]; 1];
    // The neighbours' v_a − v_b and m_b, gathered by slot (a loop of its
    // own: the arithmetic below then vectorises).
    let mut u = [[0.0; BLOCK]; 4];
    let mut qs = [0.0; BLOCK];
    let full = k / LANES * LANES;
    for start in (0..k).step_by(BLOCK) {
        let n = BLOCK.min(k - start);
        let end = start + n;
        let (r2b, sb) = (&r2s[start..end], &slots[start..end]);
        let (xb, yb, zb) = (&dx[start..end], &dy[start..end], &dz[start..end]);
        let [ux, uy, uz, mb] = &mut u;
        for i in 0..n {
            let b = index[sb[i] as usize] as usize;
            let vb = vel[b];
            ux[i] = va[0] - vb[0];
            uy[i] = va[1] - vb[1];
            uz[i] = va[2] - vb[2];
            mb[i] = mass[b];
        }
        let [t_div, t_cx, t_cy, t_cz] = &mut t;
        for i in 0..n {
            let q = (r2b[i] * inv_h2).sqrt().min(1.0);
            qs[i] = q;
            let md = mb[i] * K::df_over_q(q);
            t_div[i] = md * (ux[i] * xb[i] + uy[i] * yb[i] + uz[i] * zb[i]);
            t_cx[i] = md * (uy[i] * zb[i] - uz[i] * yb[i]);
            t_cy[i] = md * (uz[i] * xb[i] - ux[i] * zb[i]);
            t_cz[i] = md * (ux[i] * yb[i] - uy[i] * xb[i]);
        }
        add_block(&mut acc, &t, start, n, full);
        if ZETA {
            let [t_z] = &mut t_zeta;
            for i in 0..n {
                let z = mb[i] * soft.table().deps_shape(qs[i]);
                t_z[i] = if r2b[i] > 0.0 { z } else { 0.0 };
            }
            add_block(&mut acc_zeta, &t_zeta, start, n, full);
        }
    }
    let [div, cx, cy, cz] = acc;
    VelocitySums {
        div: lane_sum(div),
        curl: norm([lane_sum(cx), lane_sum(cy), lane_sum(cz)]),
        zeta: lane_sum(acc_zeta[0]),
    }
}
