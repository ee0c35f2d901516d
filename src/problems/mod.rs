//! Initial-condition generators named by `[initial_conditions] generator`.
//!
//! The box generators (`random`, `lattice`, `halton`) fill a box `[0, L)`
//! with equal-mass particles of mean density `density`; `plummer` makes an
//! isolated Plummer sphere of unit mass in an open box. IDs are 1 … N.
//! `shock_tube` and `sedov` set up the hydrodynamics tests. `file` reads a
//! snapshot-layout HDF5 file instead (see `io::ic`).

mod halton;
mod lattice;
mod params;
mod plummer;
mod random;
mod rng;
mod sedov;
mod shock_tube;

pub use halton::{halton_positions, radical_inverse};
pub use lattice::lattice_positions;
pub use params::{BoundaryKind, BoxSize, Generator, IcParams, TubeState};
pub use plummer::{plummer, plummer_mass_within, PLUMMER_R_MAX};
pub use random::random_positions;
pub use rng::Rng;
pub use sedov::deposit_blast;
pub use shock_tube::shock_tube;

use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4, WendlandC6};
use crate::math::Vec3;
use crate::neighbours::SimBox;
use crate::particles::Particles;

/// What generators of gas need from the rest of the scene.
#[derive(Debug, Clone, Copy)]
pub struct GasContext {
    /// The adiabatic index (internal energies from pressures).
    pub gamma: f64,
    /// The neighbour number (the Sedov deposit's support).
    pub n_neighbours: f64,
    /// The kernel (the Sedov deposit's weights).
    pub kernel: KernelKind,
}

/// Particles of a generator in its box; `n` particles, seeded.
pub fn generate(ic: &IcParams, n: u64, gas: &GasContext) -> Result<(Particles, SimBox), String> {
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
        Generator::Random | Generator::Glass => random_positions(n as usize, size, ic.seed),
        Generator::Lattice => lattice_positions(n, size)?,
        Generator::Halton => halton_positions(n as usize, size, ic.seed),
        Generator::Sedov => lattice_positions(n, size)?,
        Generator::ShockTube => {
            let (l, r) = (ic.left.expect("validated"), ic.right.expect("validated"));
            return Ok((shock_tube(n, size, &l, &r, gas.gamma)?, sim_box));
        }
        Generator::Plummer | Generator::File => return Err("generate: not a box generator".into()),
    };
    let n = pos.len();
    let mass = ic.density * sim_box.volume() / n as f64;
    let mut parts = Particles::new(
        (1..=n as u64).collect(),
        pos,
        vec![[0.0; 3]; n],
        vec![mass; n],
        vec![ic.internal_energy; n],
    );
    if ic.generator == Generator::Sedov {
        let p0 = ic.ambient_pressure.expect("validated");
        parts.u.fill(p0 / ((gas.gamma - 1.0) * ic.density));
        let e = ic.blast_energy.expect("validated");
        let (d, nn) = (ic.density, gas.n_neighbours);
        match gas.kernel {
            KernelKind::WendlandC2 => deposit_blast::<WendlandC2>(&mut parts, size, d, e, nn),
            KernelKind::WendlandC4 => deposit_blast::<WendlandC4>(&mut parts, size, d, e, nn),
            KernelKind::WendlandC6 => deposit_blast::<WendlandC6>(&mut parts, size, d, e, nn),
            KernelKind::CubicSpline => deposit_blast::<CubicSpline>(&mut parts, size, d, e, nn),
        }
    }
    Ok((parts, sim_box))
}
