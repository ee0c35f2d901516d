//! The record widths of the particle store, and the tests of its
//! generated selections and packing (`particle_fields!` in `declare.rs`):
//! particles as records of u64 words for the exchanges between ranks and
//! the checkpoints (`f64::to_bits`, so values travel bit for bit).
//!
//! A migrating particle carries every field of the store's families
//! ([`Particles::record_words`], at most [`RECORD_WORDS`]); a ghost carries
//! only what the density loop reads of a neighbour ([`GHOST_WORDS`]: ID,
//! position, mass, H); fields computed later (ρ) reach the ghosts through
//! the halo's refresh.

use super::declare::words;
use super::{Families, FIELDS};

/// Words per migrating particle of a store with every family.
pub const RECORD_WORDS: usize = words(FIELDS, Families::ALL, false);

/// Words per ghost of a store with every family.
pub const GHOST_WORDS: usize = words(FIELDS, Families::ALL, true);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Particles;

    #[test]
    fn words_follow_the_declaration() {
        // Ghosts: ID, position, velocity (for the h solve's velocity sums),
        // mass and H.
        assert_eq!((RECORD_WORDS, GHOST_WORDS), (40, 9));
    }

    #[test]
    fn records_carry_every_field_bit_for_bit() {
        let mut p = Particles::new(
            vec![7, 9],
            vec![[0.1, -0.2, 1e-300], [f64::MIN_POSITIVE, 2.0, 3.0]],
            vec![[1.0, 2.0, 3.0], [-0.0, 0.5, 0.25]],
            vec![1.5, 2.5],
            vec![0.3, 0.4],
        );
        p.h = vec![0.7, 0.8];
        p.rho = vec![1.1, 1.2];
        p.omega = vec![0.9, 0.95];
        p.pressure = vec![4.0, 5.0];
        p.neighbours = vec![100, 200];
        p.m0 = vec![0.99, 1.01];
        p.work = vec![12345, 67890];
        p.acc = vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        p.du_dt = vec![-1.0, 1.0];
        p.du_visc = vec![0.125, 0.0625];
        p.vel_half = vec![[7.0, 8.0, 9.0], [1.5, 2.5, 3.5]];
        p.u_half = vec![0.1, 0.2];
        p.alpha = vec![0.5, 1.0];
        p.sound_speed = vec![3.0, 4.0];
        p.balsara = vec![0.25, 0.75];
        p.div_v = vec![-2.0, 2.0];
        p.grav_acc = vec![[-1.0, -2.0, -3.0], [0.5, 0.25, 0.125]];
        p.potential = vec![-3.5, -4.5];
        p.zeta = vec![-0.01, -0.02];
        p.m1 = vec![1e-3, 2e-3];
        p.grad_m0 = vec![0.05, 0.06];
        p.min_sep = vec![0.8, 0.7];
        p.time_bin = vec![3, 17];
        p.tick_begin = vec![1 << 20, 5];
        p.tick_end = vec![1 << 21, 6];
        let mut words = Vec::new();
        p.pack_record(1, &mut words);
        p.pack_record(0, &mut words);
        assert_eq!(words.len(), 2 * RECORD_WORDS);
        let mut q = Particles::default();
        q.push_records(&words);
        assert_eq!(q, p.select(&[1, 0]));
        assert_eq!(q.vel[0][0].to_bits(), (-0.0f64).to_bits());
        for (hydro, gravity) in [(false, false), (true, false), (false, true), (true, true)] {
            let fam = Families::of(hydro, gravity);
            let p = p.clone().with_families(fam);
            let mut words = Vec::new();
            p.pack_record(1, &mut words);
            p.pack_record(0, &mut words);
            assert_eq!(words.len(), 2 * p.record_words());
            let mut q = Particles::zeroed(0, fam);
            q.push_records(&words);
            assert_eq!(q, p.select(&[1, 0]), "{}", fam.names());
            let mut ghosts = Vec::new();
            p.pack_ghost(0, &mut ghosts);
            assert_eq!(ghosts.len(), p.ghost_words());
            let mut g = Particles::zeroed(0, fam);
            g.push_ghosts(&ghosts);
            assert_eq!(
                (g.id[0], g.pos[0], g.mass[0], g.h[0]),
                (7, p.pos[0], 1.5, 0.7)
            );
            assert_eq!(g.balsara, if hydro { vec![1.0] } else { vec![] });
        }
    }

    /// Bytes per particle of the store, by the families a scene has.
    fn bytes(fam: Families) -> usize {
        let p = Particles::zeroed(1000, fam);
        let f = FIELDS.iter().filter(|f| fam.has(f.family));
        let declared: usize = f.map(|f| f.bytes).sum();
        assert_eq!(p.bytes(), 1000 * declared);
        declared
    }

    #[test]
    fn absent_families_are_not_allocated() {
        let all = Particles::zeroed(10, Families::ALL);
        let density = all.clone().with_families(Families::of(false, false));
        assert!(density.pressure.is_empty() && density.u_half.is_empty());
        assert!(density.potential.is_empty() && density.grav_acc.is_empty());
        assert_eq!(density.rho.len(), 10);
        let gravity = all.clone().with_families(Families::of(false, true));
        assert!(gravity.du_dt.is_empty() && gravity.alpha.is_empty());
        assert_eq!(gravity.potential.len(), 10);
        // The figures of the closing note: density only, gravity
        // only, hydrodynamics with gravity (every family, as before).
        assert_eq!(bytes(Families::of(false, false)), 205);
        assert_eq!(bytes(Families::of(false, true)), 245);
        assert_eq!(bytes(Families::of(true, false)), 269);
        assert_eq!(bytes(Families::ALL), 309);
        let words = |fam| Particles::zeroed(0, fam).record_words();
        assert_eq!(words(Families::of(false, false)), 27);
        assert_eq!(words(Families::of(false, true)), 32);
        assert_eq!(words(Families::of(true, false)), 35);
        assert_eq!(words(Families::ALL), RECORD_WORDS);
    }
}
