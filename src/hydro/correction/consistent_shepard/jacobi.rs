//! The largest eigenpair of a small dense symmetric matrix by the cyclic
//! Jacobi method (Golub & Van Loan, Matrix Computations, 4th ed., §8.5,
//! the cyclic-by-row sweep; rotation angles as in Press et al., Numerical
//! Recipes, 2nd ed., §11.1). For the Rayleigh–Ritz step of the Lanczos
//! iteration ([`super::lanczos`]): the matrices are at most a few tens of
//! rows, the arithmetic is in a fixed order, so every rank gets the same
//! bits from the same matrix.

/// The largest eigenvalue of the symmetric `a` (rows of equal length, only
/// the symmetric part is read) and its unit eigenvector.
pub fn top_eigenpair(a: &[Vec<f64>]) -> (f64, Vec<f64>) {
    let n = a.len();
    let mut a: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| 0.5 * (a[i][j] + a[j][i])).collect())
        .collect();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off <= 1e-32 * scale {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                // tan φ = t, the smaller root of t² + 2θt − 1 = 0 (NR 11.1.8).
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // A ← Jᵀ A J, V ← V J with J the (p, q) rotation.
                for row in a.iter_mut().chain(v.iter_mut()) {
                    let (xp, xq) = (row[p], row[q]);
                    row[p] = c * xp - s * xq;
                    row[q] = s * xp + c * xq;
                }
                for k in 0..n {
                    let (xp, xq) = (a[p][k], a[q][k]);
                    a[p][k] = c * xp - s * xq;
                    a[q][k] = s * xp + c * xq;
                }
            }
        }
    }
    let top = (0..n).fold(0, |b, i| if a[i][i] > a[b][b] { i } else { b });
    (a[top][top], v.iter().map(|row| row[top]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_second_difference_matrix_has_its_analytic_top_pair() {
        // tridiag(−1, 2, −1) of order n: eigenvalues 2 − 2 cos(kπ/(n+1)),
        // eigenvectors sin(j k π/(n+1)); the largest is k = n.
        for n in [1usize, 2, 5, 17, 40] {
            let a: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| match i.abs_diff(j) {
                            0 => 2.0,
                            1 => -1.0,
                            _ => 0.0,
                        })
                        .collect()
                })
                .collect();
            let (lambda, y) = top_eigenpair(&a);
            let m = (n + 1) as f64;
            let want = 2.0 - 2.0 * (n as f64 * PI / m).cos();
            // Measured: |λ − λ_exact| ≤ 3.4e-14 (n = 40), 9e-15 (n = 17).
            assert!((lambda - want).abs() < 1e-13, "n = {n}: {lambda} vs {want}");
            let exact: Vec<f64> = (1..=n)
                .map(|j| (j as f64 * n as f64 * PI / m).sin())
                .collect();
            let norm = exact.iter().map(|x| x * x).sum::<f64>().sqrt();
            let dot: f64 = y.iter().zip(&exact).map(|(a, b)| a * b).sum::<f64>() / norm;
            // Measured: |1 − |cos|| ≤ 4.0e-15 (n = 40).
            assert!((dot.abs() - 1.0).abs() < 1.2e-14, "n = {n}: cos = {dot}");
        }
    }
}
