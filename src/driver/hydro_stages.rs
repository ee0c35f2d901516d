//! The stages of a step that only hydrodynamics has: the equation of
//! state, the scatter side of the halo, the viscosity switch, the force
//! loop with its time-step criteria, the time-step limiter, and the check
//! for non-finite values. Each works on the particles whose step ends now
//! (see `time_steps.rs`); the others are read as neighbours, predicted.

use super::Simulation;
use crate::eos::Eos;
use crate::hydro::correction::{Correction, CorrectionKind};
use crate::hydro::force::{hydro_forces, ViscosityParams};
use crate::integrate::limiter::{settled_limits, LimiterExchange};
use crate::integrate::Stepping;
use crate::kernel::Kernel;
use crate::neighbours::{Boundary, NeighbourTree, ScatterTree};
use std::time::Instant;

/// The Balsara switch's floor, ε c / H, against shear-free gas at rest.
const BALSARA_EPS: f64 = 1e-4;

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    /// P and c of this rank's particles (and u = the compression energy for
    /// a barotropic gas): all of them, since the particles between their
    /// kicks have predicted ρ and u.
    pub(super) fn equation_of_state(&mut self, eos: &Eos) {
        let own = self.halo.local.clone();
        let p = &mut self.parts;
        for i in own {
            if let Some(u) = eos.compression_energy(p.rho[i]) {
                p.u[i] = u;
            }
            let (pr, c) = eos.pressure_and_sound_speed(p.rho[i], p.u[i]);
            p.pressure[i] = pr;
            p.sound_speed[i] = c;
        }
    }

    /// Adds the ghosts whose own H reaches this rank (the scatter side of
    /// the force loop), refreshes every field the later loops read, and
    /// returns the gather tree and the scatter tree over the new store.
    pub(super) fn scatter_halo(&mut self) -> (NeighbourTree, ScatterTree) {
        let t = Instant::now();
        let store = std::mem::take(&mut self.parts);
        // Only the groups with a particle at the end of its step.
        let own = self.halo.local.clone();
        let tick = self.clock.tick;
        let active: Vec<_> = self
            .groups
            .iter()
            .filter(|g| g.range().any(|i| store.tick_end[own.start + i] == tick))
            .copied()
            .collect();
        self.parts = self
            .halo
            .widen_scatter(self.comm, &self.bnd, &self.sim_box, store, &active);
        let p = &mut self.parts;
        let [vx, vy, vz] = split_vec3(&p.vel);
        let (mut vx, mut vy, mut vz) = (vx, vy, vz);
        self.halo.refresh(
            self.comm,
            &mut [
                &mut p.h,
                &mut p.rho,
                &mut p.omega,
                &mut p.pressure,
                &mut p.sound_speed,
                &mut p.u,
                &mut p.alpha,
                &mut vx,
                &mut vy,
                &mut vz,
            ],
        );
        for (i, v) in p.vel.iter_mut().enumerate() {
            *v = [vx[i], vy[i], vz[i]];
        }
        self.timers.add("halo", t.elapsed().as_secs_f64());
        let t = Instant::now();
        let all = self.store_groups();
        let tree = NeighbourTree::build(&all, &self.sim_box);
        let scatter = ScatterTree::build(&all, &self.parts.h);
        self.timers.add("tree", t.elapsed().as_secs_f64());
        (tree, scatter)
    }

    /// The Balsara factor of this rank's particles from ∇·v and |∇×v| of
    /// the gradient pass (Balsara 1995; 1 when the switch is off), then the
    /// ghosts' copies (and of ζ, with adaptive softening).
    pub(super) fn viscosity_switch(&mut self, visc: &ViscosityParams) {
        let own = self.halo.local.clone();
        let tick = self.clock.tick;
        let p = &mut self.parts;
        for (k, i) in own.enumerate() {
            if p.tick_end[i] != tick {
                continue;
            }
            p.balsara[i] = match visc.balsara {
                true => balsara(p.div_v[i], self.curl[k], p.sound_speed[i], p.h[i]),
                false => 1.0,
            };
        }
        match self.plan.adaptive_softening() {
            true => self
                .halo
                .refresh(self.comm, &mut [&mut p.balsara, &mut p.zeta]),
            false => self.halo.refresh(self.comm, &mut [&mut p.balsara]),
        }
    }

    /// The force loop over this rank's active particles; stores a and
    /// du/dt and each one's step from the hydrodynamic criteria in
    /// `dt_target`: C H / v_sig, and C u / |du/dt| where u falls (an ideal
    /// gas). Returns the pairs. The acceleration criterion comes after
    /// gravity (`acceleration_dt`).
    pub(super) fn forces(&mut self, scatter: &ScatterTree, visc: &ViscosityParams) -> u64 {
        let own = self.halo.local.clone();
        let active = self.active();
        let groups = self.active_groups(&active);
        let bar = self.stage_bar("forces");
        // Adaptive softening's correction: −(G/2) Σ m_b [ζ_a/Ω_a ∇W(H_a) +
        // ζ_b/Ω_b ∇W(H_b)] (Price & Monaghan 2007, eq. 26), the shape of
        // the pressure term.
        let zeta_factor = match (self.plan.adaptive_softening(), &self.plan.gravity) {
            (true, Some(g)) => 0.5 * g.g_const,
            _ => 0.0,
        };
        // The Shepard schemes change the densities, not the loop: they
        // share the uncorrected one (no compiled loop of their own).
        let corr = &self.correction.built.data;
        macro_rules! forces_with {
            ($C:ty) => {
                hydro_forces::<K, B, $C>(
                    &self.bnd,
                    &self.parts,
                    &groups,
                    &active,
                    scatter,
                    visc,
                    zeta_factor,
                    if <$C>::WIDTH == 0 { &[] } else { corr },
                    &bar,
                )
            };
        }
        use crate::hydro::correction as c;
        let out = match self.plan.loaded.scene.sph.correction {
            CorrectionKind::Cspm => forces_with!(c::Cspm),
            CorrectionKind::Fpm => forces_with!(c::Fpm),
            CorrectionKind::Iad => forces_with!(c::Iad),
            CorrectionKind::Iad0 => forces_with!(c::Iad0),
            CorrectionKind::Msph => forces_with!(c::Msph),
            CorrectionKind::Kgf => forces_with!(c::Kgf),
            CorrectionKind::None | CorrectionKind::Shepard | CorrectionKind::ConsistentShepard => {
                forces_with!(c::NoCorrection)
            }
        };
        bar.finish_and_clear();
        let courant = self.plan.loaded.scene.time.courant;
        let energy = self
            .plan
            .hydro
            .as_ref()
            .is_some_and(|h| h.eos.has_energy_equation());
        let mut pairs = 0u64;
        // Test hook (`CONSPH_FAULT=nan_force:RANK`): a NaN on step 2.
        let poison = self.step == 2 && crate::fault::injected("nan_force", self.comm.rank());
        if self.plan.loaded.scene.output.force_fields {
            self.hydro_acc = vec![[f64::NAN; 3]; own.len()];
        }
        let p = &mut self.parts;
        if poison && !own.is_empty() {
            p.acc[own.start][0] = f64::NAN;
        }
        let members = groups.iter().flat_map(|g| g.range());
        for (i, f) in members.zip(&out) {
            let k = i - own.start;
            if !active[i] || (poison && i == own.start) {
                continue;
            }
            p.acc[i] = f.acc;
            if let Some(a) = self.hydro_acc.get_mut(k) {
                *a = f.acc;
            }
            p.du_dt[i] = if energy { f.du_dt } else { 0.0 };
            p.du_visc[i] = f.du_visc;
            p.work[i] += f.pairs as u64;
            pairs += f.pairs as u64;
            let mut dt = courant * p.h[i] / f.v_sig;
            if energy && p.du_dt[i] < 0.0 {
                dt = dt.min(courant * p.u[i] / -p.du_dt[i]);
            }
            self.dt_target[k] = dt;
        }
        pairs
    }

    /// The time-step limiter (`time.limiter`, individual steps): every
    /// particle's step bounded by `limiter_factor` times its neighbours',
    /// settled across ranks ([`settled_limits`]). An active particle's
    /// next step is bounded; for the others `dt_target` holds the bound
    /// alone, and `next_steps` wakes those whose step is longer.
    pub(super) fn limit_steps(&mut self, scatter: &ScatterTree) {
        let time = &self.plan.loaded.scene.time;
        if !time.limiter || time.stepping == Stepping::Global {
            return;
        }
        let own = self.halo.local.clone();
        let active = self.active();
        let dt_tick = self.clock.dt_tick();
        // Each particle's step: the new one of an active particle, the
        // current one of the others (the whole block at the start).
        let p = &self.parts;
        let mut step = vec![0.0; p.len()];
        for (k, i) in own.clone().enumerate() {
            step[i] = match active[i] {
                true => self.dt_target[k],
                false => (p.tick_end[i] - p.tick_begin[i]) as f64 * dt_tick,
            };
        }
        let shift = own.start;
        let groups: Vec<_> = self
            .groups
            .iter()
            .map(|g| super::shifted(g, shift))
            .collect();
        let mut ranks = HaloExchange {
            comm: self.comm,
            halo: &self.halo,
        };
        let bound = settled_limits(
            &self.bnd,
            &p.pos,
            &p.h,
            &groups,
            own.clone(),
            &active,
            &mut step,
            scatter,
            time.limiter_factor,
            &mut ranks,
        );
        for (k, i) in own.enumerate() {
            self.dt_target[k] = self.dt_target[k].min(bound[i]);
        }
    }

    /// Every evolved field of this rank's particles is finite; else the
    /// step, the first such particle's ID and the field.
    pub(super) fn check_finite(&self) -> Result<(), String> {
        let p = &self.parts;
        for i in self.halo.local.clone() {
            let bad = [
                ("Coordinates", p.pos[i].iter().all(|x| x.is_finite())),
                ("Velocities", p.vel[i].iter().all(|x| x.is_finite())),
                ("InternalEnergy", p.u[i].is_finite()),
                ("Density", p.rho[i].is_finite()),
                ("SmoothingLength", p.h[i].is_finite()),
                ("Pressure", p.pressure.get(i).is_none_or(|x| x.is_finite())),
                ("Acceleration", p.acc[i].iter().all(|x| x.is_finite())),
                (
                    "Potential",
                    p.potential.get(i).is_none_or(|x| x.is_finite()),
                ),
            ]
            .into_iter()
            .find(|(_, ok)| !ok);
            if let Some((field, _)) = bad {
                return Err(format!(
                    "step {}, t = {:.6e}: particle {} has a non-finite {field}",
                    self.step, self.time, p.id[i]
                ));
            }
        }
        Ok(())
    }

    /// Writes `snapshot_emergency.hdf5` with the state as it is and returns
    /// the message of the failed check (every rank agrees on it).
    pub(super) fn emergency(&self, local: Result<(), String>) -> String {
        let msg = self
            .comm
            .all_ok(local)
            .err()
            .unwrap_or_else(|| "non-finite values".into());
        let path = self.opts.out_dir.join("snapshot_emergency.hdf5");
        let written = self
            .make_dir(&self.opts.out_dir, "output folder")
            .and_then(|()| self.write_snapshot_file(&path));
        match written {
            Ok(()) => format!("{msg}; the state is in {}", path.display()),
            Err(e) => format!("{msg}; the emergency snapshot failed too: {e}"),
        }
    }
}

/// The limiter's exchanges over this rank's halo.
struct HaloExchange<'a> {
    comm: &'a crate::comm::Comm,
    halo: &'a crate::domain::Halo,
}

impl LimiterExchange for HaloExchange<'_> {
    fn refresh(&mut self, field: &mut [f64]) {
        self.halo.refresh(self.comm, &mut [field]);
    }
    fn min_to_owners(&mut self, field: &mut [f64]) {
        self.halo.min_to_owners(self.comm, field, f64::INFINITY);
    }
    fn any(&mut self, local: bool) -> bool {
        self.comm.max_u64(local as u64) == 1
    }
    fn all_gather(&mut self, local: &[f64]) -> Vec<f64> {
        self.comm.all_gather_f64(local)
    }
    fn rank(&self) -> usize {
        self.comm.rank()
    }
}

/// The Balsara (1995) factor f = |∇·v| / (|∇·v| + |∇×v| + ε c/H). Where
/// all three vanish (gas at rest with c = 0: a cold static start) there is
/// no shear to tell compression from, and f = 1, the limit of pure
/// compression, leaves the viscosity as it is.
fn balsara(div_v: f64, curl: f64, c: f64, h: f64) -> f64 {
    let d = div_v.abs();
    let denominator = d + curl + BALSARA_EPS * c / h;
    match denominator > 0.0 {
        true => d / denominator,
        false => 1.0,
    }
}

/// The components of a vector field, as three arrays.
fn split_vec3(v: &[crate::math::Vec3]) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|d| v.iter().map(|x| x[d]).collect())
}

#[cfg(test)]
mod tests {
    use super::balsara;

    #[test]
    fn balsara_is_finite_for_cold_gas_at_rest() {
        // u = 0 gives c = 0: with ∇·v = ∇×v = 0 the factor was 0/0.
        assert_eq!(balsara(0.0, 0.0, 0.0, 0.1), 1.0);
        assert_eq!(balsara(-2.0, 0.0, 0.0, 0.1), 1.0);
        assert_eq!(balsara(0.0, 3.0, 0.0, 0.1), 0.0);
        assert_eq!(balsara(1.0, 1.0, 0.0, 0.1), 0.5);
        // The floor: pure compression of warm gas stays below 1.
        let f = balsara(1.0, 0.0, 1.0, 0.1);
        assert_eq!(f, 1.0 / (1.0 + 1e-3));
    }
}
