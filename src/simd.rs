//! Which vector instructions the hot loops use, chosen once per process.
//!
//! The pair loops are compiled twice: for the baseline x86-64 (SSE2) and
//! for AVX2, picked at run time when the CPU has it. Neither build fuses
//! multiplies and adds (no FMA), so both give the same bits; setting
//! `CONSPH_SIMD=baseline` forces the baseline build, which the tests use
//! to check exactly that.

use std::sync::OnceLock;

/// True when the AVX2 build of the pair loops should run.
#[inline]
pub fn use_avx2() -> bool {
    static CHOICE: OnceLock<bool> = OnceLock::new();
    *CHOICE.get_or_init(|| {
        let forced_baseline = std::env::var("CONSPH_SIMD").is_ok_and(|v| v == "baseline");
        #[cfg(target_arch = "x86_64")]
        let has = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let has = false;
        has && !forced_baseline
    })
}

/// Runs `f` compiled for AVX2 when [`use_avx2`] says so, else as it is.
/// `f` and what it calls inline into the AVX2 instance (the pair loops are
/// `#[inline(always)]`), so one call site serves both builds.
#[inline(always)]
pub fn best<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `use_avx2` is true only when the CPU supports AVX2.
        return unsafe { with_avx2(f) };
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}
