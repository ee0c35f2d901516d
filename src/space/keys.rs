//! Space-filling-curve keys: the 3D Hilbert curve at 21 bits per dimension,
//! in a u64.
//!
//! The key of a position is its cell on the finest grid (2²¹ cells per
//! edge) along the Hilbert curve, computed with Skilling's transpose
//! algorithm (J. Skilling 2004, "Programming the Hilbert curve", AIP Conf.
//! Proc. 707, 381): the cell coordinates are turned into the "transposed"
//! Hilbert index, whose bits interleaved give the key.
//!
//! Two properties are used throughout:
//! * the key's leading 3L bits name the level-L octree cell that holds the
//!   position, so sorted keys are an octree in depth-first order (groups,
//!   the first guess of H, the coincidence check);
//! * consecutive cells along the curve share a face, so a contiguous key
//!   range is a compact domain (Morton order jumps across the box at every
//!   level, which makes the halos of a rank's range far larger). Each
//!   binary split of a key range is a box too: the curve visits the eight
//!   children of a cell in Gray-code order, so its first four (and first
//!   two) children form a half (a quarter) of the cell.

use super::SimBox;
use crate::math::Vec3;
use rayon::prelude::*;

/// Bits per dimension.
pub const KEY_BITS: u32 = 21;

/// Spreads the low 21 bits of `v` so that bit i moves to bit 3i.
#[inline]
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// The cell of a position on the finest grid; positions on or past the
/// upper edge are clamped into the last cell.
#[inline]
fn cell(p: Vec3, sim_box: &SimBox) -> [u32; 3] {
    let cells = (1u64 << KEY_BITS) as f64;
    let mut c = [0u32; 3];
    for d in 0..3 {
        let t = (p[d] - sim_box.lo[d]) / sim_box.size[d];
        c[d] = (t * cells).clamp(0.0, cells - 1.0) as u32;
    }
    c
}

/// Skilling's AxesToTranspose for 3 dimensions and `KEY_BITS` bits: the
/// coordinates become the transposed Hilbert index, in place. Written
/// without branches: each of the paper's "if the bit is set, invert the
/// low bits of x₀, else exchange them with xᵢ's" becomes a mask, since a
/// branch on a coordinate bit is a coin toss for the predictor (the
/// paper's form is the oracle of `branch_free_transpose_is_skillings`).
#[inline]
fn axes_to_transpose(x: &mut [u32; 3]) {
    let m = 1u32 << (KEY_BITS - 1);
    // Inverse undo of the rotations and reflections, level by level.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            // All ones when bit q of xᵢ is set.
            let set = 0u32.wrapping_sub((x[i] & q != 0) as u32);
            // The exchange's bits where it is clear (none for i = 0).
            let t = (x[0] ^ x[i]) & p & !set;
            x[0] ^= (p & set) | t;
            x[i] ^= t;
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        t ^= (q - 1) & 0u32.wrapping_sub((x[2] & q != 0) as u32);
        q >>= 1;
    }
    for v in x.iter_mut() {
        *v ^= t;
    }
}

/// The Hilbert key of a grid cell.
#[inline]
fn hilbert_of_cell(mut c: [u32; 3]) -> u64 {
    axes_to_transpose(&mut c);
    (spread(c[0] as u64) << 2) | (spread(c[1] as u64) << 1) | spread(c[2] as u64)
}

/// The Hilbert key of a position in a box.
#[inline]
pub fn curve_key(p: Vec3, sim_box: &SimBox) -> u64 {
    hilbert_of_cell(cell(p, sim_box))
}

/// Keys of all positions, and the permutation that sorts particles by
/// (key, ID).
pub fn sort_order(pos: &[Vec3], ids: &[u64], sim_box: &SimBox) -> (Vec<u64>, Vec<usize>) {
    let keys: Vec<u64> = pos.par_iter().map(|&p| curve_key(p, sim_box)).collect();
    sort_by_keys(&keys, ids)
}

/// [`sort_order`] from keys already computed (`keys[i]` the curve key of
/// particle i).
pub fn sort_by_keys(keys: &[u64], ids: &[u64]) -> (Vec<u64>, Vec<usize>) {
    assert_eq!(keys.len(), ids.len(), "sort_by_keys: one key per ID");
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.par_sort_unstable_by_key(|&i| (keys[i], ids[i]));
    let sorted = order.iter().map(|&i| keys[i]).collect();
    (sorted, order)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_interleaves() {
        assert_eq!(spread(1), 1);
        assert_eq!(spread(2), 8);
        assert_eq!(spread(3), 9);
        assert_eq!(spread(0x1f_ffff).count_ones(), 21);
    }

    /// The cells of level L, each the set of finest cells sharing the
    /// leading 3L key bits: visited along the curve, consecutive ones share
    /// a face, and every cell is visited once.
    #[test]
    fn consecutive_cells_share_a_face_and_each_is_visited_once() {
        for level in 1..=4u32 {
            let n = 1u32 << level;
            let shift = KEY_BITS - level;
            let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
            for x in 0..n {
                for y in 0..n {
                    for z in 0..n {
                        // The centre of the coarse cell on the finest grid.
                        let c = [x, y, z].map(|v| (v << shift) + (1 << (shift - 1)));
                        cells.push((hilbert_of_cell(c) >> (3 * shift), [x, y, z]));
                    }
                }
            }
            cells.sort();
            let keys: Vec<u64> = cells.iter().map(|c| c.0).collect();
            assert_eq!(keys, (0..(n as u64).pow(3)).collect::<Vec<_>>());
            for w in cells.windows(2) {
                let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
                assert_eq!(d, 1, "level {level}: {:?} → {:?}", w[0], w[1]);
            }
        }
    }

    /// Skilling's AxesToTranspose as the paper writes it (2004, §3), with
    /// its branches.
    fn skilling_transpose(x: &mut [u32; 3]) {
        let m = 1u32 << (KEY_BITS - 1);
        let mut q = m;
        while q > 1 {
            let p = q - 1;
            for i in 0..3 {
                if x[i] & q != 0 {
                    x[0] ^= p;
                } else {
                    let t = (x[0] ^ x[i]) & p;
                    x[0] ^= t;
                    x[i] ^= t;
                }
            }
            q >>= 1;
        }
        x[1] ^= x[0];
        x[2] ^= x[1];
        let mut t = 0;
        let mut q = m;
        while q > 1 {
            if x[2] & q != 0 {
                t ^= q - 1;
            }
            q >>= 1;
        }
        for v in x.iter_mut() {
            *v ^= t;
        }
    }

    #[test]
    fn branch_free_transpose_is_skillings() {
        // SplitMix64 (Steele, Lea & Flood 2014) for the cells: the
        // problems' generator lives above this module.
        let mut state = 5u64;
        let mut next = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let top = (1u32 << KEY_BITS) - 1;
        let mut cells: Vec<[u32; 3]> = vec![[0; 3], [top; 3], [top, 0, top], [0, top, 0]];
        for _ in 0..200_000 {
            cells.push([0; 3].map(|_: u32| (next() >> 43) as u32 & top));
        }
        for c in cells {
            let (mut a, mut b) = (c, c);
            axes_to_transpose(&mut a);
            skilling_transpose(&mut b);
            assert_eq!(a, b, "cell {c:?}");
        }
    }

    #[test]
    fn corners_and_clamping() {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        assert_eq!(curve_key([0.0; 3], &b), 0);
        // The last cell of the curve is a corner cell next to the origin's.
        let top = curve_key([1.0, 1.0, 1.0], &b);
        assert_eq!(top, curve_key([0.999_999_99; 3], &b));
        assert!(top < 1 << 63);
    }
}
