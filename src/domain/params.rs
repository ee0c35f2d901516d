//! `[domain]` of a scene: when the decomposition rebalances, and when it
//! sorts the particles by key again.

use serde::{Deserialize, Serialize};

/// `[domain]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainParams {
    /// Rebalance (new key ranges from the last step's measured work, then
    /// migration) when the most loaded rank's work over the mean exceeds
    /// this (default 1.10, i.e. 10 %).
    #[serde(default = "default_max_imbalance")]
    pub max_imbalance: f64,
    /// Sort the particles by key again (and let those whose key left the
    /// rank's range move) once the particle updates since the last sort,
    /// summed over the steps, pass this fraction of N; they are sorted on
    /// the first step of every block too. In between, a step keeps the
    /// last sort's order and places: no sort, no migration. 0 sorts at
    /// every step (default 0.125).
    #[serde(default = "default_sort_after")]
    pub sort_after: f64,
}

fn default_sort_after() -> f64 {
    0.125
}

fn default_max_imbalance() -> f64 {
    1.10
}

impl Default for DomainParams {
    fn default() -> Self {
        DomainParams {
            max_imbalance: default_max_imbalance(),
            sort_after: default_sort_after(),
        }
    }
}

impl DomainParams {
    /// Checks the values.
    pub fn validate(&self) -> crate::Result<()> {
        if !(self.max_imbalance.is_finite() && self.max_imbalance >= 1.0) {
            return Err(format!(
                "domain.max_imbalance = {}: must be a number ≥ 1 (the most loaded rank's \
                 work over the mean; 1.10 allows 10 %)",
                self.max_imbalance
            )
            .into());
        }
        if !(self.sort_after.is_finite() && self.sort_after >= 0.0) {
            return Err(format!(
                "domain.sort_after = {}: must be a number ≥ 0 (particle updates since the \
                 last sort by key, as a fraction of N, after which the particles are sorted \
                 again; 0 sorts at every step)",
                self.sort_after
            )
            .into());
        }
        Ok(())
    }
}
