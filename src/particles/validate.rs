//! Checks of particle data that would otherwise surface as NaNs, hangs or
//! meaningless results. Each error names the offending particles by ID.

use super::Particles;
use crate::error::{Error, Result};
use crate::math::Vec3;

pub use crate::error::{listed, MAX_LISTED};

/// "1 particle" or "N particles".
pub fn particles_count(n: usize) -> String {
    match n {
        1 => "1 particle".into(),
        n => format!("{n} particles"),
    }
}

/// Finite coordinates, velocities and internal energies, positive finite
/// masses, and smoothing lengths (first guesses of H) that are finite and
/// ≥ 0 (0: no guess). Each error ([`Error::Particles`]) counts the
/// particles and lists their IDs.
pub fn check_fields(p: &Particles) -> Result<()> {
    let checks: [(&str, &dyn Fn(usize) -> bool); 5] = [
        ("non-finite (NaN or infinite) coordinates", &|i| {
            p.pos[i].iter().all(|x| x.is_finite())
        }),
        ("non-finite velocities", &|i| {
            p.vel[i].iter().all(|x| x.is_finite())
        }),
        ("non-finite internal energies", &|i| p.u[i].is_finite()),
        (
            "zero, negative or non-finite mass (every mass must be a positive finite number)",
            &|i| p.mass[i].is_finite() && p.mass[i] > 0.0,
        ),
        (
            "a negative or non-finite SmoothingLength (a first guess of H must be a finite \
             length ≥ 0; 0 means no guess)",
            &|i| p.h[i].is_finite() && p.h[i] >= 0.0,
        ),
    ];
    for (what, ok) in checks {
        let bad: Vec<u64> = (0..p.len()).filter(|&i| !ok(i)).map(|i| p.id[i]).collect();
        if !bad.is_empty() {
            return Err(Error::Particles {
                ids: bad,
                what: what.to_string(),
            });
        }
    }
    Ok(())
}

/// Refuses particles that share one position exactly. Such particles have
/// identical kernel sums, would feel no force between them and never
/// separate, which always means broken initial conditions. `keys` are the
/// particles' curve keys in the current (sorted by key) order, so
/// coincident particles are neighbours in that order. The error
/// ([`Error::Particles`]) names the pairs and lists the particles' IDs.
pub fn check_coincident(pos: &[Vec3], ids: &[u64], keys: &[u64]) -> Result<()> {
    let mut pairs = Vec::new();
    let mut at_fault = Vec::new();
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
                    at_fault.extend([ids[a], ids[b]]);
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
    at_fault.sort_unstable();
    at_fault.dedup();
    Err(Error::Particles {
        ids: at_fault,
        what: format!(
            "exactly the same position as another, in {n} pair(s) (IDs {}{}); coincident \
             particles never separate in SPH: move or merge them",
            pairs.join("; "),
            if n > MAX_LISTED { "; …" } else { "" }
        ),
    })
}
