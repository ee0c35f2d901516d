//! The limiter's passes against their definition, pair by pair.

use super::*;
use crate::space::{build_groups, curve_key};
use crate::space::{Open, SimBox};

/// A line of particles 0.1 apart with H = 0.25: each has two
/// neighbours on either side.
fn line(n: usize) -> (Vec<Vec3>, Vec<f64>, Vec<Group>) {
    let pos: Vec<Vec3> = (0..n).map(|i| [0.1 * i as f64, 0.0, 0.0]).collect();
    let sim_box = SimBox::bounding(&pos);
    let keys: Vec<u64> = pos.iter().map(|&x| curve_key(x, &sim_box)).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| keys[i]);
    let pos: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
    let keys: Vec<u64> = order.iter().map(|&i| keys[i]).collect();
    let groups = build_groups(&keys, &pos, 4);
    (pos, vec![0.25; n], groups)
}

#[test]
fn a_short_step_limits_its_neighbours_and_only_them() {
    let n = 20;
    let (pos, h, groups) = line(n);
    let hot = pos.iter().position(|x| (x[0] - 1.0).abs() < 1e-9).unwrap();
    let mut step = vec![1.0; n];
    step[hot] = 1e-3;
    let mut active = vec![false; n];
    active[hot] = true;
    let tree = ScatterTree::build(&groups, &h);
    let limit = neighbour_limits(&Open, &pos, &h, &groups, &active, &step, &tree, 4.0);
    for i in 0..n {
        let r = (pos[i][0] - 1.0).abs();
        let want = if i != hot && r < 0.25 {
            4e-3
        } else {
            f64::INFINITY
        };
        assert_eq!(limit[i], want, "particle at x = {}", pos[i][0]);
    }
}

/// Every pair of neighbours (r < H) within `factor` of each other's
/// step.
fn assert_within(pos: &[Vec3], h: &[f64], step: &[f64], factor: f64) {
    for a in 0..pos.len() {
        for b in 0..pos.len() {
            let r = (pos[a][0] - pos[b][0]).abs();
            if a != b && r < h[a].max(h[b]) {
                assert!(
                    step[a] <= factor * step[b] * (1.0 + 1e-12),
                    "x = {} step {} against x = {} step {}",
                    pos[a][0],
                    step[a],
                    pos[b][0],
                    step[b]
                );
            }
        }
    }
}

#[test]
fn a_chain_is_limited_link_by_link() {
    // c–a–b with H = 0.15 on a line 0.1 apart: c's neighbour is a, a's
    // are c and b. c takes a step of 1/64, the rest 1.
    let (pos, _, groups) = line(3);
    let h = vec![0.15; 3];
    let c = pos.iter().position(|x| x[0].abs() < 1e-9).unwrap();
    let a = pos.iter().position(|x| (x[0] - 0.1).abs() < 1e-9).unwrap();
    let b = pos.iter().position(|x| (x[0] - 0.2).abs() < 1e-9).unwrap();
    let mut step = vec![1.0; 3];
    step[c] = 1.0 / 64.0;
    let mut active = vec![false; 3];
    active[c] = true;
    let tree = ScatterTree::build(&groups, &h);
    // One pass bounds a by c but b only by a's step before the bound:
    // a and b end 16 times apart.
    let once = neighbour_limits(&Open, &pos, &h, &groups, &active, &step, &tree, 4.0);
    assert_eq!((once[a], once[b]), (4.0 / 64.0, f64::INFINITY));
    let bound = settled_limits(
        &Open,
        &pos,
        &h,
        &groups,
        0..3,
        &active,
        &mut step,
        &tree,
        4.0,
        &mut Alone,
    );
    assert_eq!(bound[c], f64::INFINITY);
    assert_eq!(bound[a], 4.0 / 64.0);
    assert_eq!(bound[b], 16.0 / 64.0);
    assert_eq!(step[b], 16.0 / 64.0);
    assert_within(&pos, &h, &step, 4.0);
}

#[test]
fn a_long_line_settles_within_the_factor_everywhere() {
    // One short step in the middle of 40 particles: the bounds spread
    // bin by bin, 4× per link, until they reach the long steps.
    let n = 40;
    let (pos, h, groups) = line(n);
    let hot = pos.iter().position(|x| (x[0] - 2.0).abs() < 1e-9).unwrap();
    let mut step = vec![1.0; n];
    step[hot] = 1.0 / 4096.0;
    let mut active = vec![false; n];
    active[hot] = true;
    let tree = ScatterTree::build(&groups, &h);
    let own = 0..n;
    settled_limits(
        &Open, &pos, &h, &groups, own, &active, &mut step, &tree, 4.0, &mut Alone,
    );
    assert_within(&pos, &h, &step, 4.0);
    // H = 0.25 reaches two neighbours on each side: each link of two
    // particles is a factor 4.
    for i in 0..n {
        let links = ((pos[i][0] - 2.0).abs() / 0.2 - 1e-9).ceil().max(0.0);
        let want = (4f64.powf(links) / 4096.0).min(1.0);
        assert_eq!(step[i], want, "x = {}", pos[i][0]);
    }
}

#[test]
fn an_active_particle_is_limited_by_its_neighbours_steps() {
    let n = 20;
    let (pos, h, groups) = line(n);
    let mut step = vec![1e-3; n];
    let calm = pos.iter().position(|x| (x[0] - 1.0).abs() < 1e-9).unwrap();
    step[calm] = 1.0;
    let mut active = vec![false; n];
    active[calm] = true;
    let tree = ScatterTree::build(&groups, &h);
    let limit = neighbour_limits(&Open, &pos, &h, &groups, &active, &step, &tree, 4.0);
    assert_eq!(limit[calm], 4e-3);
    // The inactive ones are not limited by a longer step.
    assert!(limit
        .iter()
        .enumerate()
        .all(|(i, &l)| i == calm || l == f64::INFINITY));
}

/// `n` random points in the unit cube from the generator seeded with
/// `seed`, their sorted keys and the order that sorts them.
fn random_cube(seed: u64, n: usize) -> (Vec<Vec3>, Vec<u64>, Vec<usize>) {
    let mut rng = crate::problems::Rng::new(seed);
    let raw: Vec<Vec3> = (0..n)
        .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
        .collect();
    let sim_box = SimBox::bounding(&raw);
    let ids: Vec<u64> = (0..n as u64).collect();
    let (keys, order) = crate::space::sort_order(&raw, &ids, &sim_box);
    (raw, keys, order)
}

/// The spread's batches cover the sources in order, each a run whose
/// box edges stay within its smallest H and at most `SPREAD_BATCH`
/// long; sources in key order share descents, scattered ones do not.
#[test]
fn source_batches_are_compact_runs_in_order() {
    let n = 3000;
    let (raw, _, order) = random_cube(9, n);
    let words = |pts: &mut dyn Iterator<Item = Vec3>| -> Vec<f64> {
        pts.flat_map(|x| {
            [
                x[0],
                x[1],
                x[2],
                0.05 + 0.05 * ((x[0] * 7.0).sin().abs()),
                1.0,
            ]
        })
        .collect()
    };
    let sorted = words(&mut order.iter().map(|&i| raw[i]));
    let batches = source_batches(&sorted);
    let mut next = 0;
    for batch in &batches {
        let b = &batch.sources;
        assert_eq!(b.start, next);
        assert!(b.len() <= SPREAD_BATCH && !b.is_empty());
        let s = |k: usize| &sorted[5 * k..5 * k + 5];
        let h_min = b.clone().map(|k| s(k)[3]).fold(f64::INFINITY, f64::min);
        for d in 0..3 {
            let lo = b.clone().map(|k| s(k)[d]).fold(f64::INFINITY, f64::min);
            let hi = b.clone().map(|k| s(k)[d]).fold(f64::NEG_INFINITY, f64::max);
            // The box the batch carries is its sources' own.
            assert_eq!((batch.lo[d], batch.hi[d]), (lo, hi));
            assert!(hi - lo <= h_min);
        }
        next = b.end;
    }
    assert_eq!(next, n);
    // Measured: 3000 sources in key order take 1395 descents (H about
    // the spacing here: the collapse's H of about three spacings
    // batches more); in the order drawn, 2988.
    assert!(batches.len() < n * 6 / 10, "{} batches", batches.len());
    let scattered = source_batches(&words(&mut raw.iter().copied()));
    assert!(scattered.len() > n * 9 / 10, "{} batches", scattered.len());
}

/// Against the definition, pair by pair, on a random set whose steps
/// span eight bins in patches (so that whole tree nodes are quiet and
/// pruned, and others are not): every bound of one pass, then the
/// settled bounds and steps, exactly.
#[test]
fn a_random_set_matches_the_passes_pair_by_pair() {
    let n = 2000;
    let (raw, keys, order) = random_cube(5, n);
    // The same generator, past the positions, for H, steps and flags.
    let mut rng = crate::problems::Rng::new(5);
    for _ in 0..3 * n {
        rng.uniform();
    }
    let pos: Vec<Vec3> = order.iter().map(|&i| raw[i]).collect();
    let groups = build_groups(&keys, &pos, 16);
    let h: Vec<f64> = (0..n).map(|_| 0.06 + 0.06 * rng.uniform()).collect();
    // Steps set by position (smooth patches of bins), with noise in a
    // few particles.
    let step: Vec<f64> = pos
        .iter()
        .map(|x| {
            let k = (8.0 * x[0] * x[1]).floor() + if rng.uniform() < 0.05 { 3.0 } else { 0.0 };
            0.5f64.powf(k)
        })
        .collect();
    let active: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.3).collect();
    let tree = ScatterTree::build(&groups, &h);
    let f = 4.0;
    let got = neighbour_limits(&Open, &pos, &h, &groups, &active, &step, &tree, f);
    let near = |a: usize, b: usize| {
        let r2: f64 = (0..3).map(|d| (pos[a][d] - pos[b][d]).powi(2)).sum();
        r2 < h[a].max(h[b]).powi(2)
    };
    let mut want = vec![f64::INFINITY; n];
    for a in (0..n).filter(|&a| active[a]) {
        for b in (0..n).filter(|&b| b != a && near(a, b)) {
            if step[b] > f * step[a] {
                want[b] = want[b].min(f * step[a]);
            }
            if f * step[b] < step[a] {
                want[a] = want[a].min(f * step[b]);
            }
        }
    }
    assert_eq!(got, want);
    let bounded = want.iter().filter(|l| l.is_finite()).count();
    assert!(bounded > 50 && bounded < n / 2, "bounded: {bounded}");

    // The settled bounds (the later passes, pruned too) against the
    // passes of the module doc, pair by pair: from every particle
    // whose step the last pass shortened, with its shortened step.
    let (mut want_step, mut want_bound, mut limit) = (step.clone(), vec![f64::INFINITY; n], want);
    let mut later_passes = 0;
    loop {
        let mut sources = Vec::new();
        for i in 0..n {
            want_bound[i] = want_bound[i].min(limit[i]);
            if limit[i] < want_step[i] {
                want_step[i] = limit[i];
                sources.push(i);
            }
        }
        if sources.is_empty() {
            break;
        }
        later_passes += 1;
        limit = vec![f64::INFINITY; n];
        for &a in &sources {
            for b in (0..n).filter(|&b| b != a && near(a, b)) {
                if want_step[b] > f * want_step[a] {
                    limit[b] = limit[b].min(f * want_step[a]);
                }
                if f * want_step[b] < want_step[a] {
                    limit[a] = limit[a].min(f * want_step[b]);
                }
            }
        }
    }
    assert!(later_passes >= 2, "later passes: {later_passes}");
    let mut got_step = step.clone();
    let got_bound = settled_limits(
        &Open,
        &pos,
        &h,
        &groups,
        0..n,
        &active,
        &mut got_step,
        &tree,
        f,
        &mut Alone,
    );
    assert_eq!(got_bound, want_bound);
    assert_eq!(got_step, want_step);
    // Every pair with an active or shortened member ends within the
    // factor (the set's noisy inactive pairs start outside it, and
    // nothing moves them).
    let touched = |a: usize| active[a] || got_step[a] != step[a];
    for a in (0..n).filter(|&a| touched(a)) {
        for b in (0..n).filter(|&b| b != a && near(a, b)) {
            assert!(
                got_step[a] <= f * got_step[b] && got_step[b] <= f * got_step[a],
                "{a} and {b} out of the factor"
            );
        }
    }
}
