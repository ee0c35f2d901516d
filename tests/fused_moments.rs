//! The fused sums against the separate pass, bit for bit: with no
//! correction the h solve sums ∇·v, |∇×v| and ζ at each particle's final H
//! and the force loop M0, G, M1 and the nearest separation; with a
//! correction the partition-of-unity pass computes them all. Both must give
//! the same bits (docs/design.md §3), on random particles in a periodic box
//! (many near an edge) with random velocities and H varying by the random
//! clustering.

use consph::hydro::correction::NoCorrection;
use consph::hydro::density::VelocitySums;
use consph::hydro::density::{solve_density_within, DensityParams, Within};
use consph::hydro::force::{hydro_forces, ViscosityParams};
use consph::hydro::partition_of_unity::{partition_of_unity, store_moments};
use consph::kernel::WendlandC4;
use consph::neighbours::{NeighbourTree, ScatterTree};
use consph::particles::Particles;
use consph::problems::{random_positions, Rng};
use consph::space::{build_groups, sort_order};
use consph::space::{Periodic, SimBox};

const N: usize = 3000;

/// Sorted random particles with random velocities, their groups and
/// trees, and the h solve with its velocity sums (ζ's with `ZETA`).
fn solved<const ZETA: bool>() -> (
    Particles,
    Vec<consph::space::Group>,
    NeighbourTree,
    Vec<f64>,
) {
    let sim_box = SimBox {
        lo: [0.0; 3],
        size: [1.0; 3],
        periodic: true,
    };
    let mut rng = Rng::new(11);
    let vel = (0..N)
        .map(|_| [0; 3].map(|_| rng.uniform() - 0.5))
        .collect();
    let mut p = Particles::new(
        (1..=N as u64).collect(),
        random_positions(N, [1.0; 3], 5),
        vel,
        vec![1.0 / N as f64; N],
        vec![1.0; N],
    );
    let (keys, order) = sort_order(&p.pos, &p.id, &sim_box);
    p.permute(&order);
    let groups = build_groups(&keys, &p.pos, 24);
    let tree = NeighbourTree::build(&groups, &sim_box);
    let params = DensityParams {
        n_target: 100.0,
        tolerance: 1e-6,
        h_max: 0.49,
    };
    let (reach, pending) = (vec![f64::INFINITY; N], vec![true; N]);
    let within = Within {
        reach: &reach,
        pending: &pending,
    };
    let bnd = Periodic { size: [1.0; 3] };
    let out = solve_density_within::<WendlandC4, _, true, ZETA>(
        &bnd,
        &mut p,
        &groups,
        within,
        &tree,
        &params,
        &(),
    )
    .expect("the h solve");
    assert_eq!(out.curl.len(), N, "every particle's sums");
    // ∇·v, |∇×v| and ζ by store index, finished as the switches stage does.
    let mut curl = vec![0.0; N];
    for i in 0..N {
        let s = VelocitySums {
            div: p.div_v[i],
            curl: out.curl[i],
            zeta: if ZETA { p.zeta[i] } else { 0.0 },
        };
        let g = s.finish::<WendlandC4>(p.h[i], p.omega[i], p.rho[i]);
        p.div_v[i] = g.div_v;
        curl[i] = g.curl_v;
        if ZETA {
            p.zeta[i] = g.zeta;
        }
    }
    for i in 0..N {
        p.pressure[i] = 2.0 / 3.0 * p.rho[i] * p.u[i];
        p.sound_speed[i] = (5.0 / 3.0 * p.pressure[i] / p.rho[i]).sqrt();
        p.alpha[i] = 1.0;
    }
    (p, groups, tree, curl)
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The pass's velocity gradients (and ζ) against the h solve's.
fn velocity_gradients_match<const ZETA: bool>() {
    let (fused, groups, tree, curl) = solved::<ZETA>();
    let mut pass = fused.clone();
    let bnd = Periodic { size: [1.0; 3] };
    let all = vec![true; N];
    let (_, pass_curl, _) =
        partition_of_unity::<WendlandC4, _, true, ZETA>(&bnd, &mut pass, &groups, &all, &tree, &());
    // Group order is index order here (the groups cover the store).
    assert_eq!(bits(&pass.div_v), bits(&fused.div_v), "∇·v");
    assert_eq!(bits(&pass_curl), bits(&curl), "|∇×v|");
    assert!(fused.div_v.iter().all(|d| d.is_finite() && *d != 0.0));
    if ZETA {
        assert_eq!(bits(&pass.zeta), bits(&fused.zeta), "ζ");
        assert!(fused.zeta.iter().all(|z| *z < 0.0));
    }
}

#[test]
fn velocity_gradients_of_the_h_solve_are_the_pass_bits() {
    velocity_gradients_match::<false>();
}

#[test]
fn zeta_of_the_h_solve_is_the_pass_bits() {
    velocity_gradients_match::<true>();
}

#[test]
fn moments_of_the_force_loop_are_the_pass_bits() {
    let (mut fused, groups, tree, _) = solved::<false>();
    let mut pass = fused.clone();
    let bnd = Periodic { size: [1.0; 3] };
    let all = vec![true; N];
    partition_of_unity::<WendlandC4, _, false, false>(&bnd, &mut pass, &groups, &all, &tree, &());
    let scatter = ScatterTree::build(&groups, &fused.h);
    let visc = ViscosityParams::default();
    macro_rules! forces {
        ($mom:expr) => {
            hydro_forces::<WendlandC4, _, NoCorrection, $mom>(
                &bnd,
                &fused,
                &groups,
                &all,
                &scatter,
                &visc,
                0.0,
                &[],
                &(),
            )
        };
    }
    let out = forces!(true);
    // The forces themselves are those of the loop without the moments.
    let plain = forces!(false);
    for (i, (f, g)) in out.iter().zip(&plain).enumerate() {
        assert_eq!((f.acc, f.du_dt, f.v_sig), (g.acc, g.du_dt, g.v_sig), "{i}");
        store_moments(&mut fused, i, &f.moments);
    }
    assert_eq!(bits(&pass.m0), bits(&fused.m0), "M0");
    assert_eq!(bits(&pass.grad_m0), bits(&fused.grad_m0), "G");
    assert_eq!(bits(&pass.m1), bits(&fused.m1), "M1");
    assert_eq!(
        bits(&pass.min_sep),
        bits(&fused.min_sep),
        "nearest separation"
    );
    assert_eq!(pass.work, fused.work, "kernel evaluations");
    // Random particles: M0 scatters about 1 (a check that the sums ran).
    let mean = fused.m0.iter().sum::<f64>() / N as f64;
    assert!((mean - 1.0).abs() < 0.1, "mean M0 {mean}");
}
