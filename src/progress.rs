//! Progress reports from long loops: a loop advances a [`Progress`] by the
//! particles it finished. Rank 0 on a terminal passes an indicatif bar;
//! everyone else passes `&()`, which compiles to nothing.

/// Something that counts finished work.
pub trait Progress: Sync {
    /// `n` more units are done.
    fn advance(&self, n: u64);
}

impl Progress for () {
    #[inline(always)]
    fn advance(&self, _n: u64) {}
}

impl Progress for indicatif::ProgressBar {
    fn advance(&self, n: u64) {
        self.inc(n);
    }
}
