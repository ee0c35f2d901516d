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

use super::sums::{lane_sum, PairScratch, LANES};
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
/// last full chunk in lane 0.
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
    let slots = near.slots();
    let index = &c.index[..];
    let mut div = [0.0; LANES];
    let mut curl = [[0.0; LANES]; 3];
    let mut zeta = [0.0; LANES];
    // A macro, not a closure: a closure would not inline into the AVX2
    // build; the lane is a constant of the unrolled body, so that the
    // accumulators stay in registers.
    macro_rules! term {
        ($l:expr, $j:expr) => {{
            let (l, j): (usize, usize) = ($l, $j);
            let q = (r2s[j] * inv_h2).sqrt().min(1.0);
            let b = index[slots[j] as usize] as usize;
            let (vb, mb) = (vel[b], mass[b]);
            let (ux, uy, uz) = (va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]);
            let md = mb * K::df_over_q(q);
            div[l] += md * (ux * dx[j] + uy * dy[j] + uz * dz[j]);
            curl[0][l] += md * (uy * dz[j] - uz * dy[j]);
            curl[1][l] += md * (uz * dx[j] - ux * dz[j]);
            curl[2][l] += md * (ux * dy[j] - uy * dx[j]);
            if ZETA && r2s[j] > 0.0 {
                zeta[l] += mb * soft.table().deps_shape(q);
            }
        }};
    }
    let full = k / LANES * LANES;
    for chunk in (0..full).step_by(LANES) {
        for l in 0..LANES {
            term!(l, chunk + l);
        }
    }
    for j in full..k {
        term!(0, j);
    }
    VelocitySums {
        div: lane_sum(div),
        curl: norm([lane_sum(curl[0]), lane_sum(curl[1]), lane_sum(curl[2])]),
        zeta: lane_sum(zeta),
    }
}
