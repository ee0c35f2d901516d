//! The domain stage: keys over the global box; new key ranges when the
//! last block's work was out of balance (and at the start, by count);
//! migration; key order; the coincidence check; groups.

use super::Stage;
use crate::comm::Comm;
use crate::diagnostics::StageId;
use crate::domain::{balanced_split, migrate, Halo};
use crate::driver::{Ctx, State};
use crate::kernel::Kernel;
use crate::particles::check_coincident;
use crate::particles::Particles;
use crate::space::Boundary;
use crate::space::{build_groups, curve_key, sort_order};
use crate::space::{extremes, SimBox};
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
    let (mut locals, moved) = migrate(cx.comm, locals, &keys, &st.split);
    st.scratch.traffic.migrated = moved.sent;
    let (keys, order) = sort_order(&locals.pos, &locals.id, &sim_box);
    locals.permute(&order);
    check_coincident(&locals.pos, &locals.id, &keys)?;
    let size = cx.plan.loaded.scene.sph.group_size;
    st.groups = build_groups(&keys, &locals.pos, size);
    st.halo = Halo::none(cx.comm.size(), locals.len());
    st.parts = locals;
    Ok(())
}

/// The open box around every rank's particles.
pub fn global_bounding(comm: &Comm, parts: &Particles) -> SimBox {
    let (lo, hi) = extremes(&parts.pos);
    let lo = lo.map(|x| comm.min_f64(x));
    let hi = hi.map(|x| comm.max_f64(x));
    SimBox::around(lo, hi)
}
