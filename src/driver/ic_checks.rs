//! Checks of an IC file's particles that need every rank's slab: unique
//! IDs, and positions inside a periodic box. Each rank returns the same
//! result (from reductions), so that every rank stops together; the
//! messages count the particles over all ranks and name example IDs.

use crate::comm::Comm;
use crate::eos::Eos;
use crate::particles::{listed, particles_count, Particles, MAX_LISTED};
use crate::space::SimBox;
use crate::Result;
use std::path::Path;

/// The rank that checks `id` for duplicates (a multiplicative hash, so
/// that consecutive IDs spread over the ranks).
fn owner(id: u64, ranks: usize) -> usize {
    ((id.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) % ranks as u64) as usize
}

/// The smallest (at most [`MAX_LISTED`]) of every rank's `local` values,
/// sorted.
fn smallest(comm: &Comm, mut local: Vec<u64>) -> Vec<u64> {
    local.sort_unstable();
    local.truncate(MAX_LISTED);
    let mut all: Vec<u64> = comm.all_gather_u64(&local).concat();
    all.sort_unstable();
    all.truncate(MAX_LISTED);
    all
}

/// Refuses IDs that occur more than once in the file, also in different
/// ranks' slabs: each ID goes to the rank its hash names, which finds the
/// repeats among those it holds.
pub fn check_unique_ids(comm: &Comm, ids: &[u64], file: &Path) -> Result<()> {
    let ranks = comm.size();
    let mut held = if ranks == 1 {
        ids.to_vec()
    } else {
        let mut send = vec![Vec::new(); ranks];
        for &id in ids {
            send[owner(id, ranks)].push(id);
        }
        comm.all_to_all_u64(&send).concat()
    };
    held.sort_unstable();
    let mut repeated: Vec<u64> = held
        .windows(2)
        .filter(|w| w[0] == w[1])
        .map(|w| w[0])
        .collect();
    repeated.dedup();
    let n = comm.sum_u64(repeated.len() as u64);
    if n == 0 {
        return Ok(());
    }
    let examples = smallest(comm, repeated);
    let (count, verb) = match n {
        1 => ("1 ID".to_string(), "appears"),
        n => (format!("{n} IDs"), "appear"),
    };
    Err(format!(
        "{}: {count} {verb} more than once in /PartType0/ParticleIDs: {}; every particle \
         needs its own ID",
        file.display(),
        listed(&examples)
    )
    .into())
}

/// Periodic boxes: refuses particles outside `[0, L]` in some coordinate
/// (x = L is the same point as 0) unless `wrap`; then, or for the ones on
/// the upper faces, wraps them into `[0, L)`.
pub fn check_inside_box(
    comm: &Comm,
    parts: &mut Particles,
    sim_box: &SimBox,
    wrap: bool,
    file: &Path,
) -> Result<()> {
    let size = sim_box.size;
    let outside = |x: &[f64; 3]| (0..3).any(|d| !(x[d] >= 0.0 && x[d] <= size[d]));
    let out: Vec<usize> = (0..parts.len())
        .filter(|&i| outside(&parts.pos[i]))
        .collect();
    let n = comm.sum_u64(out.len() as u64);
    if n > 0 && !wrap {
        let ids: Vec<u64> = out.iter().map(|&i| parts.id[i]).collect();
        let examples = smallest(comm, ids);
        // The position of the first example, from the rank that holds it.
        let first = examples[0];
        let mine = out.iter().find(|&&i| parts.id[i] == first);
        let at: Vec<f64> = (0..3)
            .map(|d| comm.max_f64(mine.map_or(f64::NEG_INFINITY, |&i| parts.pos[i][d])))
            .collect();
        return Err(format!(
            "{}: {} outside the periodic box [0, {}] × [0, {}] × [0, {}] (e.g. ID {first} at \
             ({}, {}, {}); IDs {}): move them into the box, or set initial_conditions.wrap = \
             true to wrap them in",
            file.display(),
            particles_count(n as usize),
            size[0],
            size[1],
            size[2],
            at[0],
            at[1],
            at[2],
            listed(&examples)
        )
        .into());
    }
    for x in parts.pos.iter_mut() {
        for d in 0..3 {
            x[d] = crate::math::wrap_into_box(x[d], size[d]);
        }
    }
    Ok(())
}

/// Refuses negative internal energies with an equation of state that
/// reads u (the ideal gas, P = (γ − 1) ρ u), counted over every rank.
pub fn check_internal_energy(
    comm: &Comm,
    parts: &Particles,
    eos: &Eos,
    source: &str,
) -> Result<()> {
    if !eos.has_energy_equation() {
        return Ok(());
    }
    let bad: Vec<u64> = (0..parts.len())
        .filter(|&i| parts.u[i] < 0.0)
        .map(|i| parts.id[i])
        .collect();
    let n = comm.sum_u64(bad.len() as u64);
    if n == 0 {
        return Ok(());
    }
    let examples = smallest(comm, bad);
    Err(format!(
        "{source}: {} with a negative InternalEnergy, IDs: {}; an ideal gas needs u ≥ 0 \
         (P = (γ − 1) ρ u)",
        particles_count(n as usize),
        listed(&examples)
    )
    .into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owners_spread_consecutive_ids() {
        let mut counts = [0usize; 4];
        for id in 1..=4000u64 {
            counts[owner(id, 4)] += 1;
        }
        // Each rank holds about a quarter (binomial σ ≈ 27).
        assert!(
            counts.iter().all(|&c| (850..1150).contains(&c)),
            "{counts:?}"
        );
    }
}
