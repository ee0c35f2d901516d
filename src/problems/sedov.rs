//! The Sedov–Taylor blast: a cubic lattice of uniform density and cold
//! ambient pressure, with the blast energy deposited as internal energy on
//! the particles nearest the centre, weighted by the kernel (as in e.g.
//! Rosswog & Price 2007; Springel 2010, §8.3): u_i += E W(r_i, H_0) /
//! (m_i Σ_j W(r_j, H_0)), with H_0 the support a particle at the centre
//! would have for n neighbours, (4π/3) H_0³ ρ_0 = n m.

use crate::kernel::Kernel;
use crate::math::{norm, Vec3};
use crate::particles::Particles;
use std::f64::consts::PI;

/// Deposits `energy` on the particles within H_0 of the box centre.
pub fn deposit_blast<K: Kernel>(p: &mut Particles, size: Vec3, density: f64, energy: f64, n: f64) {
    let centre = size.map(|l| 0.5 * l);
    let m = p.mass[0];
    let h0 = (3.0 * n * m / (4.0 * PI * density)).cbrt();
    let w: Vec<f64> = p
        .pos
        .iter()
        .map(|x| {
            let r = norm([x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]]);
            if r < h0 {
                K::w(r, h0)
            } else {
                0.0
            }
        })
        .collect();
    let total: f64 = w.iter().sum();
    for (i, wi) in w.iter().enumerate() {
        if *wi > 0.0 {
            p.u[i] += energy * wi / (total * p.mass[i]);
        }
    }
}
