//! A binary tree of bounding boxes over the particle groups, in index
//! order: node k covers a contiguous run of groups (the halves of its
//! parent's run), so its box is compact (the groups are consecutive in
//! Hilbert key) and a depth-first descent, left before right, meets the
//! groups in ascending index order. The neighbour tree's radius query and
//! the scatter tree's pair candidates both descend it.

use crate::math::Vec3;
use crate::space::{Boundary, Group};

/// A node over a run of groups: their bounding box; a leaf holds the one
/// group `first`.
#[derive(Debug, Clone, Copy)]
pub struct BoxNode {
    /// Lower corner of the box.
    pub lo: Vec3,
    /// Upper corner.
    pub hi: Vec3,
    /// Centre of the box, ½ (lo + hi), and its half-widths, ½ (hi − lo):
    /// kept, as every visit of a descent reads them.
    centre: Vec3,
    half: Vec3,
    /// The first group of the run (the leaf's group).
    pub first: u32,
    /// Children, or `u32::MAX` for a leaf.
    pub left: u32,
    /// Second child.
    pub right: u32,
}

impl BoxNode {
    /// Whether the node is a leaf (one group).
    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.left == u32::MAX
    }

    /// Centre and half-widths of the box.
    #[inline(always)]
    pub fn centre_half(&self) -> (Vec3, Vec3) {
        (self.centre, self.half)
    }
}

/// Squared distance between boxes (centre c, half-widths w), minimum image.
#[inline(always)]
pub fn box_gap2<B: Boundary>(bnd: &B, ca: Vec3, wa: Vec3, cb: Vec3, wb: Vec3) -> f64 {
    let mut d2 = 0.0;
    for d in 0..3 {
        let gap = (bnd.separation(cb[d] - ca[d], d).abs() - wa[d] - wb[d]).max(0.0);
        d2 += gap * gap;
    }
    d2
}

/// The nodes over `groups` (depth first: every child after its parent;
/// the root, when there is a group, is node 0). A leaf's box is its
/// group's, centre ± half-widths; a parent's the union of its children's.
pub fn build_boxes(groups: &[Group]) -> Vec<BoxNode> {
    let mut nodes = Vec::with_capacity(2 * groups.len());
    if !groups.is_empty() {
        node(groups, &mut nodes, 0, groups.len());
    }
    nodes
}

/// Adds the node over groups `first..end` and returns its index.
fn node(groups: &[Group], nodes: &mut Vec<BoxNode>, first: usize, end: usize) -> u32 {
    let me = nodes.len();
    nodes.push(BoxNode {
        lo: [0.0; 3],
        hi: [0.0; 3],
        centre: [0.0; 3],
        half: [0.0; 3],
        first: first as u32,
        left: u32::MAX,
        right: u32::MAX,
    });
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    if end - first == 1 {
        let g = &groups[first];
        for d in 0..3 {
            lo[d] = g.centre[d] - g.half[d];
            hi[d] = g.centre[d] + g.half[d];
        }
    } else {
        let mid = first + (end - first) / 2;
        let (l, r) = (
            node(groups, nodes, first, mid),
            node(groups, nodes, mid, end),
        );
        for c in [l, r] {
            let n = nodes[c as usize];
            for d in 0..3 {
                lo[d] = lo[d].min(n.lo[d]);
                hi[d] = hi[d].max(n.hi[d]);
            }
        }
        nodes[me].left = l;
        nodes[me].right = r;
    }
    let n = &mut nodes[me];
    (n.lo, n.hi) = (lo, hi);
    n.centre = [0, 1, 2].map(|d| 0.5 * (lo[d] + hi[d]));
    n.half = [0, 1, 2].map(|d| 0.5 * (hi[d] - lo[d]));
    me as u32
}
