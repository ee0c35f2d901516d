//! Small dense matrices of the corrections: inversion by Gauss–Jordan
//! elimination with partial pivoting, and the 1-norm condition number.

/// A square matrix, row-major.
pub type Mat<const N: usize> = [[f64; N]; N];

/// The inverse of `a` and its 1-norm condition number κ₁ = ‖A‖₁ ‖A⁻¹‖₁
/// (Golub & Van Loan 2013, §2.6); `None` when a pivot vanishes or the
/// result is not finite.
pub fn inverse<const N: usize>(a: &Mat<N>) -> Option<(Mat<N>, f64)> {
    let mut m = *a;
    let mut inv = [[0.0; N]; N];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let scale = norm1(a);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..N {
        let piv = (col..N)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap_or(col);
        if m[piv][col].abs() <= 1e-300 * scale {
            return None;
        }
        m.swap(col, piv);
        inv.swap(col, piv);
        let d = 1.0 / m[col][col];
        for k in 0..N {
            m[col][k] *= d;
            inv[col][k] *= d;
        }
        for i in 0..N {
            if i == col {
                continue;
            }
            let f = m[i][col];
            if f == 0.0 {
                continue;
            }
            for k in 0..N {
                m[i][k] -= f * m[col][k];
                inv[i][k] -= f * inv[col][k];
            }
        }
    }
    let kappa = scale * norm1(&inv);
    kappa.is_finite().then_some((inv, kappa))
}

/// The 1-norm: the largest column sum of |a_ij|.
pub fn norm1<const N: usize>(a: &Mat<N>) -> f64 {
    (0..N)
        .map(|j| (0..N).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The 3×3 matrix stored row-major in `data[..9]`.
#[inline(always)]
pub fn mat3(data: &[f64]) -> Mat<3> {
    [
        [data[0], data[1], data[2]],
        [data[3], data[4], data[5]],
        [data[6], data[7], data[8]],
    ]
}

/// y = A x.
#[inline(always)]
pub fn mul_vec<const N: usize>(a: &Mat<N>, x: &[f64; N]) -> [f64; N] {
    let mut y = [0.0; N];
    for i in 0..N {
        for k in 0..N {
            y[i] += a[i][k] * x[k];
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_well_conditioned_matrix() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let (inv, kappa) = inverse(&a).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((p - (i == j) as u8 as f64).abs() < 1e-14);
            }
        }
        assert!(kappa > 1.0 && kappa < 10.0, "κ = {kappa}");
    }

    #[test]
    fn singular_matrix_has_no_inverse() {
        let a = [[1.0, 2.0], [2.0, 4.0]];
        assert!(inverse(&a).is_none_or(|(_, k)| k > 1e15));
        assert!(inverse(&[[0.0; 2]; 2]).is_none());
    }

    #[test]
    fn condition_grows_with_near_degeneracy() {
        let eps = 1e-6;
        let a = [[1.0, 0.0], [0.0, eps]];
        let (_, kappa) = inverse(&a).unwrap();
        assert!((kappa - 1.0 / eps).abs() < 1e-6 / eps);
    }
}
