//! Monopole and quadrupole moments of a group of particles and the far field
//! they produce (Hernquist 1987, ApJS 64, 715, eqs. 2–4; Springel 2005,
//! MNRAS 364, 1105, §3.1).
//!
//! The quadrupole is the traceless tensor about the centre of mass,
//!
//! Q_ij = Σ_b m_b (3 y_i y_j − |y|² δ_ij),   y = x_b − x_com,
//!
//! stored as [xx, yy, zz, xy, xz, yz]. The dipole vanishes about the centre
//! of mass. At d = x − x_com, with r = |d|,
//!
//! φ = −G [M/r + ½ dᵀQd / r⁵],
//! a = −∇φ = −G M d/r³ + G Q d / r⁵ − (5/2) G (dᵀQd) d / r⁷.
//!
//! The expansion is Newtonian: the walk only accepts a node when every
//! particle in it is outside the softening of the pair.

use crate::math::Vec3;

/// Traceless quadrupole [xx, yy, zz, xy, xz, yz] about the centre of mass.
pub type Quadrupole = [f64; 6];

/// Mass, centre of mass and traceless quadrupole of the given particles.
/// A massless group gets `fallback` as its centre and zero moments.
pub fn moments(pos: &[Vec3], mass: &[f64], fallback: Vec3) -> (f64, Vec3, Quadrupole) {
    let total: f64 = mass.iter().sum();
    if total <= 0.0 {
        return (0.0, fallback, [0.0; 6]);
    }
    let mut com = [0.0; 3];
    for (x, m) in pos.iter().zip(mass) {
        for k in 0..3 {
            com[k] += m * x[k];
        }
    }
    com = com.map(|c| c / total);
    let mut q = [0.0; 6];
    for (x, m) in pos.iter().zip(mass) {
        let y = [x[0] - com[0], x[1] - com[1], x[2] - com[2]];
        let y2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
        q[0] += m * (3.0 * y[0] * y[0] - y2);
        q[1] += m * (3.0 * y[1] * y[1] - y2);
        q[2] += m * (3.0 * y[2] * y[2] - y2);
        q[3] += m * 3.0 * y[0] * y[1];
        q[4] += m * 3.0 * y[0] * y[2];
        q[5] += m * 3.0 * y[1] * y[2];
    }
    (total, com, q)
}

/// The field of a monopole M plus quadrupole Q at d = x − x_com, per unit G:
/// returns (a/G, φ/G) from the expansion in the module docs.
#[inline(always)]
pub fn far_field(d: Vec3, mass: f64, q: &Quadrupole) -> (Vec3, f64) {
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let inv_r2 = 1.0 / r2;
    let inv_r = inv_r2.sqrt();
    let inv_r3 = inv_r * inv_r2;
    let inv_r5 = inv_r3 * inv_r2;
    let qd = [
        q[0] * d[0] + q[3] * d[1] + q[4] * d[2],
        q[3] * d[0] + q[1] * d[1] + q[5] * d[2],
        q[4] * d[0] + q[5] * d[1] + q[2] * d[2],
    ];
    let dqd = d[0] * qd[0] + d[1] * qd[1] + d[2] * qd[2];
    let radial = -mass * inv_r3 - 2.5 * dqd * inv_r5 * inv_r2;
    let acc = [
        radial * d[0] + qd[0] * inv_r5,
        radial * d[1] + qd[1] * inv_r5,
        radial * d[2] + qd[2] * inv_r5,
    ];
    let phi = -mass * inv_r - 0.5 * dqd * inv_r5;
    (acc, phi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::Rng;

    #[test]
    fn quadrupole_is_traceless_and_com_correct() {
        let pos = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let (m, com, q) = moments(&pos, &[1.0, 1.0, 2.0], [0.0; 3]);
        assert_eq!(m, 4.0);
        assert!((com[1] - 1.0).abs() < 1e-15 && com[0].abs() < 1e-15);
        assert!((q[0] + q[1] + q[2]).abs() < 1e-14);
    }

    #[test]
    fn far_field_converges_to_direct_sum_as_r_to_the_minus_four() {
        let mut rng = Rng::new(3);
        let pos: Vec<Vec3> = (0..20)
            .map(|_| {
                [
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                ]
            })
            .collect();
        let mass: Vec<f64> = (0..20).map(|_| rng.uniform()).collect();
        let (m, com, q) = moments(&pos, &mass, [0.0; 3]);
        let mut last = f64::INFINITY;
        for &dist in &[4.0, 8.0, 16.0] {
            let x = [
                com[0] + dist * 0.6,
                com[1] - dist * 0.48,
                com[2] + dist * 0.64,
            ];
            let mut exact = [0.0; 3];
            let mut phi_exact = 0.0;
            for (p, mb) in pos.iter().zip(&mass) {
                let d = crate::math::sub(x, *p);
                let r = crate::math::norm(d);
                for k in 0..3 {
                    exact[k] -= mb * d[k] / (r * r * r);
                }
                phi_exact -= mb / r;
            }
            let (a, phi) = far_field(crate::math::sub(x, com), m, &q);
            let err = crate::math::norm(crate::math::sub(a, exact)) / crate::math::norm(exact);
            assert!(((phi - phi_exact) / phi_exact).abs() < 0.1 * err.max(1e-12) * dist);
            // Octupole error: relative error falls as (size/r)³ or faster.
            assert!(err < last / 6.0, "dist {dist}: {err:e} (previous {last:e})");
            last = err;
        }
    }
}
