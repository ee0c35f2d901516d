//! The density stage: the h solve over halos. Each round builds the halo
//! for the groups' reaches and solves the groups whose particles end their
//! step now and are still pending; a group whose member outgrew its reach
//! asks for more, and the round repeats for it alone. H, ρ and Ω are then
//! refreshed on the ghosts, and the gather tree over the final store is
//! left for the later stages.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::state::shifted;
use crate::driver::{Ctx, State};
use crate::hydro::density::{first_guess_distributed, solve_density_within, DensityParams, Within};
use crate::kernel::Kernel;
use crate::neighbours::NeighbourTree;
use crate::scene::RunPlan;
use crate::space::{build_groups, chunk_groups, curve_key, Group};
use crate::space::{Boundary, SimBox};
use crate::Result;
use std::marker::PhantomData;

/// A particle's halo first reaches this factor times its starting H: room
/// for the solve's near lists (1.1 H) and for H to grow by a quarter
/// before the halo must be widened.
const HALO_REACH: f64 = 1.4;
/// A particle that outgrew its halo asks for this factor beyond the near
/// list it needed.
const HALO_WIDEN: f64 = 1.25;

/// The h solve with kernel `K`; with `VEL` it also sums the velocity
/// gradients at each particle's final H (ζ's too with `ZETA`), for the
/// viscosity switches ([`RunPlan::fused_moments`]).
pub struct DensityStage<K, const VEL: bool = false, const ZETA: bool = false>(PhantomData<K>);

/// The stage when the plan needs densities: with gas, or without gravity
/// (a density-only scene). Gravity with fixed softening and no gas needs
/// none.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    if !plan.needs_density() {
        return None;
    }
    Some(match (plan.fused_moments(), plan.adaptive_softening()) {
        (false, _) => Box::new(DensityStage::<K>::new()),
        (true, false) => Box::new(DensityStage::<K, true, false>(PhantomData)),
        (true, true) => Box::new(DensityStage::<K, true, true>(PhantomData)),
    })
}

impl<K: Kernel> DensityStage<K> {
    /// The stage.
    pub fn new() -> Self {
        DensityStage(PhantomData)
    }
}

impl<K: Kernel> Default for DensityStage<K> {
    fn default() -> Self {
        Self::new()
    }
}

/// The largest H a particle may take: half the smallest edge of a periodic
/// box (so that no pair meets twice), twice an open box's diagonal.
pub fn h_max(sim_box: &SimBox) -> f64 {
    if sim_box.periodic {
        0.5 * sim_box.min_edge() * (1.0 - 1e-12)
    } else {
        2.0 * sim_box.diagonal()
    }
}

impl<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool> Stage<K, B>
    for DensityStage<K, VEL, ZETA>
{
    fn id(&self) -> StageId {
        StageId::Density
    }

    fn inner(&self) -> &'static [StageId] {
        &[StageId::Halo, StageId::Tree]
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let n = cx.plan.n_neighbours;
        let h_max = h_max(&st.sim_box);
        first_guesses(cx, st, h_max);
        let params = DensityParams {
            n_target: n,
            tolerance: cx.plan.loaded.scene.sph.h_tolerance,
            h_max,
        };
        // Each particle's halo reach: room for its near lists beyond H.
        let one_rank = cx.comm.size() == 1;
        let mut reach: Vec<f64> = st
            .parts
            .h
            .iter()
            .map(|&h| match one_rank {
                true => f64::INFINITY,
                false => HALO_REACH * h.min(h_max),
            })
            .collect();
        // Groups with members still to solve, and those members: the
        // particles whose step ends now.
        let tick = st.clock.tick;
        let mut todo: Vec<bool> = st.parts.tick_end.iter().map(|&t| t == tick).collect();
        let mut pending: Vec<usize> = (0..st.groups.len())
            .filter(|&k| st.groups[k].range().any(|i| todo[i]))
            .collect();
        let bar = cx.stage_bar("density: h solve", st.halo.local.len());
        if VEL {
            st.scratch.curl = vec![0.0; st.halo.local.len()];
        }
        let local_tree = st.timers.time(StageId::Tree, || {
            NeighbourTree::build(&st.groups, &st.sim_box)
        });
        loop {
            st.scratch.traffic.halo_rounds += 1;
            let tree = widen_halo(cx, st, &reach, &pending, &local_tree);
            let own = st.halo.local.clone();
            let groups: Vec<Group> = pending
                .iter()
                .map(|&k| shifted(&st.groups[k], own.start))
                .collect();
            let mut store_reach = vec![0.0; st.parts.len()];
            store_reach[own.clone()].copy_from_slice(&reach);
            let mut store_todo = vec![false; st.parts.len()];
            store_todo[own.clone()].copy_from_slice(&todo);
            let within = Within {
                reach: &store_reach,
                pending: &store_todo,
            };
            let out = solve_density_within::<K, B, VEL, ZETA>(
                &cx.bnd,
                &mut st.parts,
                &groups,
                within,
                &tree,
                &params,
                &bar,
            )
            .map_err(crate::Error::from);
            let out = cx.comm.agree(out)?;
            let c = &mut st.scratch.computed;
            c.density = c.density.merge(out.report);
            // The raw sums, finished by the switches stage (∇·v's and ζ's
            // are in the particles).
            if VEL {
                for (k, i) in own.clone().enumerate() {
                    if todo[k] {
                        st.scratch.curl[k] = out.curl[i];
                    }
                }
            }
            // A member short of neighbours asks for what it lacked, and a
            // margin; it alone is solved again.
            todo.fill(false);
            for &(i, needed) in &out.short {
                reach[i - own.start] = needed * HALO_WIDEN;
                todo[i - own.start] = true;
            }
            pending.retain(|&k| st.groups[k].range().any(|i| todo[i]));
            if cx.comm.max_u64(pending.len() as u64) == 0 {
                bar.finish_and_clear();
                // What the density loop computed, for the loops that read
                // it from neighbours (the M0 pass reads ρ; symmetric force
                // loops will read H and Ω too).
                st.timers.start(StageId::Halo);
                let p = &mut st.parts;
                st.halo
                    .refresh(cx.comm, &mut [&mut p.h, &mut p.rho, &mut p.omega]);
                st.timers.stop();
                st.scratch.computed.work += st.scratch.computed.density.pair_interactions;
                st.scratch.tree = Some(tree);
                return Ok(());
            }
        }
    }
}

/// Particles without an H (from an IC file) start from their cell's.
fn first_guesses<B>(cx: &Ctx<'_, B>, st: &mut State, h_max: f64) {
    let missing = st.parts.h.iter().any(|&h| h <= 0.0) as u64;
    if cx.comm.max_u64(missing) == 0 {
        return;
    }
    let keys: Vec<u64> = st
        .parts
        .pos
        .iter()
        .map(|&x| curve_key(x, &st.sim_box))
        .collect();
    let n = cx.plan.n_neighbours;
    let guess = first_guess_distributed(cx.comm, &keys, &st.sim_box, n, h_max);
    for (h, g) in st.parts.h.iter_mut().zip(guess) {
        if *h <= 0.0 {
            *h = g;
        }
    }
}

/// Widens the halo to hold every particle within `reach[a]` of each member
/// a of the groups `pending`, and returns the tree over ghosts and
/// particles.
fn widen_halo<B: Boundary>(
    cx: &Ctx<'_, B>,
    st: &mut State,
    reach: &[f64],
    pending: &[usize],
    local_tree: &NeighbourTree,
) -> NeighbourTree {
    let groups: Vec<Group> = pending.iter().map(|&k| st.groups[k]).collect();
    st.timers.start(StageId::Halo);
    let store = std::mem::take(&mut st.parts);
    st.parts = st
        .halo
        .widen(cx.comm, &cx.bnd, store, &groups, reach, local_tree);
    st.timers.stop();
    let all = store_groups(cx, st);
    st.timers
        .time(StageId::Tree, || NeighbourTree::build(&all, &st.sim_box))
}

/// Groups over the whole store in index order: the ghosts' runs are cut
/// like the rank's own.
pub fn store_groups<B>(cx: &Ctx<'_, B>, st: &State) -> Vec<Group> {
    let size = cx.plan.loaded.scene.sph.group_size;
    let own = st.halo.local.clone();
    let mut all = ghost_groups(st, 0..own.start, size);
    all.extend(st.groups.iter().map(|g| shifted(g, own.start)));
    all.extend(ghost_groups(st, own.end..st.parts.len(), size));
    all
}

/// Groups of the ghosts in `range` of the store: the leaves of their keys
/// when the particles were sorted at this step, else runs of consecutive
/// ghosts (their order is an earlier sort's).
fn ghost_groups(st: &State, range: std::ops::Range<usize>, size: usize) -> Vec<Group> {
    let pos = &st.parts.pos[range.clone()];
    let groups = match st.scratch.sorted {
        true => {
            let keys: Vec<u64> = pos.iter().map(|&x| curve_key(x, &st.sim_box)).collect();
            build_groups(&keys, pos, size)
        }
        false => chunk_groups(pos, size),
    };
    groups.iter().map(|g| shifted(g, range.start)).collect()
}
