//! `[output]` of a scene.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputParams {
    /// Write a `diagnostics.csv` row every this many steps (default 1; the
    /// row of step 0 is always written).
    #[serde(default = "default_every")]
    pub diagnostics_every: u64,
    /// Times of snapshots besides the first and the last (code units),
    /// positive and in increasing order (an unsorted or repeated list is
    /// refused, with the sorted list to use).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub snapshot_times: Vec<f64>,
    /// A snapshot every this much time (code units), besides those.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snapshot_every: Option<f64>,
    /// Peak densities (g/cm³) whose first crossing writes a snapshot: the
    /// particles are synchronised at the next end of the finest step.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub snapshot_densities_g_cm3: Vec<f64>,
    /// Write the checkpoint (`checkpoint/checkpoint.h5`) every this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every_steps: Option<u64>,
    /// Write the checkpoint (`checkpoint/checkpoint.h5`) every this many minutes of wall time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every_minutes: Option<f64>,
    /// Add the force loop's inputs and outputs to every snapshot's
    /// `/PartType0` (`GradHTerm`, `SoundSpeed`, `VelocityDivergence`,
    /// `BalsaraFactor`, `SofteningCorrection`, `HydroAcceleration`,
    /// `InternalEnergyRate`, and `CorrectionMatrixUsed` with a matrix
    /// correction); default false. Needs `[hydro]`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub force_fields: bool,
}

/// The keys that may differ between a checkpoint's scene and the scene of
/// its restart without `--force`: they change when the run is saved, not
/// what it computes or writes.
pub const RESTART_FREE_KEYS: [&str; 2] = [
    "output.checkpoint_every_steps",
    "output.checkpoint_every_minutes",
];

fn default_every() -> u64 {
    1
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            diagnostics_every: default_every(),
            snapshot_times: Vec::new(),
            snapshot_every: None,
            snapshot_densities_g_cm3: Vec::new(),
            checkpoint_every_steps: None,
            checkpoint_every_minutes: None,
            force_fields: false,
        }
    }
}

impl OutputParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if self.diagnostics_every == 0 {
            return Err("output.diagnostics_every = 0: must be ≥ 1 (steps)".into());
        }
        if let Some(d) = self
            .snapshot_densities_g_cm3
            .iter()
            .find(|d| !(d.is_finite() && **d > 0.0))
        {
            return Err(format!(
                "output.snapshot_densities_g_cm3 contains {d}: densities must be positive \
                 (g/cm³)"
            )
            .into());
        }
        if let Some(t) = self
            .snapshot_times
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0))
        {
            return Err(format!(
                "output.snapshot_times contains {t}: times must be positive (the first \
                 snapshot, at the start, is always written)"
            )
            .into());
        }
        if self.snapshot_times.windows(2).any(|w| w[1] <= w[0]) {
            let mut sorted = self.snapshot_times.clone();
            sorted.sort_by(f64::total_cmp);
            sorted.dedup();
            let list = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(", ");
            return Err(format!(
                "output.snapshot_times = [{}]: must be in increasing order, each time once \
                 (e.g. [{}])",
                list(&self.snapshot_times),
                list(&sorted)
            )
            .into());
        }
        if self.checkpoint_every_steps == Some(0) {
            return Err("output.checkpoint_every_steps = 0: must be ≥ 1 (steps)".into());
        }
        if let Some(m) = self.checkpoint_every_minutes {
            if !(m.is_finite() && m > 0.0) {
                return Err(Error::key_value(
                    "output.checkpoint_every_minutes",
                    m,
                    "must be a positive number of minutes",
                ));
            }
        }
        if let Some(dt) = self.snapshot_every {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::key_value(
                    "output.snapshot_every",
                    dt,
                    "must be a positive time",
                ));
            }
        }
        Ok(())
    }

    /// The first output time after `time` (infinite when none).
    pub fn next_snapshot_after(&self, time: f64) -> f64 {
        let eps = 1e-12 * time.abs().max(1e-300);
        let listed = self
            .snapshot_times
            .iter()
            .copied()
            .filter(|&t| t > time + eps)
            .fold(f64::INFINITY, f64::min);
        let every = self.snapshot_every.map_or(f64::INFINITY, |dt| {
            let k = ((time + eps) / dt).floor() + 1.0;
            k * dt
        });
        listed.min(every)
    }
}
