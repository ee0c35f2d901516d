//! The particle store: structure of arrays, one `Vec` per field, every
//! field declared once below (`particle_fields!`, `declare.rs`): its
//! element type, default, [`Family`] and whether it travels in ghosts and
//! in migration/checkpoint records. The struct, `select`, `append` and
//! the ghost and record packing follow from that list, and a store holds
//! only the families of its scene ([`Families`]; the others' fields are
//! empty `Vec`s).
//!
//! The fields the pair loops read (`pos`, `mass`, `h`, `rho`) are kept apart
//! from the rest, so that a loop touches only the memory it needs; only
//! the ID, position, mass and H travel to other ranks as ghosts.

use crate::math::Vec3;

mod cycles;
#[macro_use]
mod declare;
mod pack;
mod validate;

pub use declare::{Families, Family, FieldInfo, Word};
pub use pack::{GHOST_WORDS, RECORD_WORDS};
pub use validate::{check_coincident, check_fields, listed, particles_count, MAX_LISTED};

// The one declaration of the store's fields, in record order: doc,
// `name: element = default, family, ghost = travels in ghosts, record =
// travels in migration and checkpoint records;`.
particle_fields! {
    /// Unique global IDs, preserved across ranks, snapshots and checkpoints.
    id: u64 = 0, Core, ghost = true, record = true;
    /// Positions.
    pos: Vec3 = [0.0; 3], Core, ghost = true, record = true;
    /// Velocities (in ghosts: the h solve sums the velocity gradients).
    vel: Vec3 = [0.0; 3], Core, ghost = true, record = true;
    /// Masses.
    mass: f64 = 0.0, Core, ghost = true, record = true;
    /// Specific internal energy.
    u: f64 = 0.0, Core, ghost = false, record = true;
    /// Kernel support radius H.
    h: f64 = 0.0, Core, ghost = true, record = true;
    /// Density.
    rho: f64 = 0.0, Core, ghost = false, record = true;
    /// Grad-h factor Ω = 1 + (H / 3ρ) ∂ρ/∂H (Springel & Hernquist 2002, eq. 8,
    /// written for the support radius).
    omega: f64 = 0.0, Core, ghost = false, record = true;
    /// Pressure (zero in a density-only scene).
    pressure: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Number of particles with r < H, self included.
    neighbours: u32 = 0, Core, ghost = false, record = true;
    /// Partition of unity M0 = Σ_b (m_b / ρ_b) W(r_ab, H_a).
    m0: f64 = 0.0, Core, ghost = false, record = true;
    /// Kernel evaluations this particle's loops did in the last step: the
    /// weight of the work-balanced decomposition.
    work: u64 = 0, Core, ghost = false, record = true;
    /// Hydrodynamic acceleration of the last force evaluation.
    acc: Vec3 = [0.0; 3], Core, ghost = false, record = true;
    /// du/dt of the last force evaluation.
    du_dt: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Velocity at the half step (kick–drift–kick), between drift and kick.
    vel_half: Vec3 = [0.0; 3], Core, ghost = false, record = true;
    /// Internal energy at the half step.
    u_half: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Artificial-viscosity coefficient α.
    alpha: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Sound speed.
    sound_speed: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Balsara (1995) switch f = |∇·v| / (|∇·v| + |∇×v| + ε c/H).
    balsara: f64 = 1.0, Hydro, ghost = false, record = true;
    /// ∇·v.
    div_v: f64 = 0.0, Hydro, ghost = false, record = true;
    /// Gravitational acceleration of the last force evaluation (|a| of the
    /// last step feeds the relative opening criterion).
    grav_acc: Vec3 = [0.0; 3], Gravity, ghost = false, record = true;
    /// Specific gravitational potential φ (G included; E_pot = ½ Σ m φ).
    potential: f64 = 0.0, Gravity, ghost = false, record = true;
    /// ζ = (∂H/∂ρ) Σ_b m_b ∂φ_ab/∂H of adaptive softening (Price &
    /// Monaghan 2007, eq. 27 written for the support radius H).
    zeta: f64 = 0.0, Gravity, ghost = false, record = true;
    /// First moment M1 = |Σ_b (m_b/ρ_b)(x_b − x_a) W_ab| / H_a of the last
    /// partition-of-unity pass.
    m1: f64 = 0.0, Core, ghost = false, record = true;
    /// Gradient moment G = H_a |Σ_b (m_b/ρ_b) ∇_a W_ab| of the last pass.
    grad_m0: f64 = 0.0, Core, ghost = false, record = true;
    /// Distance to the nearest neighbour in units of (m/ρ)^{1/3}, last pass.
    min_sep: f64 = 0.0, Core, ghost = false, record = true;
    /// Time bin k: the step is the block's 2^-k (0 with a global step).
    time_bin: u8 = 0, Core, ghost = false, record = true;
    /// Tick of the block's time line where the particle's step began.
    tick_begin: u64 = 0, Core, ghost = false, record = true;
    /// Tick where it ends: the particle is active when the run reaches it.
    tick_end: u64 = 0, Core, ghost = false, record = true;
    /// The viscous part of du/dt at the last force evaluation, ½ Σ_b m_b
    /// Π_ab v_ab·∇̄W_ab (Monaghan 1997, eq. 4.15): m times it is the heat
    /// rate that `e_visc` books with the kicks, and takes back when a
    /// step is cut short.
    du_visc: f64 = 0.0, Hydro, ghost = false, record = true;
}

impl Default for Particles {
    fn default() -> Self {
        Particles::zeroed(0, Families::ALL)
    }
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
    /// internal energies, every family held; the other fields start at
    /// their default.
    pub fn new(id: Vec<u64>, pos: Vec<Vec3>, vel: Vec<Vec3>, mass: Vec<f64>, u: Vec<f64>) -> Self {
        let n = id.len();
        assert!(pos.len() == n && vel.len() == n && mass.len() == n && u.len() == n);
        Particles {
            id,
            pos,
            vel,
            mass,
            u,
            ..Particles::zeroed(n, Families::ALL)
        }
    }

    /// Reorders every field: particle k of the result is particle
    /// `order[k]` of the old store (one field at a time: the store is not
    /// copied whole).
    pub fn permute(&mut self, order: &[usize]) {
        self.reorder(order);
    }

    /// True when the store holds family `f`.
    pub fn has(&self, f: Family) -> bool {
        self.families.has(f)
    }

    /// Words of a migration or checkpoint record of this store.
    pub fn record_words(&self) -> usize {
        declare::words(FIELDS, self.families, false)
    }

    /// Words of a ghost record of this store.
    pub fn ghost_words(&self) -> usize {
        declare::words(FIELDS, self.families, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Five particles whose every field differs, holding `families`.
    fn store(families: Families) -> Particles {
        let mut p = Particles::zeroed(5, Families::ALL);
        for i in 0..5 {
            p.id[i] = 10 + i as u64;
            p.pos[i] = [i as f64, 0.5, -1.0];
            p.h[i] = 0.1 * i as f64;
            p.time_bin[i] = i as u8;
        }
        p.with_families(families)
    }

    #[test]
    fn in_place_reorders_and_cuts_match_select() {
        for fam in [Families::ALL, Families::of(false, false)] {
            let p = store(fam);
            let order = [3, 0, 4, 1, 2];
            let mut q = p.clone();
            q.permute(&order);
            assert_eq!(q, p.select(&order));
            let mut q = p.clone();
            q.keep_range(1..4);
            assert_eq!(q, p.select(&[1, 2, 3]));
            // The halo's merge: a longer and a shorter front, then a back.
            let mut q = p.select(&[2, 3]);
            q.replace_front(0, &p.select(&[0, 1]));
            assert_eq!(q, p.select(&[0, 1, 2, 3]));
            q.replace_front(2, &p.select(&[1]));
            assert_eq!(q, p.select(&[1, 2, 3]));
            q.keep_range(0..2);
            q.append(&p.select(&[3, 4]));
            assert_eq!(q, p.select(&[1, 2, 3, 4]));
            // A rank without particles of its own.
            let mut e = Particles::default();
            e.replace_front(0, &p);
            assert_eq!(e, p);
        }
    }
}
