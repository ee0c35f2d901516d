//! `[time]` of a scene.

use serde::{Deserialize, Serialize};

/// `[time]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TimeParams {
    /// End time (code units); 0 (the default) computes the initial state
    /// only.
    #[serde(default)]
    pub end: f64,
    /// Largest step (code units). Without forces every step is `max_dt`
    /// (the last one shortened to end at `end`), so it is required when
    /// `end > 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_dt: Option<f64>,
}

impl TimeParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.end.is_finite() && self.end >= 0.0) {
            return Err(format!(
                "time.end = {}: must be a finite time ≥ 0 (code units)",
                self.end
            ));
        }
        match self.max_dt {
            Some(dt) if !(dt.is_finite() && dt > 0.0) => Err(format!(
                "time.max_dt = {dt}: must be a positive time (code units)"
            )),
            None if self.end > 0.0 => Err(format!(
                "time.end = {} needs time.max_dt: without forces there is no time-step \
                 criterion, and every step is max_dt",
                self.end
            )),
            _ => Ok(()),
        }
    }

    /// The next step from `time`: `max_dt`, or what is left to `end` when
    /// that is less (or only a rounding error more); 0 at the end.
    pub fn next_dt(&self, time: f64) -> f64 {
        let left = self.end - time;
        match self.max_dt {
            Some(dt) if left > 1e-12 * self.end => {
                if left <= dt * (1.0 + 1e-9) {
                    left
                } else {
                    dt
                }
            }
            _ => 0.0,
        }
    }
}
