//! The split of the key range over ranks: rank r owns the keys in
//! [`bounds[r]`, `bounds[r+1]`), one contiguous range each, chosen so that
//! every rank holds the same share of the weight (the particles' measured
//! work of the last step, or their count at the start).
//!
//! The cuts are found by bisection on the key value, all cuts at once: one
//! all-reduce of P − 1 integer weights per bit, 63 in all. The result depends
//! only on the global set of (key, weight), never on where the particles
//! are, so every rank count and every history of migrations gives the same
//! ranges for the same particles.

use crate::comm::Comm;

/// Contiguous key ranges, one per rank.
#[derive(Debug, Clone, PartialEq)]
pub struct KeySplit {
    /// P + 1 boundaries: 0, the P − 1 cuts, `u64::MAX`.
    pub bounds: Vec<u64>,
}

impl KeySplit {
    /// One range holding every key (one rank).
    pub fn whole(ranks: usize) -> KeySplit {
        let mut bounds = vec![u64::MAX; ranks + 1];
        bounds[0] = 0;
        KeySplit { bounds }
    }

    /// The rank that owns `key`.
    #[inline]
    pub fn owner(&self, key: u64) -> usize {
        let n = self.bounds.len() - 1;
        (self.bounds[1..n].partition_point(|&b| b <= key)).min(n - 1)
    }
}

/// Weight of the particles with key below `cut`, from sorted keys and the
/// inclusive prefix sums of their weights.
fn weight_below(keys: &[u64], prefix: &[u64], cut: u64) -> u64 {
    let k = keys.partition_point(|&x| x < cut);
    if k == 0 {
        0
    } else {
        prefix[k - 1]
    }
}

/// Cuts the key range so that each rank's weight is as close to the mean as
/// particle granularity allows: cut r is the smallest key below which lies
/// at least r/P of the total weight. `keys` are this rank's, sorted;
/// `weights` align with them.
pub fn balanced_split(comm: &Comm, keys: &[u64], weights: &[u64]) -> KeySplit {
    let p = comm.size();
    if p == 1 {
        return KeySplit::whole(1);
    }
    let mut prefix = Vec::with_capacity(weights.len());
    let mut acc = 0u64;
    for &w in weights {
        acc += w;
        prefix.push(acc);
    }
    let total = comm.sum_u64(acc) as u128;
    let targets: Vec<u64> = (1..p)
        .map(|r| (total * r as u128).div_ceil(p as u128) as u64)
        .collect();
    // Invariant: weight_below(lo) < target ≤ weight_below(hi).
    let mut lo = vec![0u64; p - 1];
    let mut hi = vec![1u64 << 63; p - 1];
    while lo.iter().zip(&hi).any(|(l, h)| h - l > 1) {
        let mid: Vec<u64> = lo.iter().zip(&hi).map(|(l, h)| l + (h - l) / 2).collect();
        let local: Vec<u64> = mid
            .iter()
            .map(|&m| weight_below(keys, &prefix, m))
            .collect();
        let below = comm.sum_u64s(&local);
        for r in 0..p - 1 {
            if hi[r] - lo[r] > 1 {
                if below[r] >= targets[r] {
                    hi[r] = mid[r];
                } else {
                    lo[r] = mid[r];
                }
            }
        }
    }
    let mut bounds = Vec::with_capacity(p + 1);
    bounds.push(0);
    bounds.extend_from_slice(&hi);
    bounds.push(u64::MAX);
    // Cuts are monotone in the target; guard against equal targets.
    for r in 1..p {
        bounds[r] = bounds[r].max(bounds[r - 1]);
    }
    KeySplit { bounds }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owner_follows_the_bounds() {
        let s = KeySplit {
            bounds: vec![0, 10, 10, 20, u64::MAX],
        };
        assert_eq!(s.owner(0), 0);
        assert_eq!(s.owner(9), 0);
        assert_eq!(s.owner(10), 2);
        assert_eq!(s.owner(19), 2);
        assert_eq!(s.owner(20), 3);
        assert_eq!(s.owner(u64::MAX - 1), 3);
        assert_eq!(KeySplit::whole(1).owner(12345), 0);
    }

    #[test]
    fn weight_below_counts_strictly_smaller_keys() {
        let keys = [1, 3, 3, 7];
        let prefix = [2, 3, 7, 8];
        assert_eq!(weight_below(&keys, &prefix, 0), 0);
        assert_eq!(weight_below(&keys, &prefix, 2), 2);
        assert_eq!(weight_below(&keys, &prefix, 3), 2);
        assert_eq!(weight_below(&keys, &prefix, 4), 7);
        assert_eq!(weight_below(&keys, &prefix, 8), 8);
    }
}
