//! The kick stage (scenes with `time.end > 0`): the closing kicks of the
//! particles whose step ends now, with the new forces, and the α switch's
//! update over the step (Morris & Monaghan 1997, eq. 9); then, unless the
//! block ends here, the next bins of those particles (their criteria and
//! the limiter, on the block's grid) with their opening kicks, and the
//! steps the limiter cut short (Durier & Dalla Vecchia 2012, §3). The heat
//! viscosity makes is booked with the kicks: half a step at each end.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::hydro::force::{AlphaSwitch, ViscosityParams};
use crate::hydro::switches::morris_monaghan_alpha;
use crate::integrate::bins::{allowed_bin, bin_for, ticks, woken_end};
use crate::integrate::leapfrog::{close_kick, cut_step, open_kick};
use crate::kernel::Kernel;
use crate::particles::Family;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;

/// The kicks.
pub struct KickStage {
    /// The gas has an energy equation.
    energy: bool,
    /// The viscosity of a scene with gas.
    visc: Option<ViscosityParams>,
}

/// The stage of a scene with steps.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    (plan.loaded.scene.time.end > 0.0)
        .then(|| Box::new(KickStage::of(plan)) as super::BoxedStage<K, B>)
}

impl KickStage {
    /// The kicks of `plan`.
    pub fn of(plan: &RunPlan) -> KickStage {
        let hydro = plan.hydro.as_ref();
        KickStage {
            energy: hydro.is_some_and(|h| h.eos.has_energy_equation()),
            visc: hydro.map(|h| h.viscosity.clone()),
        }
    }

    /// The closing kicks of the particles whose step ends now, and their
    /// α switch.
    pub fn close_kicks(&self, st: &mut State) {
        let (tick, dt_tick) = (st.clock.tick, st.clock.dt_tick());
        let p = &mut st.parts;
        for i in st.halo.local.clone() {
            if p.tick_end[i] != tick {
                continue;
            }
            let dt = (p.tick_end[i] - p.tick_begin[i]) as f64 * dt_tick;
            let half = 0.5 * dt;
            close_kick(p, i, half, self.energy);
            let Some(visc) = &self.visc else {
                continue;
            };
            st.viscous_heat += p.mass[i] * p.du_visc[i] * half;
            if visc.switch == AlphaSwitch::MorrisMonaghan {
                let (h, c, div_v) = (p.h[i], p.sound_speed[i], p.div_v[i]);
                p.alpha[i] = morris_monaghan_alpha(p.alpha[i], h, c, div_v, dt, visc);
            }
        }
    }
}

impl<K: Kernel, B: Boundary> Stage<K, B> for KickStage {
    fn id(&self) -> StageId {
        StageId::Kick
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        self.close_kicks(st);
        st.scratch.block_end = st.clock.at_block_end() || synchronised(cx, st);
        if !st.scratch.block_end {
            next_steps(st);
        }
        Ok(())
    }
}

/// True when every particle of every rank ended its step in the last
/// computation.
pub fn synchronised<B>(cx: &Ctx<'_, B>, st: &State) -> bool {
    let all = cx.comm.sum_u64s(&[st.n_active, st.halo.local.len() as u64]);
    all[0] == all[1]
}

/// Within a block, after the closing kicks: the next bins of the particles
/// whose step ended (their criteria and the limiter, on the block's grid)
/// and their opening kicks; and particles the limiter woke, whose current
/// step is cut short at once, with the opening kick corrected to the
/// shorter step. The drift of the part of the step already taken is
/// corrected too, so the particle lies where a step of the new length
/// would have taken it.
fn next_steps(st: &mut State) {
    let own = st.halo.local.clone();
    let (tick, len, dt_tick) = (st.clock.tick, st.clock.len, st.clock.dt_tick());
    let p = &mut st.parts;
    let gas = p.has(Family::Hydro);
    let mut woken = 0u64;
    for (k, i) in own.enumerate() {
        let dt = st.dt_target[k];
        if p.tick_end[i] == tick {
            let bin = allowed_bin(tick, bin_for(len, dt));
            p.time_bin[i] = bin;
            p.tick_begin[i] = tick;
            p.tick_end[i] = tick + ticks(bin);
            let half = 0.5 * ticks(bin) as f64 * dt_tick;
            open_kick(p, i, half);
            if gas {
                st.viscous_heat += p.mass[i] * p.du_visc[i] * half;
            }
            continue;
        }
        let step = (p.tick_end[i] - p.tick_begin[i]) as f64 * dt_tick;
        if dt >= step {
            continue;
        }
        let bin = bin_for(len, dt).max(p.time_bin[i]);
        let end = woken_end(tick, bin);
        if end >= p.tick_end[i] {
            continue;
        }
        woken += 1;
        st.viscous_heat -= cut_step(p, i, end, bin, tick, dt_tick, &st.sim_box);
    }
    st.woken = woken;
}
