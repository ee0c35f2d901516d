//! The time-step limiter's neighbour pass (Saitoh & Makino 2009, ApJ 697,
//! L99; Durier & Dalla Vecchia 2012, MNRAS 419, 465).
//!
//! With individual steps a cold particle in a long step does not feel a
//! shock until its step ends: hot gas streams through it and energy is
//! not conserved. The limiter keeps every pair of neighbours within a
//! factor F of each other's step: a particle's next step is at most F
//! times each neighbour's, and a particle whose neighbour now needs a step
//! more than F times shorter than its own is woken (its step cut short, at
//! once). Neighbours are pairs with r_ab < max(H_a, H_b), the pairs of the
//! symmetric force loop.
//!
//! A bound moves a particle's step, and so its own neighbours' bounds:
//! along a chain c–a–b, c's short step bounds a, and a's bounded step
//! must bound b in turn. [`settled_limits`] repeats the pass from the
//! particles whose step a bound shortened until no bound changes, so that
//! every pair ends within F of each other's step (with F a power of two,
//! also once the steps are rounded down to their bins).
//!
//! The first pass starts from the active particles, whose groups' halos
//! hold every neighbour. The later passes start from the few particles a
//! bound shortened, in groups whose halos need not hold their neighbours
//! on other ranks, so their positions, H and steps go to every rank and
//! each rank pairs them with its own particles: each pair is then seen
//! once, by the neighbour's owner, on any number of ranks.

use crate::math::Vec3;
use crate::neighbours::ScatterTree;
use crate::space::Boundary;
use crate::space::Group;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// What [`settled_limits`] needs of the ranks between its passes.
pub trait LimiterExchange {
    /// Copies the owners' values of `field` into their ghosts.
    fn refresh(&mut self, field: &mut [f64]);
    /// Lowers each owner's value of `field` to the smallest its ghosts
    /// hold (ghost entries of `INFINITY` carry nothing).
    fn min_to_owners(&mut self, field: &mut [f64]);
    /// Every rank's `local` count, in rank order, on every rank.
    fn counts(&mut self, local: usize) -> Vec<usize>;
    /// Every rank's `local`, concatenated in rank order, on every rank.
    fn all_gather(&mut self, local: &[f64]) -> Vec<f64>;
    /// This rank's number.
    fn rank(&self) -> usize;
}

/// One rank and no ghosts: nothing to exchange.
pub struct Alone;

impl LimiterExchange for Alone {
    fn refresh(&mut self, _: &mut [f64]) {}
    fn min_to_owners(&mut self, _: &mut [f64]) {}
    fn counts(&mut self, local: usize) -> Vec<usize> {
        vec![local]
    }
    fn all_gather(&mut self, local: &[f64]) -> Vec<f64> {
        local.to_vec()
    }
    fn rank(&self) -> usize {
        0
    }
}

/// The limiter's bounds, settled: [`neighbour_limits`] from the `active`
/// particles, then again from each particle whose step a bound of the last
/// pass shortened (its step now that bound), until no bound changes on
/// any rank ([`spread_limits`] for the later passes). `step` (indexed like
/// the store) holds each own particle's step: the new one of an active
/// particle, the current one of the others; it is refreshed into the
/// ghosts before the first pass, and is left with the bounded steps of the
/// own particles. `groups` are the own particles' groups (store indices),
/// `own` their range in the store. Returns each store index's bound: the
/// smallest of every pass (infinite where none).
#[allow(clippy::too_many_arguments)]
pub fn settled_limits<B: Boundary>(
    bnd: &B,
    pos: &[Vec3],
    h: &[f64],
    groups: &[Group],
    own: Range<usize>,
    active: &[bool],
    step: &mut [f64],
    tree: &ScatterTree,
    factor: f64,
    ranks: &mut impl LimiterExchange,
) -> Vec<f64> {
    let mut bound = vec![f64::INFINITY; pos.len()];
    ranks.refresh(step);
    let from: Vec<Group> = groups
        .iter()
        .filter(|g| g.range().any(|i| active[i]))
        .copied()
        .collect();
    let mut limit = neighbour_limits(bnd, pos, h, &from, active, step, tree, factor);
    // A ghost's bound travels to its owner only where it binds.
    for i in (0..own.start).chain(own.end..pos.len()) {
        if limit[i] >= step[i] {
            limit[i] = f64::INFINITY;
        }
    }
    ranks.min_to_owners(&mut limit);
    loop {
        let mut sources = Vec::new();
        for i in own.clone() {
            bound[i] = bound[i].min(limit[i]);
            if limit[i] < step[i] {
                step[i] = limit[i];
                sources.push(i);
            }
        }
        // Every rank's count of sources, in one reduction: whether any
        // rank has one, and where each rank's sit in the gathered lists.
        let counts = ranks.counts(sources.len());
        if counts.iter().all(|&c| c == 0) {
            return bound;
        }
        limit = spread_limits(
            bnd,
            pos,
            h,
            own.clone(),
            &sources,
            &counts,
            step,
            tree,
            factor,
            ranks,
        );
    }
}

/// One later pass of [`settled_limits`]: the bounds that the `sources`
/// (own store indices) and their steps set on every particle of every
/// rank, and they on the sources, for the pairs r_ab < max(H_a, H_b). The
/// sources' positions, H and steps go to every rank, which pairs them with
/// its own particles through `tree`; a source's own bound is the smallest
/// any rank found. `counts` holds every rank's number of sources.
/// Infinite where nothing limits; own indices only.
#[allow(clippy::too_many_arguments)]
fn spread_limits<B: Boundary>(
    bnd: &B,
    pos: &[Vec3],
    h: &[f64],
    own: Range<usize>,
    sources: &[usize],
    counts: &[usize],
    step: &[f64],
    tree: &ScatterTree,
    factor: f64,
    ranks: &mut impl LimiterExchange,
) -> Vec<f64> {
    let mine: Vec<f64> = sources
        .iter()
        .flat_map(|&i| [pos[i][0], pos[i][1], pos[i][2], h[i], step[i]])
        .collect();
    let all = ranks.all_gather(&mine);
    let ranges = tree.ranges(step);
    let limit: Vec<AtomicU64> = (0..pos.len())
        .map(|_| AtomicU64::new(f64::INFINITY.to_bits()))
        .collect();
    let lower = |i: usize, dt: f64| {
        limit[i].fetch_min(dt.to_bits(), Ordering::Relaxed);
    };
    let theirs: Vec<f64> = source_batches(&all)
        .par_iter()
        .map_init(Scratch::default, |sc, batch| {
            let src = |k: usize| &all[5 * k..5 * k + 5];
            // One descent for the batch: its sources' box, their largest H,
            // and a node passed over only when it is quiet for every one.
            let (mut h_max, mut s_min, mut s_max) = (0.0f64, f64::INFINITY, 0.0f64);
            for k in batch.sources.clone() {
                h_max = h_max.max(src(k)[3]);
                s_min = s_min.min(src(k)[4]);
                s_max = s_max.max(src(k)[4]);
            }
            sc.cand.clear();
            // A node whose steps all lie within the factor of every
            // source's, either way, holds no pair that bounds.
            let quiet = |k: usize| ranges.hi[k] <= factor * s_min && factor * ranges.lo[k] >= s_max;
            tree.candidates_pruned(bnd, &batch.group(), h_max, pos, h, quiet, &mut sc.cand);
            sc.cand.retain(|&b| own.contains(&(b as usize)));
            sc.gather(pos, h, step, factor, s_min, s_max);
            // The source itself is among the candidates when this rank
            // owns it (r = 0: it bounds nothing; coincident particles are
            // refused at the decomposition).
            let own_limits: Vec<f64> = crate::simd::best(
                #[inline(always)]
                || {
                    batch
                        .sources
                        .clone()
                        .map(|k| {
                            let s = src(k);
                            sc.pair_bounds(bnd, [s[0], s[1], s[2]], s[3] * s[3], s[4], factor)
                        })
                        .collect()
                },
            );
            for (&b, &l) in sc.cand.iter().zip(&sc.bound) {
                if l < f64::INFINITY {
                    lower(b as usize, l);
                }
            }
            own_limits
        })
        .flatten()
        .collect();
    let mut limit: Vec<f64> = limit
        .into_iter()
        .map(|l| f64::from_bits(l.into_inner()))
        .collect();
    // Each source's bound: the smallest of every rank's, from the
    // concatenation of every rank's list for all sources.
    let every = ranks.all_gather(&theirs);
    let offset: usize = counts[..ranks.rank()].iter().sum();
    for (j, &i) in sources.iter().enumerate() {
        let s = offset + j;
        let smallest = every
            .chunks_exact(theirs.len())
            .map(|r| r[s])
            .fold(f64::INFINITY, f64::min);
        limit[i] = limit[i].min(smallest);
    }
    limit
}

/// Sources that share a descent in [`spread_limits`]: at most this many.
const SPREAD_BATCH: usize = 16;

/// A run of sources that share one descent, with their bounding box.
struct Batch {
    sources: Range<usize>,
    lo: Vec3,
    hi: Vec3,
}

impl Batch {
    /// The query group of the batch's box, its half-widths padded by 1e-12
    /// of the coordinates, so that no rounding of its centre leaves a
    /// source outside.
    fn group(&self) -> Group {
        let (lo, hi) = (self.lo, self.hi);
        let centre = [0, 1, 2].map(|d| 0.5 * (lo[d] + hi[d]));
        let half = [0, 1, 2].map(|d| 0.5 * (hi[d] - lo[d]) + 1e-12 * (lo[d].abs() + hi[d].abs()));
        Group {
            start: 0,
            end: 0,
            centre,
            extent: crate::math::norm(half),
            half,
        }
    }
}

/// The runs of consecutive sources (`all`: five words each, x, H, step)
/// that share one descent of the scatter tree: a run grows while every
/// edge of its sources' bounding box stays within the smallest H among
/// them, so that its query is little wider than each source's (an
/// owner's sources come in index order, which is key order: neighbours
/// in space mostly follow each other). Any grouping gives the same bounds:
/// each source is still tested against every particle it could pair with.
fn source_batches(all: &[f64]) -> Vec<Batch> {
    let n = all.len() / 5;
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        let mut lo = [all[5 * k], all[5 * k + 1], all[5 * k + 2]];
        let mut hi = lo;
        let mut h_min = all[5 * k + 3];
        let mut end = k + 1;
        while end < n && end - k < SPREAD_BATCH {
            let s = &all[5 * end..5 * end + 5];
            let h = h_min.min(s[3]);
            let fits = (0..3).all(|d| hi[d].max(s[d]) - lo[d].min(s[d]) <= h);
            if !fits {
                break;
            }
            for d in 0..3 {
                lo[d] = lo[d].min(s[d]);
                hi[d] = hi[d].max(s[d]);
            }
            h_min = h;
            end += 1;
        }
        out.push(Batch {
            sources: k..end,
            lo,
            hi,
        });
        k = end;
    }
    out
}

/// Per-thread buffers of both passes: the candidates that matter with
/// their positions, H² and steps side by side, and the smallest bound the
/// querying members (or sources) set on each.
#[derive(Default)]
struct Scratch {
    cand: Vec<u32>,
    x: [Vec<f64>; 3],
    h2: Vec<f64>,
    step: Vec<f64>,
    bound: Vec<f64>,
}

/// Lanes of [`Scratch::pair_bounds`]'s running minimum.
const MIN_LANES: usize = 8;

impl Scratch {
    /// The fields of the candidates that matter, those whose step lies out
    /// of the factor `f` of some member's (steps between `s_min` and
    /// `s_max`): `cand` keeps only them, with no bound on any yet.
    fn gather(&mut self, pos: &[Vec3], h: &[f64], step: &[f64], f: f64, s_min: f64, s_max: f64) {
        let [x, y, z] = &mut self.x;
        for v in [x, y, z, &mut self.h2, &mut self.step] {
            v.clear();
        }
        self.cand.retain(|&b| {
            let sb = step[b as usize];
            sb > f * s_min || f * sb < s_max
        });
        for &b in &self.cand {
            let b = b as usize;
            for d in 0..3 {
                self.x[d].push(pos[b][d]);
            }
            self.h2.push(h[b] * h[b]);
            self.step.push(step[b]);
        }
        self.bound.clear();
        self.bound.resize(self.cand.len(), f64::INFINITY);
    }

    /// The pairs (r_ab < max(H_a, H_b)) of the member at `xa` with H² `ha2`
    /// and step `sa` among the candidates, over all of them without a
    /// branch: each candidate b whose step exceeds F s_a gets the bound
    /// F s_a, and the member's own bound, the smallest F s_b below s_a, is
    /// returned (infinite when none). The member itself is a candidate at
    /// r = 0 and bounds nothing (F ≥ 2). Minima are exact in any order, so
    /// the bounds are those of a pair-by-pair loop.
    #[inline(always)]
    fn pair_bounds<B: Boundary>(&mut self, bnd: &B, xa: Vec3, ha2: f64, sa: f64, f: f64) -> f64 {
        let n = self.cand.len();
        let (xs, ys, zs) = (&self.x[0][..n], &self.x[1][..n], &self.x[2][..n]);
        let (h2, st, bound) = (&self.h2[..n], &self.step[..n], &mut self.bound[..n]);
        let fa = f * sa;
        let mut own = [f64::INFINITY; MIN_LANES];
        for j in 0..n {
            let dx = bnd.separation(xa[0] - xs[j], 0);
            let dy = bnd.separation(xa[1] - ys[j], 1);
            let dz = bnd.separation(xa[2] - zs[j], 2);
            let pair = dx * dx + dy * dy + dz * dz < ha2.max(h2[j]);
            let fb = f * st[j];
            bound[j] = if pair && st[j] > fa {
                bound[j].min(fa)
            } else {
                bound[j]
            };
            let l = j % MIN_LANES;
            own[l] = if pair && fb < sa {
                own[l].min(fb)
            } else {
                own[l]
            };
        }
        own.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// The largest step each particle of the store may take, from the pairs
/// of the `active` members of `groups` (store indices) with every particle
/// of the store: for a pair (a, b), with a active,
/// limit_b ≤ F step_a and limit_a ≤ F step_b, where `step` is each
/// particle's step (the new one of an active particle, the current one of
/// the others). Infinite where no neighbour limits. `tree` is the scatter
/// tree over the whole store.
#[allow(clippy::too_many_arguments)]
pub fn neighbour_limits<B: Boundary>(
    bnd: &B,
    pos: &[Vec3],
    h: &[f64],
    groups: &[Group],
    active: &[bool],
    step: &[f64],
    tree: &ScatterTree,
    factor: f64,
) -> Vec<f64> {
    // Positive doubles order as their bits do, so an atomic minimum of the
    // bits is the minimum of the values.
    let limit: Vec<AtomicU64> = (0..pos.len())
        .map(|_| AtomicU64::new(f64::INFINITY.to_bits()))
        .collect();
    let ranges = tree.ranges(step);
    let lower = |i: usize, dt: f64| {
        limit[i].fetch_min(dt.to_bits(), Ordering::Relaxed);
    };
    groups
        .par_iter()
        .for_each_init(<(Vec<usize>, Scratch)>::default, |(members, sc), g| {
            members.clear();
            members.extend(g.range().filter(|&a| active[a]));
            if members.is_empty() {
                return;
            }
            let (mut s_min, mut s_max, mut h_max) = (f64::INFINITY, 0.0f64, 0.0f64);
            for &a in members.iter() {
                s_min = s_min.min(step[a]);
                s_max = s_max.max(step[a]);
                h_max = h_max.max(h[a]);
            }
            sc.cand.clear();
            // The candidate test below, for a whole node: skipped when every
            // step in it is within the factor of every member's.
            let quiet = |k: usize| ranges.hi[k] <= factor * s_min && factor * ranges.lo[k] >= s_max;
            tree.candidates_pruned(bnd, g, h_max, pos, h, quiet, &mut sc.cand);
            sc.gather(pos, h, step, factor, s_min, s_max);
            crate::simd::best(
                #[inline(always)]
                || {
                    for &a in members.iter() {
                        let own = sc.pair_bounds(bnd, pos[a], h[a] * h[a], step[a], factor);
                        if own < f64::INFINITY {
                            lower(a, own);
                        }
                    }
                },
            );
            for (&b, &l) in sc.cand.iter().zip(&sc.bound) {
                if l < f64::INFINITY {
                    lower(b as usize, l);
                }
            }
        });
    limit
        .into_iter()
        .map(|l| f64::from_bits(l.into_inner()))
        .collect()
}

#[cfg(test)]
mod tests;
