//! Four f64 lanes as one value, for the group walk's sums
//! ([`super::group_walk`]): every operation is a plain loop over the lanes,
//! each lane rounded exactly as the scalar expression, so that the
//! compiler emits one vector instruction per operation (AVX2 inside
//! `crate::simd::best`, two SSE2 halves otherwise) and the bits are those
//! of the scalar code lane by lane.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per value.
pub const LANES: usize = 4;

/// Four f64, one per lane.
#[derive(Clone, Copy, Default, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct V4(pub [f64; LANES]);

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
}

/// A vector of [`LANES`] f64 that the far field is written for: [`V4`]
/// itself (plain loops, which the compiler vectorises well only in short
/// expressions), or machine vectors on x86-64 ([`Xmm2`] for the baseline
/// build, [`Ymm`] for AVX2). Every implementation rounds lane by lane as
/// the scalar operations do, so all give the same bits.
pub trait Wide:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The lanes of `v`.
    fn load(v: V4) -> Self;
    /// Back to [`V4`].
    fn store(self) -> V4;
    /// √ lane by lane.
    fn sqrt(self) -> Self;
    /// The same value in every lane.
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self::load(V4::splat(v))
    }
}

impl Wide for V4 {
    #[inline(always)]
    fn load(v: V4) -> V4 {
        v
    }
    #[inline(always)]
    fn store(self) -> V4 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> V4 {
        V4::sqrt(self)
    }
}

/// The lane masks of the group walk's Newtonian pass, for the widths it
/// is compiled in ([`V4`], and [`Ymm`] with AVX2). A mask is a vector
/// whose lanes are all ones (true) or zero (false).
pub trait Masked: Wide {
    /// self < o lane by lane (false where either is NaN).
    fn lt(self, o: Self) -> Self;
    /// The lanes where either mask is set.
    fn or(self, o: Self) -> Self;
    /// The lanes where `a` equals `b`.
    fn equal(a: &[usize; LANES], b: usize) -> Self;
    /// `yes` where the mask `self` is set, else `no`, bit for bit.
    fn select(self, yes: Self, no: Self) -> Self;
    /// The set lanes of a mask as bits (lane l is bit l).
    fn bits(self) -> u32;
    /// The larger of two lanes that are not NaN (`f64::max` there).
    fn max(self, o: Self) -> Self;
}

/// The mask of the lanes where `f` holds: all ones or zero, as the bit
/// patterns of f64 lanes.
#[inline(always)]
fn lanes_where(f: impl Fn(usize) -> bool) -> V4 {
    V4(std::array::from_fn(|l| {
        f64::from_bits(if f(l) { !0 } else { 0 })
    }))
}

impl Masked for V4 {
    #[inline(always)]
    fn lt(self, o: V4) -> V4 {
        lanes_where(|l| self.0[l] < o.0[l])
    }
    #[inline(always)]
    fn or(self, o: V4) -> V4 {
        V4(std::array::from_fn(|l| {
            f64::from_bits(self.0[l].to_bits() | o.0[l].to_bits())
        }))
    }
    #[inline(always)]
    fn equal(a: &[usize; LANES], b: usize) -> V4 {
        lanes_where(|l| a[l] == b)
    }
    #[inline(always)]
    fn select(self, yes: V4, no: V4) -> V4 {
        V4(std::array::from_fn(|l| {
            let m = self.0[l].to_bits();
            f64::from_bits((yes.0[l].to_bits() & m) | (no.0[l].to_bits() & !m))
        }))
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        let mut b = 0;
        for l in 0..LANES {
            b |= ((self.0[l].to_bits() & 1) as u32) << l;
        }
        b
    }
    #[inline(always)]
    fn max(self, o: V4) -> V4 {
        V4::max(self, o)
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86::{Xmm2, Ymm};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Wide, V4};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// Two SSE2 vectors (x86-64's baseline).
    #[derive(Clone, Copy)]
    pub struct Xmm2([__m128d; 2]);

    /// One AVX vector. Only for code compiled with AVX2 enabled (the
    /// AVX2 instance of the group walk's far field): its operations are
    /// AVX instructions.
    #[derive(Clone, Copy)]
    pub struct Ymm(__m256d);

    macro_rules! ops {
        ($t:ident, $trait:ident, $f:ident, |$a:ident, $b:ident| $e:expr) => {
            impl $trait for $t {
                type Output = $t;
                #[inline(always)]
                fn $f(self, o: $t) -> $t {
                    let ($a, $b) = (self.0, o.0);
                    // SAFETY: SSE2 is part of x86-64; `Ymm` is used only
                    // where AVX2 is enabled and present (see its doc).
                    $t(unsafe { $e })
                }
            }
        };
    }
    /// An [`ops!`] of [`Xmm2`]: intrinsic `$i` on each half.
    macro_rules! xmm2 {
        ($trait:ident, $f:ident, $i:ident) => {
            ops!(Xmm2, $trait, $f, |a, b| [$i(a[0], b[0]), $i(a[1], b[1])]);
        };
    }
    xmm2!(Add, add, _mm_add_pd);
    xmm2!(Sub, sub, _mm_sub_pd);
    xmm2!(Mul, mul, _mm_mul_pd);
    xmm2!(Div, div, _mm_div_pd);
    ops!(Ymm, Add, add, |a, b| _mm256_add_pd(a, b));
    ops!(Ymm, Sub, sub, |a, b| _mm256_sub_pd(a, b));
    ops!(Ymm, Mul, mul, |a, b| _mm256_mul_pd(a, b));
    ops!(Ymm, Div, div, |a, b| _mm256_div_pd(a, b));

    impl Neg for Xmm2 {
        type Output = Xmm2;
        #[inline(always)]
        fn neg(self) -> Xmm2 {
            // SAFETY: SSE2 is part of x86-64.
            unsafe {
                let z = _mm_set1_pd(-0.0);
                Xmm2([_mm_xor_pd(self.0[0], z), _mm_xor_pd(self.0[1], z)])
            }
        }
    }

    impl Neg for Ymm {
        type Output = Ymm;
        #[inline(always)]
        fn neg(self) -> Ymm {
            // SAFETY: as for the operations above.
            unsafe { Ymm(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
        }
    }

    impl Wide for Xmm2 {
        #[inline(always)]
        fn load(v: V4) -> Xmm2 {
            // SAFETY: [f64; 4] and two __m128d have the same size.
            Xmm2(unsafe { std::mem::transmute::<[f64; 4], [__m128d; 2]>(v.0) })
        }
        #[inline(always)]
        fn store(self) -> V4 {
            // SAFETY: as in `load`.
            V4(unsafe { std::mem::transmute::<[__m128d; 2], [f64; 4]>(self.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Xmm2 {
            // SAFETY: SSE2 is part of x86-64.
            unsafe { Xmm2([_mm_sqrt_pd(self.0[0]), _mm_sqrt_pd(self.0[1])]) }
        }
    }

    impl Wide for Ymm {
        #[inline(always)]
        fn load(v: V4) -> Ymm {
            // SAFETY: [f64; 4] and __m256d have the same size.
            Ymm(unsafe { std::mem::transmute::<[f64; 4], __m256d>(v.0) })
        }
        #[inline(always)]
        fn store(self) -> V4 {
            // SAFETY: as in `load`.
            V4(unsafe { std::mem::transmute::<__m256d, [f64; 4]>(self.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Ymm {
            // SAFETY: as for the operations above.
            unsafe { Ymm(_mm256_sqrt_pd(self.0)) }
        }
    }

    impl super::Masked for Ymm {
        #[inline(always)]
        fn lt(self, o: Ymm) -> Ymm {
            // SAFETY: as for the operations above. Ordered and quiet: false
            // where either lane is NaN, as `<` is.
            unsafe { Ymm(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn or(self, o: Ymm) -> Ymm {
            // SAFETY: as for the operations above.
            unsafe { Ymm(_mm256_or_pd(self.0, o.0)) }
        }
        #[inline(always)]
        fn equal(a: &[usize; super::LANES], b: usize) -> Ymm {
            // SAFETY: as for the operations above; [usize; 4] is 32 bytes
            // (x86-64), read unaligned.
            unsafe {
                let a = _mm256_loadu_si256(a.as_ptr() as *const __m256i);
                let e = _mm256_cmpeq_epi64(a, _mm256_set1_epi64x(b as i64));
                Ymm(_mm256_castsi256_pd(e))
            }
        }
        #[inline(always)]
        fn select(self, yes: Ymm, no: Ymm) -> Ymm {
            // SAFETY: as for the operations above. A mask's lanes are all
            // ones or zero, so the blend by sign bit is the bitwise select.
            unsafe { Ymm(_mm256_blendv_pd(no.0, yes.0, self.0)) }
        }
        #[inline(always)]
        fn bits(self) -> u32 {
            // SAFETY: as for the operations above.
            unsafe { _mm256_movemask_pd(self.0) as u32 }
        }
        #[inline(always)]
        fn max(self, o: Ymm) -> Ymm {
            // SAFETY: as for the operations above. For lanes that are not
            // NaN, `maxpd` is `f64::max` (equal lanes are equal values).
            unsafe { Ymm(_mm256_max_pd(self.0, o.0)) }
        }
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
            let m = Masked::lt(a, b);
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
            let three = <V4 as Masked>::equal(&[3, 1, 3, 0], 3);
            assert_eq!(m.or(three).bits(), bits | 0b101);
        }
    }
}
