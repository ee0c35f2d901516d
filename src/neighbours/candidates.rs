//! Candidate sets shared by a compact group of particles.
//!
//! One tree query per group (radius = the group's extent plus the largest H
//! its particles need) yields a superset of every member's neighbours. The
//! candidates come in particle index order, which is (Hilbert key, ID)
//! order, and are packed as structure-of-arrays, so that the per-particle
//! loops over them are dense, vectorisable, and sum their terms in an order
//! that depends on neither the tree nor the thread count: a sum over the
//! members of a fixed set taken in a fixed total order gives the same bits
//! wherever it is computed.

use super::{NeighbourTree, Segment};
use crate::math::Vec3;

/// Positions and one weight per candidate, in index order.
#[derive(Debug, Default, Clone)]
pub struct Candidates {
    /// x coordinates.
    pub x: Vec<f64>,
    /// y coordinates.
    pub y: Vec<f64>,
    /// z coordinates.
    pub z: Vec<f64>,
    /// The weight the loop sums (mass for density, volume m/ρ for M0).
    pub w: Vec<f64>,
    /// Index of each candidate in the particle arrays.
    pub index: Vec<u32>,
    /// Runs of candidates by source group, with their boxes.
    pub segments: Vec<Segment>,
    /// The radius about `centre` that these candidates cover.
    pub radius: f64,
}

impl Candidates {
    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Fills the set with every particle within `radius` of `centre`, in
    /// index order, with weights `weight[index]`.
    pub fn gather(
        &mut self,
        tree: &NeighbourTree,
        centre: Vec3,
        radius: f64,
        pos: &[Vec3],
        weight: &[f64],
    ) {
        self.index.clear();
        self.segments.clear();
        tree.within_segments(centre, radius, pos, &mut self.index, &mut self.segments);
        self.radius = radius;
        self.refill(pos, weight);
    }

    /// Writes the positions and weights of the candidates `index` as
    /// columns. Each column's length is set once and then written through
    /// slices (before stop 38 it was pushed to, a capacity check and a
    /// length update per value: 3 % of the Sod profile at n = 200).
    fn refill(&mut self, pos: &[Vec3], weight: &[f64]) {
        let n = self.index.len();
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.w] {
            v.resize(n, 0.0);
        }
        let (x, y, z, w) = (
            &mut self.x[..n],
            &mut self.y[..n],
            &mut self.z[..n],
            &mut self.w[..n],
        );
        for (m, &i) in self.index.iter().enumerate() {
            let p = pos[i as usize];
            x[m] = p[0];
            y[m] = p[1];
            z[m] = p[2];
            w[m] = weight[i as usize];
        }
    }
}
