//! The stages of a step by name, and their wall-clock timers: the time of
//! every stage of a step goes into `diagnostics.csv` as `wall_<stage>`.
//!
//! Time is exclusive: a stage timed inside another (the halo and the tree
//! inside the density stage) counts for itself only, and the outer stage
//! for the rest, so no stage's time is computed as a difference.

use std::time::Instant;

/// A stage of a step; each has a timer (`wall_<name>` in diagnostics.csv).
/// `driver::stages` says which run, in which order, for a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageId {
    /// Ballistic drift (scenes with `time.end > 0`).
    Drift,
    /// Hilbert keys, key ranges, migration, key order, particle groups.
    Domain,
    /// Ghosts of remote particles within reach, and their refresh.
    Halo,
    /// The tree of boxes over the particle groups.
    Tree,
    /// Smoothing-length solve and density.
    Density,
    /// The consistency correction (`sph.correction`).
    Correction,
    /// Equation of state: pressures and sound speeds.
    Eos,
    /// The viscosity switches' inputs from the h solve's velocity sums:
    /// ∇·v, |∇×v|, the Balsara factors (and ζ), on the ghosts too.
    Switches,
    /// The partition-of-unity pass: M0, its gradient, M1 (and with gas
    /// ∇·v, ∇×v and the viscosity switch).
    PartitionOfUnity,
    /// Hydrodynamic forces (pressure, viscosity, conduction).
    Force,
    /// Self-gravity: the tree (or direct summation) across ranks.
    Gravity,
    /// Sink particles: their pull on the gas and the gas's on them,
    /// accretion and creation (scenes with `[sinks]`).
    Sinks,
    /// The kicks of the kick–drift–kick leapfrog, and the time step.
    Kick,
    /// Snapshots and diagnostics.
    Io,
}

impl StageId {
    /// Every stage, in the order of their columns' names.
    pub const ALL: [StageId; 14] = [
        StageId::Drift,
        StageId::Domain,
        StageId::Halo,
        StageId::Tree,
        StageId::Density,
        StageId::Correction,
        StageId::Eos,
        StageId::Switches,
        StageId::PartitionOfUnity,
        StageId::Force,
        StageId::Gravity,
        StageId::Sinks,
        StageId::Kick,
        StageId::Io,
    ];

    /// Timer name.
    pub fn name(self) -> &'static str {
        match self {
            StageId::Drift => "drift",
            StageId::Domain => "domain",
            StageId::Halo => "halo",
            StageId::Tree => "tree",
            StageId::Density => "density",
            StageId::Correction => "correction",
            StageId::Eos => "eos",
            StageId::Switches => "switches",
            StageId::PartitionOfUnity => "pou",
            StageId::Force => "force",
            StageId::Gravity => "gravity",
            StageId::Sinks => "sinks",
            StageId::Kick => "kick",
            StageId::Io => "io",
        }
    }

    /// What the stage does, for the pipeline listing.
    pub fn describe(self) -> &'static str {
        match self {
            StageId::Drift => "to the next end of a step: x ← x + v_½ dt (wrapped in a periodic box); v, u, ρ, H predicted between kicks",
            StageId::Domain => {
                "Hilbert keys, work-balanced key ranges, migration, key order, compact groups"
            }
            StageId::Halo => {
                "ghosts of remote particles within reach (widened when H outgrows it); H, ρ, Ω refreshed"
            }
            StageId::Tree => "tree of boxes over the particle groups (the neighbour search), periodic images",
            StageId::Density => "per-particle h solve (Newton–bisection) and density by summation",
            StageId::Correction => {
                "sph.correction: Shepard factors after the density (ρ ← ρ/S), or each \
                 particle's corrected-gradient matrix after the M0 pass (fallbacks counted)"
            }
            StageId::Eos => "pressure and sound speed per particle; ghosts refreshed",
            StageId::Switches => {
                "∇·v and |∇×v| (and ζ) from the h solve's sums at the final H; Balsara \
                 factors; ghosts refreshed"
            }
            StageId::PartitionOfUnity => "M0, its gradient G and first moment M1 per particle",
            StageId::Force => {
                "pressure (grad-h) + viscosity (+ conduction) over r < max(H_a, H_b), du/dt; \
                 with no correction also M0, G and M1 over r < H_a"
            }
            StageId::Gravity => {
                "octree with quadrupoles, essential trees from every rank, softened walk; \
                 a, φ and the acceleration step"
            }
            StageId::Sinks => {
                "sinks' pull on the active gas and every rank's gas on the sinks (fixed-point \
                 sums); accretion, creation (Bate, Bonnell & Price 1995), removal; steps near sinks"
            }
            StageId::Kick => "half kicks at each particle's step ends; bins from the Courant, acceleration and energy criteria and the limiter",
            StageId::Io => "HDF5 snapshot and diagnostics.csv row",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Wall-clock seconds per stage, listed in the order the stages first ran.
#[derive(Debug, Default, Clone)]
pub struct Timers {
    seconds: [f64; StageId::ALL.len()],
    order: Vec<StageId>,
    /// The stages being timed, innermost last: each with its start and
    /// the time of the stages timed inside it.
    open: Vec<(StageId, Instant, f64)>,
}

impl Timers {
    /// Starts timing `stage` (inside the stage being timed, if any).
    pub fn start(&mut self, stage: StageId) {
        self.start_at(stage, Instant::now());
    }

    /// Stops timing the innermost stage: its time, less that of the
    /// stages timed inside it, is added to it.
    pub fn stop(&mut self) {
        self.stop_at(Instant::now());
    }

    /// [`start`](Self::start) at instant `t0`.
    fn start_at(&mut self, stage: StageId, t0: Instant) {
        self.open.push((stage, t0, 0.0));
    }

    /// [`stop`](Self::stop) at instant `t1`.
    fn stop_at(&mut self, t1: Instant) {
        let (stage, t0, inner) = self.open.pop().expect("a stage being timed");
        let elapsed = (t1 - t0).as_secs_f64();
        if let Some(outer) = self.open.last_mut() {
            outer.2 += elapsed;
        }
        self.add(stage, elapsed - inner);
    }

    /// Runs `f`, timed as `stage`.
    pub fn time<R>(&mut self, stage: StageId, f: impl FnOnce() -> R) -> R {
        self.start(stage);
        let r = f();
        self.stop();
        r
    }

    /// Adds seconds to a stage.
    pub fn add(&mut self, stage: StageId, seconds: f64) {
        if !self.order.contains(&stage) {
            self.order.push(stage);
        }
        self.seconds[stage.index()] += seconds;
    }

    /// Seconds of one stage so far (0 for a stage not run).
    pub fn get(&self, stage: StageId) -> f64 {
        self.seconds[stage.index()]
    }

    /// (stage, seconds) pairs, in the order the stages first ran.
    pub fn stages(&self) -> impl Iterator<Item = (StageId, f64)> + '_ {
        self.order.iter().map(|&s| (s, self.get(s)))
    }

    /// Sum over stages.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// Sets every stage back to zero, keeping the list of stages.
    pub fn reset(&mut self) {
        self.seconds = [0.0; StageId::ALL.len()];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_stages_count_for_themselves_only() {
        // Density from 0 to 10 ms, the halo inside it from 2 to 7 ms, the
        // tree after it from 8 to 9 ms: density keeps 10 − 5 − 1 = 4 ms.
        let t0 = Instant::now();
        let ms = |k: u64| t0 + std::time::Duration::from_millis(k);
        let mut t = Timers::default();
        t.start_at(StageId::Density, ms(0));
        t.start_at(StageId::Halo, ms(2));
        t.stop_at(ms(7));
        t.start_at(StageId::Tree, ms(8));
        t.stop_at(ms(9));
        t.stop_at(ms(10));
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(
            close(t.get(StageId::Halo), 5e-3),
            "{:?}",
            t.get(StageId::Halo)
        );
        assert!(close(t.get(StageId::Tree), 1e-3));
        assert!(close(t.get(StageId::Density), 4e-3));
        assert!(close(t.total(), 10e-3));
        let names: Vec<_> = t.stages().map(|(s, _)| s.name()).collect();
        assert_eq!(names, ["halo", "tree", "density"]);
    }

    #[test]
    fn the_enum_order_is_all() {
        for (k, s) in StageId::ALL.iter().enumerate() {
            assert_eq!(s.index(), k);
        }
    }
}
