//! Periodic images chosen once per group of particles instead of once per
//! pair.
//!
//! A pair loop over a group's candidates takes the minimum image of every
//! member–candidate difference ([`crate::math::min_image`]: two compares,
//! two selections and two adds per axis). When the group is small
//! against the box, every member sees a candidate it pairs with in the
//! same image: the one nearest the group's centre. Then that image's
//! shift s ∈ {−L, 0, L} along each axis, found once per candidate, gives
//! the separation of any member a as (x_a − x_b − s) + 0, the minimum
//! image's own arithmetic with its selection made in advance, and so the
//! same bits ([`Shifted`]).
//!
//! Why one image serves the whole group: let a member sit within `half`
//! of the centre c along an axis and pair with b, so that its minimum
//! image difference x_a − x_b − kL is shorter than `reach` (the largest
//! support of any pair). Then |c − x_b − kL| < half + reach, and when
//! that is below L/2, kL is the image nearest c. A candidate that is not a
//! pair of a member may get an image other than that member's minimum one;
//! it is then at least L/2 > reach away along that axis and stays not a
//! pair.

use super::boundary::Boundary;
use crate::math::Vec3;
use std::ops::Range;

/// Relative margin kept below L/2 for rounding (the differences are
/// within a few ulp of L; this is 1e6 of them).
const MARGIN: f64 = 1e-10;

/// How a pair loop over the candidates of a group turns a coordinate
/// difference into a separation: per pair by a [`Boundary`], or by the
/// images chosen for the group ([`Shifted`]).
pub trait Separation: Copy {
    /// The same separation for the candidates `run` only, renumbered
    /// from 0 (a view's slices cut to the run, so that loops over it need
    /// no bounds checks).
    fn slice(self, run: Range<usize>) -> Self;

    /// The separation along axis `d` of x_a − x_b (`dx`) for candidate `j`.
    fn a_minus_b(&self, dx: f64, j: usize, d: usize) -> f64;

    /// The separation along axis `d` of x_b − x_a (`dx`) for candidate `j`:
    /// the negative of [`Separation::a_minus_b`]'s, bit for bit.
    fn b_minus_a(&self, dx: f64, j: usize, d: usize) -> f64;
}

impl<B: Boundary> Separation for B {
    #[inline(always)]
    fn slice(self, _run: Range<usize>) -> Self {
        self
    }

    #[inline(always)]
    fn a_minus_b(&self, dx: f64, _j: usize, d: usize) -> f64 {
        self.separation(dx, d)
    }

    #[inline(always)]
    fn b_minus_a(&self, dx: f64, _j: usize, d: usize) -> f64 {
        self.separation(dx, d)
    }
}

/// The image shift of each candidate of a group along each axis.
#[derive(Debug, Default, Clone)]
pub struct Images {
    shift: [Vec<f64>; 3],
}

impl Images {
    /// Finds the shift of every candidate (at `x`, per axis, in index
    /// order) in the periodic box of edges `size`, for pair loops whose
    /// every pair (a, b) has |c − x_b − kL| < `bound` along each axis,
    /// kL being the pair's minimum image and c = `centre`: for a group,
    /// its half-width plus the largest support of a pair. False, and no
    /// shifts, when a bound is not below half an edge: the loops then
    /// keep the per-pair minimum image.
    pub fn fill(&mut self, size: Vec3, centre: Vec3, bound: Vec3, x: [&[f64]; 3]) -> bool {
        let fits = (0..3).all(|d| bound[d] < 0.5 * size[d] * (1.0 - MARGIN));
        if !fits {
            return false;
        }
        for d in 0..3 {
            let (l, c, s) = (size[d], centre[d], &mut self.shift[d]);
            let half = 0.5 * l;
            s.clear();
            // The shift the minimum image of c − x_b would subtract: L,
            // −L or 0, by selections (the loop vectorises).
            s.extend(x[d].iter().map(|&xb| {
                let dc = c - xb;
                let up = if dc > half { l } else { 0.0 };
                let down = if dc < -half { l } else { 0.0 };
                up - down
            }));
        }
        true
    }

    /// The shifts of the last [`Images::fill`] that returned true.
    pub fn shifted(&self) -> Shifted<'_> {
        let [x, y, z] = &self.shift;
        Shifted { shift: [x, y, z] }
    }
}

/// The images of a group's candidates, as a [`Separation`].
#[derive(Debug, Clone, Copy)]
pub struct Shifted<'a> {
    shift: [&'a [f64]; 3],
}

impl Separation for Shifted<'_> {
    #[inline(always)]
    fn slice(self, run: Range<usize>) -> Self {
        let [x, y, z] = self.shift;
        Shifted {
            shift: [&x[run.clone()], &y[run.clone()], &z[run]],
        }
    }

    /// (x_a − x_b − s) + 0: for s = L the minimum image's (dx − L) + 0,
    /// for s = −L its (dx − 0) + L, for s = 0 its (dx − 0) + 0, all the
    /// same bits (the + 0 turns a −0 into +0 as the minimum image does).
    #[inline(always)]
    fn a_minus_b(&self, dx: f64, j: usize, d: usize) -> f64 {
        (dx - self.shift[d][j]) + 0.0
    }

    /// (x_b − x_a + s) + 0: the minimum image of the opposite difference
    /// (its shift is −s).
    #[inline(always)]
    fn b_minus_a(&self, dx: f64, j: usize, d: usize) -> f64 {
        (dx + self.shift[d][j]) + 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::min_image;
    use crate::space::Periodic;

    /// SplitMix64 (Steele, Lea & Flood 2014): `space` may not use
    /// `problems` (tests/layout.rs).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Every member–candidate pair closer than `reach` in the minimum
    /// image gets the minimum image's bits, in both directions; every
    /// other pair stays at least `reach` away; and groups too wide are
    /// refused. Members and candidates sit near the faces, on lattice
    /// planes (equal coordinates, zero differences) and at 0.
    #[test]
    fn shifts_give_the_minimum_image_bits_for_every_pair() {
        let size = [2.0, 0.5, 0.5];
        let per = Periodic { size };
        let mut state = 3u64;
        let mut images = Images::default();
        let (mut pairs, mut wrapped, mut refused) = (0, 0, 0);
        for trial in 0..400 {
            let reach = 0.02 + 0.25 * uniform(&mut state);
            let half = [0.05 * uniform(&mut state); 3];
            // A centre anywhere, often near a face.
            let centre: Vec3 = std::array::from_fn(|d| match trial % 3 {
                0 => size[d] * uniform(&mut state),
                1 => half[d] * uniform(&mut state),
                _ => size[d] - half[d] * uniform(&mut state),
            });
            let wrap = |x: f64, l: f64| x.rem_euclid(l) % l;
            let lattice = |x: f64| (x * 64.0).round() / 64.0;
            let point = |state: &mut u64, spread: f64| -> Vec3 {
                std::array::from_fn(|d| {
                    let x = centre[d] + spread * (2.0 * uniform(state) - 1.0);
                    let x = if uniform(state) < 0.3 { lattice(x) } else { x };
                    wrap(x, size[d])
                })
            };
            let members: Vec<Vec3> = (0..8)
                .map(|_| {
                    std::array::from_fn(|d| {
                        let x = centre[d] + half[d] * (2.0 * uniform(&mut state) - 1.0);
                        wrap(x, size[d])
                    })
                })
                .collect();
            let mut cands: Vec<Vec3> = (0..60).map(|_| point(&mut state, 0.3)).collect();
            cands.push(members[0]);
            cands.push([0.0; 3]);
            let x: [Vec<f64>; 3] = std::array::from_fn(|d| cands.iter().map(|c| c[d]).collect());
            let bound = std::array::from_fn(|d| half[d] + reach);
            if !images.fill(size, centre, bound, [&x[0], &x[1], &x[2]]) {
                assert!((0..3).any(|d| bound[d] >= 0.5 * size[d] * (1.0 - MARGIN)));
                refused += 1;
                continue;
            }
            let s = images.shifted().slice(0..cands.len());
            for xa in &members {
                // Members may have been wrapped: keep the group's own
                // half-widths about the centre (the group box is the raw
                // coordinates').
                if (0..3).any(|d| (xa[d] - centre[d]).abs() > half[d]) {
                    continue;
                }
                for (j, xb) in cands.iter().enumerate() {
                    let exact: [f64; 3] =
                        std::array::from_fn(|d| min_image(xa[d] - xb[d], size[d]));
                    let r2 = exact.iter().map(|v| v * v).sum::<f64>();
                    let mine: [f64; 3] = std::array::from_fn(|d| s.a_minus_b(xa[d] - xb[d], j, d));
                    let back: [f64; 3] = std::array::from_fn(|d| s.b_minus_a(xb[d] - xa[d], j, d));
                    let r2_mine = mine.iter().map(|v| v * v).sum::<f64>();
                    if r2 < reach * reach {
                        pairs += 1;
                        wrapped +=
                            (exact != [xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]]) as usize;
                        for d in 0..3 {
                            assert_eq!(mine[d].to_bits(), exact[d].to_bits());
                            let other = per.separation(xb[d] - xa[d], d);
                            assert_eq!(back[d].to_bits(), other.to_bits());
                        }
                    } else {
                        assert!(r2_mine >= reach * reach);
                    }
                }
            }
        }
        // Measured: 8218 pairs, 3957 of them across a face, 64 of 400
        // groups refused.
        assert!(
            pairs > 4000 && wrapped > 1500 && refused > 20,
            "{pairs} {wrapped} {refused}"
        );
    }
}
