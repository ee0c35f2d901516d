//! A thin wrapper over kiddo's immutable k-d tree.

use super::SimBox;
use crate::math::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// A k-d tree over a set of positions; items are indices into that set.
pub struct NeighbourTree {
    tree: ImmutableKdTree<f64, 3>,
    n: usize,
    box_size: Option<Vec3>,
}

impl NeighbourTree {
    /// Builds the tree. Positions of a periodic box must lie in `[0, L)`,
    /// relative to the box's lower corner (which is then the origin).
    pub fn build(pos: &[Vec3], sim_box: &SimBox) -> NeighbourTree {
        let tree = ImmutableKdTree::new_from_slice(pos).expect("k-d tree construction");
        NeighbourTree {
            tree,
            n: pos.len(),
            box_size: sim_box.periodic.then_some(sim_box.size),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Appends to `out` the index of every point within `radius` of
    /// `centre` (periodic images included), each once, in no defined order.
    /// In a periodic box a radius of half the smallest edge or more would
    /// meet one point through two images: then every point is returned.
    pub fn within(&self, centre: Vec3, radius: f64, out: &mut Vec<u32>) {
        let r2 = radius * radius;
        match self.box_size {
            Some(size) => {
                let min_edge = size[0].min(size[1]).min(size[2]);
                if radius >= 0.5 * min_edge {
                    out.extend(0..self.n as u32);
                    return;
                }
                let found = self
                    .tree
                    .query(&centre)
                    .periodic_boundary_condition(&size)
                    .within::<SquaredEuclidean<f64>>(r2)
                    .unsorted()
                    .execute();
                out.extend(found.into_iter().map(|r| r.item));
            }
            None => {
                let found = self
                    .tree
                    .query(&centre)
                    .within::<SquaredEuclidean<f64>>(r2)
                    .unsorted()
                    .execute();
                out.extend(found.into_iter().map(|r| r.item));
            }
        }
    }
}
