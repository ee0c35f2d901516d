//! `[domain]` of a scene: when the decomposition rebalances.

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
}

fn default_max_imbalance() -> f64 {
    1.10
}

impl Default for DomainParams {
    fn default() -> Self {
        DomainParams {
            max_imbalance: default_max_imbalance(),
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
        Ok(())
    }
}
