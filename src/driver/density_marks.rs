//! The peak densities a run watches: snapshots when the peak density
//! first passes each, and the end of the run (a collapse's end condition).

use crate::scene::RunPlan;

/// The peak densities a run watches (code units): those whose first
/// crossing writes a snapshot, and the one that ends the run.
pub(super) struct DensityMarks {
    /// Not yet passed, ascending.
    snapshots: Vec<f64>,
    /// The density that ends the run.
    end: Option<f64>,
    /// A snapshot is due at the next synchronised step.
    pub due: bool,
    /// The run ends at the next synchronised step.
    pub stop: bool,
    /// The largest peak density seen.
    pub peak: f64,
}

impl DensityMarks {
    /// The marks of the plan's `output.snapshot_densities_g_cm3` and
    /// `time.stop_density_g_cm3`, in code units.
    pub fn of(plan: &RunPlan) -> DensityMarks {
        let scene = &plan.loaded.scene;
        let unit = plan.units.density_cgs();
        let mut snapshots: Vec<f64> = scene
            .output
            .snapshot_densities_g_cm3
            .iter()
            .map(|d| d / unit)
            .collect();
        snapshots.sort_by(f64::total_cmp);
        DensityMarks {
            snapshots,
            end: scene.time.stop_density_g_cm3.map(|d| d / unit),
            due: false,
            stop: false,
            peak: 0.0,
        }
    }

    /// The marks of a run restarted where it had seen `peak`: those above
    /// it are still to pass.
    pub fn resumed(plan: &RunPlan, peak: f64, due: bool, stop: bool) -> DensityMarks {
        let mut m = DensityMarks::of(plan);
        m.snapshots.retain(|&d| peak < d);
        DensityMarks {
            due,
            stop,
            peak,
            ..m
        }
    }

    /// True when `rho_max` passed a mark not passed before (each one
    /// once; several at once count as one).
    pub fn pass(&mut self, rho_max: f64) -> bool {
        self.peak = self.peak.max(rho_max);
        let before = self.snapshots.len();
        self.snapshots.retain(|&d| rho_max < d);
        let mut passed = self.snapshots.len() < before;
        if !self.stop && self.end.is_some_and(|d| rho_max >= d) {
            self.stop = true;
            passed = true;
        }
        passed
    }
}
