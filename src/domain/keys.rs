//! Morton (Z-order) keys: 21 bits per dimension interleaved into a u64.

use crate::math::Vec3;
use crate::neighbours::SimBox;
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

/// The Morton key of a position in a box; positions on or past the upper
/// edge are clamped into the last cell.
#[inline]
pub fn morton_key(p: Vec3, sim_box: &SimBox) -> u64 {
    let cells = (1u64 << KEY_BITS) as f64;
    let mut c = [0u64; 3];
    for d in 0..3 {
        let t = (p[d] - sim_box.lo[d]) / sim_box.size[d];
        c[d] = (t * cells).clamp(0.0, cells - 1.0) as u64;
    }
    (spread(c[0]) << 2) | (spread(c[1]) << 1) | spread(c[2])
}

/// Keys of all positions, and the permutation that sorts particles by
/// (key, ID).
pub fn sort_order(pos: &[Vec3], ids: &[u64], sim_box: &SimBox) -> (Vec<u64>, Vec<usize>) {
    let keys: Vec<u64> = pos.par_iter().map(|&p| morton_key(p, sim_box)).collect();
    let mut order: Vec<usize> = (0..pos.len()).collect();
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

    #[test]
    fn key_orders_octants() {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        let k0 = morton_key([0.1, 0.1, 0.1], &b);
        let k7 = morton_key([0.9, 0.9, 0.9], &b);
        assert!(k0 < k7);
        assert_eq!(k7 >> 60, 7);
        assert_eq!(morton_key([1.0, 1.0, 1.0], &b), (1u64 << 63) - 1);
    }
}
