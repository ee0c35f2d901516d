//! `consph ic`: the initial conditions of a scene as a snapshot-layout file.

use super::initial_particles;
use crate::comm::Comm;
use crate::io::snapshot::{write_snapshot, SnapshotMeta};
use crate::scene::RunPlan;
use std::path::Path;

/// Writes the plan's initial particles to `out` (atomically, by rank 0).
pub fn write_initial_conditions(plan: &RunPlan, comm: &Comm, out: &Path) -> Result<(), String> {
    let init = initial_particles(plan, comm)?;
    let r = if comm.is_root() {
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create folder {}: {e}", dir.display()))?;
        }
        let meta = SnapshotMeta {
            time: 0.0,
            sim_box: &init.sim_box,
            units: &plan.units,
            params: &plan.params,
        };
        write_snapshot(out, &init.parts, &meta)
    } else {
        Ok(())
    };
    comm.all_ok(r)
}
