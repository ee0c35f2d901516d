//! Selections of particles, and particles as records of u64 words for the
//! exchanges between ranks (`f64::to_bits`, so values travel bit for bit).
//!
//! A migrating particle carries every field ([`RECORD_WORDS`]); a ghost
//! carries only what the density loop reads of a neighbour
//! ([`GHOST_WORDS`]: ID, position, mass, H); fields computed later (ρ) reach
//! the ghosts through the halo's refresh.

use super::Particles;

/// Words per migrating particle.
pub const RECORD_WORDS: usize = 17;

/// Words per ghost.
pub const GHOST_WORDS: usize = 6;

impl Particles {
    /// The particles at `idx`, in that order, every field.
    pub fn select(&self, idx: &[usize]) -> Particles {
        fn take<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().map(|&i| v[i]).collect()
        }
        Particles {
            id: take(&self.id, idx),
            pos: take(&self.pos, idx),
            vel: take(&self.vel, idx),
            mass: take(&self.mass, idx),
            u: take(&self.u, idx),
            h: take(&self.h, idx),
            rho: take(&self.rho, idx),
            omega: take(&self.omega, idx),
            pressure: take(&self.pressure, idx),
            neighbours: take(&self.neighbours, idx),
            m0: take(&self.m0, idx),
            work: take(&self.work, idx),
        }
    }

    /// Appends every particle of `o`.
    pub fn append(&mut self, o: &Particles) {
        self.id.extend_from_slice(&o.id);
        self.pos.extend_from_slice(&o.pos);
        self.vel.extend_from_slice(&o.vel);
        self.mass.extend_from_slice(&o.mass);
        self.u.extend_from_slice(&o.u);
        self.h.extend_from_slice(&o.h);
        self.rho.extend_from_slice(&o.rho);
        self.omega.extend_from_slice(&o.omega);
        self.pressure.extend_from_slice(&o.pressure);
        self.neighbours.extend_from_slice(&o.neighbours);
        self.m0.extend_from_slice(&o.m0);
        self.work.extend_from_slice(&o.work);
    }

    /// Appends particle `i` as a full record.
    pub fn pack_record(&self, i: usize, out: &mut Vec<u64>) {
        let [x, y, z] = self.pos[i];
        let [vx, vy, vz] = self.vel[i];
        out.extend_from_slice(&[
            self.id[i],
            x.to_bits(),
            y.to_bits(),
            z.to_bits(),
            vx.to_bits(),
            vy.to_bits(),
            vz.to_bits(),
            self.mass[i].to_bits(),
            self.u[i].to_bits(),
            self.h[i].to_bits(),
            self.rho[i].to_bits(),
            self.omega[i].to_bits(),
            self.pressure[i].to_bits(),
            self.neighbours[i] as u64,
            self.m0[i].to_bits(),
            self.work[i],
            0,
        ]);
    }

    /// Appends the particles of full records.
    pub fn push_records(&mut self, words: &[u64]) {
        let f = f64::from_bits;
        for r in words.chunks_exact(RECORD_WORDS) {
            self.id.push(r[0]);
            self.pos.push([f(r[1]), f(r[2]), f(r[3])]);
            self.vel.push([f(r[4]), f(r[5]), f(r[6])]);
            self.mass.push(f(r[7]));
            self.u.push(f(r[8]));
            self.h.push(f(r[9]));
            self.rho.push(f(r[10]));
            self.omega.push(f(r[11]));
            self.pressure.push(f(r[12]));
            self.neighbours.push(r[13] as u32);
            self.m0.push(f(r[14]));
            self.work.push(r[15]);
        }
    }

    /// Appends particle `i` as a ghost record.
    pub fn pack_ghost(&self, i: usize, out: &mut Vec<u64>) {
        let [x, y, z] = self.pos[i];
        out.extend_from_slice(&[
            self.id[i],
            x.to_bits(),
            y.to_bits(),
            z.to_bits(),
            self.mass[i].to_bits(),
            self.h[i].to_bits(),
        ]);
    }

    /// Appends ghosts from their records; the fields a ghost does not carry
    /// are zero until refreshed.
    pub fn push_ghosts(&mut self, words: &[u64]) {
        let f = f64::from_bits;
        for r in words.chunks_exact(GHOST_WORDS) {
            self.id.push(r[0]);
            self.pos.push([f(r[1]), f(r[2]), f(r[3])]);
            self.vel.push([0.0; 3]);
            self.mass.push(f(r[4]));
            self.u.push(0.0);
            self.h.push(f(r[5]));
            self.rho.push(0.0);
            self.omega.push(0.0);
            self.pressure.push(0.0);
            self.neighbours.push(0);
            self.m0.push(0.0);
            self.work.push(0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut words = Vec::new();
        p.pack_record(1, &mut words);
        p.pack_record(0, &mut words);
        assert_eq!(words.len(), 2 * RECORD_WORDS);
        let mut q = Particles::default();
        q.push_records(&words);
        assert_eq!(q, p.select(&[1, 0]));
        assert_eq!(q.vel[0][0].to_bits(), (-0.0f64).to_bits());
    }
}
