//! `State`: everything a run changes as it goes — the particle store,
//! the decomposition, the clock, the per-particle step targets — and the
//! per-step scratch that one stage leaves for the next ([`Scratch`]).
//! `Ctx`: what a run reads and never changes — the plan, the
//! communicator, the options and the boundary.

use super::RunOptions;
use crate::comm::Comm;
use crate::diagnostics::Timers;
use crate::domain::{Halo, KeySplit};
use crate::hydro::correction::Built;
use crate::hydro::density::DensityReport;
use crate::integrate::Clock;
use crate::math::Vec3;
use crate::neighbours::{NeighbourTree, ScatterTree};
use crate::particles::Particles;
use crate::scene::RunPlan;
use crate::sinks::SinkState;
use crate::space::Group;
use crate::space::SimBox;

/// This rank's particles and the global box.
pub struct InitialState {
    /// This rank's slab of the particles.
    pub parts: Particles,
    /// The box (for open boundaries, the bounding box of all particles).
    pub sim_box: SimBox,
}

/// What a run reads and never changes.
pub struct Ctx<'a, B> {
    /// The resolved scene.
    pub plan: &'a RunPlan,
    /// The ranks.
    pub comm: &'a Comm,
    /// Options of `consph run` outside the scene.
    pub opts: &'a RunOptions,
    /// The boundary (open or periodic), chosen once.
    pub bnd: B,
}

/// Everything a run changes.
pub struct State {
    /// The box (an open box follows the particles' bounding box).
    pub sim_box: SimBox,
    /// This rank's particles and, around them, its ghosts.
    pub parts: Particles,
    /// Where this rank's particles and each rank's ghosts sit in `parts`.
    pub halo: Halo,
    /// The key ranges of the ranks.
    pub split: KeySplit,
    /// Groups of this rank's particles (indices into its own particles).
    pub groups: Vec<Group>,
    /// Where the run is on the block's time line.
    pub clock: Clock,
    /// The time.
    pub time: f64,
    /// Steps taken after the initial state.
    pub step: u64,
    /// Per particle of this rank (store order of the last computation):
    /// the step its criteria and the limiter allow, or for a particle
    /// whose step goes on, the limiter's bound alone (infinite: none).
    pub dt_target: Vec<f64>,
    /// True once gravity has been computed (|a_old| exists for the
    /// relative opening criterion).
    pub gravity_done: bool,
    /// The heat viscosity made on this rank's particles since the start,
    /// counted with the kicks: half a step at each end of a step.
    pub viscous_heat: f64,
    /// Particles the limiter woke in the last step (this rank).
    pub woken: u64,
    /// Particles whose step ended in the last computation (this rank).
    pub n_active: u64,
    /// This rank's work (kernel evaluations and gravity interactions)
    /// since the block began.
    pub block_work: u64,
    /// New key ranges at the next decomposition: at the start, and when
    /// the last block's work was out of balance.
    pub rebalance: bool,
    /// The next decomposition sorts the particles by key: at the start,
    /// and on the first step of each block (`driver/stages/domain.rs`).
    pub sort_due: bool,
    /// Particle updates (active particles summed over the steps and the
    /// ranks) of the steps after the last sort by key.
    pub updates_since_sort: u64,
    /// The sinks (every rank holds all of them; empty without `[sinks]`).
    pub sinks: SinkState,
    /// The step's stage timers.
    pub timers: Timers,
    /// What the stages of this step leave for the later ones.
    pub scratch: Scratch,
}

/// What one stage of a step leaves for the later ones; cleared at the
/// start of each computation, apart from the fields that outlive it (the
/// corrections' operators and the force fields, read by the snapshot).
#[derive(Default)]
pub struct Scratch {
    /// The gather tree over the store (density, partition of unity,
    /// corrections).
    pub tree: Option<NeighbourTree>,
    /// The scatter tree over the store (forces, limiter).
    pub scatter: Option<ScatterTree>,
    /// |∇×v| of this rank's particles (hydrodynamics), for the Balsara
    /// switch. With [`RunPlan::fused_moments`], from the density stage to
    /// the switches stage the active particles' raw sums (and in the
    /// particles' `div_v` and `zeta` too: [`VelocitySums`]), which the
    /// switches stage finishes.
    ///
    /// [`RunPlan::fused_moments`]: RunPlan::fused_moments
    /// [`VelocitySums`]: crate::hydro::density::VelocitySums
    pub curl: Vec<f64>,
    /// The consistency correction's state within a step.
    pub correction: CorrectionState,
    /// With `output.force_fields`, per particle of this rank: the
    /// hydrodynamic acceleration of the last force loop (NaN where the
    /// particle was not active); empty otherwise.
    pub hydro_acc: Vec<Vec3>,
    /// The computation's figures on this rank.
    pub computed: Computed,
    /// The decomposition's figures of the step on this rank.
    pub traffic: Traffic,
    /// The time the drift advanced the clock.
    pub dt: f64,
    /// After the kicks: every particle of every rank is synchronised (the
    /// block ends here).
    pub block_end: bool,
    /// This step's decomposition sorted the particles by the keys of
    /// their current positions (else they keep an earlier sort's order).
    pub sorted: bool,
}

/// What the corrections hold between the stages of a step.
#[derive(Debug, Clone, Default)]
pub struct CorrectionState {
    /// S_a of the rank's own particles, in their order (index − the start
    /// of `halo.local`; 1 for the inactive ones), for the Shepard schemes.
    pub shepard: Vec<f64>,
    /// The operators of the matrix schemes (store index).
    pub built: Built,
    /// Power steps of consistent Shepard in the last step.
    pub shepard_steps: u32,
}

/// What a computation found, on this rank.
#[derive(Debug, Clone, Copy)]
pub struct Computed {
    /// The h solve's work.
    pub density: DensityReport,
    /// Partition-of-unity statistics (all ranks).
    pub pou: crate::diagnostics::PouStats,
    /// Kernel evaluations of every loop.
    pub work: u64,
    /// Gravity interactions (accepted nodes and particle pairs).
    pub gravity: u64,
    /// Active particles whose correction matrix was ill conditioned.
    pub fallbacks: u64,
}

impl Default for Computed {
    fn default() -> Self {
        Computed {
            density: DensityReport::default(),
            pou: crate::diagnostics::PouStats::not_computed(),
            work: 0,
            gravity: 0,
            fallbacks: 0,
        }
    }
}

/// The decomposition's figures of one step, on this rank.
#[derive(Debug, Clone, Copy, Default)]
pub struct Traffic {
    /// Particles sent to other ranks.
    pub migrated: u64,
    /// Halo builds of the h solve.
    pub halo_rounds: u64,
    /// This rank's bytes sent before the step.
    pub bytes_before: u64,
    /// Tree nodes this rank's essential trees sent to other ranks.
    pub exported_nodes: u64,
    /// Particles this rank's essential trees sent to other ranks.
    pub exported_particles: u64,
}

impl State {
    /// A state of these particles in `sim_box`, at t = 0, before any
    /// computation, on `ranks` ranks.
    pub fn new(parts: Particles, sim_box: SimBox, ranks: usize) -> State {
        let n = parts.len();
        State {
            sim_box,
            parts,
            halo: Halo::none(ranks, n),
            split: KeySplit::whole(ranks),
            groups: Vec::new(),
            clock: Clock::at(0.0),
            time: 0.0,
            step: 0,
            dt_target: Vec::new(),
            gravity_done: false,
            viscous_heat: 0.0,
            woken: 0,
            n_active: 0,
            block_work: 0,
            rebalance: true,
            sort_due: true,
            updates_since_sort: 0,
            sinks: SinkState::default(),
            timers: Timers::default(),
            scratch: Scratch::default(),
        }
    }

    /// This rank's particles (copied out of the store, in key order).
    pub fn particles(&self) -> Particles {
        self.halo.locals(&self.parts)
    }

    /// This rank's particles, out of the store, the ghosts cut off in
    /// place (no copy); the store is left empty.
    pub fn take_locals(&mut self) -> Particles {
        let all = std::mem::take(&mut self.parts);
        match self.halo.n_ghosts() {
            0 => all,
            _ => self.halo.into_locals(all),
        }
    }

    /// The store's flags of the particles whose step ends now (ghosts
    /// false).
    pub fn active(&self) -> Vec<bool> {
        let own = self.halo.local.clone();
        let p = &self.parts;
        (0..p.len())
            .map(|i| own.contains(&i) && p.tick_end[i] == self.clock.tick)
            .collect()
    }

    /// The groups (store indices) with a member in `active`.
    pub fn active_groups(&self, active: &[bool]) -> Vec<Group> {
        let shift = self.halo.local.start;
        self.groups
            .iter()
            .map(|g| shifted(g, shift))
            .filter(|g| g.range().any(|i| active[i]))
            .collect()
    }

    /// The rank's groups in store indices.
    pub fn store_own_groups(&self) -> Vec<Group> {
        let shift = self.halo.local.start;
        self.groups.iter().map(|g| shifted(g, shift)).collect()
    }
}

/// `g` with its indices moved by `shift`.
pub fn shifted(g: &Group, shift: usize) -> Group {
    Group {
        start: g.start + shift,
        end: g.end + shift,
        ..*g
    }
}
