//! The neighbour tree: a kiddo k-d tree over the centres of the compact
//! particle groups (octree leaves in key order), each group knowing its
//! index range and extent.
//!
//! A query for all particles within `radius` of a point asks kiddo for the
//! groups whose bounding sphere can reach it, then filters their particles
//! by distance. The groups are held in classes of similar extent, one k-d
//! tree each, and a class is asked with `radius` + its own largest extent:
//! in a clustered set (a collapse's core inside its diffuse envelope) the
//! few wide groups would otherwise widen every query to their size. The
//! trees are small (N / group size points), a query costs a
//! few dozen tree results instead of thousands, and the particles come out
//! as contiguous index ranges, in index order. The particle arrays are kept
//! in (Hilbert key, ID) order, a total order that does not depend on the
//! tree, the threads or the ranks, so sums over candidates in that order
//! are reproducible bit for bit.

use crate::math::Vec3;
use crate::space::Group;
use crate::space::{Boundary, Open, Periodic, SimBox};
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Groups and, per class of extent, a k-d tree over their centres.
pub struct NeighbourTree {
    classes: Vec<Class>,
    groups: Vec<Group>,
    n_particles: usize,
    box_size: Option<Vec3>,
}

/// The groups of one class of extent: a k-d tree over their centres, their
/// indices, and the largest extent among them.
struct Class {
    tree: ImmutableKdTree<f64, 3>,
    index: Vec<u32>,
    max_extent: f64,
}

/// Classes of extent span a factor 2^this each (a class's query adds at
/// most 4 times the extent its narrowest group needs) ...
const CLASS_FACTOR_LOG2: f64 = 2.0;
/// ... and there are at most this many (the narrowest class takes the rest).
const MAX_CLASSES: i64 = 6;

impl NeighbourTree {
    /// Builds the tree over `groups`, which partition the particles. In a
    /// periodic box, positions lie in `[0, L)`.
    pub fn build(groups: &[Group], sim_box: &SimBox) -> NeighbourTree {
        let max_extent = groups.iter().map(|g| g.extent).fold(0.0, f64::max);
        // Class k holds the groups within 4^k to 4^(k+1) below the widest
        // (class 0 the widest); the last class also takes every narrower one.
        let class_of = |e: f64| -> usize {
            let k = ((max_extent / e).log2() / CLASS_FACTOR_LOG2).floor();
            match k.is_finite() {
                true => (k as i64).clamp(0, MAX_CLASSES - 1) as usize,
                false => (MAX_CLASSES - 1) as usize,
            }
        };
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); MAX_CLASSES as usize];
        for (i, g) in groups.iter().enumerate() {
            members[class_of(g.extent)].push(i as u32);
        }
        let classes = members
            .into_iter()
            .filter(|m| !m.is_empty())
            .map(|index| {
                let centres: Vec<Vec3> = index.iter().map(|&i| groups[i as usize].centre).collect();
                Class {
                    tree: ImmutableKdTree::new_from_slice(&centres).expect("k-d tree construction"),
                    max_extent: index
                        .iter()
                        .map(|&i| groups[i as usize].extent)
                        .fold(0.0, f64::max),
                    index,
                }
            })
            .collect();
        NeighbourTree {
            classes,
            groups: groups.to_vec(),
            n_particles: groups.last().map_or(0, |g| g.end),
            box_size: sim_box.periodic.then_some(sim_box.size),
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
    /// it trusted the k-d tree's minimum images): the tests' reference.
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
        // kiddo's periodic query measures each centre by its minimum image
        // (one traversal, each item at most once), a metric on the torus:
        // a member within `radius` of `centre` puts its group's centre within
        // `radius` + extent by the triangle inequality, even where that reach
        // passes half an edge. The filter below is exact, so the candidates
        // are those of a scan over every group.
        let mut hits: Vec<u32> = Vec::new();
        for class in &self.classes {
            let reach = radius + class.max_extent;
            let query = class.tree.query(&centre);
            let found = match self.box_size {
                Some(size) => query
                    .periodic_boundary_condition(&size)
                    .within::<SquaredEuclidean<f64>>(reach * reach)
                    .unsorted()
                    .execute(),
                None => query
                    .within::<SquaredEuclidean<f64>>(reach * reach)
                    .unsorted()
                    .execute(),
            };
            hits.extend(found.into_iter().map(|r| class.index[r.item as usize]));
        }
        hits.sort_unstable();
        let hits = hits.into_iter().map(|g| g as usize);
        self.filter(bnd, centre, radius, hits, pos, out, segments)
    }

    /// Particles of the given groups (ascending) within `radius`. A group
    /// wholly inside the sphere is taken as it is; the others are filtered
    /// with a branch-free compress (store, then advance by the comparison).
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
        let r2 = radius * radius;
        for gi in groups {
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
                continue;
            }
            let start = out.len() as u32;
            if far2 < r2 * (1.0 - 1e-12) {
                out.extend(g.start as u32..g.end as u32);
                segments.push(Segment::of(g, start, out.len() as u32));
                continue;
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
