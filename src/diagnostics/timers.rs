//! Named stage timers: the wall time of every active stage of a step goes
//! into `diagnostics.csv` as `wall_<stage>`.

use std::time::Instant;

/// Wall-clock seconds per stage, in the order the stages first ran.
#[derive(Debug, Default, Clone)]
pub struct Timers {
    stages: Vec<(&'static str, f64)>,
}

impl Timers {
    /// Runs `f`, adding its wall time to `stage`.
    pub fn time<R>(&mut self, stage: &'static str, f: impl FnOnce() -> R) -> R {
        let t0 = Instant::now();
        let r = f();
        self.add(stage, t0.elapsed().as_secs_f64());
        r
    }

    /// Adds seconds to a stage.
    pub fn add(&mut self, stage: &'static str, seconds: f64) {
        match self.stages.iter_mut().find(|(s, _)| *s == stage) {
            Some(e) => e.1 += seconds,
            None => self.stages.push((stage, seconds)),
        }
    }

    /// Seconds of one stage so far (0 for a stage not run).
    pub fn get(&self, stage: &str) -> f64 {
        self.stages
            .iter()
            .find(|(s, _)| *s == stage)
            .map_or(0.0, |e| e.1)
    }

    /// (stage, seconds) pairs.
    pub fn stages(&self) -> &[(&'static str, f64)] {
        &self.stages
    }

    /// Sum over stages.
    pub fn total(&self) -> f64 {
        self.stages.iter().map(|s| s.1).sum()
    }

    /// Sets every stage back to zero, keeping the list of stages.
    pub fn reset(&mut self) {
        for s in &mut self.stages {
            s.1 = 0.0;
        }
    }
}
