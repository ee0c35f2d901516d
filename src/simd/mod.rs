//! Which vector instructions the hot loops use, chosen once per process.
//!
//! The pair loops are compiled three times: for the baseline x86-64
//! (SSE2), for AVX2, and for AVX-512 (F, VL, DQ and BW: the x86-64-v4
//! set), and the widest the CPU has runs. The AVX-512 build lets LLVM
//! vectorise the loops over independent entries (the blocked kernel
//! sums, the pair terms, the gathers' arithmetic) eight wide; the
//! accumulators are the same fixed lanes in every build. No build fuses
//! multiplies and adds (Rust never contracts a * b + c into an FMA), so
//! all three give the same bits. `CONSPH_SIMD` caps the choice:
//! `baseline`, `avx2` or `avx512` (`auto` or unset takes the widest the
//! CPU has; any other value warns and does the same); the tests use it to
//! check that the bits agree.
//! The hand-written kernels (the compaction, the gravity lanes) are AVX2
//! in both wide builds.

use std::sync::OnceLock;

/// An instruction set the pair loops are built for, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// x86-64 as it is (SSE2), or any other architecture.
    Baseline,
    /// AVX2.
    Avx2,
    /// AVX-512 F, VL, DQ and BW.
    Avx512,
}

impl Level {
    /// Every level, narrowest first.
    pub const ALL: [Level; 3] = [Level::Baseline, Level::Avx2, Level::Avx512];

    /// The name `CONSPH_SIMD` takes for this level, as the run header
    /// prints it.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

/// The widest [`Level`] this CPU has.
fn detected() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx2")
            && has!("avx512f")
            && has!("avx512vl")
            && has!("avx512dq")
            && has!("avx512bw")
        {
            return Level::Avx512;
        }
        if has!("avx2") {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

/// The level the loops run at: the widest the CPU has, capped by
/// `CONSPH_SIMD` (`baseline`, `avx2` or `avx512`).
pub fn level() -> Level {
    static CHOICE: OnceLock<Level> = OnceLock::new();
    *CHOICE.get_or_init(|| {
        let widest = Level::Avx512;
        let cap = match std::env::var("CONSPH_SIMD").as_deref() {
            Ok("auto") | Err(_) => widest,
            Ok(other) => match Level::ALL.into_iter().find(|l| l.name() == other) {
                Some(l) => l,
                None => {
                    eprintln!(
                        "warning: CONSPH_SIMD={other} is none of baseline, avx2, avx512 or \
                         auto: taking auto (the widest the CPU has)"
                    );
                    widest
                }
            },
        };
        detected().min(cap)
    })
}

/// True when the AVX2 kernels may run (at [`Level::Avx2`] and above).
#[inline]
pub fn use_avx2() -> bool {
    level() >= Level::Avx2
}

/// Runs `f` compiled for the [`level`] chosen. `f` and what it calls
/// inline into each instance (the pair loops are `#[inline(always)]`), so
/// one call site serves every build.
#[inline(always)]
pub fn best<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    match level() {
        // SAFETY: `level` is Avx512 only when the CPU has those features…
        Level::Avx512 => return unsafe { with_avx512(f) },
        // …and Avx2 or above only when it has AVX2.
        Level::Avx2 => return unsafe { with_avx2(f) },
        Level::Baseline => {}
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,avx512dq,avx512bw")]
unsafe fn with_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// The first `n` entries of a per-thread scratch buffer of the pair
/// loops, grown (never shrunk) to hold them. The loops write every entry
/// they read, so a buffer is zeroed only where it grows: resizing it to
/// each particle's pair count instead zeroed the part between one
/// particle's count and the next's, a `memset` call per buffer and
/// particle (0.8 % of the Sod profile at n = 200).
#[inline(always)]
pub fn prefix<T: Copy + Default>(v: &mut Vec<T>, n: usize) -> &mut [T] {
    if v.len() < n {
        v.resize(n, T::default());
    }
    &mut v[..n]
}

mod compress;
mod records;

pub use compress::{append_below, slots_below, slots_below_either, SET_LANES};
pub use records::{columns, Record, RECORD_FIELDS};
