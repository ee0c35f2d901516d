//! The octree laid out for the group walk: its nodes in the order the walk
//! meets them, each with the position after its subtree (a threaded tree,
//! as in GADGET-2's walk: Springel 2005, MNRAS 364, 1105, §3.1).
//!
//! The group walk ([`super::group_walk`]) visits the nodes depth first,
//! each node's children from the last octant to the first, and passes over
//! the subtree of every node it accepts or finds empty. Laid out in that
//! order, an opened node's first child is the next entry and an accepted
//! node's subtree ends at its `skip`, so the walk moves forward through one
//! array with no stack, and reads only what the opening test needs: a
//! [`WalkNode`] holds 88 bytes of a [`Node`]'s 160, and the quadrupoles, read
//! only for accepted nodes, sit in an array of their own. The nodes met,
//! and so the interaction lists, are those of the walk down the tree by
//! its child indices, in the same order.

use super::multipole::Quadrupole;
use super::node::{cube_from_fields, Node};
use crate::math::Vec3;

/// One node in walk order: the fields of its [`Node`] that the walk reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WalkNode {
    pub centre: Vec3,
    pub half: f64,
    pub com: Vec3,
    pub mass: f64,
    pub eps_max: f64,
    /// The walk position after this node's subtree.
    pub skip: u32,
    /// First particle (tree order).
    pub start: u32,
    /// One past the last particle (tree order).
    pub end: u32,
    /// True for a leaf (no children).
    pub leaf: bool,
}

cube_from_fields!(WalkNode);

/// The nodes in walk order, with their quadrupoles beside them.
#[derive(Debug, Clone, Default)]
pub(super) struct Threaded {
    pub nodes: Vec<WalkNode>,
    pub quad: Vec<Quadrupole>,
}

impl Threaded {
    /// The layout of the tree whose root is `nodes[0]` (none for an empty
    /// tree): depth first, children from the last octant to the first,
    /// which is the order in which a walk that pushes the children onto a
    /// stack in octant order pops them.
    pub fn of(nodes: &[Node]) -> Threaded {
        let mut order = Vec::with_capacity(nodes.len());
        let mut stack = Vec::new();
        if !nodes.is_empty() {
            stack.push(0usize);
        }
        while let Some(id) = stack.pop() {
            order.push(id);
            stack.extend(nodes[id].children());
        }
        // A node's descendants follow it, so sizes add up from the back.
        let mut size = vec![1u32; nodes.len()];
        for &id in order.iter().rev() {
            size[id] += nodes[id].children().map(|c| size[c]).sum::<u32>();
        }
        let walk = order
            .iter()
            .enumerate()
            .map(|(at, &id)| {
                let n = &nodes[id];
                WalkNode {
                    centre: n.centre,
                    half: n.half,
                    com: n.com,
                    mass: n.mass,
                    eps_max: n.eps_max,
                    skip: at as u32 + size[id],
                    start: n.start,
                    end: n.end,
                    leaf: n.is_leaf(),
                }
            })
            .collect();
        let quad = order.iter().map(|&id| nodes[id].quad).collect();
        Threaded { nodes: walk, quad }
    }
}
