//! `[time]` of a scene.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// `[time]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Courant factor C of the global step with forces:
    /// dt = min_a C H_a / v_sig,a (H the support radius, so C = 0.15 is
    /// about 0.3 in units of h = H/2), also bounding sqrt(H_a / |a_a|) and
    /// u_a / |du_a/dt| (default 0.15).
    #[serde(default = "default_courant")]
    pub courant: f64,
    /// `individual` (the default): each particle in a power-of-two bin of
    /// the block step, from its own criteria; `global`: every particle
    /// takes the smallest step, for checks.
    #[serde(default)]
    pub stepping: Stepping,
    /// The time-step limiter of individual steps (default on): a
    /// particle's step is at most `limiter_factor` times its neighbours',
    /// and a particle whose neighbour needs a much shorter step is woken at
    /// once (Saitoh & Makino 2009; Durier & Dalla Vecchia 2012).
    #[serde(default = "default_limiter")]
    pub limiter: bool,
    /// The limiter's factor (default 4, two bins).
    #[serde(default = "default_limiter_factor")]
    pub limiter_factor: f64,
    /// End the run, with a snapshot, once the peak density passes this
    /// (g/cm³; none by default): a collapse's end condition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_density_g_cm3: Option<f64>,
}

/// How steps are shared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stepping {
    /// Power-of-two bins of the block step, one per particle.
    #[default]
    Individual,
    /// One step, the smallest any particle needs.
    Global,
}

fn default_limiter() -> bool {
    true
}

fn default_limiter_factor() -> f64 {
    4.0
}

fn default_courant() -> f64 {
    0.15
}

impl Default for TimeParams {
    fn default() -> Self {
        TimeParams {
            end: 0.0,
            max_dt: None,
            courant: default_courant(),
            stepping: Stepping::default(),
            limiter: default_limiter(),
            limiter_factor: default_limiter_factor(),
            stop_density_g_cm3: None,
        }
    }
}

impl TimeParams {
    /// Checks the values; `forces` when a force fixes the step.
    pub fn validate(&self, forces: bool) -> Result<()> {
        if !(self.courant.is_finite() && self.courant > 0.0 && self.courant <= 1.0) {
            return Err(Error::key_value(
                "time.courant",
                self.courant,
                "must lie in (0, 1] (0.15 is the default)",
            ));
        }
        if !(self.limiter_factor.is_finite() && self.limiter_factor >= 2.0) {
            return Err(Error::key_value(
                "time.limiter_factor",
                self.limiter_factor,
                "must be at least 2 (a step at most this many \
                 times a neighbour's; 4 is the default)",
            ));
        }
        if let Some(d) = self.stop_density_g_cm3 {
            if !(d.is_finite() && d > 0.0) {
                return Err(format!(
                    "time.stop_density_g_cm3 = {d}: must be a positive density (g/cm³)"
                )
                .into());
            }
        }
        if !(self.end.is_finite() && self.end >= 0.0) {
            return Err(Error::key_value(
                "time.end",
                self.end,
                "must be a finite time ≥ 0 (code units)",
            ));
        }
        match self.max_dt {
            Some(dt) if !(dt.is_finite() && dt > 0.0) => Err(Error::key_value(
                "time.max_dt",
                dt,
                "must be a positive time (code units)",
            )),
            None if self.end > 0.0 && !forces => Err(format!(
                "time.end = {} needs time.max_dt: without forces there is no time-step \
                 criterion, and every step is max_dt",
                self.end
            )
            .into()),
            _ => Ok(()),
        }
    }

    /// The next step from `time`: `wanted` (the force criteria; infinite
    /// without forces) capped by `max_dt`, or what is left to `stop` (the
    /// end or the next output time) when that is less or only a rounding
    /// error more; 0 at the end.
    pub fn next_dt(&self, time: f64, wanted: f64, stop: f64) -> f64 {
        if self.end - time <= 1e-12 * self.end {
            return 0.0;
        }
        let dt = wanted.min(self.max_dt.unwrap_or(f64::INFINITY));
        let left = stop.min(self.end) - time;
        if left <= dt * (1.0 + 1e-9) {
            left
        } else {
            dt
        }
    }
}
