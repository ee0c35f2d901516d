//! An octree over particles for the gravity walk (Barnes & Hut 1986;
//! multipoles after Hernquist 1987 and Springel 2005).
//!
//! Built by recursive subdivision of the bounding cube into octants until a
//! node holds at most `leaf_size` particles. The particles are stored in tree
//! order, so every node owns a contiguous range `start..end` of them; their
//! original indices are kept for self-exclusion and for mapping results back.
//! Each node carries its geometric box (centre, half-width), mass, centre of
//! mass, traceless quadrupole ([`super::multipole`]) and the largest
//! softening length of its particles.
//!
//! The moments of every node are summed from its particles directly (no
//! parallel-axis shifts): O(N × depth), exact to rounding.

use super::multipole::moments;
pub use super::node::Node;
pub(super) use super::node::NO_CHILD;
use super::threaded::Threaded;
use crate::math::Vec3;

/// Default leaf size: at most this many particles in a leaf.
pub const DEFAULT_LEAF_SIZE: usize = 8;

/// Depth beyond which a node is a leaf whatever its count (coincident
/// particles would otherwise subdivide forever).
const MAX_DEPTH: usize = 48;

/// The original index of an imported particle: matches no target.
pub const FOREIGN: usize = usize::MAX - 1;

/// An octree with its particles in tree order.
#[derive(Debug, Clone, Default)]
pub struct Octree {
    nodes: Vec<Node>,
    pos: Vec<Vec3>,
    mass: Vec<f64>,
    eps: Vec<f64>,
    index: Vec<usize>,
    /// The nodes in the group walk's order ([`super::threaded`]).
    threaded: Threaded,
}

impl Octree {
    /// Builds a tree with leaves of at most [`DEFAULT_LEAF_SIZE`] particles.
    pub fn build(pos: &[Vec3], mass: &[f64], eps: &[f64]) -> Octree {
        Self::build_with_leaf_size(pos, mass, eps, DEFAULT_LEAF_SIZE)
    }

    /// Builds a tree with leaves of at most `leaf_size` (≥ 1) particles.
    pub fn build_with_leaf_size(
        pos: &[Vec3],
        mass: &[f64],
        eps: &[f64],
        leaf_size: usize,
    ) -> Octree {
        assert_eq!(pos.len(), mass.len(), "Octree: pos and mass lengths differ");
        assert_eq!(pos.len(), eps.len(), "Octree: pos and eps lengths differ");
        assert!(
            u32::try_from(pos.len()).is_ok(),
            "Octree: more than 2³² particles"
        );
        let leaf_size = leaf_size.max(1);
        let mut tree = Octree::default();
        if pos.is_empty() {
            return tree;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for x in pos {
            for k in 0..3 {
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
        let centre = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        // Slightly larger than the bounding box so no particle sits on a face.
        let half = (0.5 * extent * (1.0 + 1e-12)).max(f64::MIN_POSITIVE);
        let mut order: Vec<usize> = (0..pos.len()).collect();
        let mut scratch = vec![0usize; pos.len()];
        let mut builder = Builder {
            pos,
            leaf_size,
            order: &mut order,
            scratch: &mut scratch,
            nodes: Vec::new(),
        };
        builder.subdivide(centre, half, 0, pos.len(), 0);
        let nodes = builder.nodes;
        tree.pos = order.iter().map(|&i| pos[i]).collect();
        tree.mass = order.iter().map(|&i| mass[i]).collect();
        tree.eps = order.iter().map(|&i| eps[i]).collect();
        tree.index = order;
        tree.nodes = nodes;
        for node in &mut tree.nodes {
            let (s, e) = (node.start as usize, node.end as usize);
            let (m, com, quad) = moments(&tree.pos[s..e], &tree.mass[s..e], node.centre);
            node.mass = m;
            node.com = com;
            node.quad = quad;
            node.eps_max = tree.eps[s..e].iter().copied().fold(0.0, f64::max);
        }
        tree.threaded = Threaded::of(&tree.nodes);
        tree
    }

    /// A tree from nodes and tree-order particles made elsewhere (an
    /// imported locally essential tree): every particle is foreign, so
    /// none is left out of a target's sum. A leaf may hold no particles
    /// and stand for its moments alone (a node the exporting rank found
    /// acceptable for every target of this rank).
    pub(super) fn from_parts(
        nodes: Vec<Node>,
        pos: Vec<Vec3>,
        mass: Vec<f64>,
        eps: Vec<f64>,
    ) -> Octree {
        let index = vec![FOREIGN; pos.len()];
        Octree {
            threaded: Threaded::of(&nodes),
            nodes,
            pos,
            mass,
            eps,
            index,
        }
    }

    /// The same tree with every particle foreign (as if imported), for
    /// tests that compare a tree with its export.
    #[cfg(test)]
    pub(super) fn as_foreign(&self) -> Octree {
        Octree {
            index: vec![FOREIGN; self.pos.len()],
            ..self.clone()
        }
    }

    /// The nodes; the root is node 0 (absent for an empty tree).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The nodes in the group walk's order.
    pub(super) fn threaded(&self) -> &Threaded {
        &self.threaded
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when the tree holds no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Positions in tree order.
    pub fn positions(&self) -> &[Vec3] {
        &self.pos
    }

    /// Masses in tree order.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Softening lengths in tree order.
    pub fn softenings(&self) -> &[f64] {
        &self.eps
    }

    /// Original index (in the arrays given to `build`) of each tree-order
    /// particle.
    pub fn original_indices(&self) -> &[usize] {
        &self.index
    }
}

/// State of the recursive build.
struct Builder<'a> {
    pos: &'a [Vec3],
    leaf_size: usize,
    order: &'a mut [usize],
    scratch: &'a mut [usize],
    nodes: Vec<Node>,
}

impl Builder<'_> {
    /// Makes the node of `order[start..end]` in the cube (centre, half) and
    /// its subtree; returns its index.
    fn subdivide(
        &mut self,
        centre: Vec3,
        half: f64,
        start: usize,
        end: usize,
        depth: usize,
    ) -> u32 {
        let id = self.nodes.len();
        self.nodes.push(Node {
            centre,
            half,
            mass: 0.0,
            com: centre,
            quad: [0.0; 6],
            eps_max: 0.0,
            start: start as u32,
            end: end as u32,
            children: [NO_CHILD; 8],
        });
        if end - start <= self.leaf_size || depth >= MAX_DEPTH {
            return id as u32;
        }
        // Counting sort of the range by octant.
        let octant = |x: &Vec3| {
            (x[0] >= centre[0]) as usize
                | ((x[1] >= centre[1]) as usize) << 1
                | ((x[2] >= centre[2]) as usize) << 2
        };
        let mut counts = [0usize; 8];
        for &i in &self.order[start..end] {
            counts[octant(&self.pos[i])] += 1;
        }
        let mut offsets = [0usize; 9];
        for o in 0..8 {
            offsets[o + 1] = offsets[o] + counts[o];
        }
        let mut fill = offsets;
        for &i in &self.order[start..end] {
            let o = octant(&self.pos[i]);
            self.scratch[start + fill[o]] = i;
            fill[o] += 1;
        }
        self.order[start..end].copy_from_slice(&self.scratch[start..end]);
        let h = 0.5 * half;
        for o in 0..8 {
            if counts[o] == 0 {
                continue;
            }
            let c = [
                centre[0] + if o & 1 != 0 { h } else { -h },
                centre[1] + if o & 2 != 0 { h } else { -h },
                centre[2] + if o & 4 != 0 { h } else { -h },
            ];
            let child = self.subdivide(c, h, start + offsets[o], start + offsets[o + 1], depth + 1);
            self.nodes[id].children[o] = child;
        }
        id as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::Rng;

    #[test]
    fn nodes_contain_their_particles_and_moments_add_up() {
        let mut rng = Rng::new(5);
        let n = 2000;
        let pos: Vec<Vec3> = (0..n)
            .map(|_| [rng.uniform(), rng.uniform().powi(3), rng.uniform()])
            .collect();
        let mass: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        let eps: Vec<f64> = (0..n).map(|_| 0.01 * rng.uniform()).collect();
        let tree = Octree::build(&pos, &mass, &eps);
        assert_eq!(tree.len(), n);
        let mut seen = vec![false; n];
        for &i in tree.original_indices() {
            seen[i] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let total: f64 = mass.iter().sum();
        assert!((tree.nodes()[0].mass - total).abs() < 1e-12 * total);
        for node in tree.nodes() {
            let (s, e) = (node.start as usize, node.end as usize);
            if node.is_leaf() {
                assert!(e - s <= DEFAULT_LEAF_SIZE);
            } else {
                let m: f64 = node.children().map(|c| tree.nodes()[c].mass).sum();
                assert!((m - node.mass).abs() < 1e-12 * node.mass);
            }
            for x in &tree.positions()[s..e] {
                for k in 0..3 {
                    assert!((x[k] - node.centre[k]).abs() <= node.half);
                }
            }
            let emax = tree.softenings()[s..e].iter().copied().fold(0.0, f64::max);
            assert_eq!(node.eps_max, emax);
        }
    }

    #[test]
    fn coincident_particles_terminate() {
        let pos = vec![[0.5; 3]; 50];
        let tree = Octree::build(&pos, &[1.0; 50], &[0.1; 50]);
        assert_eq!(tree.nodes()[0].mass, 50.0);
    }

    /// Walking the layout forward, taking `skip` where a test refuses to
    /// open a node, meets the nodes a stack walk by child indices meets,
    /// in the same order, for any choice of which nodes to open.
    #[test]
    fn the_threaded_walk_meets_the_stack_walks_nodes_in_order() {
        let mut rng = Rng::new(17);
        let n = 3000;
        let pos: Vec<Vec3> = (0..n)
            .map(|_| [rng.uniform(), rng.uniform().powi(4), rng.uniform()])
            .collect();
        let tree = Octree::build(&pos, &vec![1.0; n], &vec![0.01; n]);
        let nodes = tree.nodes();
        let t = tree.threaded();
        assert_eq!(t.nodes.len(), nodes.len());
        // Open a node holding every particle, and the others when a hash
        // of their particle range says so.
        let opens = |start: u32, end: u32, salt: u64| {
            let h = (start as u64 * 0x9E37_79B9 + end as u64 * 0x85EB_CA6B) ^ salt;
            end - start == n as u32 || !h.wrapping_mul(0xC2B2_AE35).is_multiple_of(5)
        };
        for salt in [0u64, 1, 7, 12345] {
            let mut by_stack = Vec::new();
            let mut stack = vec![0usize];
            while let Some(id) = stack.pop() {
                let node = &nodes[id];
                by_stack.push((node.start, node.end, node.half.to_bits()));
                if opens(node.start, node.end, salt) {
                    stack.extend(node.children());
                }
            }
            let mut by_skip = Vec::new();
            let mut i = 0;
            while i < t.nodes.len() {
                let w = &t.nodes[i];
                by_skip.push((w.start, w.end, w.half.to_bits()));
                let open = opens(w.start, w.end, salt) && !w.leaf;
                i = if open { i + 1 } else { w.skip as usize };
            }
            assert_eq!(by_skip, by_stack, "salt {salt}");
            assert!(
                by_stack.len() > 10 && by_stack.len() < nodes.len(),
                "{} of {}",
                by_stack.len(),
                nodes.len()
            );
        }
        // Every node once, with its own fields and quadrupole.
        let mut seen = vec![false; nodes.len()];
        for (w, q) in t.nodes.iter().zip(&t.quad) {
            let id = nodes
                .iter()
                .position(|n| n.start == w.start && n.end == w.end && n.half == w.half)
                .unwrap();
            assert!(!seen[id]);
            seen[id] = true;
            let n = &nodes[id];
            assert_eq!(
                (n.com, n.mass, n.eps_max, n.quad),
                (w.com, w.mass, w.eps_max, *q)
            );
            assert_eq!(n.is_leaf(), w.leaf);
        }
    }
}
