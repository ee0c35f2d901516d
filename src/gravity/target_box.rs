//! The boxes that describe a set of gravity targets (docs/design.md §4):
//! a cut through a tree over its active particles, each cut node's
//! particle bounding box with its largest softening and smallest |a_old|,
//! and the walk's opening test made conservative over such a box (Barnes
//! 1990, ApJ 362, 581). The locally essential tree ([`super::essential`])
//! sends other ranks these boxes; the grouped walk ([`super::group_walk`])
//! walks once per box.

use super::node::Cube;
use super::octree::Octree;
use super::walk::{Opening, BOX_ENLARGEMENT, FALLBACK_THETA};
use crate::math::Vec3;
use std::ops::Range;

/// A box of targets as seen by another rank.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetBox {
    /// Lowest corner of the targets' bounding box.
    pub lo: Vec3,
    /// Highest corner.
    pub hi: Vec3,
    /// Largest softening length of the targets.
    pub eps_max: f64,
    /// Smallest |a_old| of the targets (relative criterion); `None` on the
    /// first step.
    pub a_min: Option<f64>,
}

/// Words of one box on the wire.
const BOX_WORDS: usize = 9;

impl TargetBox {
    fn push_words(&self, out: &mut Vec<u64>) {
        let b = f64::to_bits;
        out.extend(self.lo.iter().chain(&self.hi).map(|&x| b(x)));
        out.push(b(self.eps_max));
        out.push(b(self.a_min.unwrap_or(-1.0)));
        out.push(self.a_min.is_some() as u64);
    }

    /// Boxes from their words.
    pub fn from_words(w: &[u64]) -> Vec<TargetBox> {
        let f = f64::from_bits;
        w.chunks_exact(BOX_WORDS)
            .map(|c| TargetBox {
                lo: [f(c[0]), f(c[1]), f(c[2])],
                hi: [f(c[3]), f(c[4]), f(c[5])],
                eps_max: f(c[6]),
                a_min: (c[8] == 1).then(|| f(c[7])),
            })
            .collect()
    }

    /// The boxes as words.
    pub fn to_words(boxes: &[TargetBox]) -> Vec<u64> {
        let mut out = Vec::with_capacity(boxes.len() * BOX_WORDS);
        for b in boxes {
            b.push_words(&mut out);
        }
        out
    }

    /// Squared distance from the point x to the box.
    fn distance2_to_point(&self, x: Vec3) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let d = (self.lo[k] - x[k]).max(x[k] - self.hi[k]).max(0.0);
            d2 += d * d;
        }
        d2
    }

    /// Squared distance between the box and the cube (centre, half).
    fn distance2_to_cube(&self, centre: Vec3, half: f64) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let d = (self.lo[k] - (centre[k] + half))
                .max((centre[k] - half) - self.hi[k])
                .max(0.0);
            d2 += d * d;
        }
        d2
    }

    /// True when some target in the box might open `node` in its walk
    /// ([`super::walk`]'s three tests, made conservative over the box).
    #[inline(always)]
    pub(super) fn may_open<C: Cube>(&self, node: &C, opening: Opening, g_const: f64) -> bool {
        let (centre, half) = (node.centre(), node.half());
        if self.distance2_to_cube(centre, BOX_ENLARGEMENT * half) == 0.0 {
            return true;
        }
        let reach = self.eps_max.max(node.eps_max());
        if self.distance2_to_cube(centre, half) < reach * reach {
            return true;
        }
        let r2 = self.distance2_to_point(node.com());
        let l2 = 4.0 * half * half;
        match (opening, self.a_min) {
            (Opening::Geometric { theta }, _) => l2 > theta * theta * r2,
            (Opening::Relative { tolerance }, Some(a)) => {
                node.mass() * l2 > tolerance * a / g_const * r2 * r2
            }
            (Opening::Relative { .. }, None) => l2 > FALLBACK_THETA * FALLBACK_THETA * r2,
        }
    }
}

/// A cut through a tree over its active particles ([`cut_boxes`]).
pub(super) struct Cut {
    /// Each cut node's box with the range of [`Cut::members`] it holds.
    pub groups: Vec<(TargetBox, Range<usize>)>,
    /// The tree-order indices of the active particles, in tree order.
    pub members: Vec<u32>,
}

/// The bounding boxes of the active particles (`None`: every particle) of
/// the nodes where a walk down `tree` first meets at most `small` active
/// particles, or a leaf; nodes without active particles are dropped. A
/// node's active count is O(1) from a prefix sum of the flags in tree
/// order, and a box is made from its active members alone, so past the
/// O(N) prefix sum the cut costs in proportion to the active particles.
/// `a_old` and `active` are indexed like the arrays the tree was built
/// from.
pub(super) fn cut_boxes(
    tree: &Octree,
    a_old: Option<&[f64]>,
    active: Option<&[bool]>,
    small: u32,
) -> Cut {
    let (pos, eps, index) = (tree.positions(), tree.softenings(), tree.original_indices());
    if let Some(a) = active {
        assert_eq!(
            a.len(),
            tree.len(),
            "cut_boxes: one active flag per particle"
        );
    }
    // before[j]: active particles before tree-order position j, so node
    // n holds members[before[n.start]..before[n.end]].
    let mut before = Vec::with_capacity(tree.len() + 1);
    let mut members = Vec::with_capacity(active.map_or(tree.len(), |_| 0));
    before.push(0u32);
    for (j, &i) in index.iter().enumerate() {
        if active.is_none_or(|a| a[i]) {
            members.push(j as u32);
        }
        before.push(members.len() as u32);
    }
    let nodes = tree.nodes();
    let mut groups = Vec::new();
    let mut stack = match nodes.is_empty() {
        true => Vec::new(),
        false => vec![0usize],
    };
    while let Some(id) = stack.pop() {
        let node = &nodes[id];
        let range = before[node.start as usize] as usize..before[node.end as usize] as usize;
        if range.is_empty() {
            continue;
        }
        if range.len() > small as usize && !node.is_leaf() {
            stack.extend(node.children());
            continue;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let (mut eps_max, mut a_min) = (0.0f64, f64::INFINITY);
        for &j in &members[range.clone()] {
            let j = j as usize;
            for k in 0..3 {
                lo[k] = lo[k].min(pos[j][k]);
                hi[k] = hi[k].max(pos[j][k]);
            }
            eps_max = eps_max.max(eps[j]);
            if let Some(a) = a_old {
                a_min = a_min.min(a[index[j]]);
            }
        }
        let b = TargetBox {
            lo,
            hi,
            eps_max,
            a_min: a_old.map(|_| a_min),
        };
        groups.push((b, range));
    }
    Cut { groups, members }
}
