//! The dominant eigenpair of the small Hessenberg matrix H_k of the
//! Arnoldi relation A Q_k = Q_{k+1} H̄_k ([`super::lanczos`]): the start
//! from the top eigenpair of its symmetric part (cyclic Jacobi), then the
//! Rayleigh quotient iteration (Parlett, The Symmetric Eigenvalue Problem,
//! ch. 4; for a non-symmetric matrix it is inverse iteration, Golub & Van
//! Loan, Matrix Computations, 4th ed., §7.6.1, with the Rayleigh shift),
//! each solve by Gaussian elimination with partial pivoting. H_k is H_k
//! of an operator with a real simple dominant eigenvalue (Perron), close
//! to symmetric: the iteration starts next to the dominant pair and
//! converges to it. Fixed-order arithmetic: the same bits on every rank.

use super::jacobi::top_eigenpair;

/// x solving (a − μ I) x = b, by elimination with partial pivoting; a
/// zero pivot (μ exactly an eigenvalue) is replaced by a tiny one, which
/// inverse iteration tolerates (the solution is then the eigenvector).
fn shifted_solve(a: &[Vec<f64>], mu: f64, b: &[f64]) -> Vec<f64> {
    let n = a.len();
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row: Vec<f64> = (0..n)
                .map(|j| a[i][j] - if i == j { mu } else { 0.0 })
                .collect();
            row.push(b[i]);
            row
        })
        .collect();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |s, x| s.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..n {
        let piv = (col..n).fold(col, |p, r| {
            if m[r][col].abs() > m[p][col].abs() {
                r
            } else {
                p
            }
        });
        m.swap(col, piv);
        if m[col][col].abs() < 1e-300 * scale {
            m[col][col] = f64::EPSILON * scale;
        }
        for r in col + 1..n {
            let f = m[r][col] / m[col][col];
            for c in col..=n {
                m[r][c] -= f * m[col][c];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| m[i][j] * x[j]).sum();
        x[i] = (m[i][n] - s) / m[i][i];
    }
    x
}

fn unit(x: &[f64]) -> Vec<f64> {
    let n = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    x.iter().map(|v| v / n).collect()
}

/// The dominant eigenvalue of the square `a` (close to symmetric, with a
/// real dominant eigenvalue) and a unit right eigenvector.
pub fn dominant_eigenpair(a: &[Vec<f64>]) -> (f64, Vec<f64>) {
    let n = a.len();
    let (mut mu, mut x) = top_eigenpair(a);
    let apply = |x: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| a[i][j] * x[j]).sum())
            .collect()
    };
    for _ in 0..50 {
        let y = unit(&shifted_solve(a, mu, &x));
        let ay = apply(&y);
        let next: f64 = y.iter().zip(&ay).map(|(p, q)| p * q).sum();
        // Residual of the pair, relative to the matrix scale.
        let res = ay
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - next * q).powi(2))
            .sum::<f64>()
            .sqrt();
        x = y;
        let settled = (next - mu).abs() <= 4.0 * f64::EPSILON * next.abs();
        mu = next;
        if settled || res <= 4.0 * f64::EPSILON * mu.abs() {
            break;
        }
    }
    (mu, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_symmetric_matrix_of_known_spectrum() {
        // A = P Λ P⁻¹ with P = I + ε N (N strictly upper triangular of
        // ones, P⁻¹ = Σ (−ε N)ᵏ), Λ = diag(1, 0.99, 0.98, …): A has the
        // eigenvalues Λ and the dominant eigenvector P e₀ = e₀.
        let n = 12;
        let eps = 0.05;
        let p: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if i == j {
                            1.0
                        } else if j > i {
                            eps
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        // P⁻¹ of I + εN, N the ones above the diagonal: (P⁻¹)_ij = −ε(1−ε)^(j−i−1), j > i.
        let pinv: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| match j {
                        j if j == i => 1.0,
                        j if j > i => -eps * (1.0 - eps).powi((j - i - 1) as i32),
                        _ => 0.0,
                    })
                    .collect()
            })
            .collect();
        let lam: Vec<f64> = (0..n).map(|k| 1.0 - 0.01 * k as f64).collect();
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).map(|k| p[i][k] * lam[k] * pinv[k][j]).sum())
                    .collect()
            })
            .collect();
        let (mu, x) = dominant_eigenpair(&a);
        // Measured: μ = 1 and |x₀| = 1 to the bit, |x_i| ≤ 1.3e-16 else.
        assert!((mu - 1.0).abs() <= 4.0 * f64::EPSILON, "{mu}");
        assert!((x[0].abs() - 1.0).abs() <= 4.0 * f64::EPSILON, "{x:?}");
        assert!(x[1..].iter().all(|v| v.abs() < 4e-16), "{x:?}");
    }
}
