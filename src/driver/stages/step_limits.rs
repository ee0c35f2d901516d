//! The step criteria that follow every force (scenes with forces): the
//! acceleration criterion, C sqrt(L / |a|) with C the Courant factor and L
//! the support radius H of gas, or the softening length of a gravity-only
//! scene (Springel 2005, eq. 34, with C² standing for 2η); then, with gas
//! and individual steps, the time-step limiter (`time.limiter`): every
//! particle's step bounded by `limiter_factor` times its neighbours',
//! settled across ranks ([`settled_limits`]). An active particle's next
//! step is bounded; for the others `dt_target` holds the bound alone, and
//! the kick stage wakes those whose step is longer.

use super::Stage;
use crate::comm::Comm;
use crate::diagnostics::StageId;
use crate::domain::Halo;
use crate::driver::{Ctx, State};
use crate::integrate::limiter::{settled_limits, LimiterExchange};
use crate::integrate::Stepping;
use crate::kernel::Kernel;
use crate::math::norm;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;

/// The criteria of a scene with forces.
struct StepLimits {
    courant: f64,
    /// L of the acceleration criterion where it is not H: the fixed
    /// softening length of a gravity-only scene.
    length: Option<f64>,
    /// The limiter's factor, when it runs (gas, individual steps).
    limiter: Option<f64>,
}

/// The stage of a scene with forces.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    if !plan.has_forces() {
        return None;
    }
    let time = &plan.loaded.scene.time;
    let fixed = plan
        .gravity
        .as_ref()
        .and_then(|g| g.params.softening_length);
    let gas = plan.hydro.is_some();
    let limiter = gas && time.limiter && time.stepping != Stepping::Global;
    Some(Box::new(StepLimits {
        courant: time.courant,
        length: if gas { None } else { fixed },
        limiter: limiter.then_some(time.limiter_factor),
    }))
}

impl<K: Kernel, B: Boundary> Stage<K, B> for StepLimits {
    fn id(&self) -> StageId {
        StageId::Kick
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let tick = st.clock.tick;
        let p = &st.parts;
        for (k, i) in st.halo.local.clone().enumerate() {
            if p.tick_end[i] != tick {
                continue;
            }
            let a = norm(p.acc[i]);
            let length = self.length.unwrap_or(p.h[i]);
            if a > 0.0 {
                st.dt_target[k] = st.dt_target[k].min(self.courant * (length / a).sqrt());
            }
        }
        if let Some(factor) = self.limiter {
            limit_steps(cx, st, factor);
        }
        // The scatter tree has served its last loop.
        st.scratch.scatter = None;
        Ok(())
    }
}

/// The limiter's bounds into `dt_target` (see the module doc).
fn limit_steps<B: Boundary>(cx: &Ctx<'_, B>, st: &mut State, factor: f64) {
    let own = st.halo.local.clone();
    let active = st.active();
    let dt_tick = st.clock.dt_tick();
    // Each particle's step: the new one of an active particle, the current
    // one of the others (the whole block at the start).
    let p = &st.parts;
    let mut step = vec![0.0; p.len()];
    for (k, i) in own.clone().enumerate() {
        step[i] = match active[i] {
            true => st.dt_target[k],
            false => (p.tick_end[i] - p.tick_begin[i]) as f64 * dt_tick,
        };
    }
    let groups = st.store_own_groups();
    let mut ranks = HaloExchange {
        comm: cx.comm,
        halo: &st.halo,
    };
    let scatter = st.scratch.scatter.as_ref().expect("the scatter tree");
    let bound = settled_limits(
        &cx.bnd,
        &p.pos,
        &p.h,
        &groups,
        own.clone(),
        &active,
        &mut step,
        scatter,
        factor,
        &mut ranks,
    );
    for (k, i) in own.enumerate() {
        st.dt_target[k] = st.dt_target[k].min(bound[i]);
    }
}

/// The limiter's exchanges over this rank's halo.
struct HaloExchange<'a> {
    comm: &'a Comm,
    halo: &'a Halo,
}

impl LimiterExchange for HaloExchange<'_> {
    fn refresh(&mut self, field: &mut [f64]) {
        self.halo.refresh(self.comm, &mut [field]);
    }
    fn min_to_owners(&mut self, field: &mut [f64]) {
        self.halo.min_to_owners(self.comm, field, f64::INFINITY);
    }
    fn counts(&mut self, local: usize) -> Vec<usize> {
        // One reduction: each rank sums its count into its own slot.
        let mut slots = vec![0u64; self.comm.size()];
        slots[self.comm.rank()] = local as u64;
        let all = self.comm.sum_u64s(&slots);
        all.into_iter().map(|c| c as usize).collect()
    }
    fn all_gather(&mut self, local: &[f64]) -> Vec<f64> {
        self.comm.all_gather_f64(local)
    }
    fn rank(&self) -> usize {
        self.comm.rank()
    }
}
