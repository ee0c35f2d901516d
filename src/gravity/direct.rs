//! Direct summation of softened self-gravity: the O(N²) reference the tree
//! is tested against.
//!
//! a_a = −G Σ_{b≠a} m_b ½[g(r_ab, ε_a) + g(r_ab, ε_b)] (x_a − x_b),
//! φ_a = G Σ_{b≠a} m_b ½[φ(r_ab, ε_a) + φ(r_ab, ε_b)]
//!
//! (Price & Monaghan 2007, MNRAS 374, 1347, eqs. 9–10 with the symmetrised
//! softening of their §2). The pair factor is symmetric to the last bit, so
//! Σ m_a a_a = 0 to rounding; the self term is left out of φ.

use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::Vec3;
use rayon::prelude::*;

/// Accelerations and specific potentials (G M φ summed, no self term) of
/// every particle from all others, parallel over targets.
pub fn direct_sum<K: Kernel>(
    pos: &[Vec3],
    mass: &[f64],
    eps: &[f64],
    g_const: f64,
) -> (Vec<Vec3>, Vec<f64>) {
    let all: Vec<usize> = (0..pos.len()).collect();
    direct_sum_at::<K>(pos, mass, eps, &all, g_const)
}

/// [`direct_sum`] for the particles listed in `targets` (any order), in
/// that order: each target's sum is the one [`direct_sum`] makes for it,
/// to the bit.
pub fn direct_sum_at<K: Kernel>(
    pos: &[Vec3],
    mass: &[f64],
    eps: &[f64],
    targets: &[usize],
    g_const: f64,
) -> (Vec<Vec3>, Vec<f64>) {
    check_lengths(pos, mass, eps);
    let soft = Softening::<K>::new();
    targets
        .par_iter()
        .map(|&a| field_at(&soft, pos, mass, eps, a, g_const))
        .unzip()
}

fn check_lengths(pos: &[Vec3], mass: &[f64], eps: &[f64]) {
    assert_eq!(
        pos.len(),
        mass.len(),
        "direct_sum: pos and mass lengths differ"
    );
    assert_eq!(
        pos.len(),
        eps.len(),
        "direct_sum: pos and eps lengths differ"
    );
}

/// The field at particle `a` from all the others, in index order.
#[inline]
fn field_at<K: Kernel>(
    soft: &Softening<K>,
    pos: &[Vec3],
    mass: &[f64],
    eps: &[f64],
    a: usize,
    g_const: f64,
) -> (Vec3, f64) {
    let (xa, ea) = (pos[a], eps[a]);
    let mut acc = [0.0; 3];
    let mut phi = 0.0;
    for b in 0..pos.len() {
        if b == a {
            continue;
        }
        let d = [xa[0] - pos[b][0], xa[1] - pos[b][1], xa[2] - pos[b][2]];
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let (g, p) = soft.pair(r, ea, eps[b]);
        let mg = mass[b] * g;
        for k in 0..3 {
            acc[k] -= mg * d[k];
        }
        phi += mass[b] * p;
    }
    (acc.map(|x| g_const * x), g_const * phi)
}

/// The potential energy ½ Σ_a m_a φ_a of [`direct_sum`]'s potentials.
pub fn potential_energy(mass: &[f64], potential: &[f64]) -> f64 {
    0.5 * mass.iter().zip(potential).map(|(m, p)| m * p).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC4;
    use crate::problems::Rng;

    #[test]
    fn two_particles_newtonian_beyond_softening() {
        let pos = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let (acc, pot) = direct_sum::<WendlandC4>(&pos, &[3.0, 5.0], &[0.5, 1.0], 2.0);
        // a_0 = G m_1 / r² towards particle 1; a_1 = G m_0 / r² towards 0.
        assert!((acc[0][0] - 2.0 * 5.0 / 4.0).abs() < 1e-15);
        assert!((acc[1][0] + 2.0 * 3.0 / 4.0).abs() < 1e-15);
        assert_eq!(acc[0][1], 0.0);
        assert!((pot[0] + 2.0 * 5.0 / 2.0).abs() < 1e-15);
        assert!((pot[1] + 2.0 * 3.0 / 2.0).abs() < 1e-15);
    }

    #[test]
    fn two_particles_softened_use_mean_factor() {
        let pos = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]];
        let eps = [0.5, 1.0];
        let (acc, _) = direct_sum::<WendlandC4>(&pos, &[1.0, 1.0], &eps, 1.0);
        let s = Softening::<WendlandC4>::new();
        let g = 0.5 * (s.force_factor(0.3, 0.5) + s.force_factor(0.3, 1.0));
        assert!((acc[0][0] - g * 0.3).abs() < 1e-14 * g);
        assert_eq!(acc[0][0], -acc[1][0]);
    }

    fn random_set(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>, Vec<f64>) {
        let mut rng = Rng::new(seed);
        let pos = (0..n)
            .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
            .collect();
        let mass = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        let eps = (0..n).map(|_| 0.02 + 0.1 * rng.uniform()).collect();
        (pos, mass, eps)
    }

    #[test]
    fn momentum_conserved_to_rounding() {
        let (pos, mass, eps) = random_set(1000, 7);
        let (acc, _) = direct_sum::<WendlandC4>(&pos, &mass, &eps, 1.0);
        let mut total = [0.0; 3];
        let mut scale = 0.0;
        for (a, m) in acc.iter().zip(&mass) {
            for k in 0..3 {
                total[k] += m * a[k];
            }
            scale += m * crate::math::norm(*a);
        }
        for t in total {
            assert!(t.abs() < 1e-13 * scale, "{total:?} vs {scale}");
        }
    }

    #[test]
    fn potential_energy_is_symmetric() {
        let (pos, mass, eps) = random_set(300, 11);
        let (_, pot) = direct_sum::<WendlandC4>(&pos, &mass, &eps, 1.0);
        let e = potential_energy(&mass, &pot);
        // Over pairs a < b, each counted once.
        let s = Softening::<WendlandC4>::new();
        let mut pairs = 0.0;
        for a in 0..pos.len() {
            for b in a + 1..pos.len() {
                let r = crate::math::norm(crate::math::sub(pos[a], pos[b]));
                pairs += mass[a] * mass[b] * s.pair(r, eps[a], eps[b]).1;
            }
        }
        assert!(((e - pairs) / pairs).abs() < 1e-13, "{e} vs {pairs}");
        // Reversing the particle order leaves the energy unchanged.
        let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
        let pos_r: Vec<Vec3> = pos.iter().rev().copied().collect();
        let (_, pot_r) = direct_sum::<WendlandC4>(&pos_r, &rev(&mass), &rev(&eps), 1.0);
        let e_r = potential_energy(&rev(&mass), &pot_r);
        assert!(((e - e_r) / e).abs() < 1e-13);
    }
}
