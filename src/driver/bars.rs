//! Progress bars: drawn on rank 0 of a verbose run when stderr is a
//! terminal, hidden (and nearly free) otherwise. A run of many steps shows
//! one bar over simulated time; a computation of the initial state alone
//! (`time.end = 0`) shows one bar per pair loop over the particles.

use super::Ctx;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

impl<B> Ctx<'_, B> {
    /// A bar over `n` particles for the loop `what`.
    pub fn stage_bar(&self, what: &'static str, n: usize) -> ProgressBar {
        let stepping = self.plan.loaded.scene.time.end > 0.0;
        if !self.shows_bars() || stepping {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(n as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "  {msg:<20} [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}",
            )
            .expect("valid template"),
        );
        bar.set_message(what);
        bar
    }

    /// The bar over simulated time of a run with steps: position in
    /// thousandths of `time.end`.
    pub fn run_bar(&self) -> ProgressBar {
        let end = self.plan.loaded.scene.time.end;
        if !self.shows_bars() || end <= 0.0 {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template(
                "  [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}  {msg}",
            )
            .expect("valid template"),
        );
        bar
    }

    /// Bars are drawn on rank 0 of a verbose run when stderr is a terminal.
    fn shows_bars(&self) -> bool {
        self.opts.verbose && self.comm.is_root() && std::io::stderr().is_terminal()
    }
}
