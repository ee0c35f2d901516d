//! Initial-condition generators named by `[initial_conditions] generator`.
//!
//! The box generators (`random`, `lattice`, `halton`) fill a box `[0, L)`
//! with equal-mass particles of mean density `density`; `plummer` makes an
//! isolated Plummer sphere of unit mass in an open box. IDs are 1 … N.
//! `file` reads a snapshot-layout HDF5 file instead (see `io::ic`).

mod halton;
mod lattice;
mod params;
mod plummer;
mod random;
mod rng;

pub use halton::{halton_positions, radical_inverse};
pub use lattice::lattice_positions;
pub use params::{BoundaryKind, BoxSize, Generator, IcParams};
pub use plummer::{plummer, plummer_mass_within, PLUMMER_R_MAX};
pub use random::random_positions;
pub use rng::Rng;

use crate::math::Vec3;
use crate::neighbours::SimBox;
use crate::particles::Particles;

/// Particles of a generator in its box; `n` particles, seeded.
pub fn generate(ic: &IcParams, n: u64) -> Result<(Particles, SimBox), String> {
    if ic.generator == Generator::Plummer {
        let (pos, vel) = plummer(n as usize, ic.seed);
        let sim_box = SimBox::bounding(&pos);
        let n = pos.len();
        let parts = Particles::new(
            (1..=n as u64).collect(),
            pos,
            vel,
            vec![1.0 / n as f64; n],
            vec![ic.internal_energy; n],
        );
        return Ok((parts, sim_box));
    }
    let size = ic.box_size.unwrap_or_default().edges()?;
    let sim_box = SimBox {
        lo: [0.0; 3],
        size,
        periodic: ic.boundary.unwrap_or_default() == BoundaryKind::Periodic,
    };
    let pos: Vec<Vec3> = match ic.generator {
        Generator::Random => random_positions(n as usize, size, ic.seed),
        Generator::Lattice => lattice_positions(n, size)?,
        Generator::Halton => halton_positions(n as usize, size, ic.seed),
        Generator::Plummer | Generator::File => return Err("generate: not a box generator".into()),
    };
    let n = pos.len();
    let mass = ic.density * sim_box.volume() / n as f64;
    let parts = Particles::new(
        (1..=n as u64).collect(),
        pos,
        vec![[0.0; 3]; n],
        vec![mass; n],
        vec![ic.internal_energy; n],
    );
    Ok((parts, sim_box))
}
