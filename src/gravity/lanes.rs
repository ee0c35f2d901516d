//! Four f64 lanes as one value, for the group walk's sums
//! ([`super::group_walk`]): every operation is a plain loop over the lanes,
//! each lane rounded exactly as the scalar expression, so that the
//! compiler emits one vector instruction per operation (AVX2 inside
//! `crate::simd::best`, two SSE2 halves otherwise) and the bits are those
//! of the scalar code lane by lane.

use std::ops::{Add, BitOr, Div, Mul, Neg, Sub};

/// Lanes per value.
pub const LANES: usize = 4;

/// Four f64, one per lane.
#[derive(Clone, Copy, Default, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct V4(pub [f64; LANES]);

/// A lane mask: all ones where true, zero where false.
#[derive(Clone, Copy, Default, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Mask(pub [u64; LANES]);

macro_rules! lanewise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for V4 {
            type Output = V4;
            #[inline(always)]
            fn $f(self, o: V4) -> V4 {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                V4(r)
            }
        }
    };
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for V4 {
    type Output = V4;
    #[inline(always)]
    fn neg(self) -> V4 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = -self.0[l];
        }
        V4(r)
    }
}

impl BitOr for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitor(self, o: Mask) -> Mask {
        let mut r = [0; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] | o.0[l];
        }
        Mask(r)
    }
}

impl V4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> V4 {
        V4([v; LANES])
    }

    /// √ lane by lane.
    #[inline(always)]
    pub fn sqrt(self) -> V4 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = self.0[l].sqrt();
        }
        V4(r)
    }

    /// `f64::max` lane by lane.
    #[inline(always)]
    pub fn max(self, o: V4) -> V4 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = self.0[l].max(o.0[l]);
        }
        V4(r)
    }

    /// self < o lane by lane.
    #[inline(always)]
    pub fn lt(self, o: V4) -> Mask {
        let mut r = [0; LANES];
        for l in 0..LANES {
            r[l] = if self.0[l] < o.0[l] { !0 } else { 0 };
        }
        Mask(r)
    }
}

impl Mask {
    /// a == b lane by lane.
    #[inline(always)]
    pub fn equal(a: &[usize; LANES], b: usize) -> Mask {
        let mut r = [0; LANES];
        for l in 0..LANES {
            r[l] = if a[l] == b { !0 } else { 0 };
        }
        Mask(r)
    }

    /// `yes` where the mask is set, else `no`, bit for bit.
    #[inline(always)]
    pub fn select(self, yes: V4, no: V4) -> V4 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            let m = self.0[l];
            r[l] = f64::from_bits((yes.0[l].to_bits() & m) | (no.0[l].to_bits() & !m));
        }
        V4(r)
    }

    /// The set lanes as bits (lane l is bit l).
    #[inline(always)]
    pub fn bits(self) -> u32 {
        let mut b = 0;
        for l in 0..LANES {
            b |= ((self.0[l] & 1) as u32) << l;
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::Rng;

    /// Every lane operation gives the scalar operation's bits, lane by lane.
    #[test]
    fn lanes_round_like_scalars() {
        let mut rng = Rng::new(7);
        for _ in 0..1000 {
            let mut v = || V4(std::array::from_fn(|_| (rng.uniform() - 0.3) * 1e3));
            let (a, b) = (v(), v());
            let m = a.lt(b);
            let each = |f: &dyn Fn(f64, f64) -> f64| V4(std::array::from_fn(|l| f(a.0[l], b.0[l])));
            assert_eq!(a + b, each(&|x, y| x + y));
            assert_eq!(a - b, each(&|x, y| x - y));
            assert_eq!(a * b, each(&|x, y| x * y));
            assert_eq!(a / b, each(&|x, y| x / y));
            assert_eq!(a.max(b), each(&|x, y| x.max(y)));
            assert_eq!(m.select(a, b), each(&|x, y| if x < y { x } else { y }));
            assert_eq!((-(a * a)).sqrt().0.map(f64::is_nan), [true; LANES]);
            assert_eq!((a * a).sqrt(), each(&|x, _| (x * x).sqrt()));
            let bits: u32 = (0..LANES)
                .filter(|&l| a.0[l] < b.0[l])
                .map(|l| 1 << l)
                .sum();
            assert_eq!(m.bits(), bits);
            assert_eq!((m | Mask::equal(&[3, 1, 3, 0], 3)).bits(), bits | 0b101);
        }
    }
}
