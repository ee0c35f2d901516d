//! Density and h solve against exact answers: a uniform lattice (the
//! Wendland self-contribution bias) and brute-force sums over every
//! particle, periodic and open, for random particles.

use consph::hydro::density::{solve_density, DensityParams};
use consph::hydro::partition_of_unity::{partition_of_unity, Moments};
use consph::kernel::{CubicSpline, Kernel, WendlandC2, WendlandC4, WendlandC6};
use consph::neighbours::NeighbourTree;
use consph::particles::Particles;
use consph::problems::{lattice_positions, random_positions};
use consph::space::{build_groups, sort_order, Group};
use consph::space::{Boundary, Open, Periodic, SimBox};
use std::f64::consts::PI;

/// Particles of equal mass (total 1) sorted into key order, with groups and
/// tree, and the h solve run.
fn solve<K: Kernel, B: Boundary>(
    bnd: &B,
    pos: Vec<[f64; 3]>,
    sim_box: SimBox,
    n: f64,
    tol: f64,
) -> (
    Particles,
    consph::hydro::density::DensityReport,
    Vec<consph::space::Group>,
) {
    let np = pos.len();
    let mut p = Particles::new(
        (1..=np as u64).collect(),
        pos,
        vec![[0.0; 3]; np],
        vec![sim_box.volume() / np as f64; np],
        vec![0.0; np],
    );
    let (keys, order) = sort_order(&p.pos, &p.id, &sim_box);
    p.permute(&order);
    let groups = build_groups(&keys, &p.pos, 16);
    let tree = NeighbourTree::build(&groups, &sim_box);
    let params = DensityParams {
        n_target: n,
        tolerance: tol,
        h_max: if sim_box.periodic {
            0.5 * sim_box.min_edge() * (1.0 - 1e-12)
        } else {
            2.0 * sim_box.diagonal()
        },
    };
    // The H of a uniform box, (4π/3) H³ N/V = n, as the start.
    let h0 = (3.0 * n * sim_box.volume() / (4.0 * PI * np as f64)).cbrt();
    p.h.iter_mut().for_each(|h| *h = h0);
    let report = solve_density::<K, B>(bnd, &mut p, &groups, &tree, &params, &()).unwrap();
    (p, report, groups)
}

fn unit_box(periodic: bool) -> SimBox {
    SimBox {
        lo: [0.0; 3],
        size: [1.0; 3],
        periodic,
    }
}

/// Every particle reaches the target n to the tolerance.
fn assert_converged<K: Kernel>(p: &Particles, n: f64, tol: f64) {
    for i in 0..p.len() {
        let n_eff = 4.0 * PI / 3.0 * p.h[i].powi(3) * p.rho[i] / p.mass[i];
        assert!(
            (n_eff / n - 1.0).abs() <= tol * (1.0 + 1e-9),
            "{}: particle {} n_eff {n_eff} vs {n}",
            K::NAME,
            p.id[i]
        );
        assert!(p.omega[i] > 0.0 && p.omega[i].is_finite());
    }
}

#[test]
fn lattice_density_within_self_contribution_bias() {
    let pos = lattice_positions(32768, [1.0; 3]).unwrap();
    let b = unit_box(true);
    let bnd = Periodic { size: b.size };
    for (n, bound) in [
        (100.0, 5e-3),
        (150.0, 5e-3),
        (200.0, 1e-3),
        (300.0, 1e-3),
        (500.0, 1e-3),
    ] {
        let (p, rep, _) = solve::<WendlandC4, _>(&bnd, pos.clone(), b, n, 1e-8);
        assert_converged::<WendlandC4>(&p, n, 1e-8);
        let worst = p.rho.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
        assert!(worst < bound, "n = {n}: |ρ − 1| = {worst} ≥ {bound}");
        assert!(
            rep.max_iterations < 30,
            "n = {n}: {} iterations",
            rep.max_iterations
        );
    }
}

/// ρ_a, Ω_a and the neighbour count by direct summation over all particles.
fn brute_density<K: Kernel, B: Boundary>(bnd: &B, p: &Particles, a: usize) -> (f64, f64, u32) {
    let h = p.h[a];
    let (mut rho, mut drho_dh, mut count) = (0.0, 0.0, 0);
    for b in 0..p.len() {
        let d: Vec<f64> = (0..3)
            .map(|k| bnd.separation(p.pos[b][k] - p.pos[a][k], k))
            .collect();
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if r < h {
            count += 1;
        }
        rho += p.mass[b] * K::w(r, h);
        drho_dh += p.mass[b] * K::dw_dh(r, h);
    }
    (rho, 1.0 + h / (3.0 * rho) * drho_dh, count)
}

fn check_against_brute<K: Kernel, B: Boundary>(bnd: &B, p: &Particles) {
    for a in (0..p.len()).step_by(37) {
        let (rho, omega, count) = brute_density::<K, B>(bnd, p, a);
        assert!(
            (p.rho[a] / rho - 1.0).abs() < 1e-12,
            "{}: ρ {} vs {rho}",
            K::NAME,
            p.rho[a]
        );
        assert!(
            (p.omega[a] - omega).abs() < 1e-10,
            "{}: Ω {} vs {omega}",
            K::NAME,
            p.omega[a]
        );
        assert_eq!(p.neighbours[a], count, "{}: neighbour count", K::NAME);
    }
}

fn every_kernel<B: Boundary>(bnd: &B, pos: &[[f64; 3]], b: SimBox, n: f64) {
    let (p, _, _) = solve::<WendlandC2, _>(bnd, pos.to_vec(), b, n, 1e-7);
    assert_converged::<WendlandC2>(&p, n, 1e-7);
    check_against_brute::<WendlandC2, _>(bnd, &p);
    let (p, _, _) = solve::<WendlandC4, _>(bnd, pos.to_vec(), b, n, 1e-7);
    assert_converged::<WendlandC4>(&p, n, 1e-7);
    check_against_brute::<WendlandC4, _>(bnd, &p);
    let (p, _, _) = solve::<WendlandC6, _>(bnd, pos.to_vec(), b, n, 1e-7);
    assert_converged::<WendlandC6>(&p, n, 1e-7);
    check_against_brute::<WendlandC6, _>(bnd, &p);
    let (p, _, _) = solve::<CubicSpline, _>(bnd, pos.to_vec(), b, 64.0, 1e-7);
    assert_converged::<CubicSpline>(&p, 64.0, 1e-7);
    check_against_brute::<CubicSpline, _>(bnd, &p);
}

#[test]
fn tree_density_matches_brute_force_periodic() {
    let b = SimBox {
        lo: [0.0; 3],
        size: [1.0, 0.5, 0.5],
        periodic: true,
    };
    let pos = random_positions(3000, b.size, 5);
    every_kernel(&Periodic { size: b.size }, &pos, b, 120.0);
}

#[test]
fn tree_density_matches_brute_force_open() {
    // A clustered open set: a dense ball inside a sparse cube, with one
    // particle far from the rest.
    let mut pos = random_positions(2000, [1.0; 3], 9);
    for p in pos.iter_mut().take(1000) {
        for x in p.iter_mut() {
            *x = 0.4 + 0.1 * *x;
        }
    }
    pos.push([25.0, -3.0, 7.0]);
    let b = SimBox::bounding(&pos);
    every_kernel(&Open, &pos, b, 100.0);
}

#[test]
fn far_particle_gets_a_bounded_smoothing_length() {
    let mut pos = random_positions(1000, [1.0; 3], 2);
    pos.push([100.0, 100.0, 100.0]);
    let b = SimBox::bounding(&pos);
    let (p, _, _) = solve::<WendlandC4, _>(&Open, pos, b, 100.0, 1e-6);
    let far = p.id.iter().position(|&i| i == 1001).unwrap();
    let d = (3.0f64).sqrt() * 99.5;
    assert!(
        p.h[far] > d && p.h[far] < 2.0 * b.diagonal(),
        "H = {}",
        p.h[far]
    );
    assert_converged::<WendlandC4>(&p, 100.0, 1e-6);
}

/// The moments of every particle.
fn pou_all<B: Boundary>(
    bnd: &B,
    p: &mut Particles,
    groups: &[Group],
    tree: &NeighbourTree,
) -> (Vec<Moments>, u64) {
    let all = vec![true; p.len()];
    let (moments, _, pairs) =
        partition_of_unity::<WendlandC4, B, false, false>(bnd, p, groups, &all, tree, &());
    (moments, pairs)
}

#[test]
fn partition_of_unity_of_lattice_is_one_and_random_scatters() {
    let b = unit_box(true);
    let bnd = Periodic { size: b.size };
    let pos = lattice_positions(8000, [1.0; 3]).unwrap();
    let (mut p, _, groups) = solve::<WendlandC4, _>(&bnd, pos, b, 200.0, 1e-8);
    let tree = NeighbourTree::build(&groups, &b);
    let (m, _) = pou_all(&bnd, &mut p, &groups, &tree);
    for mi in &m {
        assert!((mi.m0 - 1.0).abs() < 1e-10, "lattice M0 {}", mi.m0);
        assert!(mi.grad < 1e-10 && mi.m1 < 1e-10);
    }
    let pos = random_positions(8000, [1.0; 3], 3);
    let (mut p, _, groups) = solve::<WendlandC4, _>(&bnd, pos, b, 200.0, 1e-8);
    let tree = NeighbourTree::build(&groups, &b);
    let (m, _) = pou_all(&bnd, &mut p, &groups, &tree);
    let mean = m.iter().map(|x| x.m0).sum::<f64>() / m.len() as f64;
    let std = (m.iter().map(|x| (x.m0 - mean).powi(2)).sum::<f64>() / m.len() as f64).sqrt();
    assert!((mean - 1.0).abs() < 2e-2, "random mean M0 {mean}");
    assert!(std > 1e-2 && std < 0.2, "random σ(M0) {std}");
    // M0 of a particle by brute force.
    for a in (0..p.len()).step_by(101) {
        let mut m0 = 0.0;
        for c in 0..p.len() {
            let d: Vec<f64> = (0..3)
                .map(|k| bnd.separation(p.pos[c][k] - p.pos[a][k], k))
                .collect();
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            m0 += p.mass[c] / p.rho[c] * WendlandC4::w(r, p.h[a]);
        }
        assert!((p.m0[a] - m0).abs() < 1e-12, "M0 {} vs brute {m0}", p.m0[a]);
    }
}

#[test]
fn results_do_not_depend_on_group_size() {
    let b = unit_box(true);
    let bnd = Periodic { size: b.size };
    let pos = random_positions(4000, [1.0; 3], 17);
    let run = |gs: usize| {
        let np = pos.len();
        let mut p = Particles::new(
            (1..=np as u64).collect(),
            pos.clone(),
            vec![[0.0; 3]; np],
            vec![1.0 / np as f64; np],
            vec![0.0; np],
        );
        let (keys, order) = sort_order(&p.pos, &p.id, &b);
        p.permute(&order);
        let groups = build_groups(&keys, &p.pos, gs);
        let tree = NeighbourTree::build(&groups, &b);
        let params = DensityParams {
            n_target: 128.0,
            tolerance: 1e-6,
            h_max: 0.4999,
        };
        p.h.iter_mut().for_each(|h| *h = 0.19);
        solve_density::<WendlandC4, _>(&bnd, &mut p, &groups, &tree, &params, &()).unwrap();
        pou_all(&bnd, &mut p, &groups, &tree);
        p
    };
    let a = run(4);
    let c = run(64);
    assert_eq!(a.h, c.h);
    assert_eq!(a.rho, c.rho);
    assert_eq!(a.m0, c.m0);
    assert_eq!(a.neighbours, c.neighbours);
}

/// A Plummer sphere (G = M = a = 1) truncated at r = 10, seeded.
fn plummer(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = consph::problems::Rng::new(seed);
    let mut pos = Vec::with_capacity(n);
    while pos.len() < n {
        let x: f64 = rng.uniform().max(1e-12);
        let r = 1.0 / (x.powf(-2.0 / 3.0) - 1.0).sqrt();
        if r > 10.0 {
            continue;
        }
        let u = 2.0 * rng.uniform() - 1.0;
        let phi = 2.0 * PI * rng.uniform();
        let s = (1.0 - u * u).sqrt();
        pos.push([r * s * phi.cos(), r * s * phi.sin(), r * u]);
    }
    pos
}

#[test]
fn clustered_set_starts_from_cell_densities_not_the_box_mean() {
    use consph::hydro::density::first_guess;
    let pos = plummer(20000, 4);
    let b = SimBox::bounding(&pos);
    let n = 100.0;
    let np = pos.len();
    let mut p = Particles::new(
        (1..=np as u64).collect(),
        pos,
        vec![[0.0; 3]; np],
        vec![1.0 / np as f64; np],
        vec![0.0; np],
    );
    let (keys, order) = sort_order(&p.pos, &p.id, &b);
    p.permute(&order);
    let groups = build_groups(&keys, &p.pos, 24);
    let tree = NeighbourTree::build(&groups, &b);
    let h_max = 2.0 * b.diagonal();
    p.h = first_guess(&keys, &b, n, h_max);
    let params = DensityParams {
        n_target: n,
        tolerance: 1e-6,
        h_max,
    };
    let rep = solve_density::<WendlandC4, _>(&Open, &mut p, &groups, &tree, &params, &()).unwrap();
    assert_converged::<WendlandC4>(&p, n, 1e-6);
    let iterations = rep.total_iterations as f64 / np as f64;
    let scanned = rep.candidates as f64 / np as f64;
    // From the box mean the core's first iteration scans most of the set
    // (8.3 iterations and 1.2e4 candidates per particle here; 4.5 and 3.4e3
    // from cell densities).
    assert!(iterations < 5.0, "{iterations} iterations per particle");
    assert!(scanned < 50.0 * n, "{scanned} candidates per particle");
    check_against_brute::<WendlandC4, _>(&Open, &p);
}
