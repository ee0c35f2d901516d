//! The viscosity switches: the Balsara factor against shear, and the
//! Morris & Monaghan time-dependent α.

use super::force::ViscosityParams;

/// The Balsara switch's floor, ε c / H, against shear-free gas at rest.
const BALSARA_EPS: f64 = 1e-4;

/// The Balsara (1995) factor f = |∇·v| / (|∇·v| + |∇×v| + ε c/H). Where
/// all three vanish (gas at rest with c = 0: a cold static start) there is
/// no shear to tell compression from, and f = 1, the limit of pure
/// compression, leaves the viscosity as it is.
pub fn balsara(div_v: f64, curl: f64, c: f64, h: f64) -> f64 {
    let d = div_v.abs();
    let denominator = d + curl + BALSARA_EPS * c / h;
    match denominator > 0.0 {
        true => d / denominator,
        false => 1.0,
    }
}

/// α after a step `dt` of the Morris & Monaghan (1997) switch, eq. 9:
/// dα/dt = −(α − α_min)/τ + max(−∇·v, 0)(α_max − α), τ = H / (2 ℓ c)
/// (ℓ = `decay`; H the support radius), clamped to [α_min, α_max].
pub fn morris_monaghan_alpha(
    alpha: f64,
    h: f64,
    c: f64,
    div_v: f64,
    dt: f64,
    visc: &ViscosityParams,
) -> f64 {
    let tau = h / (2.0 * visc.decay * c);
    let source = (-div_v).max(0.0) * (visc.alpha - alpha);
    let da = -(alpha - visc.alpha_min) / tau + source;
    (alpha + da * dt).clamp(visc.alpha_min, visc.alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balsara_is_finite_for_cold_gas_at_rest() {
        // u = 0 gives c = 0: with ∇·v = ∇×v = 0 the factor was 0/0.
        assert_eq!(balsara(0.0, 0.0, 0.0, 0.1), 1.0);
        assert_eq!(balsara(-2.0, 0.0, 0.0, 0.1), 1.0);
        assert_eq!(balsara(0.0, 3.0, 0.0, 0.1), 0.0);
        assert_eq!(balsara(1.0, 1.0, 0.0, 0.1), 0.5);
        // The floor: pure compression of warm gas stays below 1.
        let f = balsara(1.0, 0.0, 1.0, 0.1);
        assert_eq!(f, 1.0 / (1.0 + 1e-3));
    }

    #[test]
    fn alpha_decays_to_its_floor_and_rises_in_compression() {
        let visc = ViscosityParams {
            alpha: 1.0,
            alpha_min: 0.1,
            decay: 0.1,
            ..ViscosityParams::default()
        };
        // No compression: α falls towards α_min, never below.
        let a = morris_monaghan_alpha(0.5, 0.1, 1.0, 0.0, 0.01, &visc);
        assert!((0.1..0.5).contains(&a));
        assert_eq!(morris_monaghan_alpha(0.5, 0.1, 1.0, 0.0, 1e3, &visc), 0.1);
        // Strong compression: α rises, never above α_max.
        assert!(morris_monaghan_alpha(0.5, 0.1, 1.0, -100.0, 0.01, &visc) > 0.5);
        assert_eq!(morris_monaghan_alpha(0.5, 0.1, 1.0, -1e6, 1.0, &visc), 1.0);
    }
}
