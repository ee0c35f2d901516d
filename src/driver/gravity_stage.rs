//! The self-gravity stage of a step, and the acceleration criterion of the
//! time step that every force shares.
//!
//! Softening ε: `softening_length` for every particle (fixed), or H
//! (adaptive, whose ζ correction enters through the SPH force loop). The
//! relative criterion needs |a| of the last step; the initial state has
//! none, so it is computed twice there: first with the geometric fallback
//! (Springel 2005, §3.1), then with the relative criterion and those
//! accelerations, so that the initial forces written with `time.end = 0`
//! have the accuracy of every later step.

use super::Simulation;
use crate::gravity::{direct_field, tree_field, Field, Opening, SofteningKind, SolverKind};
use crate::kernel::Kernel;
use crate::math::norm;
use crate::scene::GravityPlan;
use crate::space::Boundary;
use std::time::Instant;

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    /// The gravity stage, timed as `gravity`: nothing (and no timer) in a
    /// scene without `[gravity]`. Returns the interactions.
    pub(super) fn gravity(&mut self) -> u64 {
        let Some(grav) = self.plan.gravity.as_ref() else {
            return 0;
        };
        let t = Instant::now();
        let interactions = self.gravity_field(grav);
        self.timers.add("gravity", t.elapsed().as_secs_f64());
        interactions
    }

    /// Gravitational accelerations and potentials of this rank's particles
    /// whose step ends now (added to `acc` when the hydrodynamic forces are
    /// already there), from every particle at its drifted position;
    /// returns the interactions (accepted nodes and particle pairs).
    fn gravity_field(&mut self, grav: &GravityPlan) -> u64 {
        let own = self.halo.local.clone();
        let active = self.active();
        let active = &active[own.clone()];
        let p = &self.parts;
        let pos = &p.pos[own.clone()];
        let mass = &p.mass[own.clone()];
        let eps: Vec<f64> = match (grav.params.softening, grav.params.softening_length) {
            (SofteningKind::Fixed, Some(e)) => vec![e; own.len()],
            _ => p.h[own.clone()].to_vec(),
        };
        let g = grav.g_const;
        let opening = grav.params.opening_criterion();
        let targets = Some(active);
        let field: Field = match grav.params.solver {
            SolverKind::Direct => direct_field::<K>(self.comm, pos, mass, &eps, g, targets),
            SolverKind::Tree => {
                let relative = matches!(opening, Opening::Relative { .. });
                let mut a_old: Option<Vec<f64>> = (relative && self.gravity_done)
                    .then(|| p.grav_acc[own.clone()].iter().map(|a| norm(*a)).collect());
                if relative && a_old.is_none() {
                    let first =
                        tree_field::<K>(self.comm, pos, mass, &eps, None, opening, g, targets);
                    a_old = Some(first.acc.iter().map(|a| norm(*a)).collect());
                }
                let a_old = a_old.as_deref();
                tree_field::<K>(self.comm, pos, mass, &eps, a_old, opening, g, targets)
            }
        };
        self.gravity_done = true;
        let add = self.plan.hydro.is_some();
        let p = &mut self.parts;
        let mut interactions = 0u64;
        for (k, i) in own.enumerate() {
            if !active[k] {
                continue;
            }
            let a = field.acc[k];
            p.grav_acc[i] = a;
            p.potential[i] = field.potential[k];
            p.acc[i] = match add {
                true => [0, 1, 2].map(|d| p.acc[i][d] + a[d]),
                false => a,
            };
            p.work[i] += field.interactions[k] as u64;
            interactions += field.interactions[k] as u64;
        }
        interactions
    }

    /// Bounds the next step of each active particle (`dt_target`) by the
    /// accelerations: C sqrt(L / |a|) with C the Courant factor and L the
    /// support radius H of gas, or the softening length of a gravity-only
    /// scene (Springel 2005, eq. 34, with C² standing for 2η).
    pub(super) fn acceleration_dt(&mut self) {
        let courant = self.plan.loaded.scene.time.courant;
        let fixed = self
            .plan
            .gravity
            .as_ref()
            .and_then(|g| g.params.softening_length);
        let gas = self.plan.hydro.is_some();
        let forces = self.plan.has_forces();
        let tick = self.clock.tick;
        let p = &self.parts;
        for (k, i) in self.halo.local.clone().enumerate() {
            if !forces || p.tick_end[i] != tick {
                continue;
            }
            let a = norm(p.acc[i]);
            let length = match (gas, fixed) {
                (false, Some(e)) => e,
                _ => p.h[i],
            };
            if a > 0.0 {
                self.dt_target[k] = self.dt_target[k].min(courant * (length / a).sqrt());
            }
        }
    }
}
