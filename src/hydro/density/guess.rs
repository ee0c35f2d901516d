//! A first smoothing length for particles that have none, from the number
//! of particles in their octree cell: a few passes over the sorted keys, no
//! neighbour search.
//!
//! Each particle takes the finest cell of the implied octree that still
//! holds at least n/2 particles; with N_c particles in a cell of volume V_c
//! the number density is N_c / V_c, and (4π/3) H³ N_c / V_c = n gives H
//! (the mass-weighted condition of docs/design.md §3 for locally equal masses).
//! In clustered sets this starts every particle near its own H instead of
//! the box average's, which in a dense core would make the first iteration
//! scan far too many candidates.
//!
//! Counts are integers, so the guess depends only on the global key set:
//! on several ranks the cells cut by a rank boundary (the first and last
//! cell of each rank, per level) get their global counts from one
//! all-gather, and the guess is the one-rank guess, bit for bit.

use crate::comm::Comm;
use crate::space::SimBox;
use crate::space::KEY_BITS;
use std::f64::consts::PI;

/// The first and last cell of one rank's keys at one level, and their
/// local counts; `None` for a rank without particles.
type Edges = Option<(u64, u64, u64, u64)>;

/// First H per particle (keys sorted, every particle on this process).
pub fn first_guess(keys: &[u64], sim_box: &SimBox, n: f64, h_max: f64) -> Vec<f64> {
    guess_with(keys, sim_box, n, h_max, |e| {
        e.iter()
            .map(|x| x.map_or((0, 0), |(_, cf, _, cl)| (cf, cl)))
            .collect()
    })
}

/// First H per particle of this rank, whose keys are sorted and form one
/// contiguous key range; ranks hold ascending ranges.
pub fn first_guess_distributed(
    comm: &Comm,
    keys: &[u64],
    sim_box: &SimBox,
    n: f64,
    h_max: f64,
) -> Vec<f64> {
    guess_with(keys, sim_box, n, h_max, |edges| {
        let words: Vec<u64> = edges
            .iter()
            .flat_map(|e| match *e {
                Some((f, cf, l, cl)) => [1, f, cf, l, cl],
                None => [0; 5],
            })
            .collect();
        let all: Vec<Vec<Edges>> = comm
            .all_gather_u64(&words)
            .iter()
            .map(|w| {
                w.chunks_exact(5)
                    .map(|r| (r[0] == 1).then_some((r[1], r[2], r[3], r[4])))
                    .collect()
            })
            .collect();
        combine(&all, edges)
    })
}

/// The global counts of this rank's first and last cell per level, from
/// every rank's edges (`all`, by rank). A cell cut by rank boundaries is
/// the last cell of the ranks before and the first of those after; a rank
/// inside it has it as first and last cell, counted once.
fn combine(all: &[Vec<Edges>], edges: &[Edges]) -> Vec<(u64, u64)> {
    let count_of = |level: usize, cell: u64| -> u64 {
        all.iter()
            .map(|e| match e[level] {
                Some((f, cf, _, _)) if f == cell => cf,
                Some((_, _, l, cl)) if l == cell => cl,
                _ => 0,
            })
            .sum()
    };
    edges
        .iter()
        .enumerate()
        .map(|(level, e)| match *e {
            Some((f, _, l, _)) => (count_of(level, f), count_of(level, l)),
            None => (0, 0),
        })
        .collect()
}

/// The guess, with `global_edges` turning each level's local edge cells
/// into the global counts of the first and the last cell.
fn guess_with(
    keys: &[u64],
    sim_box: &SimBox,
    n: f64,
    h_max: f64,
    global_edges: impl FnOnce(&[Edges]) -> Vec<(u64, u64)>,
) -> Vec<f64> {
    let levels = KEY_BITS as usize + 1;
    let shift = |level: usize| 3 * (KEY_BITS - level as u32);
    let edges: Vec<Edges> = (0..levels)
        .map(|level| {
            let s = shift(level);
            let (first, last) = (keys.first()? >> s, keys.last()? >> s);
            let cf = keys.partition_point(|&k| k >> s == first) as u64;
            let cl = (keys.len() - keys.partition_point(|&k| k >> s < last)) as u64;
            Some((first, cf, last, cl))
        })
        .collect();
    let totals = global_edges(&edges);
    let target = (0.5 * n).ceil().max(1.0) as u64;
    let mut guess = vec![h_max; keys.len()];
    // Coarse to fine: a finer cell that is still full enough overwrites.
    for level in 0..levels {
        let s = shift(level);
        let cell_volume = sim_box.volume() / 8f64.powi(level as i32);
        let mut start = 0;
        while start < keys.len() {
            let cell = keys[start] >> s;
            let end = start + keys[start..].partition_point(|&k| k >> s == cell);
            let count = if start == 0 {
                totals[level].0
            } else if end == keys.len() {
                totals[level].1
            } else {
                (end - start) as u64
            };
            if count >= target {
                let h = (3.0 * n * cell_volume / (4.0 * PI * count as f64)).cbrt();
                guess[start..end].fill(h.min(h_max));
            }
            start = end;
        }
    }
    guess
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_box_gets_the_uniform_h() {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        // 4096 particles, one per level-4 cell: keys k << (3 · 17). With
        // n = 16 the finest cells holding n/2 = 8 are those of level 3.
        let keys: Vec<u64> = (0..4096u64).map(|k| k << (3 * 17)).collect();
        let g = first_guess(&keys, &b, 16.0, 0.5);
        let want = (3.0 * 16.0 / (4.0 * PI * 4096.0)).cbrt();
        assert!(g.iter().all(|&h| (h / want - 1.0).abs() < 1e-12));
    }

    #[test]
    fn split_key_set_gets_the_whole_sets_guess() {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: false,
        };
        let mut s = 99u64;
        let mut keys: Vec<u64> = (0..3000)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                // Clustered: small keys far more often.
                (s >> 1) >> (s % 20)
            })
            .collect();
        keys.sort_unstable();
        let whole = first_guess(&keys, &b, 50.0, 1.0);
        // Three "ranks": the edge counts of each part, summed by hand as the
        // all-gather does.
        let cuts = [0, 1000, 1700, 3000];
        let parts: Vec<&[u64]> = (0..3).map(|r| &keys[cuts[r]..cuts[r + 1]]).collect();
        let mut all_edges = Vec::new();
        for p in &parts {
            guess_with(p, &b, 50.0, 1.0, |e| {
                all_edges.push(e.to_vec());
                vec![(0, 0); e.len()]
            });
        }
        let mut joined = Vec::new();
        for p in &parts {
            joined.extend(guess_with(p, &b, 50.0, 1.0, |e| combine(&all_edges, e)));
        }
        assert_eq!(whole, joined);
    }
}
