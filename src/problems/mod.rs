//! Initial-condition generators named by `[initial_conditions] generator`.
//!
//! Every generator fills a periodic box `[0, L)` with equal-mass particles
//! of mean density `density`, IDs 1 … N. `file` reads a snapshot-layout
//! HDF5 file instead (see `io::ic`).

mod halton;
mod lattice;
mod params;
mod random;
mod rng;

pub use halton::{halton_positions, radical_inverse};
pub use lattice::lattice_positions;
pub use params::{BoundaryKind, BoxSize, Generator, IcParams};
pub use random::random_positions;
pub use rng::Rng;

use crate::math::Vec3;
use crate::neighbours::SimBox;
use crate::particles::Particles;

/// Particles of a generator in its box; `n` particles, seeded.
pub fn generate(ic: &IcParams, n: u64) -> Result<(Particles, SimBox), String> {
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
        Generator::File => return Err("generator = \"file\" is read by io::ic".into()),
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
