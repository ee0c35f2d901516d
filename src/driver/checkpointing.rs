//! Checkpoints of a run and its restart (`io/checkpoint.rs` has the file).
//!
//! A checkpoint is written at the end of a step: every K steps
//! (`output.checkpoint_every_steps`), every T minutes of wall time
//! (`output.checkpoint_every_minutes`, by rank 0's clock), and after a
//! SIGTERM or SIGINT on any rank, after which the run returns. The end of a
//! step is a complete state: the particles with their bins, ticks, half
//! kicks, forces and viscosity switches, each particle's allowed step, the
//! clock, the key ranges, the work counters and the heat viscosity made. A restart on the same
//! number of ranks gives each rank back exactly its particles in its store
//! order, so the run goes on bit for bit as if it had never stopped; on
//! another number of ranks the particles are spread by key and the next
//! decomposition balances them.

use super::{DensityMarks, Progress, RunSummary, Simulation};
use crate::comm::Comm;
use crate::diagnostics::DiagnosticsCsv;
use crate::domain::KeySplit;
use crate::io::checkpoint::{checkpoint_path, write_checkpoint, Checkpoint, RankShare, RunState};
use crate::io::OutputParams;
use crate::kernel::Kernel;
use crate::neighbours::Boundary;
use crate::scene::RunPlan;
use crate::signals;
use std::time::{Duration, Instant};

/// When checkpoints are due.
pub(super) struct Saving {
    every_steps: Option<u64>,
    every: Option<Duration>,
    last: Instant,
}

impl Saving {
    /// The policy of `[output]`, its clock started now.
    pub fn of(output: &OutputParams) -> Saving {
        Saving {
            every_steps: output.checkpoint_every_steps,
            every: output
                .checkpoint_every_minutes
                .map(|m| Duration::from_secs_f64(60.0 * m)),
            last: Instant::now(),
        }
    }
}

impl<'a, K: Kernel, B: Boundary> Simulation<'a, K, B> {
    /// A run restarted from checkpoint `cp` of `plan` (the particles and
    /// state are this rank's share), continued to the end.
    pub fn resume(
        plan: &'a RunPlan,
        comm: &'a Comm,
        opts: &'a super::RunOptions,
        cp: Checkpoint,
        bnd: B,
    ) -> Result<RunSummary, String> {
        let st = cp.state;
        let init = super::InitialState {
            parts: cp.parts,
            sim_box: st.sim_box,
        };
        let mut sim = Self::of_particles(plan, comm, opts, init, bnd);
        sim.dt_target = cp.dt_target;
        sim.time = st.time;
        sim.step = st.step;
        sim.clock = super::Clock {
            start: st.block_start,
            len: st.block_len,
            tick: st.tick,
        };
        sim.gravity_done = st.gravity_done;
        sim.rebalance = st.rebalance || !cp.same_ranks;
        if cp.same_ranks {
            sim.split = KeySplit {
                bounds: st.key_split,
            };
            sim.block_work = st.block_work[comm.rank()];
            sim.viscous_heat = st.viscous_heat[comm.rank()];
        } else if comm.is_root() {
            sim.viscous_heat = st.viscous_heat.iter().sum();
        }
        let progress = Progress {
            snapshot: st.next_snapshot as usize,
            marks: DensityMarks::resumed(plan, st.peak_density, st.mark_due, st.mark_stop),
            in_block: st.in_block,
            stop: st.block_stop,
        };
        // Rank 0 writes the diagnostics; a failure there stops every rank.
        let path = opts.out_dir.join("diagnostics.csv");
        let mut csv = None;
        comm.root_ok(|| DiagnosticsCsv::resume(&path, st.step).map(|c| csv = Some(c)))?;
        if opts.verbose {
            eprintln!(
                "restarted from {} at step {}, t = {:.6e}{}",
                checkpoint_path(&opts.out_dir).display(),
                st.step,
                st.time,
                match cp.same_ranks {
                    true => String::new(),
                    false => format!(
                        " (written on {} ranks, spread over {})",
                        st.counts.len(),
                        comm.size()
                    ),
                }
            );
        }
        sim.run_on(csv, progress, RunSummary::default())
    }

    /// After a step: writes a checkpoint when one is due, and returns true
    /// when a stop signal ends the run here. The ranks agree on both in one
    /// reduction.
    pub(super) fn checkpoint_if_due(
        &mut self,
        saving: &mut Saving,
        progress: &Progress,
    ) -> Result<bool, String> {
        let by_time =
            self.comm.is_root() && saving.every.is_some_and(|d| saving.last.elapsed() >= d);
        let local = signals::signal_number() << 1 | by_time as u64;
        let agreed = self.comm.max_u64(local);
        let signal = agreed >> 1;
        let by_steps = saving
            .every_steps
            .is_some_and(|k| self.step.is_multiple_of(k));
        if signal == 0 && agreed & 1 == 0 && !by_steps {
            return Ok(false);
        }
        self.write_checkpoint(progress)?;
        saving.last = Instant::now();
        if signal == 0 {
            return Ok(false);
        }
        let name = signals::signal_name(signal);
        if self.comm.is_root() {
            eprintln!(
                "{name}: stopped after step {} at t = {:.6e}; checkpoint written. \
                 Go on with: consph run --restart {}",
                self.step,
                self.time,
                self.opts.out_dir.display()
            );
        }
        Ok(true)
    }

    /// A new run into a folder that holds an earlier run's checkpoint
    /// removes it, now that its first snapshot has replaced that run's: a
    /// restart from it would mix the two runs.
    pub(super) fn remove_earlier_checkpoint(&self) -> Result<(), String> {
        let path = checkpoint_path(&self.opts.out_dir);
        self.comm.root_ok(|| match path.exists() {
            true => std::fs::remove_file(&path)
                .map_err(|e| format!("cannot remove the earlier run's {}: {e}", path.display())),
            false => Ok(()),
        })
    }

    /// Writes `checkpoint/checkpoint.h5` into the output folder, timed as
    /// `io`.
    fn write_checkpoint(&mut self, progress: &Progress) -> Result<(), String> {
        let t = Instant::now();
        let path = checkpoint_path(&self.opts.out_dir);
        self.make_dir(
            path.parent().expect("a file in a folder"),
            "checkpoint folder",
        )?;
        let loaded = &self.plan.loaded;
        let state = RunState {
            step: self.step,
            time: self.time,
            block_start: self.clock.start,
            block_len: self.clock.len,
            tick: self.clock.tick,
            in_block: progress.in_block,
            block_stop: progress.stop,
            next_snapshot: progress.snapshot as u64,
            rebalance: self.rebalance,
            gravity_done: self.gravity_done,
            peak_density: progress.marks.peak,
            mark_due: progress.marks.due,
            mark_stop: progress.marks.stop,
            sim_box: self.sim_box,
            counts: Vec::new(),
            key_split: self.split.bounds.clone(),
            block_work: Vec::new(),
            viscous_heat: Vec::new(),
            // Absolute, so that a restart from another folder finds the
            // files the scene names beside it.
            scene_path: std::fs::canonicalize(&loaded.path)
                .unwrap_or_else(|_| loaded.path.clone())
                .display()
                .to_string(),
            scene_text: loaded.text.clone(),
            scene_sets: loaded.sets.clone(),
        };
        let parts = self.particles();
        let share = RankShare {
            dt_target: &self.dt_target,
            block_work: self.block_work,
            viscous_heat: self.viscous_heat,
        };
        write_checkpoint(self.comm, &path, &state, &parts, &share).map_err(|e| e.to_string())?;
        self.timers.add("io", t.elapsed().as_secs_f64());
        if self.opts.verbose {
            eprintln!("wrote {} (step {})", path.display(), self.step);
        }
        Ok(())
    }
}
