//! The neighbour tree: a binary tree of boxes over the compact particle
//! groups (octree leaves in key order, [`super::group_boxes`]), each group
//! knowing its index range and bounding box.
//!
//! A query for all particles within `radius` of a point descends the tree,
//! left before right, past every node whose box lies farther than `radius`,
//! so the groups it reaches come in ascending index order with no sort;
//! each such group whose own box reaches the sphere is taken whole when it
//! lies inside and filtered particle by particle otherwise. A query costs a
//! few dozen nodes instead of thousands of particles, and the particles
//! come out as contiguous index ranges, in index order. The particle arrays
//! are kept in (Hilbert key, ID) order, a total order that does not depend
//! on the tree, the threads or the ranks, so sums over candidates in that
//! order are reproducible bit for bit.
//!
//! (Until stop 32, issue 20, the groups were found by a kiddo k-d tree
//! over their centres, in classes of extent, and then sorted; the groups a
//! query keeps are the same, as the group test below is unchanged and the
//! descent only skips boxes that hold no group it could keep.)

use super::group_boxes::{box_gap2, build_boxes, BoxNode};
use crate::math::Vec3;
use crate::space::Group;
use crate::space::{Boundary, Open, Periodic, SimBox};

/// Groups and the tree of boxes over them.
pub struct NeighbourTree {
    nodes: Vec<BoxNode>,
    groups: Vec<Group>,
    n_particles: usize,
    box_size: Option<Vec3>,
    /// Added to each node's half-widths when a query tests it: far above
    /// the rounding of the box arithmetic (1e-12 of the coordinates'
    /// scale, or of the query centre's when that is larger), so that a
    /// node is never skipped for a group its own test would keep.
    pad: f64,
}

/// Depth of the descent's stack: the tree halves its runs, so its depth is
/// at most 33 for u32 group indices.
const STACK: usize = 64;

impl NeighbourTree {
    /// Builds the tree over `groups`, which partition the particles. In a
    /// periodic box, positions lie in `[0, L)`.
    pub fn build(groups: &[Group], sim_box: &SimBox) -> NeighbourTree {
        let mut scale = match sim_box.periodic {
            true => sim_box.size.iter().copied().fold(0.0, f64::max),
            false => 0.0f64,
        };
        for g in groups {
            for d in 0..3 {
                scale = scale.max(g.centre[d].abs() + g.half[d]);
            }
        }
        NeighbourTree {
            nodes: build_boxes(groups),
            groups: groups.to_vec(),
            n_particles: groups.last().map_or(0, |g| g.end),
            box_size: sim_box.periodic.then_some(sim_box.size),
            pad: 1e-12 * scale,
        }
    }

    /// Number of particles covered.
    pub fn len(&self) -> usize {
        self.n_particles
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.n_particles == 0
    }

    /// Appends to `out`, in ascending index order, every particle within
    /// `radius` of `centre`, each once. In a periodic box the distance is
    /// the minimum image's, for any radius: past half an edge, a particle is
    /// not met again through a second image (the loops measure pairs by
    /// minimum image too, with H below half the smallest edge). Before,
    /// such a radius returned every particle: in a slab whose thin edge is
    /// about 2H every group query asked for more than half of it, and the
    /// density and gradient passes scanned all N particles per group.
    pub fn within(&self, centre: Vec3, radius: f64, pos: &[Vec3], out: &mut Vec<u32>) {
        self.within_segments(centre, radius, pos, out, &mut Vec::new());
    }

    /// [`within`](Self::within), also recording for each source group the
    /// run of `out` it filled and that group's bounding box, so that loops
    /// over the result can skip whole runs out of their reach.
    pub fn within_segments(
        &self,
        centre: Vec3,
        radius: f64,
        pos: &[Vec3],
        out: &mut Vec<u32>,
        segments: &mut Vec<Segment>,
    ) {
        match self.box_size {
            Some(size) => self.collect(&Periodic { size }, centre, radius, pos, out, segments),
            None => self.collect(&Open, centre, radius, pos, out, segments),
        }
    }

    /// The exact filter over every group (what a periodic query did before
    /// it trusted minimum images): the tests' reference.
    #[cfg(test)]
    pub(super) fn scan_every_group(
        &self,
        c: Vec3,
        r: f64,
        pos: &[Vec3],
    ) -> (Vec<u32>, Vec<Segment>) {
        let bnd = Periodic {
            size: self.box_size.expect("a periodic tree"),
        };
        let (mut out, mut segments) = (Vec::new(), Vec::new());
        let all = 0..self.groups.len();
        self.filter(&bnd, c, r, all, pos, &mut out, &mut segments);
        (out, segments)
    }

    #[allow(clippy::too_many_arguments)]
    fn collect<B: Boundary>(
        &self,
        bnd: &B,
        centre: Vec3,
        radius: f64,
        pos: &[Vec3],
        out: &mut Vec<u32>,
        segments: &mut Vec<Segment>,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let r2 = radius * radius;
        // A centre far outside the groups rounds its separations at its own
        // scale: the pad covers that too.
        let pad = centre.iter().fold(self.pad, |p, &c| p.max(1e-12 * c.abs()));
        // Depth first, left before right: the groups in ascending order.
        let mut stack = [0u32; STACK];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let n = &self.nodes[stack[depth] as usize];
            // The box's distance from the centre, taken as a box of
            // half-width `pad`, by minimum image (a node wider than half an
            // edge comes out at 0: it is opened).
            let (c, w) = n.centre_half();
            if box_gap2(bnd, centre, [pad; 3], c, w) > r2 {
                continue;
            }
            if n.is_leaf() {
                self.take_group(bnd, centre, r2, n.first as usize, pos, out, segments);
                continue;
            }
            stack[depth] = n.right;
            stack[depth + 1] = n.left;
            depth += 2;
        }
    }

    /// Particles of the given groups (ascending) within `radius`.
    #[cfg(test)]
    #[allow(clippy::too_many_arguments)]
    fn filter<B: Boundary>(
        &self,
        bnd: &B,
        centre: Vec3,
        radius: f64,
        groups: impl Iterator<Item = usize>,
        pos: &[Vec3],
        out: &mut Vec<u32>,
        segments: &mut Vec<Segment>,
    ) {
        for gi in groups {
            self.take_group(bnd, centre, radius * radius, gi, pos, out, segments);
        }
    }

    /// The particles of group `gi` within √`r2` of `centre`, appended in
    /// index order with their segment: none when the group's box lies
    /// beyond, all when it lies inside, the others by a branch-free
    /// compress (store, then advance by the comparison).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn take_group<B: Boundary>(
        &self,
        bnd: &B,
        centre: Vec3,
        r2: f64,
        gi: usize,
        pos: &[Vec3],
        out: &mut Vec<u32>,
        segments: &mut Vec<Segment>,
    ) {
        let g = &self.groups[gi];
        // Nearest and farthest points of the group's box from the centre.
        let (mut near2, mut far2) = (0.0, 0.0);
        for d in 0..3 {
            let off = bnd.separation(g.centre[d] - centre[d], d).abs();
            let near = (off - g.half[d]).max(0.0);
            let far = off + g.half[d];
            near2 += near * near;
            far2 += far * far;
        }
        if near2 > r2 {
            return;
        }
        let start = out.len() as u32;
        if far2 < r2 * (1.0 - 1e-12) {
            out.extend(g.start as u32..g.end as u32);
            segments.push(Segment::of(g, start, out.len() as u32));
            return;
        }
        let base = out.len();
        out.resize(base + g.end - g.start, 0);
        let slots = &mut out[base..];
        let mut k = 0;
        for (i, p) in pos[g.range()].iter().enumerate() {
            let dx = bnd.separation(p[0] - centre[0], 0);
            let dy = bnd.separation(p[1] - centre[1], 1);
            let dz = bnd.separation(p[2] - centre[2], 2);
            slots[k] = (g.start + i) as u32;
            k += (dx * dx + dy * dy + dz * dz <= r2) as usize;
        }
        out.truncate(base + k);
        if k > 0 {
            segments.push(Segment::of(g, start, out.len() as u32));
        }
    }
}

/// A run of consecutive candidates that came from one source group, with
/// that group's bounding box (which holds every candidate of the run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First candidate of the run.
    pub start: u32,
    /// One past the last.
    pub end: u32,
    /// Centre of the source group's box.
    pub centre: Vec3,
    /// Its half-widths.
    pub half: Vec3,
}

impl Segment {
    fn of(g: &Group, start: u32, end: u32) -> Segment {
        Segment {
            start,
            end,
            centre: g.centre,
            half: g.half,
        }
    }

    /// Squared distance from `x` to the nearest point of the box.
    #[inline(always)]
    pub fn near2<B: Boundary>(&self, bnd: &B, x: Vec3) -> f64 {
        let mut s = 0.0;
        for d in 0..3 {
            let off = bnd.separation(self.centre[d] - x[d], d).abs();
            let near = (off - self.half[d]).max(0.0);
            s += near * near;
        }
        s
    }
}
