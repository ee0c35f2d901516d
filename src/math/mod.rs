//! Small vector helpers and the periodic wrap used by every pair loop.

/// A 3-vector of positions or velocities.
pub type Vec3 = [f64; 3];

/// Squared Euclidean norm.
#[inline(always)]
pub fn norm2(v: Vec3) -> f64 {
    v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
}

/// Euclidean norm.
#[inline(always)]
pub fn norm(v: Vec3) -> f64 {
    norm2(v).sqrt()
}

/// `a - b`.
#[inline(always)]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product `a × b`.
#[inline(always)]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Wraps a coordinate into `[0, l)`.
#[inline]
pub fn wrap_into_box(x: f64, l: f64) -> f64 {
    let y = x - l * (x / l).floor();
    // `floor` can leave y == l for x a tiny negative number.
    if y >= l {
        0.0
    } else {
        y
    }
}

/// Minimum image of a coordinate difference `dx = x_b - x_a` of two points
/// that both lie in `[0, l)`, so that `|dx| < l`. Branch-free (compare and
/// mask) so that the pair loops vectorise without SSE4.1 rounding.
#[inline(always)]
pub fn min_image(dx: f64, l: f64) -> f64 {
    let half = 0.5 * l;
    let up = if dx > half { l } else { 0.0 };
    let down = if dx < -half { l } else { 0.0 };
    dx - up + down
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_stays_in_box() {
        for &x in &[-1e-17, -0.3, 0.0, 0.999_999, 1.0, 2.5, -7.25] {
            let y = wrap_into_box(x, 1.0);
            assert!((0.0..1.0).contains(&y), "{x} -> {y}");
        }
    }

    #[test]
    fn min_image_is_nearest() {
        let l = 2.0;
        for &(a, b) in &[(0.1, 1.95), (1.9, 0.05), (0.5, 1.4), (0.0, 1.0)] {
            let d = min_image(b - a, l);
            assert!(d.abs() <= 0.5 * l + 1e-15);
            let k = ((b - a - d) / l).round();
            assert!((b - a - d - k * l).abs() < 1e-14);
        }
    }
}
