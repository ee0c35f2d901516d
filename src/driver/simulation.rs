//! `Simulation`: the stages of a step, each with its timer.
//!
//! Until the decomposition lands, every rank holds all particles and the
//! groups are split over ranks in key order (replicated data): each rank
//! solves its share, the results are gathered, and every per-particle value
//! is the same, bit for bit, on any number of ranks and threads.

use super::{InitialState, RunOptions};
use crate::comm::Comm;
use crate::diagnostics::{conserved, pou_stats, Conserved, DiagnosticsCsv, PouStats, Timers};
use crate::domain::{build_groups, sort_order, Group};
use crate::hydro::density::{first_guess, solve_density, DensityParams, DensityReport};
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::io::snapshot::{snapshot_path, write_snapshot, SnapshotMeta};
use crate::kernel::Kernel;
use crate::neighbours::{Boundary, NeighbourTree, SimBox};
use crate::particles::{check_coincident, Particles};
use crate::scene::RunPlan;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::marker::PhantomData;
use std::ops::Range;
use std::time::Instant;

/// What a finished run reports.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Global totals of the last step.
    pub conserved: Conserved,
    /// Partition-of-unity statistics of the last step.
    pub pou: PouStats,
    /// The density stage's work.
    pub density: DensityReport,
    /// Kernel evaluations of the last step, all loops, all ranks.
    pub pair_interactions: u64,
    /// Wall seconds per stage.
    pub timers: Timers,
}

/// A run, generic over kernel and boundary.
pub struct Simulation<'a, K: Kernel, B: Boundary> {
    plan: &'a RunPlan,
    comm: &'a Comm,
    opts: &'a RunOptions,
    bnd: B,
    sim_box: SimBox,
    parts: Particles,
    /// Morton keys of the particles, in their (sorted) order.
    keys: Vec<u64>,
    groups: Vec<Group>,
    /// This rank's share of `groups`.
    own_groups: Range<usize>,
    timers: Timers,
    time: f64,
    _kernel: PhantomData<K>,
}

impl<'a, K: Kernel, B: Boundary> Simulation<'a, K, B> {
    /// A simulation of the plan's initial state.
    pub fn new(
        plan: &'a RunPlan,
        comm: &'a Comm,
        opts: &'a RunOptions,
        init: InitialState,
        bnd: B,
    ) -> Self {
        Simulation {
            plan,
            comm,
            opts,
            bnd,
            sim_box: init.sim_box,
            parts: init.parts,
            keys: Vec::new(),
            groups: Vec::new(),
            own_groups: 0..0,
            timers: Timers::default(),
            time: 0.0,
            _kernel: PhantomData,
        }
    }

    /// The particles of this rank (after `run`: all of them, with results).
    pub fn particles(&self) -> &Particles {
        &self.parts
    }

    /// Runs the density-only pipeline: domain → tree → density → M0 →
    /// output.
    pub fn run(mut self) -> Result<RunSummary, String> {
        let t_step = Instant::now();
        let t = Instant::now();
        let r = self.domain();
        self.comm.all_ok(r)?;
        self.timers.add("domain", t.elapsed().as_secs_f64());

        let t = Instant::now();
        let tree = NeighbourTree::build(&self.groups, &self.sim_box);
        self.timers.add("tree", t.elapsed().as_secs_f64());

        let t = Instant::now();
        let r = self.density(&tree);
        let density = self
            .comm
            .all_ok(r.as_ref().map(|_| ()).map_err(|e| e.clone()))
            .and(r)?;
        self.timers.add("density", t.elapsed().as_secs_f64());

        let t = Instant::now();
        let (pou, pou_pairs) = self.partition_of_unity(&tree);
        self.timers.add("pou", t.elapsed().as_secs_f64());
        drop(tree);

        let own = self.own_particles();
        let cons = conserved(self.comm, &self.parts, own);
        let local_work = density.pair_interactions + pou_pairs;
        let pair_interactions = self.comm.sum_u64(local_work);
        // The most loaded rank's work over the mean.
        let mean_work = pair_interactions as f64 / self.comm.size() as f64;
        let work = Work {
            pair_interactions,
            imbalance: self.comm.max_u64(local_work) as f64 / mean_work.max(1.0),
        };
        let t = Instant::now();
        let r = self.output(&cons, &pou, &work, t_step);
        self.comm.all_ok(r)?;
        self.timers.add("io", t.elapsed().as_secs_f64());
        Ok(RunSummary {
            conserved: cons,
            pou,
            density,
            pair_interactions,
            timers: self.timers,
        })
    }

    /// Key order, coincidence check, groups, and this rank's share.
    fn domain(&mut self) -> Result<(), String> {
        let (keys, order) = sort_order(&self.parts.pos, &self.parts.id, &self.sim_box);
        self.parts.permute(&order);
        check_coincident(&self.parts.pos, &self.parts.id, &keys)?;
        self.keys = keys;
        let size = self.plan.loaded.scene.sph.group_size;
        self.groups = build_groups(&self.keys, &self.parts.pos, size);
        self.own_groups = share(&self.groups, self.comm.rank(), self.comm.size());
        Ok(())
    }

    /// A progress bar over this rank's particles: drawn on rank 0 when
    /// stderr is a terminal, hidden (and nearly free) otherwise.
    fn stage_bar(&self, what: &'static str) -> ProgressBar {
        let n = self.own_particles().len() as u64;
        if !(self.opts.verbose && std::io::stderr().is_terminal()) {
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

    fn own_particles(&self) -> Range<usize> {
        let g = &self.groups[self.own_groups.clone()];
        match (g.first(), g.last()) {
            (Some(a), Some(b)) => a.start..b.end,
            _ => 0..0,
        }
    }

    fn density(&mut self, tree: &NeighbourTree) -> Result<DensityReport, String> {
        let n = self.plan.n_neighbours;
        let h_max = if self.sim_box.periodic {
            0.5 * self.sim_box.min_edge() * (1.0 - 1e-12)
        } else {
            2.0 * self.sim_box.diagonal()
        };
        // Particles without an H (from the IC file) start from their cell's.
        let guess = first_guess(&self.keys, &self.parts.mass, &self.sim_box, n, h_max);
        for (h, g) in self.parts.h.iter_mut().zip(guess) {
            if *h <= 0.0 {
                *h = g;
            }
        }
        let params = DensityParams {
            n_target: n,
            tolerance: self.plan.loaded.scene.sph.h_tolerance,
            h_max,
        };
        let groups = &self.groups[self.own_groups.clone()];
        let bar = self.stage_bar("density: h solve");
        let report = solve_density::<K, B>(&self.bnd, &mut self.parts, groups, tree, &params, &bar)
            .map_err(|e| e.to_string());
        bar.finish_and_clear();
        let report = report?;
        let own = self.own_particles();
        gather_field(self.comm, &mut self.parts.h, own.clone());
        gather_field(self.comm, &mut self.parts.rho, own.clone());
        gather_field(self.comm, &mut self.parts.omega, own.clone());
        gather_counts(self.comm, &mut self.parts.neighbours, own);
        Ok(report)
    }

    fn partition_of_unity(&mut self, tree: &NeighbourTree) -> (PouStats, u64) {
        let groups = &self.groups[self.own_groups.clone()];
        let bar = self.stage_bar("partition of unity");
        let (moments, pairs) =
            partition_of_unity::<K, B>(&self.bnd, &mut self.parts, groups, tree, &bar);
        bar.finish_and_clear();
        let own = self.own_particles();
        gather_field(self.comm, &mut self.parts.m0, own);
        (pou_stats(self.comm, &moments), pairs)
    }

    fn output(
        &self,
        cons: &Conserved,
        pou: &PouStats,
        work: &Work,
        t_step: Instant,
    ) -> Result<(), String> {
        if !self.comm.is_root() {
            return Ok(());
        }
        let dir = &self.opts.out_dir;
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create output folder {}: {e}", dir.display()))?;
        let path = snapshot_path(dir, 0);
        let meta = SnapshotMeta {
            time: self.time,
            sim_box: &self.sim_box,
            units: &self.plan.units,
            params: &self.plan.params,
        };
        let t_io = Instant::now();
        write_snapshot(&path, &self.parts, &meta)?;
        // The row's io time is the snapshot's (the row cannot time itself).
        let mut timers = self.timers.clone();
        timers.add("io", t_io.elapsed().as_secs_f64());
        let mut csv = DiagnosticsCsv::create(&dir.join("diagnostics.csv"))?;
        let mut row = diagnostics_row(0, self.time, 0.0, cons, pou, work);
        for (stage, s) in timers.stages() {
            row.push((format!("wall_{stage}"), *s));
        }
        row.push(("wall_step".into(), t_step.elapsed().as_secs_f64()));
        csv.write_row(&row)?;
        if self.opts.verbose {
            eprintln!("wrote {}", path.display());
        }
        Ok(())
    }
}

/// The work of a step.
struct Work {
    /// Kernel evaluations inside the support, all loops, all ranks.
    pair_interactions: u64,
    /// The most loaded rank's kernel evaluations over the mean.
    imbalance: f64,
}

/// The columns of DESIGN.md §5 (and the decomposition issue's `imbalance`)
/// before the timers.
fn diagnostics_row(
    step: u64,
    time: f64,
    dt: f64,
    c: &Conserved,
    p: &PouStats,
    w: &Work,
) -> Vec<(String, f64)> {
    let cols: [(&str, f64); 28] = [
        ("step", step as f64),
        ("time", time),
        ("dt", dt),
        ("n_particles", c.n_particles as f64),
        ("e_kin", c.e_kin),
        ("e_int", c.e_int),
        ("e_pot", c.e_pot),
        ("e_tot", c.e_tot()),
        ("px", c.p[0]),
        ("py", c.p[1]),
        ("pz", c.p[2]),
        ("lx", c.l[0]),
        ("ly", c.l[1]),
        ("lz", c.l[2]),
        ("rho_max", c.rho_max),
        ("m0_mean", p.m0_mean),
        ("m0_std", p.m0_std),
        ("m0_min", p.m0_min),
        ("m0_max", p.m0_max),
        ("m1_mean", p.m1_mean),
        ("m1_max", p.m1_max),
        ("grad_m0_mean", p.grad_m0_mean),
        ("grad_m0_max", p.grad_m0_max),
        ("neighbours_mean", c.neighbours_mean),
        ("neighbours_min", c.neighbours_min as f64),
        ("neighbours_max", c.neighbours_max as f64),
        ("pair_interactions", w.pair_interactions as f64),
        ("imbalance", w.imbalance),
    ];
    cols.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

/// Rank `rank`'s contiguous share of the groups, balanced by particle count.
fn share(groups: &[Group], rank: usize, size: usize) -> Range<usize> {
    let total = groups.last().map_or(0, |g| g.end);
    let cut = |r: usize| {
        let target = total * r / size;
        groups.partition_point(|g| g.start < target)
    };
    cut(rank)..cut(rank + 1)
}

/// Replaces `v` by the concatenation of every rank's `own` slice.
fn gather_field(comm: &Comm, v: &mut [f64], own: Range<usize>) {
    if comm.size() > 1 {
        let all = comm.all_gather_f64(&v[own]);
        v.copy_from_slice(&all);
    }
}

fn gather_counts(comm: &Comm, v: &mut [u32], own: Range<usize>) {
    if comm.size() > 1 {
        let mine: Vec<f64> = v[own].iter().map(|&c| c as f64).collect();
        let all = comm.all_gather_f64(&mine);
        for (d, s) in v.iter_mut().zip(all) {
            *d = s as u32;
        }
    }
}

impl RunSummary {
    /// Human-readable stage timings and statistics.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for (stage, t) in self.timers.stages() {
            s += &format!("  {stage:<8} {t:9.3} s\n");
        }
        let d = &self.density;
        let n = self.conserved.n_particles.max(1) as f64;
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
