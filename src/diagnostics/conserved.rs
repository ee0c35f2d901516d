//! Conserved quantities and density/neighbour extremes, reduced over ranks.

use crate::comm::Comm;
use crate::math::cross;
use crate::particles::Particles;
use std::ops::Range;

/// Global totals of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Conserved {
    /// Number of particles.
    pub n_particles: u64,
    /// Σ ½ m v².
    pub e_kin: f64,
    /// Σ m u.
    pub e_int: f64,
    /// Gravitational potential energy ½ Σ m φ (0 without gravity).
    pub e_pot: f64,
    /// Linear momentum.
    pub p: [f64; 3],
    /// Angular momentum about the origin.
    pub l: [f64; 3],
    /// Largest density.
    pub rho_max: f64,
    /// Mean neighbour count.
    pub neighbours_mean: f64,
    /// Smallest neighbour count.
    pub neighbours_min: u64,
    /// Largest neighbour count.
    pub neighbours_max: u64,
}

impl Conserved {
    /// e_kin + e_int + e_pot.
    pub fn e_tot(&self) -> f64 {
        self.e_kin + self.e_int + self.e_pot
    }
}

/// Reduces the totals over the particles `own` of every rank (the rank's
/// own particles, not its ghosts or replicas).
pub fn conserved(comm: &Comm, p: &Particles, own: Range<usize>) -> Conserved {
    let mut local = [0.0f64; 10];
    for i in own.clone() {
        let (m, v, x) = (p.mass[i], p.vel[i], p.pos[i]);
        local[0] += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        local[1] += m * p.u[i];
        let l = cross(x, v);
        for d in 0..3 {
            local[2 + d] += m * v[d];
            local[5 + d] += m * l[d];
        }
        local[8] += p.neighbours[i] as f64;
        if let Some(phi) = p.potential.get(i) {
            local[9] += 0.5 * m * phi;
        }
    }
    let s = comm.sum_f64s(&local);
    let n = comm.sum_u64(own.len() as u64);
    let counts = &p.neighbours[own.clone()];
    Conserved {
        n_particles: n,
        e_kin: s[0],
        e_int: s[1],
        e_pot: s[9],
        p: [s[2], s[3], s[4]],
        l: [s[5], s[6], s[7]],
        rho_max: comm.max_f64(p.rho[own].iter().copied().fold(0.0, f64::max)),
        neighbours_mean: s[8] / n.max(1) as f64,
        neighbours_min: comm.min_u64(counts.iter().map(|&c| c as u64).min().unwrap_or(u64::MAX)),
        neighbours_max: comm.max_u64(counts.iter().map(|&c| c as u64).max().unwrap_or(0)),
    }
}
