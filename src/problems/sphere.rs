//! Equal-mass particles of a spherically symmetric ball, shared by the
//! `evrard` and `polytrope` generators.
//!
//! 1. A face-centred cubic lattice (cubic cell a = 1, four points per cell,
//!    so every point has 12 nearest neighbours at a/√2: the close packing,
//!    whose SPH density is smoother than a simple cubic lattice's) is laid
//!    around a centre c drawn uniformly in one cell from the seed. A generic
//!    c leaves no two points at the same distance from it, so the ranks of
//!    step 3 never split a shell of equal radii (about a lattice point the
//!    shells hold 12, 6, 24, … points each, which ranks would spread over a
//!    factor 2 in radius near the centre).
//! 2. The points are sorted by |p − c| (ties, which a generic c makes
//!    unlikely, broken by generation index). The n − m innermost are kept,
//!    and the last m = min(⌈√n⌉, 2048) are picked from the next 2m points
//!    (a band a small fraction of a spacing thick) greedily, each pick the
//!    one that leaves the smallest dipole Σ (p − c): the n innermost of a
//!    generic centre alone leave a centre of mass ~5e-4 R off at n = 2e4
//!    (~3e-3 R at n = 5e3), the balanced band ~1/n R (3e-5 R at n = 2e4).
//! 3. Each kept point k = 1 … n (in that order) is given the mass fraction
//!    X_k = (k − ½)/n, the middle of the mass shell it carries: as a uniform
//!    sphere of radius R it sits at r_u = R X_k^{1/3} (rank-based scaling).
//!    Because the count of lattice points within a radius follows the
//!    volume closely, r_u differs little from a plain rescaling of |p − c|:
//!    nearest-neighbour distances stay within 1 % of the lattice's for the
//!    median particle, and within −13 % … +1 % for all (the largest
//!    deviations in the innermost few shells, where the count of lattice
//!    points fluctuates most about the volume), so the lattice keeps its
//!    local order, while the enclosed mass is exact to 1/(2n) at every
//!    radius and the outermost particle sits just inside R, at
//!    R (1 − 1/(2n))^{1/3}: a clean surface with no particle outside R.
//!    (A plain rescaling would keep the lattice exact but leave the lattice's
//!    count fluctuations in M(<r), ~10 % within the innermost ~100
//!    particles.)
//! 4. The directions p − c are turned by one seeded uniformly random
//!    rotation (Shoemake 1992, "Uniform random rotations", Graphics Gems
//!    III, 124), so the lattice planes are not aligned with the axes.
//! 5. A generator maps X_k to the radius r_k of its profile, M(<r_k)/M =
//!    X_k (the radial "stretch" of the uniform sphere), in the same
//!    direction.
//!
//! The centre of mass is not shifted afterwards (that would push particles
//! past R); it lies ~1/n R from the origin (step 2).

use super::Rng;
use crate::math::Vec3;
use std::f64::consts::PI;

/// The basis of the face-centred cubic cell (edge 1).
const FCC_BASIS: [Vec3; 4] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.5],
    [0.0, 0.5, 0.5],
];

/// A uniformly random rotation matrix from three uniforms (Shoemake 1992):
/// the unit quaternion (√(1−u₁) sin 2πu₂, √(1−u₁) cos 2πu₂, √u₁ sin 2πu₃,
/// √u₁ cos 2πu₃).
pub(super) fn random_rotation(rng: &mut Rng) -> [Vec3; 3] {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (x, y) = (a * (2.0 * PI * u2).sin(), a * (2.0 * PI * u2).cos());
    let (z, w) = (b * (2.0 * PI * u3).sin(), b * (2.0 * PI * u3).cos());
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// The fcc points p within `reach` of `c`, as offsets p − c.
pub(super) fn fcc_ball(c: Vec3, reach: f64) -> Vec<Vec3> {
    let r2max = reach * reach;
    let lo = |d: usize| (c[d] - reach).floor() as i64 - 1;
    let hi = |d: usize| (c[d] + reach).ceil() as i64 + 1;
    let mut out = Vec::new();
    for i in lo(0)..=hi(0) {
        for j in lo(1)..=hi(1) {
            for k in lo(2)..=hi(2) {
                for b in FCC_BASIS {
                    let d = [
                        i as f64 + b[0] - c[0],
                        j as f64 + b[1] - c[1],
                        k as f64 + b[2] - c[2],
                    ];
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r2max {
                        out.push(d);
                    }
                }
            }
        }
    }
    out
}

/// `n` unit directions with the mass fractions X_k = (k − ½)/n, in order of
/// X, of the seeded rotated fcc ball described in the module docs.
pub fn lattice_sphere(n: usize, seed: u64) -> Vec<(Vec3, f64)> {
    if n == 0 {
        return Vec::new();
    }
    let mut rng = Rng::new(seed);
    let c = [rng.uniform(), rng.uniform(), rng.uniform()];
    let rot = random_rotation(&mut rng);
    // The outer band where the selection balances the dipole: the last m
    // particles are chosen among the next 2m lattice points.
    let m = ((n as f64).sqrt().ceil() as usize).clamp(1, 2048).min(n);
    // Four points per unit cell: a ball of radius ρ holds ≈ (16π/3) ρ³.
    let mut want = (n + m) as f64 * 1.05 + 64.0;
    let pts = loop {
        let reach = (3.0 * want / (16.0 * PI)).cbrt() + 1.0;
        let pts = fcc_ball(c, reach);
        if pts.len() >= n + m {
            break pts;
        }
        want *= 1.5;
    };
    let r2: Vec<f64> = pts.iter().map(|d| crate::math::norm2(*d)).collect();
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_unstable_by(|&a, &b| r2[a].total_cmp(&r2[b]).then(a.cmp(&b)));
    order.truncate(n + m);
    let band = order.split_off(n - m);
    let mut dipole = [0.0; 3];
    for &i in &order {
        for (s, x) in dipole.iter_mut().zip(pts[i]) {
            *s += x;
        }
    }
    // Greedy: each step takes the band point that leaves the smallest
    // dipole (ties to the innermost).
    let mut free = band;
    for _ in 0..m {
        let after = |i: usize| {
            let d = pts[i];
            (0..3).map(|k| (dipole[k] + d[k]).powi(2)).sum::<f64>()
        };
        let (j, _) = free.iter().enumerate().map(|(j, &i)| (j, after(i))).fold(
            (0, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        );
        let i = free.remove(j);
        for (s, x) in dipole.iter_mut().zip(pts[i]) {
            *s += x;
        }
        order.push(i);
    }
    let tail = n - m;
    order[tail..].sort_unstable_by(|&a, &b| r2[a].total_cmp(&r2[b]).then(a.cmp(&b)));
    order
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let d = pts[i];
            let len = r2[i].sqrt().max(f64::MIN_POSITIVE);
            let mut e = [0.0; 3];
            for (row, ek) in rot.iter().zip(e.iter_mut()) {
                *ek = (row[0] * d[0] + row[1] * d[1] + row[2] * d[2]) / len;
            }
            (e, (k as f64 + 0.5) / n as f64)
        })
        .collect()
}

/// `n` positions of a ball whose enclosed-mass fraction at r is given by
/// the inverse `radius_of_fraction`: X ↦ r with M(<r)/M = X.
pub fn stretched_sphere(n: usize, seed: u64, radius_of_fraction: impl Fn(f64) -> f64) -> Vec<Vec3> {
    lattice_sphere(n, seed)
        .into_iter()
        .map(|(e, x)| {
            let r = radius_of_fraction(x);
            [r * e[0], r * e[1], r * e[2]]
        })
        .collect()
}

/// Test helper: `pos` holds equal masses whose enclosed fraction within r
/// follows `fraction(r)` to half a particle's mass (the rank-based mass
/// fractions), with the centre of mass at the origin.
#[cfg(test)]
pub(super) fn assert_profile_and_centre(pos: &[Vec3], fraction: impl Fn(f64) -> f64) {
    let n = pos.len();
    let m = 1.0 / n as f64;
    for r in [0.1, 0.25, 0.5, 0.75] {
        let frac = pos.iter().filter(|p| crate::math::norm(**p) < r).count() as f64 * m;
        let want = fraction(r);
        assert!((frac - want).abs() <= m, "M(<{r}) = {frac}, model {want}");
    }
    for d in 0..3 {
        let x = pos.iter().map(|p| p[d]).sum::<f64>() * m;
        assert!(x.abs() < 1e-3, "centre of mass [{d}] = {x}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::norm;

    #[test]
    fn rotation_is_orthonormal() {
        let m = random_rotation(&mut Rng::new(5));
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-14, "row {i}·row {j} = {dot}");
            }
        }
        // A proper rotation: det = +1.
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        assert!((det - 1.0).abs() < 1e-14);
    }

    #[test]
    fn exactly_n_unit_directions_in_mass_order() {
        for n in [1, 2, 13, 1000, 4321] {
            let s = lattice_sphere(n, 3);
            assert_eq!(s.len(), n);
            for (k, (e, x)) in s.iter().enumerate() {
                assert!((norm(*e) - 1.0).abs() < 1e-14);
                assert_eq!(*x, (k as f64 + 0.5) / n as f64);
            }
        }
    }

    #[test]
    fn uniform_sphere_keeps_the_lattice_spacing() {
        // Mapped as a uniform ball, neighbours stay at the fcc distance
        // a/√2 of the lattice scaled to radius 1: the median to 1 %, all to
        // −13 % … +1 % (seed 7 has the worst centre of seeds 1 … 9).
        let n = 5000;
        let pos = stretched_sphere(n, 7, f64::cbrt);
        let a = (4.0 * PI / 3.0 / n as f64 * 4.0).cbrt();
        let want = a / 2f64.sqrt();
        let mut ratio: Vec<f64> = pos
            .iter()
            .map(|p| {
                pos.iter()
                    .map(|q| norm(crate::math::sub(*q, *p)))
                    .filter(|&d| d > 0.0)
                    .fold(f64::INFINITY, f64::min)
                    / want
            })
            .collect();
        ratio.sort_by(f64::total_cmp);
        let (lo, med, hi) = (ratio[0], ratio[n / 2], ratio[n - 1]);
        assert!(
            lo > 0.85 && hi < 1.02,
            "nearest neighbours {lo} … {hi} of the lattice's"
        );
        assert!((med - 1.0).abs() < 0.01, "median nearest neighbour {med}");
    }

    #[test]
    fn balanced_band_centres_the_mass() {
        for (n, tol) in [(1000, 2e-3), (20_000, 1e-4)] {
            for seed in 1..6 {
                let s = lattice_sphere(n, seed);
                for d in 0..3 {
                    let x = s.iter().map(|(e, x)| e[d] * x.cbrt()).sum::<f64>() / n as f64;
                    assert!(x.abs() < tol, "n = {n}, seed {seed}: centre [{d}] = {x:e}");
                }
            }
        }
    }

    #[test]
    fn seeded_and_reproducible() {
        let s = |seed| stretched_sphere(500, seed, f64::cbrt);
        assert_eq!(s(4), s(4));
        assert_ne!(s(4), s(5));
    }
}
