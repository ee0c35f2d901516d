//! Kernel invariants: normalisation, positivity, monotonicity, compact
//! support, and derivatives against finite differences.

use super::*;

/// ∫ W dV = 4π ∫₀^H W(r) r² dr, by composite Simpson on 20 000 intervals.
fn volume_integral<K: Kernel>(h: f64) -> f64 {
    let n = 20_000;
    let dr = h / n as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let r = i as f64 * dr;
        let wgt = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += wgt * K::w(r, h) * r * r;
    }
    4.0 * PI * s * dr / 3.0
}

fn check_invariants<K: Kernel>() {
    for &h in &[0.3, 1.0, 2.7] {
        let integral = volume_integral::<K>(h);
        assert!(
            (integral - 1.0).abs() < 1e-6,
            "{}: ∫W dV = {integral} at H = {h}",
            K::NAME
        );
        assert_eq!(K::w(h, h), 0.0, "{}: W(H) != 0", K::NAME);
        assert_eq!(K::w(1.5 * h, h), 0.0, "{}: W beyond H != 0", K::NAME);
        let n = 1000;
        let mut prev = f64::INFINITY;
        for i in 0..=n {
            let r = h * i as f64 / n as f64;
            let w = K::w(r, h);
            assert!(w >= 0.0, "{}: W < 0 at r = {r}", K::NAME);
            assert!(w <= prev + 1e-15, "{}: W increases at r = {r}", K::NAME);
            prev = w;
            assert!(K::dw_dr(r, h) <= 0.0, "{}: dW/dr > 0 at r = {r}", K::NAME);
        }
    }
}

fn check_derivatives<K: Kernel>() {
    let h = 1.3;
    let eps = 1e-6;
    for i in 1..200 {
        let r = h * i as f64 / 200.0;
        let fd_r = (K::w(r + eps, h) - K::w(r - eps, h)) / (2.0 * eps);
        let fd_h = (K::w(r, h + eps) - K::w(r, h - eps)) / (2.0 * eps);
        let scale = K::SIGMA / h.powi(4);
        assert!(
            (fd_r - K::dw_dr(r, h)).abs() < 1e-6 * scale,
            "{}: dW/dr at r = {r}: {} vs fd {fd_r}",
            K::NAME,
            K::dw_dr(r, h)
        );
        assert!(
            (fd_h - K::dw_dh(r, h)).abs() < 1e-6 * scale,
            "{}: dW/dH at r = {r}: {} vs fd {fd_h}",
            K::NAME,
            K::dw_dh(r, h)
        );
        let q = r / h;
        assert!((K::df(q) - q * K::df_over_q(q)).abs() < 1e-14);
        // Central differences of f' are good to eps² f'''' where f''' is
        // smooth and to eps |Δf'''| at a break of f''' (the cubic spline's
        // q = ½): 1e-4 covers both.
        let fd_q = (K::df(q + eps) - K::df(q - eps)) / (2.0 * eps);
        assert!(
            (fd_q - K::d2f(q)).abs() < 1e-4 * (1.0 + fd_q.abs()),
            "{}: f'' at q = {q}: {} vs fd {fd_q}",
            K::NAME,
            K::d2f(q)
        );
    }
}

#[test]
fn wendland_c2_invariants() {
    check_invariants::<WendlandC2>();
    check_derivatives::<WendlandC2>();
}

#[test]
fn wendland_c4_invariants() {
    check_invariants::<WendlandC4>();
    check_derivatives::<WendlandC4>();
}

#[test]
fn wendland_c6_invariants() {
    check_invariants::<WendlandC6>();
    check_derivatives::<WendlandC6>();
}

#[test]
fn cubic_spline_invariants() {
    check_invariants::<CubicSpline>();
    check_derivatives::<CubicSpline>();
}

#[test]
fn self_contribution_of_c4_is_about_21() {
    let s = WendlandC4::self_neighbours();
    assert!((s - 20.625).abs() < 1e-12, "C4 self-contribution {s}");
}
