//! Interpolation tests of the corrections on random and low-discrepancy
//! particles in a periodic box (the glass is tested through the binary,
//! `python/tests/test_corrections.py`).

use super::*;
use crate::hydro::density::{first_guess, solve_density, DensityParams};
use crate::kernel::WendlandC4;
use crate::neighbours::NeighbourTree;
use crate::particles::Particles;
use crate::problems::{halton_positions, random_positions};
use crate::space::Periodic;
use crate::space::SimBox;
use crate::space::{build_groups, sort_order};

struct Set {
    parts: Particles,
    groups: Vec<crate::space::Group>,
    tree: NeighbourTree,
    bnd: Periodic,
}

fn set(pos: Vec<Vec3>, n: f64) -> Set {
    let np = pos.len();
    let mut parts = Particles::new(
        (1..=np as u64).collect(),
        pos,
        vec![[0.0; 3]; np],
        vec![1.0 / np as f64; np],
        vec![1.0; np],
    );
    let sim_box = SimBox {
        lo: [0.0; 3],
        size: [1.0; 3],
        periodic: true,
    };
    let bnd = Periodic { size: [1.0; 3] };
    let (keys, order) = sort_order(&parts.pos, &parts.id, &sim_box);
    parts.permute(&order);
    let groups = build_groups(&keys, &parts.pos, 24);
    let tree = NeighbourTree::build(&groups, &sim_box);
    let h_max = 0.5 * (1.0 - 1e-12);
    parts.h = first_guess(&keys, &sim_box, n, h_max);
    let params = DensityParams {
        n_target: n,
        tolerance: 1e-8,
        h_max,
    };
    solve_density::<WendlandC4, _>(&bnd, &mut parts, &groups, &tree, &params, &()).unwrap();
    Set {
        parts,
        groups,
        tree,
        bnd,
    }
}

const G: Vec3 = [0.3, -0.7, 0.5];
const Q: [[f64; 3]; 3] = [[0.4, 0.1, -0.2], [0.1, -0.3, 0.15], [-0.2, 0.15, 0.25]];

fn linear(x: Vec3) -> f64 {
    1.0 + G[0] * x[0] + G[1] * x[1] + G[2] * x[2]
}

fn quadratic(x: Vec3) -> f64 {
    let mut q = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            q += x[i] * Q[i][j] * x[j];
        }
    }
    linear(x) + q
}

fn quadratic_grad(x: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| G[i] + 2.0 * (0..3).map(|j| Q[i][j] * x[j]).sum::<f64>())
}

/// The interpolants and the fallback count of `C` on `s`.
fn interpolants<C: Correction>(
    s: &Set,
    f: &(impl Fn(Vec3) -> f64 + Sync),
) -> (Vec<Interpolant>, u64) {
    let all = vec![true; s.parts.len()];
    let max = C::KIND.default_max_condition();
    let built =
        build_corrections::<WendlandC4, _, C>(&s.bnd, &s.parts, &s.groups, &all, &s.tree, max);
    let out =
        interpolate_field::<WendlandC4, _, C>(&s.bnd, &s.parts, &s.groups, &s.tree, &built, f);
    (out, built.fallbacks)
}

fn max_rel_grad_error(s: &Set, out: &[Interpolant], grad: impl Fn(Vec3) -> Vec3) -> f64 {
    out.iter()
        .enumerate()
        .map(|(i, o)| {
            let g = grad(s.parts.pos[i]);
            let e = crate::math::norm(crate::math::sub(o.grad, g));
            e / crate::math::norm(g)
        })
        .fold(0.0, f64::max)
}

/// A random and a low-discrepancy set with `n` neighbours.
fn sets(n: f64) -> Vec<(&'static str, Set)> {
    vec![
        ("random", set(random_positions(3000, [1.0; 3], 7), n)),
        ("halton", set(halton_positions(3000, [1.0; 3], 3), n)),
    ]
}

/// MSPH's 10×10 system needs more neighbours than the others: at n = 64 a
/// random set has ~1 % of particles whose neighbourhood leaves it singular
/// (κ₁ > 1e18), at n = 100 none (largest κ₁ ~ 3e4).
const MSPH_N: f64 = 100.0;

fn gradient_of_linear_is_exact<C: Correction>(n: f64) {
    for (name, s) in sets(n) {
        let (out, fallbacks) = interpolants::<C>(&s, &linear);
        assert_eq!(
            fallbacks,
            0,
            "{}: {name}: fallbacks in a periodic box",
            C::KIND.name()
        );
        let e = max_rel_grad_error(&s, &out, |_| G);
        assert!(
            e < 1e-10,
            "{}: {name}: gradient error {e:e}",
            C::KIND.name()
        );
    }
}

#[test]
fn cspm_gradient_of_a_linear_function_is_exact() {
    gradient_of_linear_is_exact::<Cspm>(64.0);
}

#[test]
fn fpm_gradient_of_a_linear_function_is_exact() {
    gradient_of_linear_is_exact::<Fpm>(64.0);
}

#[test]
fn iad_gradient_of_a_linear_function_is_exact() {
    gradient_of_linear_is_exact::<Iad>(64.0);
}

#[test]
fn msph_gradient_of_a_linear_function_is_exact() {
    gradient_of_linear_is_exact::<Msph>(MSPH_N);
}

#[test]
fn kgf_gradient_of_a_linear_function_is_exact() {
    gradient_of_linear_is_exact::<Kgf>(64.0);
}

#[test]
fn fpm_kgf_msph_values_of_a_linear_function_are_exact() {
    let s = set(random_positions(3000, [1.0; 3], 11), MSPH_N);
    let check = |out: &[Interpolant], name: &str| {
        for (i, o) in out.iter().enumerate() {
            let f = linear(s.parts.pos[i]);
            assert!((o.f - f).abs() < 1e-10 * f.abs(), "{name}: {} vs {f}", o.f);
        }
    };
    check(&interpolants::<Fpm>(&s, &linear).0, "fpm");
    check(&interpolants::<Kgf>(&s, &linear).0, "kgf");
    check(&interpolants::<Msph>(&s, &linear).0, "msph");
}

#[test]
fn msph_second_derivatives_of_a_quadratic_are_exact() {
    for (name, s) in sets(MSPH_N) {
        let (out, fallbacks) = interpolants::<Msph>(&s, &quadratic);
        assert_eq!(fallbacks, 0);
        let mut worst = (0.0f64, 0.0f64);
        for (i, o) in out.iter().enumerate() {
            let h = o.hess.expect("MSPH gives second derivatives");
            let want = [Q[0][0], Q[1][1], Q[2][2], Q[0][1], Q[0][2], Q[1][2]].map(|q| 2.0 * q);
            for k in 0..6 {
                worst.0 = worst.0.max((h[k] - want[k]).abs() / 0.8);
            }
            let g = quadratic_grad(s.parts.pos[i]);
            let e = crate::math::norm(crate::math::sub(o.grad, g)) / crate::math::norm(g);
            worst.1 = worst.1.max(e);
        }
        assert!(
            worst.0 < 1e-8,
            "{name}: second derivatives off by {:e}",
            worst.0
        );
        assert!(
            worst.1 < 1e-8,
            "{name}: gradient of the quadratic off by {:e}",
            worst.1
        );
    }
}

#[test]
fn shepard_reproduces_a_constant_exactly() {
    let s = set(random_positions(2000, [1.0; 3], 5), 64.0);
    let (out, _) = interpolants::<Shepard>(&s, &|_| 2.5);
    for o in &out {
        assert!((o.f - 2.5).abs() <= 1e-14 * 2.5, "{}", o.f);
        assert!(crate::math::norm(o.grad) == 0.0);
    }
    // Without the correction the constant is off by M0 − 1.
    let (plain, _) = interpolants::<NoCorrection>(&s, &|_| 2.5);
    let worst = plain
        .iter()
        .map(|o| (o.f / 2.5 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        worst > 1e-3,
        "the uncorrected constant is off by only {worst:e}"
    );
}

#[test]
fn corrected_gradient_operator_matches_the_interpolation() {
    // Σ_b V_b (f_b − f_a) Ĝ_ab with the pair operator equals the
    // interpolated gradient (the force loop uses the former).
    fn check<C: Correction>(s: &Set) {
        let all = vec![true; s.parts.len()];
        let built =
            build_corrections::<WendlandC4, _, C>(&s.bnd, &s.parts, &s.groups, &all, &s.tree, 1e12);
        let stride = Built::stride::<C>();
        let vol: Vec<f64> = s
            .parts
            .mass
            .iter()
            .zip(&s.parts.rho)
            .map(|(m, r)| m / r)
            .collect();
        let mut cand = crate::neighbours::Candidates::default();
        let mut scratch = crate::hydro::density::PairScratch::default();
        let mut nb = Neighbourhood::default();
        for g in s.groups.iter().take(20) {
            let h_max = s.parts.h[g.range()].iter().copied().fold(0.0, f64::max);
            cand.gather(&s.tree, g.centre, g.extent + h_max, &s.parts.pos, &vol);
            for i in g.range() {
                let x = s.parts.pos[i];
                fill_neighbourhood::<WendlandC4, _>(
                    &s.bnd,
                    x,
                    s.parts.h[i],
                    &cand,
                    &mut scratch,
                    &mut nb,
                    C::SECOND,
                );
                let data = &built.data[i * stride + FLAG..(i + 1) * stride];
                let mut grad = [0.0; 3];
                for j in 0..nb.len() {
                    let p = nb.pair(j);
                    let df = linear([0, 1, 2].map(|d| x[d] + p.d[d])) - linear(x);
                    let gh = C::gradient(data, &p);
                    for d in 0..3 {
                        grad[d] += nb.vol[j] * df * gh[d];
                    }
                }
                let e = crate::math::norm(crate::math::sub(grad, G)) / crate::math::norm(G);
                assert!(
                    e < 1e-10,
                    "{}: operator gradient off by {e:e}",
                    C::KIND.name()
                );
            }
        }
    }
    let s = set(halton_positions(2000, [1.0; 3], 9), MSPH_N);
    check::<Cspm>(&s);
    check::<Fpm>(&s);
    check::<Iad>(&s);
    check::<Msph>(&s);
    check::<Kgf>(&s);
}

#[test]
fn condition_estimates_grow_as_the_neighbourhood_thins() {
    // The fallback's premise: κ₁ of every scheme's matrix rises as n falls
    // (κ₁ median and 99.9th percentile, random set).
    fn quantiles<C: Correction>(s: &Set) -> (f64, f64) {
        let vol: Vec<f64> = s
            .parts
            .mass
            .iter()
            .zip(&s.parts.rho)
            .map(|(m, r)| m / r)
            .collect();
        let mut cand = crate::neighbours::Candidates::default();
        let mut scratch = crate::hydro::density::PairScratch::default();
        let mut nb = Neighbourhood::default();
        let mut ks = vec![];
        let mut out = vec![0.0; C::WIDTH];
        for g in s.groups.iter() {
            let h_max = s.parts.h[g.range()].iter().copied().fold(0.0, f64::max);
            cand.gather(&s.tree, g.centre, g.extent + h_max, &s.parts.pos, &vol);
            for i in g.range() {
                let (x, h) = (s.parts.pos[i], s.parts.h[i]);
                fill_neighbourhood::<WendlandC4, _>(
                    &s.bnd,
                    x,
                    h,
                    &cand,
                    &mut scratch,
                    &mut nb,
                    C::SECOND,
                );
                ks.push(C::build(&nb, &mut out));
            }
        }
        ks.sort_by(|a, b| a.total_cmp(b));
        (ks[ks.len() / 2], ks[ks.len() * 999 / 1000])
    }
    let sparse = set(random_positions(3000, [1.0; 3], 7), 64.0);
    let dense = set(random_positions(3000, [1.0; 3], 7), 128.0);
    fn check<C: Correction>(sparse: &Set, dense: &Set) {
        let (a, b) = (quantiles::<C>(sparse), quantiles::<C>(dense));
        assert!(
            a.0 > b.0 && a.1 > b.1,
            "{}: κ₁ at n = 64 {a:?}, at 128 {b:?}",
            C::KIND.name()
        );
        assert!(
            b.1 < C::KIND.default_max_condition(),
            "{}: {b:?}",
            C::KIND.name()
        );
    }
    check::<Cspm>(&sparse, &dense);
    check::<Fpm>(&sparse, &dense);
    check::<Iad>(&sparse, &dense);
    check::<Msph>(&sparse, &dense);
    check::<Kgf>(&sparse, &dense);
}
