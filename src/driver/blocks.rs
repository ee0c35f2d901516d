//! Blocks of steps: where a block begins (every particle synchronised,
//! with the forces of that time) its length and each particle's bin are
//! set and the opening kicks given; within it the steps go on until every
//! particle is synchronised again ([`crate::integrate::leapfrog`] has the
//! per-particle arithmetic, `stages/kick.rs` the kicks within a block).
//!
//! With a global step the block is one step of the smallest any particle
//! needs, every particle in bin 0: the kick–drift–kick of one shared step.
//! The block of individual steps is the largest step any particle needs,
//! capped by `time.max_dt`, the next output and the finest bin.

use super::{Ctx, State};
use crate::integrate::bins::{bin_for, ticks, woken_end, BINS, TICKS};
use crate::integrate::leapfrog::{cut_step, open_kick};
use crate::integrate::{Clock, Stepping};
use crate::particles::Family;

/// Begins a block where every particle is synchronised, with the steps
/// `dt_target` of the last computation: its length (see the module doc),
/// each particle's bin and the opening kicks. Returns false at the end of
/// the run (nothing left to `stop`, the end or the next output).
pub fn begin_block<B>(cx: &Ctx<'_, B>, st: &mut State, stop: f64) -> bool {
    let time = &cx.plan.loaded.scene.time;
    let dt_min = smallest_target(cx, st);
    let individual = time.stepping == Stepping::Individual && dt_min.is_finite();
    let wanted = match individual {
        // The largest step, as long as the finest bin holds the smallest.
        // (A block fitted to the smallest step instead, so that it is
        // taken exactly, measured more steps on the Evrard collapse: the
        // shortest steps keep shrinking, and a particle at its limit soon
        // has to halve its step.)
        true => {
            let local_max = st.dt_target.iter().copied().fold(0.0, f64::max);
            let largest = cx.comm.max_f64(local_max);
            largest.min(dt_min * (1u64 << (BINS - 1)) as f64)
        }
        false => dt_min,
    };
    let len = time.next_dt(st.time, wanted, stop);
    if len <= 0.0 {
        return false;
    }
    start_block(st, len, individual);
    true
}

/// The smallest step any particle of any rank wants.
pub fn smallest_target<B>(cx: &Ctx<'_, B>, st: &State) -> f64 {
    let local = st.dt_target.iter().copied().fold(f64::INFINITY, f64::min);
    cx.comm.min_f64(local)
}

/// Begins a block of length `len`: bins from `dt_target` (`individual`)
/// or all 0, and the opening kicks.
pub fn start_block(st: &mut State, len: f64, individual: bool) {
    let own = st.halo.local.clone();
    st.clock = Clock {
        start: st.time,
        len,
        tick: 0,
    };
    let p = &mut st.parts;
    for (k, i) in own.clone().enumerate() {
        p.time_bin[i] = match individual {
            true => bin_for(len, st.dt_target[k]),
            false => 0,
        };
        p.tick_begin[i] = 0;
        p.tick_end[i] = ticks(p.time_bin[i]);
    }
    let dt_tick = st.clock.dt_tick();
    let gas = p.has(Family::Hydro);
    for i in own {
        let half = 0.5 * p.tick_end[i] as f64 * dt_tick;
        open_kick(p, i, half);
        if gas {
            st.viscous_heat += p.mass[i] * p.du_visc[i] * half;
        }
    }
}

/// Ends every particle's step at the next end of the finest step in use
/// (the steps are cut short as the limiter's waking cuts them), so that
/// all are synchronised there: for a snapshot at a peak density, or the
/// end of the run.
pub fn synchronise<B>(cx: &Ctx<'_, B>, st: &mut State) {
    let own = st.halo.local.clone();
    let p = &st.parts;
    let finest = own.clone().map(|i| p.time_bin[i] as u64).max().unwrap_or(0);
    let finest = cx.comm.max_u64(finest) as u8;
    let (tick, dt_tick) = (st.clock.tick, st.clock.dt_tick());
    let target = woken_end(tick, finest).min(TICKS);
    let p = &mut st.parts;
    for i in own {
        if p.tick_end[i] > target {
            st.viscous_heat -= cut_step(p, i, target, finest, tick, dt_tick, &st.sim_box);
        }
    }
}

/// Global counts of the particles per bin, and of those whose step ended
/// in the last computation.
pub fn bin_counts<B>(cx: &Ctx<'_, B>, st: &State) -> (Vec<u64>, u64) {
    let p = &st.parts;
    let mut local = vec![0u64; BINS + 1];
    for i in st.halo.local.clone() {
        local[p.time_bin[i] as usize] += 1;
    }
    local[BINS] = st.n_active;
    let mut all = cx.comm.sum_u64s(&local);
    let active = all.pop().unwrap_or(0);
    (all, active)
}
