//! The shock tube: two cubic lattices of equal-mass particles, the left
//! state on 0 ≤ x < Lx/2 and the right one on Lx/2 ≤ x < Lx, the density
//! ratio carried by the particle spacing (Sod 1978 in 3D, as in e.g.
//! Price 2008, §4.1). In a periodic box the tube's far ends meet at x = 0,
//! a second, mirrored discontinuity.

use super::params::TubeState;
use crate::math::Vec3;
use crate::particles::Particles;
use crate::{Error, Result};

/// Lattice counts (left, right) per dimension for `cells` left cells per
/// unit length in a box `size`: the right spacing is the left one times
/// (ρ_L/ρ_R)^{1/3}, rounded to fit the box.
fn counts(cells: u64, size: Vec3, left: &TubeState, right: &TubeState) -> [[u64; 3]; 2] {
    let ratio = (left.density / right.density).cbrt();
    let half = [0.5 * size[0], size[1], size[2]];
    let per = |c: f64| half.map(|l| ((l * c).round() as u64).max(1));
    [per(cells as f64), per(cells as f64 / ratio)]
}

fn total(c: &[[u64; 3]; 2]) -> u64 {
    c.iter().map(|d| d.iter().product::<u64>()).sum()
}

/// The tube with exactly `n` particles, or an error naming the nearest
/// particle numbers a pair of lattices gives.
pub fn shock_tube(
    n: u64,
    size: Vec3,
    left: &TubeState,
    right: &TubeState,
    gamma: f64,
) -> Result<Particles> {
    // Lattice pairs whose particle numbers carry the density ratio to 0.1 %
    // with equal masses.
    let half_volume = 0.5 * size[0] * size[1] * size[2];
    let carries_ratio = |c: &[[u64; 3]; 2]| {
        let (nl, nr) = (
            c[0].iter().product::<u64>() as f64,
            c[1].iter().product::<u64>() as f64,
        );
        let rho_right = left.density * nr / nl;
        (rho_right / right.density - 1.0).abs() < 1e-3 && half_volume > 0.0
    };
    let fits = (1..4096u64)
        .map(|c| counts(c, size, left, right))
        .filter(|c| carries_ratio(c));
    let Some(c) = fits.clone().find(|c| total(c) == n) else {
        let mut near: Vec<u64> = fits.map(|c| total(&c)).collect();
        near.sort_by_key(|&m| m.abs_diff(n));
        near.dedup();
        return Err(Error::key_value(
            "initial_conditions.n_particles",
            n,
            format!(
                "two lattices of equal-mass particles \
             that carry the density ratio {} in this box hold N = {} particles (nearest; \
             also {}); use one of those",
                left.density / right.density,
                near.first().copied().unwrap_or(0),
                near.get(1).copied().unwrap_or(0)
            ),
        ));
    };
    let half = 0.5 * size[0];
    let mut pos = Vec::with_capacity(n as usize);
    let mut u = Vec::with_capacity(n as usize);
    for (side, st) in [(0usize, left), (1, right)] {
        let [nx, ny, nz] = c[side];
        let d = [half / nx as f64, size[1] / ny as f64, size[2] / nz as f64];
        let x0 = side as f64 * half;
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    pos.push([
                        x0 + (i as f64 + 0.5) * d[0],
                        (j as f64 + 0.5) * d[1],
                        (k as f64 + 0.5) * d[2],
                    ]);
                    u.push(st.pressure / ((gamma - 1.0) * st.density));
                }
            }
        }
    }
    let n_left = c[0].iter().product::<u64>() as f64;
    let mass = left.density * half * size[1] * size[2] / n_left;
    let n = pos.len();
    Ok(Particles::new(
        (1..=n as u64).collect(),
        pos,
        vec![[0.0; 3]; n],
        vec![mass; n],
        u,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sod_lattices_carry_the_density_ratio() {
        let (l, r) = (
            TubeState {
                density: 1.0,
                pressure: 1.0,
            },
            TubeState {
                density: 0.125,
                pressure: 0.1,
            },
        );
        let size = [2.0, 0.5, 0.5];
        let p = shock_tube(104_976, size, &l, &r, 5.0 / 3.0).unwrap();
        let left = p.pos.iter().filter(|x| x[0] < 1.0).count();
        assert_eq!(left, 72 * 36 * 36);
        let m = p.mass[0];
        let rho_right = m * (p.len() - left) as f64 / 0.25;
        assert!((rho_right - 0.125).abs() < 1e-12);
        assert!((p.u[0] - 1.5).abs() < 1e-12 && (p.u[p.len() - 1] - 1.2).abs() < 1e-12);
        let e = shock_tube(100_000, size, &l, &r, 5.0 / 3.0).unwrap_err();
        assert!(e.to_string().contains("N = 104976"), "{e}");
    }
}
