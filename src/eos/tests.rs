use super::*;

fn numeric_c2(eos: &Eos, rho: f64) -> f64 {
    let d = rho * 1e-6;
    let p = |r: f64| eos.pressure_and_sound_speed(r, 0.0).0;
    (p(rho + d) - p(rho - d)) / (2.0 * d)
}

fn numeric_du(eos: &Eos, rho: f64) -> f64 {
    let d = rho * 1e-6;
    let u = |r: f64| eos.compression_energy(r).unwrap();
    (u(rho + d) - u(rho - d)) / (2.0 * d)
}

fn kinds() -> Vec<Eos> {
    let p = |kind, th: Option<Vec<f64>>| EosParams {
        kind,
        gamma: 5.0 / 3.0,
        c0: Some(0.3),
        rho_crit: Some(2.0),
        thresholds: th,
        k: Some(0.7),
    };
    vec![
        p(EosKind::Polytropic, None).resolve().unwrap(),
        p(EosKind::Isothermal, None).resolve().unwrap(),
        p(EosKind::Barotropic, None).resolve().unwrap(),
        p(EosKind::Piecewise, Some(vec![1.0, 10.0, 100.0]))
            .resolve()
            .unwrap(),
    ]
}

#[test]
fn ideal_gas_pressure_and_sound_speed() {
    let e = Eos::Ideal { gamma: 5.0 / 3.0 };
    let (p, c) = e.pressure_and_sound_speed(2.0, 1.5);
    assert!((p - 2.0).abs() < 1e-14);
    assert!((c - (5.0f64 / 3.0).sqrt()).abs() < 1e-14);
    assert!(e.has_energy_equation() && e.compression_energy(1.0).is_none());
}

/// c² = dP/dρ and du/dρ = P/ρ² (the compression energy), for every
/// barotropic kind, across the piecewise thresholds.
#[test]
fn barotropic_kinds_are_consistent() {
    for e in kinds() {
        assert!(!e.has_energy_equation());
        for rho in [0.01, 0.5, 1.7, 3.0, 20.0, 500.0] {
            let (p, c) = e.pressure_and_sound_speed(rho, 0.0);
            assert!(
                (c * c / numeric_c2(&e, rho) - 1.0).abs() < 1e-6,
                "{e:?} {rho}"
            );
            assert!((numeric_du(&e, rho) / (p / (rho * rho)) - 1.0).abs() < 1e-6);
        }
    }
}

/// The piecewise EOS of `kinds()`, picked by its variant (not by position).
fn piecewise_kind() -> Eos {
    let e = kinds()
        .into_iter()
        .find(|e| matches!(e, Eos::Piecewise { .. }))
        .expect("kinds() holds a piecewise EOS");
    match &e {
        Eos::Piecewise { thresholds, .. } => assert_eq!(thresholds, &[1.0, 10.0, 100.0]),
        _ => unreachable!(),
    }
    e
}

/// P and u are continuous at each of the three thresholds, and the segments
/// really change there (γ below ≠ γ above, so a jump would show). The
/// oracle is independent of `piecewise()`: with c0 = 0.3 and thresholds
/// 1, 10, 100, P(ρ1) = c0² ρ1, P(ρ2) = P(ρ1) (ρ2/ρ1)^(7/5) and
/// P(ρ3) = P(ρ2) (ρ3/ρ2)^(11/10). Measured (`cargo test --release --lib
/// eos::tests::piecewise`): |P_below/P_above − 1| ≤ 1.4e-12 (the 1e-12 step
/// times γ; bound 4e-12), |P/oracle − 1| = 0 (bound 1e-15), |γ − γ_exact|
/// ≤ 4.4e-16 (bound 2e-15), |u_below − u_at| ≤ 1.0 eps P/ρ (bound 3 eps P/ρ).
/// A jump of 1e-6 in K_2 fails it (tried: "P jumps at ρ = 10").
#[test]
fn piecewise_pressure_is_continuous() {
    let e = piecewise_kind();
    let c0sq = 0.09f64;
    let p1 = c0sq * 1.0;
    let p2 = p1 * 10f64.powf(1.4);
    let p3 = p2 * 10f64.powf(1.1);
    let gammas = [(1.0, 1.4), (1.4, 1.1), (1.1, 5.0 / 3.0)];
    for ((t, p_exact), (g_below, g_above)) in
        [(1.0, p1), (10.0, p2), (100.0, p3)].into_iter().zip(gammas)
    {
        let eps = 1e-12;
        let (below, c_below) = e.pressure_and_sound_speed(t * (1.0 - eps), 0.0);
        let (above, c_above) = e.pressure_and_sound_speed(t, 0.0);
        assert!(
            (below / above - 1.0).abs() < 4e-12,
            "P jumps at ρ = {t}: {below} below, {above} at"
        );
        assert!(
            (above / p_exact - 1.0).abs() < 1e-15,
            "P({t}) = {above}, oracle {p_exact}"
        );
        // The segment switches at t: c² = γ P/ρ picks up the new γ.
        let g_b = c_below * c_below * t * (1.0 - eps) / below;
        let g_a = c_above * c_above * t / above;
        assert!((g_b - g_below).abs() < 2e-15, "γ below {t}: {g_b}");
        assert!((g_a - g_above).abs() < 2e-15, "γ at {t}: {g_a}");
        let ub = e.compression_energy(t * (1.0 - eps)).unwrap();
        let ua = e.compression_energy(t).unwrap();
        // du/dρ = P/ρ², so the step changes u by about eps P/ρ.
        assert!(
            (ub - ua).abs() < 3.0 * eps * above / t + 1e-15 * ua.abs(),
            "u jumps at ρ = {t}: {ub} below, {ua} at"
        );
    }
}

#[test]
fn missing_keys_are_named() {
    let e = EosParams {
        kind: EosKind::Barotropic,
        c0: Some(1.0),
        ..EosParams::default()
    }
    .resolve()
    .unwrap_err()
    .to_string();
    assert!(e.contains("eos.rho_crit"), "{e}");
    let e = EosParams {
        gamma: 1.0,
        ..EosParams::default()
    }
    .resolve()
    .unwrap_err()
    .to_string();
    assert!(e.contains("eos.gamma"), "{e}");
}

/// `Eos::states` over a run of particles gives, bit for bit, what
/// `compression_energy` and `pressure_and_sound_speed` give one particle at
/// a time (the EOS stage's former loop), for every kind, ideal included.
#[test]
fn states_of_a_run_are_the_per_particle_states_bit_for_bit() {
    let rho: Vec<f64> = (0..400).map(|k| 1e-3 * 1.037f64.powi(k)).collect();
    let u0: Vec<f64> = (0..400).map(|k| 0.1 + 0.01 * k as f64).collect();
    let mut all = kinds();
    all.push(Eos::Ideal { gamma: 5.0 / 3.0 });
    for e in all {
        let (mut u, mut p, mut c) = (u0.clone(), vec![0.0; 400], vec![0.0; 400]);
        e.states(&rho, &mut u, &mut p, &mut c);
        for i in 0..rho.len() {
            let ui = e.compression_energy(rho[i]).unwrap_or(u0[i]);
            let (pi, ci) = e.pressure_and_sound_speed(rho[i], ui);
            assert_eq!(
                [u[i].to_bits(), p[i].to_bits(), c[i].to_bits()],
                [ui.to_bits(), pi.to_bits(), ci.to_bits()],
                "{e:?} at rho = {}",
                rho[i]
            );
        }
    }
}
