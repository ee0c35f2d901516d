//! Stream compaction of the pair loops' selections: the slots j of a
//! candidate list whose squared separation lies below a bound, in
//! increasing order.
//!
//! The scalar form stores every slot and advances the cursor by the test
//! (no branch to mispredict), but the cursor's chain through the stores
//! holds it near two cycles per candidate, and the pair loops scan three
//! to five candidates per pair. The AVX2 form tests four candidates at
//! once and writes their kept slots with one store from a table of the 16
//! lane subsets, the cursor advanced by the mask's popcount. Both give
//! the same slots: compaction chooses, it computes nothing.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The set lanes of each 4-bit mask, lowest first (unused entries 0):
/// row m lists the l with bit l of m set.
pub const SET_LANES: [[u32; 4]; 16] = {
    let mut t = [[0u32; 4]; 16];
    let mut m = 0;
    while m < 16 {
        let (mut n, mut l) = (0, 0);
        while l < 4 {
            if m & (1 << l) != 0 {
                t[m][n] = l as u32;
                n += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// What a compaction keeps and writes: the j with `all[j]` below
/// `max(r2a, r2b[j])` (with `EITHER`; else below `r2a`), j ≠ `skip`,
/// written as `base + j`.
#[derive(Clone, Copy)]
struct Test<'a> {
    all: &'a [f64],
    r2b: &'a [f64],
    r2a: f64,
    skip: usize,
    base: u32,
}

impl Test<'_> {
    /// The bound of slot j.
    #[inline(always)]
    fn bound<const EITHER: bool>(&self, j: usize) -> f64 {
        match EITHER {
            true => self.r2a.max(self.r2b[j]),
            false => self.r2a,
        }
    }
}

/// Sets `slot` to the j with `all[j] < r2max`, j ≠ `skip`, in increasing
/// order (`skip` = `usize::MAX` skips nothing). Returns their number.
#[inline]
pub fn slots_below(all: &[f64], r2max: f64, skip: usize, slot: &mut Vec<u32>) -> usize {
    let t = Test {
        all,
        r2b: &[],
        r2a: r2max,
        skip,
        base: 0,
    };
    slot.resize(all.len(), 0);
    let k = append::<false>(t, slot, 0);
    slot.truncate(k);
    k
}

/// Writes `base + j` for the j with `all[j] < r2max` at `slot[k..]`, in
/// increasing order, and returns the new cursor. `slot` must have room
/// for every j: `slot.len() ≥ k + all.len()`.
#[inline]
pub fn append_below(all: &[f64], r2max: f64, base: u32, slot: &mut [u32], k: usize) -> usize {
    let t = Test {
        all,
        r2b: &[],
        r2a: r2max,
        skip: usize::MAX,
        base,
    };
    append::<false>(t, slot, k)
}

/// Sets `slot` to the j with `all[j] < max(r2a, r2b[j])`, j ≠ `skip`, in
/// increasing order: the pairs within either end's support. Returns their
/// number.
#[inline]
pub fn slots_below_either(
    all: &[f64],
    r2b: &[f64],
    r2a: f64,
    skip: usize,
    slot: &mut Vec<u32>,
) -> usize {
    assert_eq!(all.len(), r2b.len());
    let t = Test {
        all,
        r2b,
        r2a,
        skip,
        base: 0,
    };
    slot.resize(all.len(), 0);
    let k = append::<true>(t, slot, 0);
    slot.truncate(k);
    k
}

/// The compaction in the build the CPU allows, into `slot` from cursor
/// `k`.
#[inline(always)]
fn append<const EITHER: bool>(t: Test<'_>, slot: &mut [u32], k: usize) -> usize {
    assert!(slot.len() >= k + t.all.len(), "no room for the slots");
    assert!(!EITHER || t.r2b.len() == t.all.len());
    #[cfg(target_arch = "x86_64")]
    if super::use_avx2() {
        // SAFETY: `use_avx2` is true only when the CPU has AVX2.
        return unsafe { append_avx2::<EITHER>(t, slot, k) };
    }
    tail::<EITHER>(t, slot, 0, k)
}

/// The compaction from slot `from` on, one slot at a time (the cursor
/// stays at most `k₀ + j`: in bounds).
#[inline(always)]
fn tail<const EITHER: bool>(t: Test<'_>, slot: &mut [u32], from: usize, mut k: usize) -> usize {
    for j in from..t.all.len() {
        slot[k] = t.base + j as u32;
        k += ((t.all[j] < t.bound::<EITHER>(j)) & (j != t.skip)) as usize;
    }
    k
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn append_avx2<const EITHER: bool>(t: Test<'_>, slot: &mut [u32], mut k: usize) -> usize {
    let n = t.all.len();
    let blocks = n / 4 * 4;
    let a = _mm256_set1_pd(t.r2a);
    let mut j = 0;
    while j < blocks {
        // SAFETY: j + 4 ≤ n, and `r2b` is as long as `all` with EITHER.
        let r2 = unsafe { _mm256_loadu_pd(t.all.as_ptr().add(j)) };
        let lim = match EITHER {
            true => _mm256_max_pd(a, unsafe { _mm256_loadu_pd(t.r2b.as_ptr().add(j)) }),
            false => a,
        };
        let mut bits = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, lim)) as usize;
        // Clear the skipped slot's lane when it falls in this block.
        let off = t.skip.wrapping_sub(j);
        bits &= !(((off < 4) as usize) << (off & 3));
        let lanes = &SET_LANES[bits];
        let v = _mm_add_epi32(
            // SAFETY: a table row is four u32.
            unsafe { _mm_loadu_si128(lanes.as_ptr() as *const __m128i) },
            _mm_set1_epi32((t.base + j as u32) as i32),
        );
        // The cursor is at most k₀ + j, and slot holds k₀ + n.
        let dst = &mut slot[k..k + 4];
        unsafe { _mm_storeu_si128(dst.as_mut_ptr() as *mut __m128i, v) };
        k += bits.count_ones() as usize;
        j += 4;
    }
    tail::<EITHER>(t, slot, blocks, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slots a plain filter gives.
    fn filtered(all: &[f64], r2b: Option<&[f64]>, r2a: f64, skip: usize) -> Vec<u32> {
        (0..all.len())
            .filter(|&j| j != skip && all[j] < r2b.map_or(r2a, |b| r2a.max(b[j])))
            .map(|j| j as u32)
            .collect()
    }

    #[test]
    fn compaction_keeps_the_slots_below_in_order() {
        // A small deterministic generator: every length from 0 to 70,
        // bounds that keep none, some and all, skips inside and outside.
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 0..70 {
            let all: Vec<f64> = (0..n).map(|_| next()).collect();
            let r2b: Vec<f64> = (0..n).map(|_| next()).collect();
            for r2a in [0.0, 0.3, 0.7, 2.0] {
                for skip in [usize::MAX, 0, n / 2, n.saturating_sub(1), n] {
                    let mut slot = vec![7; 3];
                    slots_below(&all, r2a, skip, &mut slot);
                    assert_eq!(slot, filtered(&all, None, r2a, skip), "n {n} r2a {r2a}");
                    slots_below_either(&all, &r2b, r2a, skip, &mut slot);
                    assert_eq!(slot, filtered(&all, Some(&r2b), r2a, skip), "n {n}");
                    let mut scalar = vec![0; n];
                    let t = Test {
                        all: &all,
                        r2b: &r2b,
                        r2a,
                        skip,
                        base: 0,
                    };
                    let k = tail::<true>(t, &mut scalar, 0, 0);
                    assert_eq!(scalar[..k], slot[..]);
                    // Appended after three entries, offset by a base.
                    let mut at = vec![9; n + 3];
                    let k = append_below(&all, r2a, 100, &mut at, 3);
                    let want: Vec<u32> = filtered(&all, None, r2a, usize::MAX)
                        .iter()
                        .map(|j| j + 100)
                        .collect();
                    assert_eq!((&at[..3], &at[3..k]), (&[9, 9, 9][..], &want[..]));
                }
            }
        }
    }

    #[test]
    fn a_bound_equal_to_the_separation_is_not_below() {
        let all = [1.0, 0.5, 1.0, 0.25, 1.0];
        let mut slot = Vec::new();
        slots_below(&all, 1.0, usize::MAX, &mut slot);
        assert_eq!(slot, [1, 3]);
        slots_below_either(&all, &[0.0, 0.0, 1.5, 0.0, 0.0], 1.0, 1, &mut slot);
        assert_eq!(slot, [2, 3]);
    }
}
