//! A simple cubic lattice, cell-centred, with cubic cells.

use crate::math::Vec3;
use crate::{Error, Result};

/// `n` = nx·ny·nz lattice positions in `[0, size)`; the cells must be cubes,
/// so nx : ny : nz = Lx : Ly : Lz.
pub fn lattice_positions(n: u64, size: Vec3) -> Result<Vec<Vec3>> {
    let volume = size[0] * size[1] * size[2];
    let spacing = (volume / n as f64).cbrt();
    let counts: Vec<u64> = size
        .iter()
        .map(|&l| ((l / spacing).round() as u64).max(1))
        .collect();
    let product: u64 = counts.iter().product();
    let cubic = (0..3).all(|d| ((size[d] / counts[d] as f64) / spacing - 1.0).abs() < 1e-9);
    if product != n || !cubic {
        let nearest: u64 = counts.iter().product();
        return Err(Error::key_value(
            "initial_conditions.n_particles",
            n,
            format!(
                "a lattice with cubic cells in a box of \
             {:?} needs N = nx·ny·nz with nx:ny:nz = Lx:Ly:Lz; the nearest such N is {nearest} \
             ({} × {} × {})",
                size, counts[0], counts[1], counts[2]
            ),
        ));
    }
    let dx = [
        size[0] / counts[0] as f64,
        size[1] / counts[1] as f64,
        size[2] / counts[2] as f64,
    ];
    let mut pos = Vec::with_capacity(n as usize);
    for i in 0..counts[0] {
        for j in 0..counts[1] {
            for k in 0..counts[2] {
                pos.push([
                    (i as f64 + 0.5) * dx[0],
                    (j as f64 + 0.5) * dx[1],
                    (k as f64 + 0.5) * dx[2],
                ]);
            }
        }
    }
    Ok(pos)
}
