//! The Newtonian pairs of the group walk ([`super::group_walk`]): the
//! particles of the opened leaves, in blocks of [`LANES`], summed at one
//! target as m/r³ and −m/r without branches. A pair inside either
//! softening (or the target itself) weighs zero here and its list position
//! is handed to the softened pass ([`super::near`]).

#[cfg(target_arch = "x86_64")]
use super::lanes::Ymm;
use super::lanes::{Masked, LANES, V4};
use crate::math::Vec3;

/// [`LANES`] consecutive entries of the group walk's particle list (list
/// position k in block k / LANES, lane k mod LANES), each quantity as one
/// lane vector.
#[derive(Clone, Copy, Default)]
pub(super) struct ParticleBlock {
    pub x: [V4; 3],
    pub m: V4,
    pub eps: V4,
    pub index: [usize; LANES],
}

/// One block of the Newtonian pass at x with softening `eps`: the
/// separations x − x_b, the mask of the pairs left to the softened pass
/// (inside either softening, or the target `me` itself), and per lane
/// m/r³ and −m/r (zero where masked).
#[inline(always)]
fn block_terms<W: Masked>(b: &ParticleBlock, x: Vec3, eps: f64, me: usize) -> ([W; 3], W, W, W) {
    let (zero, one) = (W::splat(0.0), W::splat(1.0));
    let bx = [W::load(b.x[0]), W::load(b.x[1]), W::load(b.x[2])];
    let d = [
        W::splat(x[0]) - bx[0],
        W::splat(x[1]) - bx[1],
        W::splat(x[2]) - bx[2],
    ];
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let reach = W::splat(eps).max(W::load(b.eps));
    let is_near = r2.lt(reach * reach).or(W::equal(&b.index, me));
    let (w, r2) = (is_near.select(zero, W::load(b.m)), is_near.select(one, r2));
    let inv = one / r2.sqrt();
    (d, is_near, w * inv * inv * inv, -w * inv)
}

/// The list positions of block `k` whose bits are set, in lane order,
/// appended to `near` without a branch on the bits (a branch there would
/// be mispredicted often, and each miss restarts the divisions in flight):
/// four positions are written from a table of the set lanes, and the
/// length moves by their number.
#[inline(always)]
fn push_near(near: &mut Vec<u32>, k: usize, bits: u32) {
    const _: () = assert!(LANES == 4, "SET_LANES is written for four lanes");
    let bits = (bits & 0b1111) as usize;
    let base = (k * LANES) as u32;
    let len = near.len();
    near.extend_from_slice(&crate::simd::SET_LANES[bits].map(|lane| base + lane));
    near.truncate(len + bits.count_ones() as usize);
}

/// The Newtonian pass over whole particle blocks, lane by lane (list
/// position k in lane k mod [`LANES`]): the lanes of a/G (three) and φ/G,
/// the masked pairs' positions pushed to `near`.
#[inline(always)]
fn newtonian_blocks<W: Masked>(
    blocks: &[ParticleBlock],
    x: Vec3,
    eps: f64,
    me: usize,
    near: &mut Vec<u32>,
) -> [V4; 4] {
    let zero = W::splat(0.0);
    let (mut acc, mut phi) = ([zero; 3], zero);
    for (k, b) in blocks.iter().enumerate() {
        let (d, is_near, mg, p) = block_terms::<W>(b, x, eps, me);
        for c in 0..3 {
            acc[c] = acc[c] - mg * d[c];
        }
        phi = phi + p;
        push_near(near, k, is_near.bits());
    }
    [acc[0].store(), acc[1].store(), acc[2].store(), phi.store()]
}

/// [`newtonian_blocks`] in AVX2 vectors.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn newtonian_blocks_avx2(
    blocks: &[ParticleBlock],
    x: Vec3,
    eps: f64,
    me: usize,
    near: &mut Vec<u32>,
) -> [V4; 4] {
    newtonian_blocks::<Ymm>(blocks, x, eps, me, near)
}

/// [`newtonian_blocks`] in AVX2 vectors when the CPU has them, else in
/// [`V4`] (the same bits in either).
#[inline(always)]
fn newtonian_best(
    blocks: &[ParticleBlock],
    x: Vec3,
    eps: f64,
    me: usize,
    near: &mut Vec<u32>,
) -> [V4; 4] {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::use_avx2() {
        // SAFETY: `use_avx2` is true only when the CPU has AVX2.
        return unsafe { newtonian_blocks_avx2(blocks, x, eps, me, near) };
    }
    newtonian_blocks::<V4>(blocks, x, eps, me, near)
}

/// The Newtonian pass over the first `n` entries of the particle list
/// `blocks` at x with softening `eps`, as lanes of a/G (three) and φ/G to
/// be summed by the caller: list position k sits in lane k mod [`LANES`],
/// except the last partial block, whose entries all go to lane 0 in
/// order. The pairs inside either softening, and the target `me` itself,
/// weigh zero, and their list positions go to `near` (in list order).
#[inline(always)]
pub(super) fn newtonian_lanes(
    blocks: &[ParticleBlock],
    n: usize,
    x: Vec3,
    eps: f64,
    me: usize,
    near: &mut Vec<u32>,
) -> [V4; 4] {
    near.clear();
    let full = n / LANES;
    let [a0, a1, a2, mut phi] = newtonian_best(&blocks[..full], x, eps, me, near);
    let mut acc = [a0, a1, a2];
    // The last, partial block sums into lane 0 in list order; its unused
    // lanes are left out.
    if let Some(b) = blocks.get(full) {
        let used = n % LANES;
        let (d, is_near, mg, p) = block_terms::<V4>(b, x, eps, me);
        for l in 0..used {
            for c in 0..3 {
                acc[c].0[0] -= mg.0[l] * d[c].0[l];
            }
            phi.0[0] += p.0[l];
        }
        push_near(near, full, Masked::bits(is_near) & ((1 << used) - 1));
    }
    [acc[0], acc[1], acc[2], phi]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::Rng;

    /// A particle list of `n` entries near the origin, with softenings that
    /// put about a third of the pairs at x = 0 inside one, the target `me`
    /// at entry 2 and another particle coincident with it at entry 5.
    fn list(n: usize, me: usize, rng: &mut Rng) -> Vec<ParticleBlock> {
        let mut blocks = vec![ParticleBlock::default(); n.div_ceil(LANES)];
        for k in 0..n {
            let (b, l) = (&mut blocks[k / LANES], k % LANES);
            let x: Vec3 = std::array::from_fn(|_| rng.uniform() - 0.5);
            let x = if k == 2 || k == 5 { [0.0; 3] } else { x };
            for d in 0..3 {
                b.x[d].0[l] = x[d];
            }
            b.m.0[l] = 1.0 + rng.uniform();
            b.eps.0[l] = 0.3 * rng.uniform();
            b.index[l] = if k == 2 { me } else { 1000 + k };
        }
        blocks
    }

    /// The lanes are the pair sums m/r³ (x − x_b) and −m/r taken in list
    /// order, lane k mod 4 (the last partial block in lane 0), bit for bit;
    /// the pairs inside either softening and the target itself are left to
    /// `near`, in list order; and the AVX2 blocks have the plain ones' bits.
    #[test]
    fn lanes_are_the_pair_sums_in_list_order() {
        let mut rng = Rng::new(23);
        let (x, eps, me): (Vec3, f64, usize) = ([0.0; 3], 0.2, 7);
        for n in [1usize, 3, 4, 5, 6, 8, 37, 203] {
            let blocks = list(n, me, &mut rng);
            let mut want = [V4::default(); 4];
            let mut want_near = Vec::new();
            for k in 0..n {
                let (b, l) = (&blocks[k / LANES], k % LANES);
                let d: Vec3 = std::array::from_fn(|c| x[c] - b.x[c].0[l]);
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let reach = eps.max(b.eps.0[l]);
                if r2 < reach * reach || b.index[l] == me {
                    want_near.push(k as u32);
                    continue;
                }
                let lane = if k < n - n % LANES { l } else { 0 };
                let (m, inv) = (b.m.0[l], 1.0 / r2.sqrt());
                for c in 0..3 {
                    want[c].0[lane] -= m * inv * inv * inv * d[c];
                }
                want[3].0[lane] += -m * inv;
            }
            assert!(n < 6 || (!want_near.is_empty() && want_near.len() < n));
            let mut near = vec![99];
            assert_eq!(
                newtonian_lanes(&blocks, n, x, eps, me, &mut near),
                want,
                "{n}"
            );
            assert_eq!(near, want_near, "{n} entries");
            let full = &blocks[..n / LANES];
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let plain = newtonian_blocks::<V4>(full, x, eps, me, &mut a);
            assert_eq!(newtonian_best(full, x, eps, me, &mut b), plain);
            assert_eq!(a, b);
        }
    }

    /// Every 4-bit mask appends its set lanes of the block, in order, and
    /// nothing else.
    #[test]
    fn push_near_appends_the_set_lanes() {
        for bits in 0..16u32 {
            let mut near = vec![1, 2];
            push_near(&mut near, 3, bits);
            let want: Vec<u32> = [1, 2]
                .into_iter()
                .chain((0..4).filter(|l| bits & (1 << l) != 0).map(|l| 12 + l))
                .collect();
            assert_eq!(near, want, "bits {bits:04b}");
        }
    }
}
