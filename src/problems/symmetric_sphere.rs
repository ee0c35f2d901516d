//! A point-symmetric fcc ball: every point x has its twin −x. Used by the
//! `boss_bodenheimer` generator, whose cloud must stay symmetric under
//! x → −x (so that the m = 2 collapse forms two equal fragments and no
//! lattice noise seeds an m = 1 mode).
//!
//! [`lattice_sphere`](super::sphere::lattice_sphere) lays its lattice about
//! a generic centre, which has no inversion symmetry; mirroring half of it
//! would interleave two lattices with a random offset and put some points
//! arbitrarily close to others. Here instead:
//!
//! 1. The fcc lattice (cubic cell a = 1) is laid about c = (½, 0, 0), an
//!    octahedral hole of the lattice: a centre of inversion (p ↦ 2c − p maps
//!    the lattice onto itself) with the full cubic point group, and not a
//!    lattice point, so no point is its own twin. The offsets d = p − c are
//!    multiples of ½, so |d|² and the comparisons below are exact.
//! 2. One point of each twin pair is kept (the first non-zero component of
//!    d positive) and the kept points are sorted by |d|, ties by generation
//!    index. Shells of equal |d| are taken whole, innermost first, until
//!    `n_pairs` are reached; the last shell is usually taken in part, its
//!    pairs picked greedily to keep the traceless second moment
//!    Σ (d dᵀ − |d|² I/3) of the set at zero (every whole shell has none,
//!    by the cubic symmetry about c), so that the set stays isotropic to
//!    second order and the moment of inertia about any axis is the same.
//! 3. Each shell of pairs with ranks k0 … k0 + s − 1 (of n_pairs) gets the
//!    mass fraction X = (k0 + s/2) / n_pairs, the middle of the mass it
//!    carries, as in `lattice_sphere` but shell by shell: a uniform sphere
//!    of radius R places it at R X^{1/3}. A shell keeps one radius, so the
//!    lattice's local order is kept while the enclosed mass is exact to
//!    half a shell at every radius and no point lies outside R.
//! 4. The directions are turned by one seeded uniformly random rotation
//!    (Shoemake 1992), the same for both twins, so the lattice planes are
//!    not aligned with the axes.
//!
//! The caller places the kept point at r e and its twin at −(r e), exactly.

use super::sphere::{fcc_ball, random_rotation};
use super::Rng;
use crate::math::Vec3;
use std::f64::consts::PI;

/// The inversion centre of step 1: an octahedral hole of the fcc cell.
const CENTRE: Vec3 = [0.5, 0.0, 0.0];

/// True for the kept point of a twin pair: the first non-zero component of
/// d is positive.
fn kept(d: &Vec3) -> bool {
    d.iter().find(|&&x| x != 0.0).is_some_and(|&x| x > 0.0)
}

/// The traceless second moment d dᵀ − |d|² I/3 as its six components
/// (xx, yy, zz, xy, xz, yz).
fn traceless_moment(d: Vec3) -> [f64; 6] {
    let t = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / 3.0;
    [
        d[0] * d[0] - t,
        d[1] * d[1] - t,
        d[2] * d[2] - t,
        d[0] * d[1],
        d[0] * d[2],
        d[1] * d[2],
    ]
}

/// The squared Frobenius norm of a symmetric tensor in the six-component
/// form of [`traceless_moment`].
fn frobenius2(q: &[f64; 6]) -> f64 {
    q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + 2.0 * (q[3] * q[3] + q[4] * q[4] + q[5] * q[5])
}

/// `n_pairs` unit directions e with their mass fractions X (in
/// non-decreasing order of X) of the point-symmetric fcc ball described in
/// the module docs: the kept point of each twin pair. Its twin is −e with
/// the same X.
pub fn symmetric_lattice_sphere(n_pairs: usize, seed: u64) -> Vec<(Vec3, f64)> {
    if n_pairs == 0 {
        return Vec::new();
    }
    let mut rng = Rng::new(seed);
    let rot = random_rotation(&mut rng);
    // Four points per unit cell: a ball of radius ρ holds ≈ (16π/3) ρ³
    // points, half of them kept. Every point within `reach` is generated,
    // so every shell with |d| ≤ reach is whole.
    let mut want = 2.0 * n_pairs as f64 * 1.05 + 64.0;
    let pts: Vec<Vec3> = loop {
        let reach = (3.0 * want / (16.0 * PI)).cbrt() + 1.0;
        let pts: Vec<Vec3> = fcc_ball(CENTRE, reach).into_iter().filter(kept).collect();
        if pts.len() >= n_pairs {
            break pts;
        }
        want *= 1.5;
    };
    let r2: Vec<f64> = pts.iter().map(|d| crate::math::norm2(*d)).collect();
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_unstable_by(|&a, &b| r2[a].total_cmp(&r2[b]).then(a.cmp(&b)));
    // The whole shells below the last one, then a greedy pick of the rest
    // from the last shell.
    let last = r2[order[n_pairs - 1]];
    let inner = order.partition_point(|&i| r2[i] < last);
    let shell_end = order.partition_point(|&i| r2[i] <= last);
    let mut chosen: Vec<usize> = order[..inner].to_vec();
    let mut free: Vec<usize> = order[inner..shell_end].to_vec();
    let mut q = [0.0; 6];
    while chosen.len() < n_pairs {
        let after = |i: usize| {
            let m = traceless_moment(pts[i]);
            let mut s = q;
            for (sk, mk) in s.iter_mut().zip(m) {
                *sk += mk;
            }
            frobenius2(&s)
        };
        let (j, _) = free.iter().enumerate().map(|(j, &i)| (j, after(i))).fold(
            (0, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        );
        let i = free.remove(j);
        for (sk, mk) in q.iter_mut().zip(traceless_moment(pts[i])) {
            *sk += mk;
        }
        chosen.push(i);
    }
    // Mass fractions shell by shell.
    let mut out = Vec::with_capacity(n_pairs);
    let mut k0 = 0;
    while k0 < n_pairs {
        let shell = r2[chosen[k0]];
        let s = chosen[k0..].partition_point(|&i| r2[i] == shell);
        let x = (k0 as f64 + 0.5 * s as f64) / n_pairs as f64;
        for &i in &chosen[k0..k0 + s] {
            let d = pts[i];
            let len = r2[i].sqrt();
            let mut e = [0.0; 3];
            for (row, ek) in rot.iter().zip(e.iter_mut()) {
                *ek = (row[0] * d[0] + row[1] * d[1] + row[2] * d[2]) / len;
            }
            out.push((e, x));
        }
        k0 += s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{norm, sub};

    /// The points r e and their twins −r e of a uniform unit ball.
    fn ball(n_pairs: usize, seed: u64) -> Vec<Vec3> {
        let mut pos = Vec::new();
        for (e, x) in symmetric_lattice_sphere(n_pairs, seed) {
            let r = x.cbrt();
            let p = [r * e[0], r * e[1], r * e[2]];
            pos.push(p);
            pos.push([-p[0], -p[1], -p[2]]);
        }
        pos
    }

    #[test]
    fn exactly_n_pairs_of_unit_directions_inside_the_ball() {
        for n in [1, 2, 3, 7, 500, 2345] {
            let s = symmetric_lattice_sphere(n, 3);
            assert_eq!(s.len(), n);
            let mut last = 0.0;
            for (e, x) in &s {
                assert!((norm(*e) - 1.0).abs() < 1e-14);
                assert!(*x > 0.0 && *x < 1.0 && *x >= last);
                last = *x;
            }
        }
    }

    #[test]
    fn no_point_is_near_its_twin_or_another() {
        // The lattice spacing of n points in the unit ball is a/√2 with
        // (16π/3)(1/a)³ = n; the shell-wise mapping keeps every nearest
        // neighbour within −20 % … +5 % of it.
        let n_pairs = 2000;
        let pos = ball(n_pairs, 5);
        let a = (4.0 * PI / 3.0 / (2 * n_pairs) as f64 * 4.0).cbrt();
        let want = a / 2f64.sqrt();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for p in &pos {
            let d = pos
                .iter()
                .map(|q| norm(sub(*q, *p)))
                .filter(|&d| d > 0.0)
                .fold(f64::INFINITY, f64::min);
            lo = lo.min(d / want);
            hi = hi.max(d / want);
        }
        assert!(lo > 0.8 && hi < 1.05, "nearest neighbours {lo} … {hi}");
    }

    #[test]
    fn second_moment_is_isotropic() {
        // Σ x xᵀ / n = (1/5) I for a uniform unit ball.
        for (n_pairs, tol) in [(500, 1e-2), (10_000, 2e-3)] {
            let pos = ball(n_pairs, 2);
            let n = pos.len() as f64;
            for i in 0..3 {
                for j in 0..3 {
                    let m = pos.iter().map(|p| p[i] * p[j]).sum::<f64>() / n;
                    let want = if i == j { 0.2 } else { 0.0 };
                    assert!((m - want).abs() < tol, "n = {n}: <x{i} x{j}> = {m}");
                }
            }
        }
    }

    #[test]
    fn enclosed_mass_follows_the_volume() {
        // Each shell sits at the middle of the mass it carries: the
        // fraction strictly inside it and the fraction up to and including
        // it bracket X, and differ from X by half the shell.
        let n_pairs = 10_000;
        let s = symmetric_lattice_sphere(n_pairs, 1);
        let np = n_pairs as f64;
        let mut largest = 0;
        let mut k0 = 0;
        while k0 < n_pairs {
            let x = s[k0].1;
            let k1 = k0 + s[k0..].partition_point(|p| p.1 == x);
            assert!(k0 as f64 / np < x && x < k1 as f64 / np);
            assert!((x - 0.5 * (k0 + k1) as f64 / np).abs() < 1e-15);
            largest = largest.max(k1 - k0);
            k0 = k1;
        }
        // The largest shells of the lattice about c hold 168 pairs at this
        // n (|d|² values with many representations), so M(<r) = r³ holds to
        // half of that, 0.8 %, at worst.
        assert!(largest <= 200, "largest shell {largest} pairs");
        let pos = ball(n_pairs, 1);
        let n = pos.len() as f64;
        for r in [0.2, 0.5, 0.8] {
            let frac = pos.iter().filter(|p| norm(**p) < r).count() as f64 / n;
            let want: f64 = r * r * r;
            assert!(
                (frac - want).abs() <= 0.5 * largest as f64 / np,
                "M(<{r}) = {frac}, {want}"
            );
        }
    }

    #[test]
    fn seeded_and_reproducible() {
        assert_eq!(
            symmetric_lattice_sphere(300, 4),
            symmetric_lattice_sphere(300, 4)
        );
        assert_ne!(
            symmetric_lattice_sphere(300, 4),
            symmetric_lattice_sphere(300, 5)
        );
    }
}
