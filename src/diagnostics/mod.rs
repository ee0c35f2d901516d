//! Per-step diagnostics: conserved quantities, partition-of-unity
//! statistics, stage timers, and the `diagnostics.csv` writer.

mod conserved;
mod csv;
mod pou_stats;
mod timers;

pub use conserved::{conserved, Conserved};
pub use csv::DiagnosticsCsv;
pub use pou_stats::{pou_stats, PouStats};
pub use timers::{StageId, Timers};
