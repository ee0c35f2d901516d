//! The time line of hierarchical (block) time steps.
//!
//! A block of length Δ (the largest step) is cut into [`TICKS`] ticks; a
//! particle in bin k takes steps of Δ / 2^k, that is [`ticks`]`(k)` ticks,
//! which begin and end on multiples of that many ticks (Hernquist & Katz
//! 1989; Springel 2005, GADGET-2, §5). Integer ticks keep every step's
//! begin and end exact, so particles of different bins meet at the same
//! times bit for bit. Every particle ends its step at the end of the block:
//! the block is where steps are chosen afresh and where snapshots are
//! written.

/// Time bins: 0 (the block) to `BINS − 1` (the block over 2^(BINS−1)).
pub const BINS: usize = 24;

/// Ticks per block: one tick is the finest bin's step.
pub const TICKS: u64 = 1 << (BINS - 1);

/// The length of a step of bin `bin`, in ticks.
pub fn ticks(bin: u8) -> u64 {
    TICKS >> bin
}

/// The coarsest bin whose step, `block` / 2^k, is at most `dt`; the
/// finest bin when even that is too long (the caller shortens the block so
/// that it is not).
pub fn bin_for(block: f64, dt: f64) -> u8 {
    let mut k = 0u8;
    // Rounding slack: a step equal to the wanted one up to 1e-12 fits.
    while (k as usize) < BINS - 1 && block / (1u64 << k) as f64 > dt * (1.0 + 1e-12) {
        k += 1;
    }
    k
}

/// The bin of a particle whose step ends at `tick` and which wants bin
/// `wanted`: a finer bin is always allowed, a coarser one only where
/// `tick` is a multiple of its step (so that the step ends on the block's
/// grid); otherwise the coarsest bin, not coarser than wanted, that is.
pub fn allowed_bin(tick: u64, wanted: u8) -> u8 {
    let mut k = wanted;
    while !tick.is_multiple_of(ticks(k)) {
        k += 1;
    }
    k
}

/// Where a particle woken at `tick` into bin `bin` ends its shortened
/// step: the next multiple of the new step after `tick` (Saitoh & Makino
/// 2009, §2.3: "at once", on the grid of the new bin).
pub fn woken_end(tick: u64, bin: u8) -> u64 {
    let t = ticks(bin);
    (tick / t + 1) * t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_halve_the_step() {
        assert_eq!(ticks(0), TICKS);
        assert_eq!(ticks((BINS - 1) as u8), 1);
        assert_eq!(bin_for(1.0, 2.0), 0);
        assert_eq!(bin_for(1.0, 1.0), 0);
        assert_eq!(bin_for(1.0, 0.5), 1);
        assert_eq!(bin_for(1.0, 0.49), 2);
        assert_eq!(bin_for(1.0, 1e-300), (BINS - 1) as u8);
    }

    #[test]
    fn coarser_bins_wait_for_their_grid() {
        // At tick 3·ticks(5) a particle may not go up to bin 4 or 3.
        let t = 3 * ticks(5);
        assert_eq!(allowed_bin(t, 3), 5);
        assert_eq!(allowed_bin(t, 6), 6);
        assert_eq!(allowed_bin(4 * ticks(5), 3), 3);
        assert_eq!(allowed_bin(0, 0), 0);
        assert_eq!(allowed_bin(TICKS / 2, 0), 1);
    }

    #[test]
    fn a_woken_step_ends_on_the_next_grid_point() {
        assert_eq!(woken_end(0, 2), ticks(2));
        assert_eq!(woken_end(ticks(2), 2), 2 * ticks(2));
        assert_eq!(woken_end(ticks(2) + 1, 2), 2 * ticks(2));
        assert!(woken_end(TICKS - 1, 1) <= TICKS);
    }
}
