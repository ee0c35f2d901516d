//! `[output]` of a scene.

use serde::{Deserialize, Serialize};

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputParams {
    /// Write a `diagnostics.csv` row every this many steps (default 1; the
    /// row of step 0 is always written).
    #[serde(default = "default_every")]
    pub diagnostics_every: u64,
}

fn default_every() -> u64 {
    1
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            diagnostics_every: default_every(),
        }
    }
}

impl OutputParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), String> {
        if self.diagnostics_every == 0 {
            return Err("output.diagnostics_every = 0: must be ≥ 1 (steps)".into());
        }
        Ok(())
    }
}
