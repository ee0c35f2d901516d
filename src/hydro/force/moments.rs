//! M0, G and M1 of a particle within the force loop, for gas with no
//! correction ([`crate::scene::RunPlan::fused_moments`]): the sums of
//! [`crate::hydro::partition_of_unity`] without a pass of their own.
//!
//! They are the same bits as that pass's: its list is the candidates
//! within H_a, self included, in index order, and the force loop's
//! candidates (every b with r_ab < max(H_a, H_b), in index order) hold
//! them all in the same order; r²_ab is the same number from either end
//! (x_a − x_b = −(x_b − x_a) exactly, and the minimum image is odd), the
//! displacements and volumes V_b = m_b/ρ_b are the pass's expressions, and
//! [`moments`] is the pass's own loop.

use super::gathered::Gathered;
use crate::hydro::density::PairScratch;
use crate::hydro::partition_of_unity::{moments, Moments};
use crate::kernel::Kernel;
use crate::space::Separation;

/// Per-thread buffers: the list's candidate slots and the list itself.
#[derive(Debug, Default, Clone)]
pub(super) struct MomentList {
    slot: Vec<u32>,
    list: PairScratch,
}

impl MomentList {
    /// The moments of the particle at `xa` with support `h`, whose squared
    /// separations from the candidates `g` are `all` (the force loop's
    /// first pass).
    #[inline(always)]
    pub(super) fn moments<K: Kernel, S: Separation>(
        &mut self,
        sep: S,
        xa: [f64; 3],
        h: f64,
        all: &[f64],
        g: &Gathered,
    ) -> Moments {
        let n = g.idx.len();
        let sep = sep.slice(0..n);
        let h2 = h * h;
        // The candidates within H, compacted in order (as `select_within`).
        let all = &all[..n];
        let k = crate::simd::slots_below(all, h2, usize::MAX, &mut self.slot);
        let l = &mut self.list;
        let [dx, dy, dz] = &mut l.dx;
        for v in [&mut l.r2, &mut l.w, dx, dy, dz] {
            crate::simd::prefix(v, k);
        }
        // Local slices, so that the stores do not reload the Vecs.
        let (xs, ys, zs) = (&g.x[0][..n], &g.x[1][..n], &g.x[2][..n]);
        let vol = &g.vol[..n];
        let [dx, dy, dz] = &mut l.dx;
        let (dx, dy, dz) = (&mut dx[..k], &mut dy[..k], &mut dz[..k]);
        let (r2, w) = (&mut l.r2[..k], &mut l.w[..k]);
        for (e, &j) in self.slot[..k].iter().enumerate() {
            let j = j as usize;
            r2[e] = all[j];
            w[e] = vol[j];
            dx[e] = sep.b_minus_a(xs[j] - xa[0], j, 0);
            dy[e] = sep.b_minus_a(ys[j] - xa[1], j, 1);
            dz[e] = sep.b_minus_a(zs[j] - xa[2], j, 2);
        }
        l.len = k;
        moments::<K>(h, l)
    }
}
