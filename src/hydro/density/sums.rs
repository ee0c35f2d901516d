//! The pair sums of the density loop over a shared candidate set.
//!
//! Two phases. Phase 1 ([`select_within`]) computes the squared separations
//! of a particle from every candidate of its group in one dense loop and
//! keeps, in candidate order, those within a radius a little larger than H
//! (the particle's *near list*). Phase 2 ([`density_sums`]) runs the kernel
//! over the near list with q clamped to 1, where every kernel shape is
//! exactly zero, so the loop has no branch and vectorises. The h solve
//! repeats only phase 2 while H stays inside the near radius.
//!
//! Both phases add their terms in a fixed order: candidate order (a total
//! order over the particles, see `neighbours::tree`) and fixed lanes. The
//! near list of a particle is the set of particles within its near radius,
//! whatever superset it was cut from, so the sums do not depend on the
//! group, the thread or the tree.

use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::neighbours::Candidates;
use crate::space::Boundary;

/// Accumulator lanes of the dense pair loops.
pub const LANES: usize = 4;

/// Sum of the lanes in a fixed order; `+ 0.0` turns a −0 into +0.
#[inline(always)]
pub fn lane_sum(a: [f64; LANES]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + 0.0
}

/// Per-thread buffers of the pair loops.
#[derive(Debug, Default, Clone)]
pub struct PairScratch {
    /// Squared distances of all candidates.
    pub all: Vec<f64>,
    /// The near list: squared distances…
    pub r2: Vec<f64>,
    /// …weights…
    pub w: Vec<f64>,
    /// …and displacements x_b − x_a, by component (filled only when asked
    /// for).
    pub dx: [Vec<f64>; 3],
    /// The candidate slot of each entry (the selection's own output).
    index: Vec<u32>,
    /// Keep the slots through [`tighten`] too, so that
    /// `displacements_within` can finish a list cut from a wider one.
    pub keep_slots: bool,
    /// Length of the near list.
    pub len: usize,
    /// Candidates examined by the last [`select_within`].
    pub scanned: usize,
}

impl PairScratch {
    /// The candidate slot of each near-list entry (kept through
    /// [`tighten`] only with `keep_slots`).
    pub fn slots(&self) -> &[u32] {
        &self.index[..self.len]
    }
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

/// Phase 1: fills the near list of a particle at `xa` with the candidates
/// closer than `radius`, in candidate order, with their displacements when
/// `with_dx`. The selection is a compaction of the candidates' slots
/// ([`crate::simd::append_below`]), which has no branch to mispredict;
/// the kept entries' values are fetched by slot after it.
#[inline(always)]
pub fn select_within<B: Boundary>(
    bnd: &B,
    xa: Vec3,
    radius: f64,
    c: &Candidates,
    out: &mut PairScratch,
    with_dx: bool,
) -> usize {
    let n = c.len();
    let (xs, ys, zs) = (&c.x[..n], &c.y[..n], &c.z[..n]);
    out.all.resize(n, 0.0);
    out.r2.resize(n + LANES, 0.0);
    out.w.resize(n + LANES, 0.0);
    out.index.resize(n + LANES, 0);
    let r2max = radius * radius;
    let (k, scanned) = if radius < 0.3 * c.radius {
        scan_near_runs(bnd, xa, r2max, c, out)
    } else {
        (scan_run(bnd, xa, r2max, c, 0..n, out, 0), n)
    };
    // Fetch what the kept pairs need.
    let (all, r2s, ws, cw) = (&out.all[..n], &mut out.r2[..k], &mut out.w[..k], &c.w[..n]);
    let index = &out.index[..k];
    for (m, &j) in index.iter().enumerate() {
        let j = j as usize;
        r2s[m] = all[j];
        ws[m] = cw[j];
    }
    if with_dx {
        for d in out.dx.iter_mut() {
            d.resize(k, 0.0);
        }
        let [dxs, dys, dzs] = &mut out.dx;
        let (dxs, dys, dzs) = (&mut dxs[..k], &mut dys[..k], &mut dzs[..k]);
        for (m, &j) in index.iter().enumerate() {
            let j = j as usize;
            dxs[m] = bnd.separation(xs[j] - xa[0], 0);
            dys[m] = bnd.separation(ys[j] - xa[1], 1);
            dzs[m] = bnd.separation(zs[j] - xa[2], 2);
        }
    }
    out.len = k;
    out.scanned = scanned;
    k
}

/// A small ball in a large candidate set (a sparse group beside a dense
/// region): scans only the runs whose source box reaches within the radius
/// (the margin keeps that test conservative), which gives the same list as
/// scanning them all. Returns the list length and the candidates scanned.
#[inline(never)]
fn scan_near_runs<B: Boundary>(
    bnd: &B,
    xa: Vec3,
    r2max: f64,
    c: &Candidates,
    out: &mut PairScratch,
) -> (usize, usize) {
    let beyond = r2max * (1.0 + 1e-9);
    let (mut k, mut scanned) = (0, 0);
    for seg in &c.segments {
        if seg.near2(bnd, xa) <= beyond {
            let run = seg.start as usize..seg.end as usize;
            scanned += run.len();
            k = scan_run(bnd, xa, r2max, c, run, out, k);
        }
    }
    (k, scanned)
}

/// Scans candidates `run`: squared separations in one dense loop, then the
/// slots of those below `r2max` appended at `k`. Returns the new list
/// length.
#[inline(always)]
fn scan_run<B: Boundary>(
    bnd: &B,
    xa: Vec3,
    r2max: f64,
    c: &Candidates,
    run: std::ops::Range<usize>,
    out: &mut PairScratch,
    k: usize,
) -> usize {
    let (xs, ys, zs) = (&c.x[run.clone()], &c.y[run.clone()], &c.z[run.clone()]);
    let all = &mut out.all[run.clone()];
    for j in 0..all.len() {
        let dx = bnd.separation(xs[j] - xa[0], 0);
        let dy = bnd.separation(ys[j] - xa[1], 1);
        let dz = bnd.separation(zs[j] - xa[2], 2);
        all[j] = dx * dx + dy * dy + dz * dz;
    }
    crate::simd::append_below(all, r2max, run.start as u32, &mut out.index, k)
}

/// Keeps, in order, the near-list entries closer than `radius` (a radius
/// inside the list's own): the list is then exactly the one
/// [`select_within`] would cut at `radius`.
#[inline(always)]
pub fn tighten(near: &mut PairScratch, radius: f64) {
    let r2max = radius * radius;
    let mut k = 0;
    if near.keep_slots {
        for j in 0..near.len {
            let r2 = near.r2[j];
            near.r2[k] = r2;
            near.w[k] = near.w[j];
            near.index[k] = near.index[j];
            k += (r2 < r2max) as usize;
        }
    } else {
        for j in 0..near.len {
            let r2 = near.r2[j];
            near.r2[k] = r2;
            near.w[k] = near.w[j];
            k += (r2 < r2max) as usize;
        }
    }
    near.len = k;
}

/// Cuts a near list kept with slots (`keep_slots`) to `radius` (inside
/// its own) and fills its displacements x_b − x_a from the candidates
/// `c`: the list [`select_within`] with displacements would give at
/// `radius` (the same entries in the same order, the same bits).
#[inline(always)]
pub fn displacements_within<B: Boundary>(
    bnd: &B,
    xa: Vec3,
    radius: f64,
    c: &Candidates,
    near: &mut PairScratch,
) {
    assert!(near.keep_slots, "a list without slots");
    tighten(near, radius);
    let k = near.len;
    for d in near.dx.iter_mut() {
        d.resize(k, 0.0);
    }
    let n = c.len();
    let (xs, ys, zs) = (&c.x[..n], &c.y[..n], &c.z[..n]);
    let [dxs, dys, dzs] = &mut near.dx;
    for (m, &j) in near.index[..k].iter().enumerate() {
        let j = j as usize;
        dxs[m] = bnd.separation(xs[j] - xa[0], 0);
        dys[m] = bnd.separation(ys[j] - xa[1], 1);
        dzs[m] = bnd.separation(zs[j] - xa[2], 2);
    }
}

/// Entries per block of the two-pass pair sums: the terms of a block
/// are computed in one loop over independent entries (which vectorises
/// across entries: the square root and the kernel in four-wide vectors),
/// then added into the lanes. A multiple of [`LANES`], so that an entry's
/// lane is its list position mod [`LANES`] as before.
pub const BLOCK: usize = 64;
const _: () = assert!(BLOCK.is_multiple_of(LANES));

/// Adds the block terms `t[f][..n]` of the list entries `start..start + n`
/// into the lane sums `acc[f]`: entry j in lane j mod [`LANES`] up to
/// `full` (the end of the list's last whole chunk), in lane 0 after it.
#[inline(always)]
pub fn add_block<const F: usize>(
    acc: &mut [[f64; LANES]; F],
    t: &[[f64; BLOCK]; F],
    start: usize,
    n: usize,
    full: usize,
) {
    let whole = full.saturating_sub(start).min(n);
    for c in (0..whole).step_by(LANES) {
        for f in 0..F {
            for l in 0..LANES {
                acc[f][l] += t[f][c + l];
            }
        }
    }
    for i in whole..n {
        for f in 0..F {
            acc[f][0] += t[f][i];
        }
    }
}

/// Phase 2: the ρ-sums at support `h` over a near list whose weights are
/// masses (any list entry beyond `h` adds an exact zero). Entry j's terms
/// go into lane j mod [`LANES`], and those past the last whole chunk into
/// lane 0, computed a [`BLOCK`] at a time ([`add_block`]).
#[inline(always)]
pub fn density_sums<K: Kernel>(near: &PairScratch, h: f64) -> DensitySums {
    let k = near.len;
    let h2 = h * h;
    let inv_h2 = 1.0 / h2;
    let (r2s, ws) = (&near.r2[..k], &near.w[..k]);
    let mut acc = [[0.0; LANES]; 2];
    let mut t = [[0.0; BLOCK]; 2];
    let full = k / LANES * LANES;
    for start in (0..k).step_by(BLOCK) {
        let n = BLOCK.min(k - start);
        let (r2b, wb) = (&r2s[start..start + n], &ws[start..start + n]);
        let [t0, t1] = &mut t;
        for i in 0..n {
            let q2 = r2b[i] * inv_h2;
            let q = q2.sqrt().min(1.0);
            t0[i] = wb[i] * K::f(q);
            t1[i] = wb[i] * q2 * K::df_over_q(q);
        }
        add_block(&mut acc, &t, start, n, full);
    }
    // Each lane counts its entries inside H; the total is their sum.
    let count = r2s.iter().filter(|&&r2| r2 < h2).count() as u32;
    DensitySums {
        s0: lane_sum(acc[0]),
        s2: lane_sum(acc[1]),
        count,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC4;
    use crate::neighbours::NeighbourTree;
    use crate::problems::random_positions;
    use crate::space::{build_groups, sort_order};
    use crate::space::{Open, Periodic, SimBox};

    fn setup() -> (Vec<Vec3>, Vec<f64>, NeighbourTree, SimBox) {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        let pos = random_positions(3000, b.size, 13);
        let ids: Vec<u64> = (0..3000).collect();
        let (keys, order) = sort_order(&pos, &ids, &b);
        let pos: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
        let groups = build_groups(&keys, &pos, 24);
        (
            pos,
            vec![1.0 / 3000.0; 3000],
            NeighbourTree::build(&groups, &b),
            b,
        )
    }

    #[test]
    fn tightened_near_list_is_the_fresh_selection() {
        let (pos, w, tree, b) = setup();
        let bnd = Periodic { size: b.size };
        let mut c = Candidates::default();
        let xa = pos[1234];
        c.gather(&tree, xa, 0.3, &pos, &w);
        let mut wide = PairScratch::default();
        select_within(&bnd, xa, 0.25, &c, &mut wide, false);
        tighten(&mut wide, 0.17);
        let mut fresh = PairScratch::default();
        select_within(&bnd, xa, 0.17, &c, &mut fresh, false);
        assert_eq!(wide.len, fresh.len);
        assert_eq!(wide.r2[..wide.len], fresh.r2[..fresh.len]);
        assert_eq!(
            density_sums::<WendlandC4>(&wide, 0.16),
            density_sums::<WendlandC4>(&fresh, 0.16)
        );
    }

    #[test]
    fn a_list_cut_with_its_slots_is_the_fresh_selection_with_displacements() {
        let (pos, w, tree, b) = setup();
        let bnd = Periodic { size: b.size };
        let mut c = Candidates::default();
        // Near the box's corner: the displacements wrap.
        for xa in [pos[1234], [0.01, 0.99, 0.02]] {
            c.gather(&tree, xa, 0.3, &pos, &w);
            let mut wide = PairScratch {
                keep_slots: true,
                ..Default::default()
            };
            select_within(&bnd, xa, 0.25, &c, &mut wide, false);
            displacements_within(&bnd, xa, 0.17, &c, &mut wide);
            let mut fresh = PairScratch::default();
            select_within(&bnd, xa, 0.17, &c, &mut fresh, true);
            assert!(fresh.len > 30, "{}", fresh.len);
            assert_eq!(wide.len, fresh.len);
            assert_eq!(wide.r2[..wide.len], fresh.r2[..fresh.len]);
            assert_eq!(wide.slots(), fresh.slots());
            for d in 0..3 {
                assert_eq!(wide.dx[d][..wide.len], fresh.dx[d][..fresh.len]);
            }
        }
    }

    #[test]
    fn open_and_periodic_agree_bit_for_bit_inside_the_box() {
        let (pos, w, tree, b) = setup();
        let bnd = Periodic { size: b.size };
        let mut c = Candidates::default();
        let mut checked = 0;
        for a in (0..pos.len()).step_by(50) {
            let (xa, r) = (pos[a], 0.15);
            if !bnd.contains_ball(xa, r) {
                continue;
            }
            // Candidates from a wider ball, which may wrap across the edge.
            c.gather(&tree, xa, 0.3, &pos, &w);
            let (mut p, mut o) = (PairScratch::default(), PairScratch::default());
            select_within(&bnd, xa, r, &c, &mut p, false);
            select_within(&Open, xa, r, &c, &mut o, false);
            assert_eq!(p.r2[..p.len], o.r2[..o.len]);
            assert_eq!(
                density_sums::<WendlandC4>(&p, 0.14),
                density_sums::<WendlandC4>(&o, 0.14)
            );
            checked += 1;
        }
        assert!(checked > 5);
    }

    #[test]
    fn skipping_far_runs_gives_the_full_scan_list() {
        let (pos, w, tree, b) = setup();
        let bnd = Periodic { size: b.size };
        let xa = pos[77];
        // A wide candidate set: a ball of 0.06 is small against it, so the
        // scan skips runs; a snug one is scanned whole.
        let (mut wide, mut snug) = (Candidates::default(), Candidates::default());
        wide.gather(&tree, xa, 0.45, &pos, &w);
        snug.gather(&tree, xa, 0.07, &pos, &w);
        for with_dx in [false, true] {
            let (mut a, mut s) = (PairScratch::default(), PairScratch::default());
            select_within(&bnd, xa, 0.06, &wide, &mut a, with_dx);
            select_within(&bnd, xa, 0.06, &snug, &mut s, with_dx);
            assert!(a.scanned < wide.len() / 4, "runs were not skipped");
            assert_eq!(a.len, s.len);
            assert_eq!(a.r2[..a.len], s.r2[..s.len]);
            assert_eq!(a.w[..a.len], s.w[..s.len]);
            if with_dx {
                assert_eq!(a.dx, s.dx);
            }
        }
    }

    /// The sums of the module doc's order, one entry at a time: entry j in
    /// lane j mod LANES up to the last whole chunk, lane 0 after it.
    fn lane_by_lane(r2s: &[f64], ws: &[f64], h: f64) -> DensitySums {
        let (h2, k) = (h * h, r2s.len());
        let inv_h2 = 1.0 / h2;
        let (mut s0, mut s2, mut count) = ([0.0; LANES], [0.0; LANES], 0);
        for j in 0..k {
            let l = if j < k / LANES * LANES { j % LANES } else { 0 };
            let q2 = r2s[j] * inv_h2;
            let q = q2.sqrt().min(1.0);
            s0[l] += ws[j] * WendlandC4::f(q);
            s2[l] += ws[j] * q2 * WendlandC4::df_over_q(q);
            count += (r2s[j] < h2) as u32;
        }
        DensitySums {
            s0: lane_sum(s0),
            s2: lane_sum(s2),
            count,
        }
    }

    #[test]
    fn the_blocked_sums_add_every_entry_in_its_lane() {
        use crate::kernel::Kernel;
        // Lengths across whole blocks, whole chunks and a remainder. Lane 0
        // holds masses of 1e17 (an ulp of 16) and the others masses near 1,
        // so that a term added in a wrong lane is rounded differently.
        for k in [0, 1, 3, 4, 5, 63, 64, 65, 130, 203] {
            let r2s: Vec<f64> = (0..k).map(|j| ((j * 37) % 101) as f64 * 1.1e-4).collect();
            let ws: Vec<f64> = (0..k)
                .map(|j| match j % LANES {
                    0 => 1e17 * (1.0 + (j % 3) as f64 * 0.1),
                    _ => 1.0 + ((j * 13) % 7) as f64 * 0.37,
                })
                .collect();
            let near = PairScratch {
                r2: r2s.clone(),
                w: ws.clone(),
                len: k,
                ..Default::default()
            };
            for h in [0.05, 0.09, 0.2] {
                let got = density_sums::<WendlandC4>(&near, h);
                assert_eq!(got, lane_by_lane(&r2s, &ws, h), "k {k} h {h}");
                assert!(k < 5 || got.s0 > 0.0 && WendlandC4::f(1.0) == 0.0);
            }
        }
    }
}
