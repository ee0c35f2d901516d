//! Halos: copies (ghosts) of the remote particles that this rank's loops
//! can reach, and the refresh of their fields after a loop computed them.
//!
//! Each particle a of this rank asks for every particle within its reach
//! R_a (a margin over its H). The requests travel per group: the group's
//! centre, the radius of the sphere that covers its members' balls, and the
//! members' (x_a, R_a). A request goes to the ranks whose particles'
//! bounding box the covering sphere touches (minimum image in a periodic
//! box); each of those finds its particles inside the sphere with one query
//! of its own tree and keeps those inside some member's ball. (Answering
//! the covering sphere alone would be cheaper to test, but in a clustered
//! set it reaches into denser gas and doubles the ghosts.) The ghosts from
//! rank r keep rank r's store order (they are merged by their index
//! there), every rank's store is its stretch of the global order, and rank
//! key ranges ascend with r, so
//!
//! ```text
//! [ghosts from ranks < me] [this rank's particles] [ghosts from ranks > me]
//! ```
//!
//! is the global order restricted to what this rank holds: the (key, ID)
//! order of the last sort (`driver/stages/domain.rs`; between sorts no
//! particle changes rank or place, so the order holds on any rank count). The
//! loops then visit neighbours in the same order as on one rank, and give
//! the same sums bit for bit.
//!
//! When the h solve finds a particle whose H outgrew its reach, the halo
//! is widened ([`Halo::widen`]): only the requests of the groups still
//! unsolved travel, and only the ghosts not yet held come back.
//!
//! A ghost is the particle itself, at its own position: distances in a
//! periodic box are minimum images of differences, so no image copies are
//! made, and one rank that owns everything needs no ghosts at all.

use crate::comm::Comm;
use crate::math::{norm, Vec3};
use crate::neighbours::{NeighbourTree, ScatterTree};
use crate::particles::{Particles, GHOST_WORDS};
use crate::space::Group;
use crate::space::{extremes, Boundary};
use rayon::prelude::*;
use std::borrow::Cow;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

/// Words of a request's head (centre, covering radius, member count) and
/// per member (position, reach).
const HEAD_WORDS: usize = 5;
const MEMBER_WORDS: usize = 4;
/// Requests are answered with radius × (1 + this), so that rounding in the
/// distance never drops a particle the solve counts as covered.
const REQUEST_SLACK: f64 = 1e-9;

/// The halo of this rank: who gets which of its particles, and where the
/// ghosts it received sit.
#[derive(Debug, Clone, Default)]
pub struct Halo {
    /// Indices (into this rank's particles) sent to each rank, ascending.
    send: Vec<Vec<usize>>,
    /// Each rank's ghosts in the combined store.
    ghost_ranges: Vec<Range<usize>>,
    /// Each rank's ghosts' indices among that rank's particles, ascending:
    /// the order of the ghosts in `ghost_ranges`.
    ghost_origin: Vec<Vec<u64>>,
    /// This rank's particles in the combined store.
    pub local: Range<usize>,
}

impl Halo {
    /// No ghosts: the combined store is `n` local particles.
    pub fn none(ranks: usize, n: usize) -> Halo {
        Halo {
            send: vec![Vec::new(); ranks],
            ghost_ranges: vec![0..0; ranks],
            ghost_origin: vec![Vec::new(); ranks],
            local: 0..n,
        }
    }

    /// Ghosts held, from all ranks.
    pub fn n_ghosts(&self) -> usize {
        self.ghost_ranges.iter().map(|r| r.len()).sum()
    }

    /// Widens the halo so that it holds every remote particle within
    /// `reach[a]` of each member a of `groups`, and returns the new store.
    /// `groups`, `reach` and `tree` (the neighbour tree of this rank's
    /// particles) index this rank's particles, `store[self.local]`, which
    /// are in the global order. Ghosts already held stay; only the
    /// missing ones travel, and each rank's ghosts stay in its order.
    #[allow(clippy::too_many_arguments)]
    pub fn widen<B: Boundary>(
        &mut self,
        comm: &Comm,
        bnd: &B,
        store: Particles,
        groups: &[Group],
        reach: &[f64],
        tree: &NeighbourTree,
    ) -> Particles {
        let p = comm.size();
        let me = comm.rank();
        if p == 1 {
            return store;
        }
        let pos = &store.pos[self.local.clone()];
        // Every rank's bounding box, to address requests.
        let (lo, hi) = extremes(pos);
        let words: Vec<u64> = lo.iter().chain(&hi).map(|x| x.to_bits()).collect();
        let boxes: Vec<(Vec3, Vec3)> = comm
            .all_gather_u64(&words)
            .iter()
            .map(|w| {
                let f = |i: usize| f64::from_bits(w[i]);
                ([f(0), f(1), f(2)], [f(3), f(4), f(5)])
            })
            .collect();
        let mut out_req = vec![Vec::new(); p];
        for g in groups {
            let c = g.centre;
            let cover = g
                .range()
                .map(|a| {
                    let x = pos[a];
                    norm([0, 1, 2].map(|d| bnd.separation(x[d] - c[d], d))) + reach[a]
                })
                .fold(0.0, f64::max);
            for (rank, (blo, bhi)) in boxes.iter().enumerate() {
                if rank != me && touches(bnd, c, cover, *blo, *bhi) {
                    let w = &mut out_req[rank];
                    w.extend([c[0], c[1], c[2], cover].map(f64::to_bits));
                    w.push(g.range().len() as u64);
                    for a in g.range() {
                        let x = pos[a];
                        w.extend([x[0], x[1], x[2], reach[a]].map(f64::to_bits));
                    }
                }
            }
        }
        let in_req = comm.all_to_all_u64(&out_req);
        drop(out_req);
        let fresh: Vec<Vec<usize>> = in_req
            .iter()
            .zip(&self.send)
            .map(|(words, sent)| answer(bnd, tree, pos, words, sent))
            .collect();
        self.add(comm, store, fresh)
    }

    /// Widens the halo with the scatter side of symmetric loops: every
    /// particle b of this rank whose own ball (x_b, H_b) reaches a group of
    /// another rank among that rank's `groups` goes there (if not already).
    /// `groups` are the groups this rank asks for (its active ones),
    /// `own_groups` all of its groups; both index `store[self.local]`,
    /// which holds the final H. The particles tested are those a tree
    /// over `own_groups` finds near the other rank's groups, not all of
    /// them: a step's cost follows its active groups.
    pub fn widen_scatter<B: Boundary>(
        &mut self,
        comm: &Comm,
        bnd: &B,
        store: Particles,
        groups: &[Group],
        own_groups: &[Group],
    ) -> Particles {
        let p = comm.size();
        if p == 1 {
            return store;
        }
        let words: Vec<u64> = groups
            .iter()
            .flat_map(|g| {
                let (c, w) = (g.centre, g.half);
                [c[0], c[1], c[2], w[0], w[1], w[2]].map(f64::to_bits)
            })
            .collect();
        let boxes = comm.all_gather_u64(&words);
        let local = self.local.clone();
        let (pos, h) = (&store.pos[local.clone()], &store.h[local]);
        debug_assert_eq!(own_groups.last().map_or(0, |g| g.end), pos.len());
        let mine = ScatterTree::build(own_groups, h);
        let fresh: Vec<Vec<usize>> = boxes
            .iter()
            .enumerate()
            .map(|(rank, w)| {
                if rank == comm.rank() {
                    return Vec::new();
                }
                let theirs: Vec<Group> = w
                    .chunks_exact(6)
                    .map(|b| {
                        let f = |i: usize| f64::from_bits(b[i]);
                        Group {
                            start: 0,
                            end: 0,
                            centre: [f(0), f(1), f(2)],
                            extent: 0.0,
                            half: [f(3), f(4), f(5)],
                        }
                    })
                    .collect();
                let tree = ScatterTree::build(&theirs, &[]);
                let mut sent = vec![false; pos.len()];
                for &i in &self.send[rank] {
                    sent[i] = true;
                }
                // The groups of mine near some group of theirs, then the
                // exact test on their particles alone.
                let near = mine.groups_reaching(bnd, &tree, REQUEST_SLACK);
                let candidates: Vec<usize> =
                    near.iter().flat_map(|&k| own_groups[k].range()).collect();
                candidates
                    .into_par_iter()
                    .filter(|&i| {
                        !sent[i] && tree.any_within(bnd, pos[i], h[i] * (1.0 + REQUEST_SLACK))
                    })
                    .collect()
            })
            .collect();
        self.add(comm, store, fresh)
    }

    /// Sends `fresh[r]` (indices into this rank's particles, ascending, not
    /// sent before) to each rank r as ghosts, receives theirs, and returns
    /// the store with every rank's ghosts merged in that rank's order.
    fn add(&mut self, comm: &Comm, mut store: Particles, fresh: Vec<Vec<usize>>) -> Particles {
        let p = comm.size();
        let me = comm.rank();
        let mut out_ghosts = vec![Vec::new(); p];
        let mut out_origin = vec![Vec::new(); p];
        for (rank, idx) in fresh.iter().enumerate() {
            out_ghosts[rank].reserve(idx.len() * GHOST_WORDS);
            for &i in idx {
                store.pack_ghost(self.local.start + i, &mut out_ghosts[rank]);
            }
            out_origin[rank] = idx.iter().map(|&i| i as u64).collect();
        }
        let in_ghosts = comm.all_to_all_u64(&out_ghosts);
        let in_origin = comm.all_to_all_u64(&out_origin);
        drop(out_ghosts);
        for (sent, new) in self.send.iter_mut().zip(fresh) {
            if !new.is_empty() {
                sent.extend(new);
                sent.sort_unstable();
            }
        }
        // The new store: per rank, the ghosts held and those received, in
        // the order of their indices there (the order `refresh` sends in).
        // Only a side (the ghosts before or after this rank's particles)
        // that received some is rebuilt, and put in place in the store:
        // this rank's particles are neither copied nor moved for ghosts
        // after them, and moved once, in place, for ghosts before them.
        let changed = |mut r: Range<usize>| r.any(|k| !in_ghosts[k].is_empty());
        let (front_changed, back_changed) = (changed(0..me), changed(me + 1..p));
        let mut counts: Vec<usize> = self.ghost_ranges.iter().map(|r| r.len()).collect();
        counts[me] = self.local.len();
        let mut side = |ranks: Range<usize>, counts: &mut [usize]| {
            let mut out = Particles::default();
            for rank in ranks {
                let mut ghosts = store.select(&self.ghost_ranges[rank].clone().collect::<Vec<_>>());
                let words = &in_ghosts[rank];
                if !words.is_empty() {
                    ghosts.push_ghosts(words);
                    let origin = &mut self.ghost_origin[rank];
                    origin.extend_from_slice(&in_origin[rank]);
                    let mut order: Vec<usize> = (0..origin.len()).collect();
                    order.sort_unstable_by_key(|&k| origin[k]);
                    ghosts.permute(&order);
                    *origin = order.iter().map(|&k| origin[k]).collect();
                }
                counts[rank] = ghosts.len();
                match out.is_empty() {
                    true => out = ghosts,
                    false => out.append(&ghosts),
                }
            }
            out
        };
        let front = front_changed.then(|| side(0..me, &mut counts));
        let back = back_changed.then(|| side(me + 1..p, &mut counts));
        if let Some(back) = back {
            store.keep_range(0..self.local.end);
            store.append(&back);
        }
        if let Some(front) = front {
            store.replace_front(self.local.start, &front);
        }
        let mut start = 0;
        for (rank, &n) in counts.iter().enumerate() {
            match rank == me {
                true => self.local = start..start + n,
                false => self.ghost_ranges[rank] = start..start + n,
            }
            start += n;
        }
        store
    }

    /// This rank's particles to read: the combined store itself where it
    /// holds no ghosts, else a copy (for the writers of snapshots and
    /// checkpoints, so that a store is not held twice without need).
    pub fn locals_view<'a>(&self, combined: &'a Particles) -> Cow<'a, Particles> {
        match self.local == (0..combined.len()) {
            true => Cow::Borrowed(combined),
            false => Cow::Owned(self.locals(combined)),
        }
    }

    /// This rank's particles, cut out of the combined store in place.
    pub fn into_locals(&self, mut combined: Particles) -> Particles {
        combined.keep_range(self.local.clone());
        combined
    }

    /// This rank's particles, taken out of the combined store.
    pub fn locals(&self, combined: &Particles) -> Particles {
        let idx: Vec<usize> = self.local.clone().collect();
        combined.select(&idx)
    }

    /// Copies the values of `fields` (each over the combined store) from
    /// their owners to the ghosts, through the send lists of [`build`].
    ///
    /// [`build`]: Halo::build
    pub fn refresh(&self, comm: &Comm, fields: &mut [&mut [f64]]) {
        if comm.size() == 1 {
            return;
        }
        let nf = fields.len();
        let out: Vec<Vec<u64>> = self
            .send
            .iter()
            .map(|idx| {
                let mut w = Vec::with_capacity(idx.len() * nf);
                for &i in idx {
                    for f in fields.iter() {
                        w.push(f[self.local.start + i].to_bits());
                    }
                }
                w
            })
            .collect();
        let got = comm.all_to_all_u64(&out);
        for (rank, words) in got.iter().enumerate() {
            let range = self.ghost_ranges[rank].clone();
            debug_assert_eq!(words.len(), range.len() * nf);
            for (slot, rec) in range.zip(words.chunks_exact(nf.max(1))) {
                for (f, &w) in fields.iter_mut().zip(rec) {
                    f[slot] = f64::from_bits(w);
                }
            }
        }
    }
}

impl Halo {
    /// The reverse of [`refresh`](Self::refresh) for a minimum: every
    /// ghost's value in `field` (over the combined store) that is below
    /// `skip` goes back to its owner, which keeps the least of its own and
    /// all that came back. Used by the time-step limiter, where a rank
    /// finds that another's particle must be woken.
    pub fn min_to_owners(&self, comm: &Comm, field: &mut [f64], skip: f64) {
        if comm.size() == 1 {
            return;
        }
        // (position in the owner's send list, value) for each ghost run.
        let out: Vec<Vec<u64>> = self
            .ghost_ranges
            .iter()
            .map(|range| {
                let mut w = Vec::new();
                for (k, slot) in range.clone().enumerate() {
                    if field[slot] < skip {
                        w.push(k as u64);
                        w.push(field[slot].to_bits());
                    }
                }
                w
            })
            .collect();
        let got = comm.all_to_all_u64(&out);
        for (rank, words) in got.iter().enumerate() {
            for pair in words.chunks_exact(2) {
                let i = self.local.start + self.send[rank][pair[0] as usize];
                field[i] = field[i].min(f64::from_bits(pair[1]));
            }
        }
    }
}

/// One group's request: the covering sphere and the members' balls.
struct Request {
    centre: Vec3,
    cover: f64,
    members: Vec<(Vec3, f64)>,
}

fn parse_requests(words: &[u64]) -> Vec<Request> {
    let f = f64::from_bits;
    let mut out = Vec::new();
    let mut at = 0;
    while at < words.len() {
        let h = &words[at..at + HEAD_WORDS];
        let m = h[4] as usize;
        let body = &words[at + HEAD_WORDS..at + HEAD_WORDS + m * MEMBER_WORDS];
        out.push(Request {
            centre: [f(h[0]), f(h[1]), f(h[2])],
            cover: f(h[3]),
            members: body
                .chunks_exact(MEMBER_WORDS)
                .map(|w| ([f(w[0]), f(w[1]), f(w[2])], f(w[3])))
                .collect(),
        });
        at += HEAD_WORDS + m * MEMBER_WORDS;
    }
    out
}

/// The indices of `pos` inside some member's ball of the requests in
/// `words` and not in `already` (sent before), ascending and without
/// repeats: one tree query per request for
/// its covering sphere, then the exact test per candidate (skipped for
/// candidates another request already claimed; the union does not depend
/// on the order).
fn answer<B: Boundary>(
    bnd: &B,
    tree: &NeighbourTree,
    pos: &[Vec3],
    words: &[u64],
    already: &[usize],
) -> Vec<usize> {
    let reqs = parse_requests(words);
    let flag: Vec<AtomicBool> = (0..pos.len()).map(|_| AtomicBool::new(false)).collect();
    for &i in already {
        flag[i].store(true, Ordering::Relaxed);
    }
    let slack2 = (1.0 + REQUEST_SLACK) * (1.0 + REQUEST_SLACK);
    reqs.par_iter().for_each_init(Vec::new, |hits, rq| {
        hits.clear();
        tree.within(rq.centre, rq.cover * (1.0 + REQUEST_SLACK), pos, hits);
        for &b in hits.iter() {
            if flag[b as usize].load(Ordering::Relaxed) {
                continue;
            }
            let xb = pos[b as usize];
            let inside = rq.members.iter().any(|(xa, r)| {
                let d = [0, 1, 2].map(|k| bnd.separation(xb[k] - xa[k], k));
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r * r * slack2
            });
            if inside {
                flag[b as usize].store(true, Ordering::Relaxed);
            }
        }
    });
    let mut was = vec![false; pos.len()];
    for &i in already {
        was[i] = true;
    }
    (0..pos.len())
        .filter(|&i| !was[i] && flag[i].load(Ordering::Relaxed))
        .collect()
}

/// Whether the sphere (c, r) reaches the box [lo, hi] (minimum image).
fn touches<B: Boundary>(bnd: &B, c: Vec3, r: f64, lo: Vec3, hi: Vec3) -> bool {
    if lo[0] > hi[0] {
        return false; // a rank without particles
    }
    let mut d2 = 0.0;
    for d in 0..3 {
        let half = 0.5 * (hi[d] - lo[d]);
        let off = bnd.separation(c[d] - 0.5 * (lo[d] + hi[d]), d).abs();
        let e = (off - half).max(0.0);
        d2 += e * e;
    }
    let reach = r * (1.0 + 2.0 * REQUEST_SLACK);
    d2 <= reach * reach
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{build_groups, sort_order};
    use crate::space::{Open, Periodic, SimBox};

    fn points(n: usize, seed: u64) -> Vec<Vec3> {
        let mut s = seed;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| [rnd(), rnd(), rnd()]).collect()
    }

    /// The answer to a set of requests is exactly the particles inside
    /// some sphere, by brute force, in open and periodic boxes.
    #[test]
    fn answer_matches_brute_force() {
        for periodic in [false, true] {
            let pos = points(3000, 7);
            let ids: Vec<u64> = (0..pos.len() as u64).collect();
            let b = SimBox {
                lo: [0.0; 3],
                size: [1.0; 3],
                periodic,
            };
            let (keys, order) = sort_order(&pos, &ids, &b);
            let pos: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
            let groups = build_groups(&keys, &pos, 16);
            let tree = NeighbourTree::build(&groups, &b);
            let sep = |d: f64, k: usize| {
                if periodic {
                    Periodic { size: [1.0; 3] }.separation(d, k)
                } else {
                    Open.separation(d, k)
                }
            };
            let centres = points(40, 99);
            let reqs: Vec<(Vec3, f64)> = centres
                .iter()
                .enumerate()
                .map(|(k, &c)| (c, 0.02 + 0.005 * k as f64))
                .collect();
            // Two requests of 25 and 15 members, each with a covering
            // sphere about the first member.
            let mut words = Vec::new();
            for part in [&reqs[..25], &reqs[25..]] {
                let c = part[0].0;
                let cover = part
                    .iter()
                    .map(|(x, r)| {
                        let d = [0, 1, 2].map(|k| sep(x[k] - c[k], k));
                        norm(d) + r
                    })
                    .fold(0.0, f64::max);
                words.extend([c[0], c[1], c[2], cover].map(f64::to_bits));
                words.push(part.len() as u64);
                for (x, r) in part {
                    words.extend([x[0], x[1], x[2], *r].map(f64::to_bits));
                }
            }
            let got = if periodic {
                answer(&Periodic { size: [1.0; 3] }, &tree, &pos, &words, &[])
            } else {
                answer(&Open, &tree, &pos, &words, &[])
            };
            let want: Vec<usize> = (0..pos.len())
                .filter(|&i| {
                    reqs.iter().any(|(c, r)| {
                        let d2: f64 = (0..3).map(|k| sep(pos[i][k] - c[k], k).powi(2)).sum();
                        d2 <= r * r
                    })
                })
                .collect();
            assert_eq!(got, want, "periodic = {periodic}");
        }
    }
}
