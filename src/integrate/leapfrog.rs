//! The kick–drift–kick leapfrog of one particle, on the block's clock.
//!
//! Hierarchical steps (Hernquist & Katz 1989; Springel 2005, GADGET-2,
//! §5; Springel 2010, AREPO, §7). A block begins where every particle is
//! synchronised, with the forces of that time. Each particle takes steps
//! of its bin's length ([`super::bins`]): it opens a step with a half kick,
//! v_{½} = v + a dt/2 (and u likewise), drifts with v_{½}, and closes it
//! with the forces at its end, v = v_{½} + a' dt/2. Between its kicks a
//! particle is predicted where neighbours read it: v = v_{½} + a (t − t_mid),
//! u = u_{½} + (du/dt)(t − t_mid), and ρ and H follow the last ∇·v,
//! ρ ← ρ e^{−∇·v Δt}, H ← H e^{∇·v Δt / 3} (as GADGET-2 drifts them).
//! A step cut short by the limiter takes back the part of its opening kick
//! beyond the new end (Durier & Dalla Vecchia 2012, §3).
//!
//! Times are kept in ticks of the block ([`Clock`]); every time below is
//! a whole number of ticks times [`Clock::dt_tick`], so that halves of
//! steps are exact in binary.

use super::bins::TICKS;
use crate::math::wrap_into_box;
use crate::particles::{Family, Particles};
use crate::space::SimBox;

/// Where a run is on its time line.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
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

/// The opening half kick of particle i: v_{½} = v + a `half`, and with
/// gas u_{½} = u + (du/dt) `half`.
pub fn open_kick(p: &mut Particles, i: usize, half: f64) {
    let (v, a) = (p.vel[i], p.acc[i]);
    p.vel_half[i] = [0, 1, 2].map(|d| v[d] + a[d] * half);
    if p.has(Family::Hydro) {
        p.u_half[i] = p.u[i] + p.du_dt[i] * half;
    }
}

/// The closing half kick of particle i with the forces at the end of its
/// step: v = v_{½} + a `half`, and u likewise where the gas has an energy
/// equation.
pub fn close_kick(p: &mut Particles, i: usize, half: f64, energy: bool) {
    let (vh, a) = (p.vel_half[i], p.acc[i]);
    p.vel[i] = [0, 1, 2].map(|d| vh[d] + a[d] * half);
    if energy {
        p.u[i] = p.u_half[i] + p.du_dt[i] * half;
    }
}

/// Drifts particle i by `dt` to tick `next` with v_{½} (wrapped into a
/// periodic box) and predicts v there; with gas also u, and a particle
/// whose step goes on past `next` has ρ and H drifted by its last ∇·v.
pub fn drift(
    p: &mut Particles,
    i: usize,
    dt: f64,
    next: u64,
    dt_tick: f64,
    sim_box: &SimBox,
    gas: bool,
) {
    let vh = p.vel_half[i];
    for d in 0..3 {
        let mut x = p.pos[i][d] + vh[d] * dt;
        if sim_box.periodic {
            x = wrap_into_box(x, sim_box.size[d]);
        }
        p.pos[i][d] = x;
    }
    let since_mid = since_mid(p, i, next, dt_tick);
    let a = p.acc[i];
    p.vel[i] = [0, 1, 2].map(|d| vh[d] + a[d] * since_mid);
    if gas {
        p.u[i] = p.u_half[i] + p.du_dt[i] * since_mid;
    }
    if gas && p.tick_end[i] != next {
        let f = (-p.div_v[i] * dt).exp();
        p.rho[i] *= f;
        p.h[i] /= f.cbrt();
    }
}

/// Cuts particle i's step short to end at tick `end` in bin `bin`, at
/// tick `tick`: the part of its opening kick beyond the new step is taken
/// back, with the drift that part caused since the step began, and v is
/// predicted anew (Durier & Dalla Vecchia 2012, §3). Returns the viscous
/// heat that part of the kick had booked (m du_visc/dt times the cut), for
/// `e_visc` to take back with it.
pub fn cut_step(
    p: &mut Particles,
    i: usize,
    end: u64,
    bin: u8,
    tick: u64,
    dt_tick: f64,
    sim_box: &SimBox,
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
pub fn since_mid(p: &Particles, i: usize, tick: u64, dt_tick: f64) -> f64 {
    0.5 * (2 * tick) as f64 * dt_tick - 0.5 * (p.tick_begin[i] + p.tick_end[i]) as f64 * dt_tick
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cut_step_is_the_shorter_step_from_its_start() {
        // A particle under constant a opens a step of 8 ticks, drifts 2,
        // and is cut to end at tick 4: it must lie, move and be kicked as
        // if it had opened a step of 4 ticks (x = x0 + v_½ t, with
        // v_½ = v0 + a·2 ticks).
        let mut p = Particles::new(
            vec![1],
            vec![[0.0; 3]],
            vec![[1.0, 0.0, 0.0]],
            vec![1.0],
            vec![0.0],
        );
        p.acc[0] = [2.0, 0.0, 0.0];
        let sim_box = SimBox::bounding(&[[0.0; 3], [1.0; 3]]);
        let dt_tick = 0.125;
        p.tick_begin[0] = 0;
        p.tick_end[0] = 8;
        open_kick(&mut p, 0, 0.5 * 8.0 * dt_tick);
        drift(&mut p, 0, 2.0 * dt_tick, 2, dt_tick, &sim_box, false);
        cut_step(&mut p, 0, 4, 2, 2, dt_tick, &sim_box);
        let v_half = 1.0 + 2.0 * 0.5 * 4.0 * dt_tick;
        assert!((p.vel_half[0][0] - v_half).abs() < 1e-15);
        assert!((p.pos[0][0] - v_half * 2.0 * dt_tick).abs() < 1e-15);
        // At tick 2, the middle of the new step, v is v_½.
        assert!((p.vel[0][0] - v_half).abs() < 1e-15);
    }
}
