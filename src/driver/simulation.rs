//! `Simulation`: the stages of a step, each with its timer.
//!
//! A run is a sequence of blocks of steps (`time_steps.rs`): at each step
//! the clock moves to the next end of some particle's step and every
//! particle drifts there; then, for the particles whose step ends (the
//! active ones): domain (keys, new key ranges after a block out of
//! balance, migration, key order, groups) → halo and h solve (widened and
//! repeated where H outgrew the halo) → ghost refresh → equation of state →
//! scatter halo → partition of unity and velocity gradients → forces →
//! gravity → next steps (criteria and limiter) → closing kicks →
//! diagnostics → output at the block's end. Each rank holds its own
//! particles and, around them, ghosts in global key order (see [`Halo`]),
//! so every per-particle value is the same, bit for bit, on any number of
//! ranks and threads.

use super::output::{diagnostics_row, Work};
use super::{global_bounding, InitialState, RunOptions};
use crate::comm::Comm;
use crate::diagnostics::{conserved, pou_stats, Conserved, DiagnosticsCsv, PouStats, Timers};
use crate::domain::{
    balanced_split, build_groups, curve_key, migrate, sort_order, Group, Halo, KeySplit,
};
use crate::hydro::correction::CorrectionKind;
use crate::hydro::density::DensityReport;
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::io::snapshot::{snapshot_path, write_snapshot_ranks, ForceRows, SnapshotMeta};
use crate::kernel::Kernel;
use crate::neighbours::{Boundary, NeighbourTree, SimBox};
use crate::particles::{check_coincident, Families, Particles};
use crate::scene::RunPlan;
use crate::with_correction;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::marker::PhantomData;
use std::time::Instant;

#[path = "checkpointing.rs"]
mod checkpointing;
#[path = "correction_stage.rs"]
mod correction_stage;
#[path = "density_marks.rs"]
mod density_marks;
#[path = "density_stage.rs"]
mod density_stage;
#[path = "gravity_stage.rs"]
mod gravity_stage;
#[path = "hydro_stages.rs"]
mod hydro_stages;
#[path = "interpolation.rs"]
mod interpolation;
#[path = "relax.rs"]
mod relax;
#[path = "time_steps.rs"]
mod time_steps;

use checkpointing::Saving;
use correction_stage::CorrectionState;
use density_marks::DensityMarks;
pub use interpolation::{
    append_interpolation_csv, interpolation_csv, InterpolationReport, InterpolationRow,
};
use time_steps::Clock;

pub use relax::{relaxation_plan, star_relaxation_plan, RELAX_STEPS};

/// What a finished run reports.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Global totals of the last step.
    pub conserved: Conserved,
    /// Partition-of-unity statistics of the last step.
    pub pou: PouStats,
    /// The density stage's work in the last step (this rank).
    pub density: DensityReport,
    /// Kernel evaluations of the last step, all loops, all ranks.
    pub pair_interactions: u64,
    /// The last step's decomposition figures.
    pub work: Work,
    /// Steps taken after the initial state.
    pub steps: u64,
    /// Wall seconds per stage, over the whole run.
    pub timers: Timers,
}

/// Where the run loop is: saved in a checkpoint, with the particles.
struct Progress {
    /// The index of the next snapshot.
    snapshot: usize,
    /// The peak densities still watched.
    marks: DensityMarks,
    /// The current block has steps left.
    in_block: bool,
    /// Where the current block must end: the next output, or the end.
    stop: f64,
}

/// A run, generic over kernel and boundary.
pub struct Simulation<'a, K: Kernel, B: Boundary> {
    plan: &'a RunPlan,
    comm: &'a Comm,
    opts: &'a RunOptions,
    bnd: B,
    sim_box: SimBox,
    /// This rank's particles and, around them, its ghosts.
    parts: Particles,
    /// Where this rank's particles and each rank's ghosts sit in `parts`.
    halo: Halo,
    /// The key ranges of the ranks.
    split: KeySplit,
    /// Groups of this rank's particles (indices into `parts`).
    groups: Vec<Group>,
    /// |∇×v| of this rank's particles (hydrodynamics), for the Balsara
    /// switch.
    curl: Vec<f64>,
    /// True once gravity has been computed (|a_old| exists for the
    /// relative opening criterion).
    gravity_done: bool,
    /// Where the run is on the block's time line.
    clock: Clock,
    /// Per particle of this rank (store order of the last computation):
    /// the step its criteria and the limiter allow, or for a particle
    /// whose step goes on, the limiter's bound alone (infinite: none).
    dt_target: Vec<f64>,
    /// With `output.force_fields`, per particle of this rank (store order
    /// of the last computation): the hydrodynamic acceleration of the last
    /// force loop (NaN where the particle was not active); empty otherwise.
    hydro_acc: Vec<crate::math::Vec3>,
    /// The heat viscosity made on this rank's particles since the start,
    /// counted with the kicks: half a step at each end of a step.
    viscous_heat: f64,
    /// Particles the limiter woke in the last step (this rank).
    woken: u64,
    /// Particles whose step ended in the last computation (this rank).
    n_active: u64,
    /// This rank's work (kernel evaluations and gravity interactions)
    /// since the block began.
    block_work: u64,
    /// New key ranges at the next decomposition: at the start, and when
    /// the last block's work was out of balance.
    rebalance: bool,
    /// Per-step timers, and their sum over the run.
    timers: Timers,
    total: Timers,
    time: f64,
    step: u64,
    /// The consistency correction's state within a step.
    correction: CorrectionState,
    _kernel: PhantomData<K>,
}

/// What [`Simulation::compute`] found, on this rank.
#[derive(Debug, Clone, Copy)]
struct Computed {
    density: DensityReport,
    pou: PouStats,
    /// Kernel evaluations of every loop.
    work: u64,
    /// Gravity interactions (accepted nodes and particle pairs).
    gravity: u64,
    /// Active particles whose correction matrix was ill conditioned.
    fallbacks: u64,
}

/// The decomposition's figures of one step, on this rank.
#[derive(Debug, Clone, Copy, Default)]
struct Traffic {
    migrated: u64,
    halo_rounds: u64,
    bytes_before: u64,
}

impl<'a, K: Kernel, B: Boundary> Simulation<'a, K, B> {
    /// A simulation of this rank's slab of the initial state.
    pub fn new(
        plan: &'a RunPlan,
        comm: &'a Comm,
        opts: &'a RunOptions,
        init: InitialState,
        bnd: B,
    ) -> Self {
        let mut init = init;
        if let Some(h) = &plan.hydro {
            init.parts.alpha.fill(h.viscosity.alpha_start());
        }
        Self::of_particles(plan, comm, opts, init, bnd)
    }

    /// A simulation of these particles as they are.
    fn of_particles(
        plan: &'a RunPlan,
        comm: &'a Comm,
        opts: &'a RunOptions,
        init: InitialState,
        bnd: B,
    ) -> Self {
        let mut timers = Timers::default();
        for s in &plan.pipeline {
            timers.add(s.name(), 0.0);
        }
        let n = init.parts.len();
        Simulation {
            plan,
            comm,
            opts,
            bnd,
            sim_box: init.sim_box,
            parts: (init.parts)
                .with_families(Families::of(plan.hydro.is_some(), plan.gravity.is_some())),
            halo: Halo::none(comm.size(), n),
            split: KeySplit::whole(comm.size()),
            groups: Vec::new(),
            curl: Vec::new(),
            gravity_done: false,
            clock: Clock::at(0.0),
            dt_target: Vec::new(),
            hydro_acc: Vec::new(),
            viscous_heat: 0.0,
            correction: CorrectionState::default(),
            woken: 0,
            n_active: 0,
            block_work: 0,
            rebalance: true,
            total: timers.clone(),
            timers,
            time: 0.0,
            step: 0,
            _kernel: PhantomData,
        }
    }

    /// This rank's particles (after `run`: with their results), in global
    /// key order.
    pub fn particles(&self) -> Particles {
        self.halo.locals(&self.parts)
    }

    /// Runs the initial state and then every step to `time.end`: blocks
    /// of steps ([`time_steps`]), each ending where every particle is
    /// synchronised, at an output time or before. A checkpoint is written
    /// when one is due (`checkpointing.rs`); after a stop signal the run
    /// returns there.
    pub fn run(mut self) -> Result<RunSummary, String> {
        // Created with the first output, so that a run refused in its
        // first step leaves nothing behind.
        let mut csv: Option<DiagnosticsCsv> = None;
        let t_step = Instant::now();
        let mut traffic = self.traffic();
        let c = self.compute(&mut traffic)?;
        let summary = self.report(&mut csv, 0.0, &c, Some(0), t_step, traffic)?;
        self.remove_earlier_checkpoint()?;
        let progress = Progress {
            snapshot: 1,
            marks: DensityMarks::of(self.plan),
            in_block: false,
            stop: 0.0,
        };
        self.run_on(csv, progress, summary)
    }

    /// The steps from `progress` on.
    fn run_on(
        mut self,
        mut csv: Option<DiagnosticsCsv>,
        mut progress: Progress,
        mut summary: RunSummary,
    ) -> Result<RunSummary, String> {
        let scene = &self.plan.loaded.scene;
        let (time, output) = (&scene.time, &scene.output);
        let bar = self.run_bar();
        let mut saving = Saving::of(output);
        loop {
            if !progress.in_block {
                progress.stop = output.next_snapshot_after(self.time).min(time.end);
                self.rebalance_after_block();
                if progress.marks.stop || !self.begin_block(progress.stop) {
                    break;
                }
                progress.in_block = true;
            }
            summary = self.step(&mut csv, &mut progress)?;
            bar.set_position((1000.0 * self.time / time.end).round() as u64);
            bar.set_message(format!("step {} t = {:.4e}", self.step, self.time));
            if self.checkpoint_if_due(&mut saving, &progress)? {
                break;
            }
        }
        if progress.marks.stop && self.comm.is_root() && self.opts.verbose {
            eprintln!(
                "peak density {:.4e} g/cm³ passed time.stop_density_g_cm3 at t = {:.6e}",
                summary.conserved.rho_max * self.plan.units.density_cgs(),
                self.time
            );
        }
        bar.finish_and_clear();
        self.flush_timers();
        summary.steps = self.step;
        summary.timers = self.total;
        Ok(summary)
    }

    /// One step: the clock to the next end of a step, the computation for
    /// the particles whose step ends, their closing kicks and next steps,
    /// diagnostics, and the snapshots due (at an output time, or where the
    /// peak density passed a mark: then every particle is synchronised at
    /// the next end of the finest step, and written there).
    fn step(
        &mut self,
        csv: &mut Option<DiagnosticsCsv>,
        progress: &mut Progress,
    ) -> Result<RunSummary, String> {
        self.flush_timers();
        let t_step = Instant::now();
        let mut traffic = self.traffic();
        let t = Instant::now();
        let dt = self.advance();
        self.timers.add("drift", t.elapsed().as_secs_f64());
        self.step += 1;
        let c = self.compute(&mut traffic)?;
        let t = Instant::now();
        self.close_kicks();
        let end = self.clock.at_block_end() || self.synchronised();
        if !end {
            self.next_steps();
        }
        self.timers.add("kick", t.elapsed().as_secs_f64());
        let r = self.check_finite();
        if self.comm.all_ok(r.clone()).is_err() {
            return Err(self.emergency(r));
        }
        let marks = &mut progress.marks;
        let at_output = end && (self.time >= progress.stop * (1.0 - 1e-12) || marks.due);
        let index = at_output.then_some(progress.snapshot);
        let summary = self.report(csv, dt, &c, index, t_step, traffic)?;
        progress.snapshot += at_output as usize;
        marks.due &= !at_output;
        if marks.pass(summary.conserved.rho_max) {
            if end {
                if !at_output {
                    self.write_snapshot(progress.snapshot)?;
                    progress.snapshot += 1;
                }
            } else {
                marks.due = true;
                self.synchronise();
            }
        }
        progress.in_block = !end;
        Ok(summary)
    }

    /// At the end of a block: new key ranges at the next decomposition
    /// when the block's work was out of balance over the ranks.
    fn rebalance_after_block(&mut self) {
        let work = std::mem::take(&mut self.block_work);
        let mean = self.comm.sum_u64(work) as f64 / self.comm.size() as f64;
        let imbalance = self.comm.max_u64(work) as f64 / mean.max(1.0);
        self.rebalance |= imbalance > self.plan.loaded.scene.domain.max_imbalance;
    }

    fn traffic(&self) -> Traffic {
        Traffic {
            bytes_before: self.comm.bytes_sent(),
            ..Traffic::default()
        }
    }

    /// Adds the step's timers to the run's, and zeroes them.
    fn flush_timers(&mut self) {
        for (s, v) in self.timers.stages() {
            self.total.add(s, *v);
        }
        self.timers.reset();
    }

    /// The state at the current positions, for the particles whose step
    /// ends now (the active ones; all of them at the start): domain, halo
    /// and density, and with hydrodynamics the equation of state, the
    /// scatter halo, the velocity gradients and the forces; gravity; the
    /// partition of unity always; and each active particle's next step
    /// (`dt_target`), with the limiter.
    fn compute(&mut self, traffic: &mut Traffic) -> Result<Computed, String> {
        let t = Instant::now();
        let r = self.domain(traffic);
        self.comm.all_ok(r)?;
        self.timers.add("domain", t.elapsed().as_secs_f64());
        self.dt_target = vec![f64::INFINITY; self.halo.local.len()];
        let tick = self.clock.tick;
        self.n_active = self.parts.tick_end.iter().filter(|&&t| t == tick).count() as u64;
        if !self.plan.needs_density() {
            // Gravity alone, with fixed softening: nothing needs densities.
            let gravity = self.gravity();
            self.acceleration_dt();
            return Ok(Computed {
                density: DensityReport::default(),
                pou: PouStats::not_computed(),
                work: 0,
                gravity,
                fallbacks: 0,
            });
        }

        let t = Instant::now();
        let (density, tree) = self.density(traffic)?;
        // The halo's share is timed apart.
        let halo_time = self.timers.get("halo") + self.timers.get("tree");
        self.timers
            .add("density", t.elapsed().as_secs_f64() - halo_time);
        let correction = self.plan.loaded.scene.sph.correction().kind;
        let shepard_pairs = match correction.shepard() {
            true => self.shepard_stage(&tree),
            false => 0,
        };
        let Some(hydro) = self.plan.hydro.as_ref() else {
            let t = Instant::now();
            let pou_pairs = self.partition_of_unity::<false, false>(&tree);
            self.shepard_m0();
            let pou = self.pou_stats();
            self.timers.add("pou", t.elapsed().as_secs_f64());
            return Ok(Computed {
                density,
                pou,
                work: density.pair_interactions + shepard_pairs + pou_pairs,
                gravity: 0,
                fallbacks: 0,
            });
        };
        let t = Instant::now();
        self.equation_of_state(&hydro.eos);
        self.timers.add("eos", t.elapsed().as_secs_f64());
        drop(tree);
        let (tree, scatter) = self.scatter_halo();
        let t = Instant::now();
        let pou_pairs = match self.plan.adaptive_softening() {
            true => self.partition_of_unity::<true, true>(&tree),
            false => self.partition_of_unity::<true, false>(&tree),
        };
        self.shepard_m0();
        self.viscosity_switch(&hydro.viscosity);
        let pou = self.pou_stats();
        self.timers.add("pou", t.elapsed().as_secs_f64());
        let corr_pairs = with_correction!(correction, C => self.correction_stage::<C>(&tree));
        drop(tree);
        let t = Instant::now();
        let force_pairs = self.forces(&scatter, &hydro.viscosity);
        self.timers.add("force", t.elapsed().as_secs_f64());
        let gravity = self.gravity();
        self.acceleration_dt();
        let t = Instant::now();
        self.limit_steps(&scatter);
        self.timers.add("kick", t.elapsed().as_secs_f64());
        Ok(Computed {
            density,
            pou,
            work: density.pair_interactions + shepard_pairs + pou_pairs + corr_pairs + force_pairs,
            gravity,
            fallbacks: self.correction.built.fallbacks,
        })
    }

    /// Diagnostics of the state after a step of `dt` (the work of
    /// [`compute`](Self::compute)), and snapshot `snapshot` when given.
    fn report(
        &mut self,
        csv: &mut Option<DiagnosticsCsv>,
        dt: f64,
        c: &Computed,
        snapshot: Option<usize>,
        t_step: Instant,
        traffic: Traffic,
    ) -> Result<RunSummary, String> {
        let own = self.halo.local.clone();
        let cons = conserved(self.comm, &self.parts, own);
        // This rank's work: every kernel evaluation, also those of groups
        // that outgrew the halo and were solved again.
        let pair_interactions = self.comm.sum_u64(c.work);
        let gravity_interactions = self.comm.sum_u64(c.gravity);
        let all = pair_interactions + gravity_interactions;
        let mean_work = all as f64 / self.comm.size() as f64;
        let imbalance = self.comm.max_u64(c.work + c.gravity) as f64 / mean_work.max(1.0);
        self.block_work += c.work + c.gravity;
        let work = Work {
            pair_interactions,
            gravity_interactions,
            imbalance,
            ghosts: self.comm.sum_u64(self.halo.n_ghosts() as u64),
            halo_rounds: traffic.halo_rounds,
            migrated: self.comm.sum_u64(traffic.migrated),
            bytes_sent: self
                .comm
                .sum_u64(self.comm.bytes_sent() - traffic.bytes_before),
        };
        if let Some(index) = snapshot {
            self.write_snapshot(index)?;
        }
        let every = self.plan.loaded.scene.output.diagnostics_every;
        if self.step.is_multiple_of(every) {
            // Time bins: with forces, the particles per bin and those
            // whose step ended (all of them at the start).
            let bins = self.plan.has_forces().then(|| self.bin_counts());
            let woken = self.comm.sum_u64(self.woken);
            // With hydrodynamics: the heat viscosity made since the start
            // (kept in u by an ideal gas, lost by a barotropic one).
            let viscous_heat = self
                .plan
                .hydro
                .is_some()
                .then(|| self.comm.sum_f64(self.viscous_heat));
            let fallbacks = self.comm.sum_u64(c.fallbacks);
            let shepard_steps = (self.plan.loaded.scene.sph.correction().kind
                == CorrectionKind::ConsistentShepard)
                .then_some(self.correction.shepard_steps);
            // Every particle's energies are of this time only where every
            // step ended: elsewhere the inactive particles' potentials are
            // those of their last force computation, and e_pot and e_tot
            // are left out (NaN) rather than mixing times.
            let synchronised = bins
                .as_ref()
                .is_none_or(|(_, active)| *active == cons.n_particles);
            if self.comm.is_root() {
                let mut row =
                    diagnostics_row(self.step, self.time, dt, &cons, &c.pou, &work, synchronised);
                if let Some(heat) = viscous_heat {
                    row.push(("e_visc".into(), heat));
                }
                row.push(("correction_fallbacks".into(), fallbacks as f64));
                if let Some(steps) = shepard_steps {
                    row.push(("shepard_iterations".into(), steps as f64));
                }
                if let Some((counts, active)) = bins {
                    row.push(("n_active".into(), active as f64));
                    row.push(("n_woken".into(), woken as f64));
                    for (k, n) in counts.iter().enumerate() {
                        row.push((format!("bin_{k:02}"), *n as f64));
                    }
                }
                // The pipeline's stages, so that every row has the
                // header's columns (a stage timed outside its pipeline,
                // as the kicks of a scene without forces, is not one).
                for st in &self.plan.pipeline {
                    row.push((format!("wall_{}", st.name()), self.timers.get(st.name())));
                }
                row.push(("wall_step".into(), t_step.elapsed().as_secs_f64()));
                let r = match csv {
                    Some(c) => c.write_row(&row),
                    None => DiagnosticsCsv::create(&self.opts.out_dir.join("diagnostics.csv"))
                        .and_then(|c| csv.insert(c).write_row(&row)),
                };
                // Only rank 0 writes; a failure there stops every rank.
                self.comm.all_ok(r)?;
            } else {
                self.comm.all_ok(Ok(()))?;
            }
        }
        Ok(RunSummary {
            conserved: cons,
            pou: c.pou,
            density: global_report(self.comm, &c.density),
            pair_interactions,
            work,
            steps: self.step,
            timers: Timers::default(),
        })
    }

    /// Snapshot `index` into the output folder, timed as `io`.
    fn write_snapshot(&mut self, index: usize) -> Result<(), String> {
        let t = Instant::now();
        self.make_dir(&self.opts.out_dir, "output folder")?;
        self.snapshot(index)?;
        self.timers.add("io", t.elapsed().as_secs_f64());
        Ok(())
    }

    /// This rank's particles, out of the store (without a copy when there
    /// are no ghosts); the store is left empty.
    fn take_locals(&mut self) -> Particles {
        let p = match self.halo.n_ghosts() {
            0 => std::mem::take(&mut self.parts),
            _ => self.halo.locals(&self.parts),
        };
        self.parts = Particles::default();
        p
    }

    /// Creates folder `dir` (rank 0; `what` names it in the error),
    /// agreed by every rank.
    fn make_dir(&self, dir: &std::path::Path, what: &str) -> Result<(), String> {
        self.comm.root_ok(|| {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {what} {}: {e}", dir.display()))
        })
    }

    /// Keys over the global box; new key ranges when the last step's work
    /// was out of balance (and at the start, by count); migration; key
    /// order; coincidence check; groups.
    fn domain(&mut self, traffic: &mut Traffic) -> Result<(), String> {
        let mut locals = self.take_locals();
        if !self.sim_box.periodic {
            self.sim_box = global_bounding(self.comm, &locals);
        }
        let rebalance = std::mem::take(&mut self.rebalance);
        // Migration needs each particle's key; the split needs them in
        // order, and only then are the particles sorted twice.
        let keys: Vec<u64> = match rebalance {
            true => {
                let (keys, order) = sort_order(&locals.pos, &locals.id, &self.sim_box);
                locals.permute(&order);
                keys
            }
            false => locals
                .pos
                .par_iter()
                .map(|&x| curve_key(x, &self.sim_box))
                .collect(),
        };
        if rebalance {
            // Weight: the particle's kernel evaluations of its last step
            // (none at the start, where the count decides), times its
            // steps per block.
            let weights: Vec<u64> = (0..locals.len())
                .map(|i| (1 + locals.work[i]) << locals.time_bin[i])
                .collect();
            self.split = balanced_split(self.comm, &keys, &weights);
        }
        let (mut locals, moved) = migrate(self.comm, locals, &keys, &self.split);
        traffic.migrated = moved.sent;
        let (keys, order) = sort_order(&locals.pos, &locals.id, &self.sim_box);
        locals.permute(&order);
        check_coincident(&locals.pos, &locals.id, &keys).map_err(|e| e.to_string())?;
        let size = self.plan.loaded.scene.sph.group_size;
        self.groups = build_groups(&keys, &locals.pos, size);
        self.halo = Halo::none(self.comm.size(), locals.len());
        self.parts = locals;
        Ok(())
    }

    /// A progress bar over this rank's particles: drawn on rank 0 when
    /// stderr is a terminal, hidden (and nearly free) otherwise.
    fn stage_bar(&self, what: &'static str) -> ProgressBar {
        let n = self.halo.local.len() as u64;
        // A run of many steps shows one bar over time instead.
        let stepping = self.plan.loaded.scene.time.end > 0.0;
        if !self.shows_bars() || stepping {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(n);
        bar.set_style(
            ProgressStyle::with_template(
                "  {msg:<20} [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}",
            )
            .expect("valid template"),
        );
        bar.set_message(what);
        bar
    }

    /// Bars are drawn on rank 0 of a verbose run when stderr is a terminal.
    fn shows_bars(&self) -> bool {
        self.opts.verbose && self.comm.is_root() && std::io::stderr().is_terminal()
    }

    /// The bar over simulated time of a run with steps (hidden when bars
    /// are not shown): position in thousandths of `time.end`.
    fn run_bar(&self) -> ProgressBar {
        let end = self.plan.loaded.scene.time.end;
        if !self.shows_bars() || end <= 0.0 {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template(
                "  [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}  {msg}",
            )
            .expect("valid template"),
        );
        bar
    }

    /// M0, G and M1 of this rank's active particles (stored in the
    /// particles); with `VEL` also ∇·v (in `div_v`) and |∇×v| (kept for
    /// the viscosity switch). Returns the kernel evaluations.
    fn partition_of_unity<const VEL: bool, const ZETA: bool>(
        &mut self,
        tree: &NeighbourTree,
    ) -> u64 {
        let own = self.halo.local.clone();
        let active = self.active();
        let groups = self.active_groups(&active);
        let bar = self.stage_bar("partition of unity");
        let (moments, pairs) = partition_of_unity::<K, B, VEL, ZETA>(
            &self.bnd,
            &mut self.parts,
            &groups,
            &active,
            tree,
            &bar,
        );
        bar.finish_and_clear();
        if VEL {
            self.curl = vec![0.0; own.len()];
            let members = groups.iter().flat_map(|g| g.range());
            for (i, m) in members.zip(&moments) {
                self.curl[i - own.start] = m.curl_sum;
            }
        }
        pairs
    }

    /// Writes this rank's particles to the snapshot `path` (with the force
    /// fields of `output.force_fields`).
    fn write_snapshot_file(&self, path: &std::path::Path) -> Result<(), String> {
        let (hydro_acc, used) = self.force_field_rows();
        let meta = SnapshotMeta {
            time: self.time,
            sim_box: &self.sim_box,
            units: &self.plan.units,
            params: &self.plan.params,
            gravity: self.plan.gravity.is_some(),
            force: self
                .plan
                .loaded
                .scene
                .output
                .force_fields
                .then(|| ForceRows {
                    hydro_acc: &hydro_acc,
                    correction_used: used.as_deref(),
                }),
        };
        write_snapshot_ranks(self.comm, path, &self.particles(), &meta)
    }

    /// The rows of `output.force_fields` that the particles do not hold,
    /// in the order of [`particles`](Self::particles): the hydrodynamic
    /// acceleration (NaN where none was computed) and, with a matrix
    /// correction, the flag of each particle's operator (empty without
    /// the key).
    fn force_field_rows(&self) -> (Vec<crate::math::Vec3>, Option<Vec<u8>>) {
        if !self.plan.loaded.scene.output.force_fields {
            return (Vec::new(), None);
        }
        let own = self.halo.local.clone();
        let hydro_acc = match self.hydro_acc.len() == own.len() {
            true => self.hydro_acc.clone(),
            false => vec![[f64::NAN; 3]; own.len()],
        };
        let kind = self.plan.loaded.scene.sph.correction().kind;
        let matrix = !matches!(
            kind,
            CorrectionKind::None | CorrectionKind::Shepard | CorrectionKind::ConsistentShepard
        );
        // `FLAG + C::WIDTH` floats per store index, the flag first (none
        // built: empty).
        let (data, n) = (&self.correction.built.data, self.parts.len());
        let stride = match n > 0 && data.len() % n == 0 {
            true => data.len() / n,
            false => 0,
        };
        let used = matrix.then(|| {
            own.map(|i| (stride > 0 && data[i * stride] == 1.0) as u8)
                .collect()
        });
        (hydro_acc, used)
    }

    /// The groups (store indices) with a member in `active`.
    fn active_groups(&self, active: &[bool]) -> Vec<Group> {
        let shift = self.halo.local.start;
        self.groups
            .iter()
            .map(|g| shifted(g, shift))
            .filter(|g| g.range().any(|i| active[i]))
            .collect()
    }

    /// The partition-of-unity statistics over every particle of every
    /// rank, each with the moments of its last step.
    fn pou_stats(&self) -> PouStats {
        pou_stats(self.comm, &self.parts, self.halo.local.clone())
    }

    /// Snapshot `index` from every rank's particles, rows in global key
    /// order.
    fn snapshot(&self, index: usize) -> Result<(), String> {
        let path = snapshot_path(&self.opts.out_dir, index);
        self.write_snapshot_file(&path)?;
        if self.opts.verbose && self.comm.is_root() {
            eprintln!("wrote {}", path.display());
        }
        Ok(())
    }
}

/// The density report summed over ranks.
fn global_report(comm: &Comm, r: &DensityReport) -> DensityReport {
    let s = comm.sum_u64s(&[
        r.pair_interactions,
        r.candidates,
        r.queries,
        r.near_lists,
        r.total_iterations,
    ]);
    DensityReport {
        pair_interactions: s[0],
        candidates: s[1],
        queries: s[2],
        near_lists: s[3],
        total_iterations: s[4],
        max_iterations: comm.max_u64(r.max_iterations as u64) as u32,
    }
}

/// `g` with its indices moved by `shift`.
fn shifted(g: &Group, shift: usize) -> Group {
    Group {
        start: g.start + shift,
        end: g.end + shift,
        ..*g
    }
}

impl RunSummary {
    /// Human-readable stage timings and statistics.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for (stage, t) in self.timers.stages() {
            s += &format!("  {stage:<8} {t:9.3} s\n");
        }
        let w = &self.work;
        s += &format!(
            "  decomposition: imbalance {:.3}, {} ghosts, {} halo rounds, {} migrated, {:.3e} bytes sent\n",
            w.imbalance, w.ghosts, w.halo_rounds, w.migrated, w.bytes_sent as f64
        );
        let d = &self.density;
        let n = self.conserved.n_particles.max(1) as f64;
        if self.work.gravity_interactions > 0 {
            s += &format!(
                "  gravity: {:.0} interactions per particle, E_pot = {:.6e}\n",
                self.work.gravity_interactions as f64 / n,
                self.conserved.e_pot
            );
        }
        if self.pou.m0_mean.is_nan() {
            // No density loop (gravity only, fixed softening).
            return s;
        }
        s += &format!(
            "  h solve: {:.2} iterations per particle (max {}), {:.3e} pair evaluations in all\n",
            d.total_iterations as f64 / n,
            d.max_iterations,
            self.pair_interactions as f64
        );
        let p = &self.pou;
        s += &format!(
            "  M0 mean {:.6} σ {:.3e} [{:.6}, {:.6}]   G mean {:.3e}   M1 mean {:.3e}\n",
            p.m0_mean, p.m0_std, p.m0_min, p.m0_max, p.grad_m0_mean, p.m1_mean
        );
        s += &format!(
            "  neighbours mean {:.1} [{}, {}]\n",
            self.conserved.neighbours_mean,
            self.conserved.neighbours_min,
            self.conserved.neighbours_max
        );
        s
    }
}
