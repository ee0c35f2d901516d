//! What a finished run reports: the last step's figures and the stage
//! times over the run, and their text for `consph run -v`.

use super::output::Work;
use crate::diagnostics::{Conserved, PouStats, Timers};
use crate::hydro::density::DensityReport;

/// What a finished run reports.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Global totals of the last step.
    pub conserved: Conserved,
    /// Partition-of-unity statistics of the last step.
    pub pou: PouStats,
    /// The density stage's work in the last step (all ranks).
    pub density: DensityReport,
    /// Kernel evaluations of the last step, all loops, all ranks.
    pub pair_interactions: u64,
    /// The last step's decomposition figures.
    pub work: Work,
    /// Steps taken after the initial state.
    pub steps: u64,
    /// Wall seconds per stage, over the whole run.
    pub timers: Timers,
}

impl RunSummary {
    /// Human-readable stage timings and statistics.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for (stage, t) in self.timers.stages() {
            s += &format!("  {:<8} {t:9.3} s\n", stage.name());
        }
        let w = &self.work;
        s += &format!(
            "  decomposition: imbalance {:.3}, {} ghosts, {} halo rounds, {} migrated, {:.3e} bytes sent\n",
            w.imbalance, w.ghosts, w.halo_rounds, w.migrated, w.bytes_sent as f64
        );
        let d = &self.density;
        let n = self.conserved.n_particles.max(1) as f64;
        if self.work.gravity_interactions > 0 {
            s += &format!(
                "  gravity: {:.0} interactions per particle, E_pot = {:.6e}\n",
                self.work.gravity_interactions as f64 / n,
                self.conserved.e_pot
            );
        }
        if self.pou.m0_mean.is_nan() {
            // No density loop (gravity only, fixed softening).
            return s;
        }
        s += &format!(
            "  h solve: {:.2} iterations per particle (max {}), {:.3e} pair evaluations in all\n",
            d.total_iterations as f64 / n,
            d.max_iterations,
            self.pair_interactions as f64
        );
        let p = &self.pou;
        s += &format!(
            "  M0 mean {:.6} σ {:.3e} [{:.6}, {:.6}]   G mean {:.3e}   M1 mean {:.3e}\n",
            p.m0_mean, p.m0_std, p.m0_min, p.m0_max, p.grad_m0_mean, p.m1_mean
        );
        s += &format!(
            "  neighbours mean {:.1} [{}, {}]\n",
            self.conserved.neighbours_mean,
            self.conserved.neighbours_min,
            self.conserved.neighbours_max
        );
        s
    }
}
