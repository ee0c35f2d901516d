//! The moment systems of the matrix schemes, in units of H so that their
//! entries are of order one and the condition estimate means the same at
//! every resolution: with test functions ψ_k and basis φ_l of the Taylor
//! expansion f_b = Σ_l u_l φ_l(x_b − x_a), the system is
//! A u = b with A_kl = Σ_b V_b ψ_k(b) φ_l(b) and b_k = Σ_b V_b f_b ψ_k(b)
//! (Liu & Liu 2006, eqs. 27–31). Written with ψ̂ = S_ψ ψ and φ̂ = S_φ φ
//! (powers of H), A⁻¹ = S_φ Â⁻¹ S_ψ.

use super::linalg::{inverse, Mat};
use super::{Neighbourhood, Pair};
use crate::math::Vec3;

/// Â = Σ_j V_j ψ̂(j) φ̂(j)ᵀ, from the scaled pair (d/H) and H.
#[inline(always)]
pub fn moment_matrix<const N: usize>(
    nb: &Neighbourhood,
    psi: impl Fn(&Pair, f64) -> [f64; N],
    phi: impl Fn(Vec3) -> [f64; N],
) -> Mat<N> {
    let inv_h = 1.0 / nb.h;
    let mut a = [[0.0; N]; N];
    for j in 0..nb.len() {
        let p = nb.pair(j);
        let ps = psi(&p, nb.h);
        let ph = phi(p.d.map(|x| x * inv_h));
        let v = nb.vol[j];
        for k in 0..N {
            let vk = v * ps[k];
            for l in 0..N {
                a[k][l] += vk * ph[l];
            }
        }
    }
    a
}

/// b̂ = Σ_j V_j f_j ψ̂(j).
#[inline(always)]
pub fn moment_rhs<const N: usize>(
    nb: &Neighbourhood,
    f: &[f64],
    psi: impl Fn(&Pair, f64) -> [f64; N],
) -> [f64; N] {
    let mut b = [0.0; N];
    for j in 0..nb.len() {
        let ps = psi(&nb.pair(j), nb.h);
        let vf = nb.vol[j] * f[j];
        for k in 0..N {
            b[k] += vf * ps[k];
        }
    }
    b
}

/// The inverse of the scaled system and its condition estimate (∞ when
/// singular). The rows are first equilibrated (each divided by its largest
/// entry, Golub & Van Loan 2013, §3.5.2), so that κ₁ measures how close the
/// neighbourhood is to a degenerate one, not how the units fall.
pub fn solve_system<const N: usize>(a: &Mat<N>) -> (Mat<N>, f64) {
    let mut r = [0.0; N];
    let mut eq = *a;
    for k in 0..N {
        let m = a[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        r[k] = if m > 0.0 { 1.0 / m } else { 0.0 };
        for v in eq[k].iter_mut() {
            *v *= r[k];
        }
    }
    match inverse(&eq) {
        // A⁻¹ = (R A)⁻¹ R.
        Some((mut inv, kappa)) => {
            for row in inv.iter_mut() {
                for (v, s) in row.iter_mut().zip(&r) {
                    *v *= s;
                }
            }
            (inv, kappa)
        }
        None => ([[0.0; N]; N], f64::INFINITY),
    }
}

/// The solution û = Â⁻¹ b̂ of the scaled system for the samples `f`: the
/// value, then the derivatives times powers of H (û_k = u_k H^order).
#[inline(always)]
pub fn moment_solution<const N: usize>(
    nb: &Neighbourhood,
    f: &[f64],
    psi: impl Fn(&Pair, f64) -> [f64; N] + Copy,
    phi: impl Fn(Vec3) -> [f64; N],
) -> [f64; N] {
    let (inv, _) = solve_system(&moment_matrix(nb, psi, phi));
    super::linalg::mul_vec(&inv, &moment_rhs(nb, f, psi))
}
