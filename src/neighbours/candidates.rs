//! Candidate sets shared by a compact group of particles.
//!
//! One tree query per group (radius = the group's extent plus the largest H
//! its particles need) yields a superset of every member's neighbours. The
//! candidates are sorted by particle ID and packed as structure-of-arrays,
//! so that the per-particle loops over them are dense, vectorisable, and sum
//! their terms in an order that depends on neither the tree, the thread
//! count nor (later) the split over ranks: a sum over the members of a
//! fixed set taken in ID order gives the same bits wherever it is computed.

use super::NeighbourTree;
use crate::math::Vec3;

/// Positions and one weight per candidate, sorted by particle ID.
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
    /// The radius about `centre` that these candidates cover.
    pub radius: f64,
    scratch: Vec<(u64, u32)>,
    found: Vec<u32>,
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

    /// Fills the set with every particle within `radius` of `centre`,
    /// sorted by ID, with weights `weight[index]`.
    pub fn gather(
        &mut self,
        tree: &NeighbourTree,
        centre: Vec3,
        radius: f64,
        pos: &[Vec3],
        ids: &[u64],
        weight: &[f64],
    ) {
        self.found.clear();
        tree.within(centre, radius, &mut self.found);
        self.scratch.clear();
        self.scratch
            .extend(self.found.iter().map(|&i| (ids[i as usize], i)));
        self.scratch.sort_unstable();
        self.index.clear();
        self.index.extend(self.scratch.iter().map(|&(_, i)| i));
        self.radius = radius;
        self.refill(pos, weight);
    }

    /// Refreshes positions and weights of the current candidates (after the
    /// weights changed, for example densities for the M0 pass).
    pub fn refill(&mut self, pos: &[Vec3], weight: &[f64]) {
        let n = self.index.len();
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.w] {
            v.clear();
            v.reserve(n);
        }
        for &i in &self.index {
            let p = pos[i as usize];
            self.x.push(p[0]);
            self.y.push(p[1]);
            self.z.push(p[2]);
            self.w.push(weight[i as usize]);
        }
    }
}
