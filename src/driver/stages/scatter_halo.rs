//! The scatter halo (gas only): the ghosts whose own H reaches this rank
//! (the scatter side of the force loop) are added, every field the later
//! loops read is refreshed on the ghosts, and the gather and scatter trees
//! over the new store are left for the later stages.

use super::density::store_groups;
use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::kernel::Kernel;
use crate::neighbours::{NeighbourTree, ScatterTree};
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;

/// The scatter halo.
struct ScatterHaloStage;

/// The stage of a scene with gas.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    plan.hydro.as_ref()?;
    Some(Box::new(ScatterHaloStage))
}

impl<K: Kernel, B: Boundary> Stage<K, B> for ScatterHaloStage {
    fn id(&self) -> StageId {
        StageId::Halo
    }

    fn inner(&self) -> &'static [StageId] {
        &[StageId::Tree]
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        // The density stage's tree is of the store before the new ghosts.
        st.scratch.tree = None;
        let store = std::mem::take(&mut st.parts);
        // Only the groups with a particle at the end of its step.
        let own = st.halo.local.clone();
        let tick = st.clock.tick;
        let active: Vec<_> = st
            .groups
            .iter()
            .filter(|g| g.range().any(|i| store.tick_end[own.start + i] == tick))
            .copied()
            .collect();
        st.parts = st
            .halo
            .widen_scatter(cx.comm, &cx.bnd, store, &active, &st.groups);
        let p = &mut st.parts;
        // Velocities travel with the ghosts (the owners' drift is done).
        st.halo.refresh(
            cx.comm,
            &mut [
                &mut p.h,
                &mut p.rho,
                &mut p.omega,
                &mut p.pressure,
                &mut p.sound_speed,
                &mut p.u,
                &mut p.alpha,
            ],
        );
        st.timers.start(StageId::Tree);
        let all = store_groups(cx, st);
        st.scratch.tree = Some(NeighbourTree::build(&all, &st.sim_box));
        st.scratch.scatter = Some(ScatterTree::build(&all, &st.parts.h));
        st.timers.stop();
        Ok(())
    }
}
