//! The C allocator's threshold for blocks of their own (glibc's
//! `M_MMAP_THRESHOLD`), fixed for a run.
//!
//! The per-particle arrays of a step (a million particles: 8 MB a field)
//! are made and freed every step. glibc maps a block above the threshold
//! on its own and returns it to the system when it is freed, but after the
//! first such free it raises the threshold to that block's size (up to
//! 32 MB), so that the later arrays come from the heap, whose freed holes
//! it keeps: the resident set grows past the memory in use. A fixed
//! threshold of 256 KiB keeps every large array in its own mapping
//! (measured: Sod, 316 368 particles, n = 380, 1 rank: peak resident set
//! 191 → 173 MB). The arrays' contents do not depend on where they live.

/// Sets the threshold (glibc on Linux; elsewhere nothing).
pub fn fix_large_block_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        /// glibc's `M_MMAP_THRESHOLD` (malloc.h).
        const M_MMAP_THRESHOLD: i32 = -3;
        // SAFETY: mallopt only sets an allocator parameter; any value is
        // accepted or refused (returning 0), never undefined.
        unsafe {
            mallopt(M_MMAP_THRESHOLD, 256 << 10);
        }
    }
}
