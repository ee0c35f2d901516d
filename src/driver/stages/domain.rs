//! The domain stage: keys over the global box; new key ranges when the
//! last block's work was out of balance (and at the start, by count);
//! migration; key order; the coincidence check; groups.
//!
//! All of that only when the particles are due to be sorted again: on the
//! first step of a block, at a rebalance, and once the particle updates
//! since the last sort pass `domain.sort_after` × N. On the steps in
//! between (with individual time steps, most of a block's steps, each
//! with few active particles) every particle keeps its rank and its place
//! in the store, so the global order stays the last sort's (key, ID) order
//! on any number of ranks and the sums over neighbours stay rank
//! invariant; only the groups' boxes follow the drift. (The choice is made
//! from global counts, the same on any number of ranks: a rebalance comes
//! only at a block's first step or at a restart on other ranks.)

use super::Stage;
use crate::comm::Comm;
use crate::diagnostics::StageId;
use crate::domain::{balanced_split, migrate, Halo};
use crate::driver::{Ctx, State};
use crate::kernel::Kernel;
use crate::particles::check_coincident;
use crate::particles::Particles;
use crate::space::Boundary;
use crate::space::{build_groups, chunk_groups, curve_key, refit_groups};
use crate::space::{extremes, SimBox};
use crate::space::{sort_by_keys, sort_order};
use crate::Result;
use rayon::prelude::*;

/// Keys, key ranges, migration, key order, groups.
pub struct DomainStage;

impl<K: Kernel, B: Boundary> Stage<K, B> for DomainStage {
    fn id(&self) -> StageId {
        StageId::Domain
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let r = decompose(cx, st);
        cx.comm.all_ok(r)?;
        // Every later stage of the computation starts from here.
        st.dt_target = vec![f64::INFINITY; st.halo.local.len()];
        let tick = st.clock.tick;
        st.n_active = st.parts.tick_end.iter().filter(|&&t| t == tick).count() as u64;
        Ok(())
    }
}

/// The decomposition of this rank's particles (see the module doc).
fn decompose<B>(cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
    let mut locals = st.take_locals();
    if !st.sim_box.periodic {
        st.sim_box = global_bounding(cx.comm, &locals);
    }
    let tick = st.clock.tick;
    let active = locals.tick_end.iter().filter(|&&t| t == tick).count() as u64;
    let sums = cx.comm.sum_u64s(&[active, locals.len() as u64]);
    let (updates, n_total) = (sums[0], sums[1]);
    let due = (st.updates_since_sort + updates) as f64
        >= cx.plan.loaded.scene.domain.sort_after * n_total as f64;
    st.scratch.sorted = std::mem::take(&mut st.sort_due) || st.rebalance || due;
    if !st.scratch.sorted {
        st.updates_since_sort += updates;
        keep_places(cx, st, locals);
        return Ok(());
    }
    st.updates_since_sort = 0;
    let rebalance = std::mem::take(&mut st.rebalance);
    // Migration needs each particle's key; the split needs them in
    // order, and only then are the particles sorted twice.
    let sim_box = st.sim_box;
    let keys: Vec<u64> = match rebalance {
        true => {
            let (keys, order) = sort_order(&locals.pos, &locals.id, &sim_box);
            locals.permute(&order);
            keys
        }
        false => locals
            .pos
            .par_iter()
            .map(|&x| curve_key(x, &sim_box))
            .collect(),
    };
    if rebalance {
        // Weight: the particle's kernel evaluations of its last step
        // (none at the start, where the count decides), times its
        // steps per block.
        let weights: Vec<u64> = (0..locals.len())
            .map(|i| (1 + locals.work[i]) << locals.time_bin[i])
            .collect();
        st.split = balanced_split(cx.comm, &keys, &weights);
    }
    let (mut locals, mut keys, moved) = migrate(cx.comm, locals, &keys, &st.split);
    st.scratch.traffic.migrated = moved.sent;
    // The kept particles' keys travel through the migration; only the
    // received ones' are computed (the same function of the same
    // position, so the same keys).
    let received = &locals.pos[keys.len()..];
    keys.par_extend(received.par_iter().map(|&x| curve_key(x, &sim_box)));
    let (keys, order) = sort_by_keys(&keys, &locals.id);
    locals.permute(&order);
    check_coincident(&locals.pos, &locals.id, &keys)?;
    let size = cx.plan.loaded.scene.sph.group_size;
    st.groups = build_groups(&keys, &locals.pos, size);
    st.halo = Halo::none(cx.comm.size(), locals.len());
    st.parts = locals;
    Ok(())
}

/// A step between sorts: the particles stay where they are, no message
/// is sent, and the groups' runs keep their members with boxes refitted to
/// the drifted positions (after a restart, which keeps no groups, runs of
/// consecutive particles are cut).
fn keep_places<B>(cx: &Ctx<'_, B>, st: &mut State, locals: Particles) {
    st.scratch.traffic.migrated = 0;
    let covered = st.groups.last().map(|g| g.end) == Some(locals.len());
    match covered {
        true => refit_groups(&mut st.groups, &locals.pos),
        false => st.groups = chunk_groups(&locals.pos, cx.plan.loaded.scene.sph.group_size),
    }
    st.halo = Halo::none(cx.comm.size(), locals.len());
    st.parts = locals;
}

/// The open box around every rank's particles.
pub fn global_bounding(comm: &Comm, parts: &Particles) -> SimBox {
    let (lo, hi) = extremes(&parts.pos);
    let lo = lo.map(|x| comm.min_f64(x));
    let hi = hi.map(|x| comm.max_f64(x));
    SimBox::around(lo, hi)
}
