//! The time line of a run: blocks, bins, kicks and drifts.
//!
//! Kick–drift–kick leapfrog with hierarchical steps (Hernquist & Katz
//! 1989; Springel 2005, GADGET-2, §5; Springel 2010, AREPO, §7). A block
//! begins where every particle is synchronised, with the forces of that
//! time. Each particle takes steps of its bin's length
//! ([`crate::integrate::bins`]): it opens a step with a half kick,
//! v_{½} = v + a dt/2 (and u likewise), drifts with v_{½}, and closes it
//! with the forces at its end, v = v_{½} + a' dt/2. Between its kicks a
//! particle is predicted where neighbours read it: v = v_{½} + a (t − t_mid),
//! u = u_{½} + (du/dt)(t − t_mid), and ρ and H follow the last ∇·v,
//! ρ ← ρ e^{−∇·v Δt}, H ← H e^{∇·v Δt / 3} (as GADGET-2 drifts them).
//!
//! With a global step the block is one step of the smallest any particle
//! needs, every particle in bin 0: the kick–drift–kick of one shared step.
//! The block of individual steps is the largest step any particle needs,
//! capped by `time.max_dt`, the next output and the finest bin.

use super::Simulation;
use crate::hydro::force::AlphaSwitch;
use crate::integrate::bins::{allowed_bin, bin_for, ticks, woken_end, BINS, TICKS};
use crate::integrate::Stepping;
use crate::kernel::Kernel;
use crate::math::wrap_into_box;
use crate::neighbours::Boundary;
use crate::particles::Family;

/// Where a run is on its time line.
#[derive(Debug, Clone, Copy)]
pub(super) struct Clock {
    /// Time at the start of the block.
    pub start: f64,
    /// The block's length.
    pub len: f64,
    /// Ticks into the block.
    pub tick: u64,
}

impl Clock {
    /// A clock at `time` with no block begun.
    pub fn at(time: f64) -> Clock {
        Clock {
            start: time,
            len: 0.0,
            tick: 0,
        }
    }

    /// One tick, in time units.
    pub fn dt_tick(&self) -> f64 {
        self.len / TICKS as f64
    }

    /// The time at tick `t` of the block (the block's end exactly at its
    /// last tick).
    pub fn time_at(&self, t: u64) -> f64 {
        match t == TICKS {
            true => self.start + self.len,
            false => self.start + t as f64 * self.dt_tick(),
        }
    }

    /// True at the end of the block, where every particle is synchronised.
    pub fn at_block_end(&self) -> bool {
        self.tick == TICKS
    }
}

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    /// Begins a block where every particle is synchronised, with the steps
    /// `dt_target` of the last computation: its length (see the module
    /// doc), each particle's bin and the opening kicks. Returns false at
    /// the end of the run (nothing left to `stop`, the end or the next
    /// output).
    pub(super) fn begin_block(&mut self, stop: f64) -> bool {
        let time = &self.plan.loaded.scene.time;
        let targets = &self.dt_target;
        let dt_min = self.smallest_target();
        let individual = time.stepping == Stepping::Individual && dt_min.is_finite();
        let wanted = match individual {
            // The largest step, as long as the finest bin holds the
            // smallest. (A block fitted to the smallest step instead, so
            // that it is taken exactly, measured more steps on the Evrard
            // collapse: the shortest steps keep shrinking, and a particle
            // at its limit soon has to halve its step.)
            true => {
                let local_max = targets.iter().copied().fold(0.0, f64::max);
                let largest = self.comm.max_f64(local_max);
                largest.min(dt_min * (1u64 << (BINS - 1)) as f64)
            }
            false => dt_min,
        };
        let len = time.next_dt(self.time, wanted, stop);
        if len <= 0.0 {
            return false;
        }
        self.start_block(len, individual);
        true
    }

    /// The smallest step any particle of any rank wants.
    pub(super) fn smallest_target(&self) -> f64 {
        let local = self.dt_target.iter().copied().fold(f64::INFINITY, f64::min);
        self.comm.min_f64(local)
    }

    /// Begins a block of length `len`: bins from `dt_target` (`individual`)
    /// or all 0, and the opening kicks.
    pub(super) fn start_block(&mut self, len: f64, individual: bool) {
        let own = self.halo.local.clone();
        let targets = &self.dt_target;
        self.clock = Clock {
            start: self.time,
            len,
            tick: 0,
        };
        let p = &mut self.parts;
        for (k, i) in own.enumerate() {
            p.time_bin[i] = match individual {
                true => bin_for(len, targets[k]),
                false => 0,
            };
            p.tick_begin[i] = 0;
            p.tick_end[i] = ticks(p.time_bin[i]);
        }
        self.open_kicks();
    }

    /// Within a block, after the closing kicks: the next bins of the
    /// particles whose step ended (their criteria and the limiter, on the
    /// block's grid) and their opening kicks; and particles the limiter
    /// woke, whose current step is cut short at once, with the opening
    /// kick corrected to the shorter step (Durier & Dalla Vecchia 2012,
    /// §3). The drift of the part of the step already taken is corrected
    /// too, so the particle lies where a step of the new length would have
    /// taken it.
    pub(super) fn next_steps(&mut self) {
        let own = self.halo.local.clone();
        let (tick, len, dt_tick) = (self.clock.tick, self.clock.len, self.clock.dt_tick());
        let p = &mut self.parts;
        let mut woken = 0u64;
        for (k, i) in own.enumerate() {
            let dt = self.dt_target[k];
            if p.tick_end[i] == tick {
                let bin = allowed_bin(tick, bin_for(len, dt));
                p.time_bin[i] = bin;
                p.tick_begin[i] = tick;
                p.tick_end[i] = tick + ticks(bin);
                let half = 0.5 * ticks(bin) as f64 * dt_tick;
                open_kick(p, i, half);
                if p.has(Family::Hydro) {
                    self.viscous_heat += p.mass[i] * p.du_visc[i] * half;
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
            self.viscous_heat -= cut_step(p, i, end, bin, tick, dt_tick, &self.sim_box);
        }
        self.woken = woken;
    }

    /// Ends every particle's step at the next end of the finest step in
    /// use (the steps are cut short as the limiter's waking cuts them), so
    /// that all are synchronised there: for a snapshot at a peak density,
    /// or the end of the run.
    pub(super) fn synchronise(&mut self) {
        let own = self.halo.local.clone();
        let p = &self.parts;
        let finest = own.clone().map(|i| p.time_bin[i] as u64).max().unwrap_or(0);
        let finest = self.comm.max_u64(finest) as u8;
        let (tick, dt_tick) = (self.clock.tick, self.clock.dt_tick());
        let target = woken_end(tick, finest).min(TICKS);
        let p = &mut self.parts;
        for i in own {
            if p.tick_end[i] > target {
                self.viscous_heat -= cut_step(p, i, target, finest, tick, dt_tick, &self.sim_box);
            }
        }
    }

    /// True when every particle of every rank ended its step in the last
    /// computation.
    pub(super) fn synchronised(&self) -> bool {
        let all = self
            .comm
            .sum_u64s(&[self.n_active, self.halo.local.len() as u64]);
        all[0] == all[1]
    }

    /// The opening kicks of the particles that begin a step at this tick.
    fn open_kicks(&mut self) {
        let own = self.halo.local.clone();
        let (tick, dt_tick) = (self.clock.tick, self.clock.dt_tick());
        let p = &mut self.parts;
        for i in own {
            if p.tick_begin[i] == tick {
                let half = 0.5 * (p.tick_end[i] - tick) as f64 * dt_tick;
                open_kick(p, i, half);
                if p.has(Family::Hydro) {
                    self.viscous_heat += p.mass[i] * p.du_visc[i] * half;
                }
            }
        }
    }

    /// Moves the clock to the next end of a step on any rank, and every
    /// particle with it: positions with v_{½}, the predicted v and u, and
    /// the drifted ρ and H of the particles whose step goes on. The
    /// ghosts are dropped. Returns the time advanced.
    pub(super) fn advance(&mut self) -> f64 {
        let mut p = self.take_locals();
        let next_local = p.tick_end.iter().copied().min().unwrap_or(TICKS);
        let next = self.comm.min_u64(next_local);
        let dt_tick = self.clock.dt_tick();
        let dt = (next - self.clock.tick) as f64 * dt_tick;
        let hydro = self.plan.hydro.is_some();
        for i in 0..p.len() {
            let vh = p.vel_half[i];
            for d in 0..3 {
                let mut x = p.pos[i][d] + vh[d] * dt;
                if self.sim_box.periodic {
                    x = wrap_into_box(x, self.sim_box.size[d]);
                }
                p.pos[i][d] = x;
            }
            let since_mid = since_mid(&p, i, next, dt_tick);
            let a = p.acc[i];
            p.vel[i] = [0, 1, 2].map(|d| vh[d] + a[d] * since_mid);
            if hydro {
                p.u[i] = p.u_half[i] + p.du_dt[i] * since_mid;
            }
            if hydro && p.tick_end[i] != next {
                let f = (-p.div_v[i] * dt).exp();
                p.rho[i] *= f;
                p.h[i] /= f.cbrt();
            }
        }
        self.halo = crate::domain::Halo::none(self.comm.size(), p.len());
        self.parts = p;
        self.clock.tick = next;
        self.time = self.clock.time_at(next);
        self.woken = 0;
        dt
    }

    /// The store's flags of the particles whose step ends now (ghosts
    /// false).
    pub(super) fn active(&self) -> Vec<bool> {
        let own = self.halo.local.clone();
        let p = &self.parts;
        (0..p.len())
            .map(|i| own.contains(&i) && p.tick_end[i] == self.clock.tick)
            .collect()
    }

    /// The closing kicks of the particles whose step ends now, with the
    /// new forces, and the α switch's update over the step (Morris &
    /// Monaghan 1997, eq. 9 with τ = H / (2 ℓ c)).
    pub(super) fn close_kicks(&mut self) {
        let own = self.halo.local.clone();
        let (tick, dt_tick) = (self.clock.tick, self.clock.dt_tick());
        let hydro = self.plan.hydro.as_ref();
        let energy = hydro.is_some_and(|h| h.eos.has_energy_equation());
        let p = &mut self.parts;
        for i in own {
            if p.tick_end[i] != tick {
                continue;
            }
            let dt = (p.tick_end[i] - p.tick_begin[i]) as f64 * dt_tick;
            let half = 0.5 * dt;
            if hydro.is_some() {
                self.viscous_heat += p.mass[i] * p.du_visc[i] * half;
            }
            let (vh, a) = (p.vel_half[i], p.acc[i]);
            p.vel[i] = [0, 1, 2].map(|d| vh[d] + a[d] * half);
            if energy {
                p.u[i] = p.u_half[i] + p.du_dt[i] * half;
            }
            let Some(visc) = hydro.map(|h| &h.viscosity) else {
                continue;
            };
            if visc.switch == AlphaSwitch::MorrisMonaghan {
                let tau = p.h[i] / (2.0 * visc.decay * p.sound_speed[i]);
                let source = (-p.div_v[i]).max(0.0) * (visc.alpha - p.alpha[i]);
                let da = -(p.alpha[i] - visc.alpha_min) / tau + source;
                p.alpha[i] = (p.alpha[i] + da * dt).clamp(visc.alpha_min, visc.alpha);
            }
        }
    }

    /// Global counts of the particles per bin, and of those whose step
    /// ended in the last computation.
    pub(super) fn bin_counts(&self) -> (Vec<u64>, u64) {
        let own = self.halo.local.clone();
        let p = &self.parts;
        let mut local = vec![0u64; BINS + 1];
        for i in own {
            local[p.time_bin[i] as usize] += 1;
        }
        local[BINS] = self.n_active;
        let mut all = self.comm.sum_u64s(&local);
        let active = all.pop().unwrap_or(0);
        (all, active)
    }
}

/// Cuts particle i's step short to end at tick `end` in bin `bin`, at
/// tick `tick`: the part of its opening kick beyond the new step is taken
/// back, with the drift that part caused since the step began, and v is
/// predicted anew (Durier & Dalla Vecchia 2012, §3). Returns the viscous
/// heat that part of the kick had booked (m du_visc/dt times the cut), for
/// `e_visc` to take back with it.
fn cut_step(
    p: &mut crate::particles::Particles,
    i: usize,
    end: u64,
    bin: u8,
    tick: u64,
    dt_tick: f64,
    sim_box: &crate::neighbours::SimBox,
) -> f64 {
    let cut = 0.5 * (p.tick_end[i] - end) as f64 * dt_tick;
    let elapsed = (tick - p.tick_begin[i]) as f64 * dt_tick;
    let a = p.acc[i];
    for d in 0..3 {
        p.vel_half[i][d] -= a[d] * cut;
        p.pos[i][d] -= a[d] * cut * elapsed;
        if sim_box.periodic {
            p.pos[i][d] = wrap_into_box(p.pos[i][d], sim_box.size[d]);
        }
    }
    let mut heat = 0.0;
    if p.has(Family::Hydro) {
        p.u_half[i] -= p.du_dt[i] * cut;
        heat = p.mass[i] * p.du_visc[i] * cut;
    }
    p.time_bin[i] = bin;
    p.tick_end[i] = end;
    // The prediction at this time, with the new midpoint.
    let since_mid = since_mid(p, i, tick, dt_tick);
    p.vel[i] = [0, 1, 2].map(|d| p.vel_half[i][d] + a[d] * since_mid);
    heat
}

/// t − t_mid of particle i at tick `tick`, t_mid the middle of its step;
/// exact in ticks (halves are exact in binary).
fn since_mid(p: &crate::particles::Particles, i: usize, tick: u64, dt_tick: f64) -> f64 {
    0.5 * (2 * tick) as f64 * dt_tick - 0.5 * (p.tick_begin[i] + p.tick_end[i]) as f64 * dt_tick
}

/// v_{½} = v + a `half`, u_{½} = u + (du/dt) `half`.
fn open_kick(p: &mut crate::particles::Particles, i: usize, half: f64) {
    let (v, a) = (p.vel[i], p.acc[i]);
    p.vel_half[i] = [0, 1, 2].map(|d| v[d] + a[d] * half);
    if p.has(Family::Hydro) {
        p.u_half[i] = p.u[i] + p.du_dt[i] * half;
    }
}
