//! The particle store: structure of arrays, one `Vec` per field.
//!
//! The fields the pair loops read (`pos`, `mass`, `h`, `rho`) are kept apart
//! from the rest, so that a loop touches only the memory it needs; only
//! these hot fields will travel to other ranks as ghosts.

use crate::math::Vec3;

mod validate;

pub use validate::{check_coincident, check_fields};

/// All particles of this rank.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Particles {
    /// Unique global IDs, preserved across ranks, snapshots and checkpoints.
    pub id: Vec<u64>,
    /// Positions.
    pub pos: Vec<Vec3>,
    /// Velocities.
    pub vel: Vec<Vec3>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Specific internal energy.
    pub u: Vec<f64>,
    /// Kernel support radius H.
    pub h: Vec<f64>,
    /// Density.
    pub rho: Vec<f64>,
    /// Grad-h factor Ω = 1 + (H / 3ρ) ∂ρ/∂H (Springel & Hernquist 2002, eq. 8,
    /// written for the support radius).
    pub omega: Vec<f64>,
    /// Pressure (zero in a density-only scene).
    pub pressure: Vec<f64>,
    /// Number of particles with r < H, self included.
    pub neighbours: Vec<u32>,
    /// Partition of unity M0 = Σ_b (m_b / ρ_b) W(r_ab, H_a).
    pub m0: Vec<f64>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Particles with the given IDs, positions, velocities, masses and
    /// internal energies; the derived fields start at zero.
    pub fn new(id: Vec<u64>, pos: Vec<Vec3>, vel: Vec<Vec3>, mass: Vec<f64>, u: Vec<f64>) -> Self {
        let n = id.len();
        assert!(pos.len() == n && vel.len() == n && mass.len() == n && u.len() == n);
        Particles {
            id,
            pos,
            vel,
            mass,
            u,
            h: vec![0.0; n],
            rho: vec![0.0; n],
            omega: vec![0.0; n],
            pressure: vec![0.0; n],
            neighbours: vec![0; n],
            m0: vec![0.0; n],
        }
    }

    /// Reorders every field: particle `i` of the result is particle
    /// `order[i]` of `self`.
    pub fn permute(&mut self, order: &[usize]) {
        fn take<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            if v.len() == order.len() {
                *v = order.iter().map(|&i| v[i]).collect();
            }
        }
        take(&mut self.id, order);
        take(&mut self.pos, order);
        take(&mut self.vel, order);
        take(&mut self.mass, order);
        take(&mut self.u, order);
        take(&mut self.h, order);
        take(&mut self.rho, order);
        take(&mut self.omega, order);
        take(&mut self.pressure, order);
        take(&mut self.neighbours, order);
        take(&mut self.m0, order);
    }
}
