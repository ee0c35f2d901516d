//! The locally essential tree (docs/design.md §4; Salmon 1991, Dubinski 1996;
//! Warren & Salmon 1993): what one rank's tree must send another so that
//! the other can walk it as if the whole tree were local.
//!
//! Each rank describes its targets by a few hundred boxes, the particle
//! bounding boxes of a cut through its own tree (nodes of at most
//! 1/[`BOXES_PER_RANK`] of its targets), each with the largest softening
//! and, for the relative criterion, the smallest |a_old| of its targets.
//! The targets are the rank's active particles (with individual time
//! steps only those on the current sub-step; otherwise all of them): the
//! cut counts, and the boxes cover, active particles only, while the tree
//! and what it exports hold every particle.
//! The exporter walks its tree against those boxes: a node that every box
//! still looking at it would accept is sent as its moments alone (a leaf
//! without particles); a node some box must open is sent with its
//! children; an opened leaf is sent with its particles. "Would accept" is
//! the walk's own test made conservative over the box: the closest point
//! of the box to the centre of mass for the criterion (any target is at
//! least that far), the box meeting the node's enlarged cube for the
//! "target inside" test, and the box's distance to the cube against the
//! largest softening of the pair. So every target of the box, walking the
//! imported tree with its own test, finds what it would have found in the
//! exporter's tree: the same accepted nodes and the same particles.
//!
//! Cutting the targets into many boxes keeps the export small when one
//! rank's particles are spread out (an outlier far from the cloud gets a
//! box of its own, from which nearly everything is far).

use super::group_walk::GROUP_SIZE;
use super::octree::{Node, Octree, NO_CHILD};
use super::target_box::{cut_boxes, TargetBox};
use super::walk::Opening;
use crate::math::Vec3;

/// A rank's targets are described by about this many boxes.
pub const BOXES_PER_RANK: usize = 256;

/// Words of one node and of one particle on the wire.
const NODE_WORDS: usize = 25;
const PARTICLE_WORDS: usize = 5;

/// The boxes of this rank's targets: the particle bounding boxes of the
/// nodes where a walk down `tree` first meets at most 1/[`BOXES_PER_RANK`]
/// of the active particles, and at least a walk group's worth
/// ([`GROUP_SIZE`]), or a leaf. Every walk group then lies inside one box,
/// and accepts whatever its box accepts. `a_old` and `active` are indexed
/// like the arrays the tree was built from; `active` (`None`: every
/// particle) marks the targets, and a box covers its node's active
/// particles only, so a rank without active particles has no boxes.
pub fn target_boxes(
    tree: &Octree,
    a_old: Option<&[f64]>,
    active: Option<&[bool]>,
) -> Vec<TargetBox> {
    let targets = active.map_or(tree.len(), |a| a.iter().filter(|&&x| x).count());
    let small = (targets / BOXES_PER_RANK).max(GROUP_SIZE) as u32;
    cut_boxes(tree, a_old, active, small)
        .groups
        .into_iter()
        .map(|(b, _)| b)
        .collect()
}

/// The part of `tree` that the targets in `boxes` need, as words for
/// [`import`].
pub fn export(tree: &Octree, boxes: &[TargetBox], opening: Opening, g_const: f64) -> Vec<u64> {
    let mut out = Exported::default();
    if !tree.nodes().is_empty() && !boxes.is_empty() {
        let all: Vec<u32> = (0..boxes.len() as u32).collect();
        out.visit(tree, 0, &all, boxes, opening, g_const);
    }
    out.into_words()
}

/// The nodes and particles being exported.
#[derive(Default)]
struct Exported {
    nodes: Vec<Node>,
    pos: Vec<Vec3>,
    mass: Vec<f64>,
    eps: Vec<f64>,
}

impl Exported {
    /// Exports node `id`, opened for the boxes `active` may need it
    /// opened; returns its index in the export.
    fn visit(
        &mut self,
        tree: &Octree,
        id: usize,
        active: &[u32],
        boxes: &[TargetBox],
        opening: Opening,
        g_const: f64,
    ) -> u32 {
        let node = &tree.nodes()[id];
        let me = self.nodes.len();
        let start = self.pos.len() as u32;
        self.nodes.push(Node {
            start,
            end: start,
            children: [NO_CHILD; 8],
            ..node.clone()
        });
        if node.mass == 0.0 {
            return me as u32;
        }
        let opening_boxes: Vec<u32> = active
            .iter()
            .copied()
            .filter(|&b| boxes[b as usize].may_open(node, opening, g_const))
            .collect();
        if opening_boxes.is_empty() {
            return me as u32;
        }
        if node.is_leaf() {
            let (s, e) = (node.start as usize, node.end as usize);
            self.pos.extend_from_slice(&tree.positions()[s..e]);
            self.mass.extend_from_slice(&tree.masses()[s..e]);
            self.eps.extend_from_slice(&tree.softenings()[s..e]);
            self.nodes[me].end = self.pos.len() as u32;
            return me as u32;
        }
        for (slot, &child) in node.children.iter().enumerate() {
            if child != NO_CHILD {
                let c = self.visit(
                    tree,
                    child as usize,
                    &opening_boxes,
                    boxes,
                    opening,
                    g_const,
                );
                self.nodes[me].children[slot] = c;
            }
        }
        me as u32
    }

    fn into_words(self) -> Vec<u64> {
        let b = f64::to_bits;
        let mut w =
            Vec::with_capacity(2 + self.nodes.len() * NODE_WORDS + self.pos.len() * PARTICLE_WORDS);
        w.push(self.nodes.len() as u64);
        w.push(self.pos.len() as u64);
        for n in &self.nodes {
            w.extend(n.centre.iter().map(|&x| b(x)));
            w.push(b(n.half));
            w.push(b(n.mass));
            w.extend(n.com.iter().map(|&x| b(x)));
            w.extend(n.quad.iter().map(|&x| b(x)));
            w.push(b(n.eps_max));
            w.push(n.start as u64);
            w.push(n.end as u64);
            w.extend(n.children.iter().map(|&c| c as u64));
        }
        for j in 0..self.pos.len() {
            w.extend(self.pos[j].iter().map(|&x| b(x)));
            w.push(b(self.mass[j]));
            w.push(b(self.eps[j]));
        }
        w
    }
}

/// The tree another rank exported (empty words: an empty tree).
pub fn import(words: &[u64]) -> Octree {
    if words.is_empty() {
        return Octree::default();
    }
    let f = f64::from_bits;
    let (n_nodes, n_parts) = (words[0] as usize, words[1] as usize);
    let body = &words[2..];
    let (node_words, part_words) = body.split_at(n_nodes * NODE_WORDS);
    assert_eq!(
        part_words.len(),
        n_parts * PARTICLE_WORDS,
        "essential tree: truncated message"
    );
    let nodes = node_words
        .chunks_exact(NODE_WORDS)
        .map(|c| {
            let mut children = [NO_CHILD; 8];
            for (k, ch) in children.iter_mut().enumerate() {
                *ch = c[17 + k] as u32;
            }
            Node {
                centre: [f(c[0]), f(c[1]), f(c[2])],
                half: f(c[3]),
                mass: f(c[4]),
                com: [f(c[5]), f(c[6]), f(c[7])],
                quad: [f(c[8]), f(c[9]), f(c[10]), f(c[11]), f(c[12]), f(c[13])],
                eps_max: f(c[14]),
                start: c[15] as u32,
                end: c[16] as u32,
                children,
            }
        })
        .collect();
    let mut pos = Vec::with_capacity(n_parts);
    let mut mass = Vec::with_capacity(n_parts);
    let mut eps = Vec::with_capacity(n_parts);
    for c in part_words.chunks_exact(PARTICLE_WORDS) {
        pos.push([f(c[0]), f(c[1]), f(c[2])]);
        mass.push(f(c[3]));
        eps.push(f(c[4]));
    }
    Octree::from_parts(nodes, pos, mass, eps)
}
