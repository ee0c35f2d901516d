//! Checks of particle data that would otherwise surface as NaNs, hangs or
//! meaningless results. Each error names the offending particles by ID.

use super::Particles;
use crate::math::Vec3;
use std::collections::HashSet;

/// Lists at most this many IDs in an error message.
const MAX_LISTED: usize = 8;

fn listed(ids: &[u64]) -> String {
    let mut s: Vec<String> = ids.iter().take(MAX_LISTED).map(|i| i.to_string()).collect();
    if ids.len() > MAX_LISTED {
        s.push(format!("… ({} in all)", ids.len()));
    }
    s.join(", ")
}

/// Finite coordinates, velocities and internal energies, positive finite
/// masses, unique IDs.
pub fn check_fields(p: &Particles) -> Result<(), String> {
    let bad: Vec<u64> = (0..p.len())
        .filter(|&i| p.pos[i].iter().any(|x| !x.is_finite()))
        .map(|i| p.id[i])
        .collect();
    if !bad.is_empty() {
        return Err(format!(
            "particles with non-finite (NaN or infinite) coordinates, IDs: {}",
            listed(&bad)
        ));
    }
    let bad: Vec<u64> = (0..p.len())
        .filter(|&i| p.vel[i].iter().any(|x| !x.is_finite()) || !p.u[i].is_finite())
        .map(|i| p.id[i])
        .collect();
    if !bad.is_empty() {
        return Err(format!(
            "particles with non-finite velocities or internal energies, IDs: {}",
            listed(&bad)
        ));
    }
    let bad: Vec<u64> = (0..p.len())
        .filter(|&i| !(p.mass[i].is_finite() && p.mass[i] > 0.0))
        .map(|i| p.id[i])
        .collect();
    if !bad.is_empty() {
        return Err(format!(
            "particles with zero, negative or non-finite mass, IDs: {} \
             (every mass must be a positive finite number)",
            listed(&bad)
        ));
    }
    let mut seen = HashSet::with_capacity(p.len());
    let dup: Vec<u64> = p.id.iter().copied().filter(|&i| !seen.insert(i)).collect();
    if !dup.is_empty() {
        return Err(format!("duplicate particle IDs: {}", listed(&dup)));
    }
    Ok(())
}

/// Refuses particles that share one position exactly. Such particles have
/// identical kernel sums, would feel no force between them and never
/// separate, which always means broken initial conditions. `keys` are the
/// particles' curve keys in the current (sorted by key) order, so
/// coincident particles are neighbours in that order.
pub fn check_coincident(pos: &[Vec3], ids: &[u64], keys: &[u64]) -> Result<(), String> {
    let mut pairs = Vec::new();
    let mut start = 0;
    while start < keys.len() {
        let mut end = start + 1;
        while end < keys.len() && keys[end] == keys[start] {
            end += 1;
        }
        for a in start..end {
            for b in a + 1..end {
                if pos[a] == pos[b] {
                    pairs.push(format!("{} and {}", ids[a], ids[b]));
                }
            }
        }
        start = end;
    }
    if pairs.is_empty() {
        return Ok(());
    }
    let n = pairs.len();
    pairs.truncate(MAX_LISTED);
    Err(format!(
        "{n} pair(s) of particles at exactly the same position (IDs {}{}); \
         coincident particles never separate in SPH: move or merge them",
        pairs.join("; "),
        if n > MAX_LISTED { "; …" } else { "" }
    ))
}
