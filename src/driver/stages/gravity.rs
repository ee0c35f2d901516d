//! The self-gravity stage (scenes with `[gravity]`).
//!
//! Accelerations and potentials of this rank's particles whose step ends
//! now (added to `acc` when the hydrodynamic forces are already there),
//! from every particle at its drifted position. Softening ε:
//! `softening_length` for every particle (fixed), or H (adaptive, whose ζ
//! correction enters through the SPH force loop). The relative opening
//! criterion needs |a| of the last step; the initial state has none, so it
//! is computed twice there: first with the geometric fallback (Springel
//! 2005, §3.1), then with the relative criterion and those accelerations,
//! so that the initial forces written with `time.end = 0` have the
//! accuracy of every later step.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::gravity::{
    direct_field, tree_field, Exported, Field, Opening, SofteningKind, SolverKind,
};
use crate::kernel::Kernel;
use crate::math::norm;
use crate::scene::{GravityPlan, RunPlan};
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// Gravity with kernel `K`'s softening.
struct GravityStage<K> {
    grav: GravityPlan,
    /// Gas forces are there to add to.
    add: bool,
    _kernel: PhantomData<K>,
}

/// The stage of a scene with `[gravity]`.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    let grav = plan.gravity.clone()?;
    Some(Box::new(GravityStage::<K> {
        grav,
        add: plan.hydro.is_some(),
        _kernel: PhantomData,
    }))
}

impl<K: Kernel, B: Boundary> Stage<K, B> for GravityStage<K> {
    fn id(&self) -> StageId {
        StageId::Gravity
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let grav = &self.grav;
        let own = st.halo.local.clone();
        let active = st.active();
        let active = &active[own.clone()];
        let p = &st.parts;
        let pos = &p.pos[own.clone()];
        let mass = &p.mass[own.clone()];
        let eps: Vec<f64> = match (grav.params.softening, grav.params.softening_length) {
            (SofteningKind::Fixed, Some(e)) => vec![e; own.len()],
            _ => p.h[own.clone()].to_vec(),
        };
        let (g, comm) = (grav.g_const, cx.comm);
        let opening = grav.params.opening_criterion();
        let targets = Some(active);
        // What the essential trees sent (both passes of the first step).
        let mut sent = Exported::default();
        let field: Field = match grav.params.solver {
            SolverKind::Direct => direct_field::<K>(comm, pos, mass, &eps, g, targets),
            SolverKind::Tree => {
                let tree = |a_old: Option<&[f64]>, sent: &mut Exported| {
                    let (f, e) = tree_field::<K>(comm, pos, mass, &eps, a_old, opening, g, targets);
                    sent.nodes += e.nodes;
                    sent.particles += e.particles;
                    f
                };
                let relative = matches!(opening, Opening::Relative { .. });
                let mut a_old: Option<Vec<f64>> = (relative && st.gravity_done)
                    .then(|| p.grav_acc[own.clone()].iter().map(|a| norm(*a)).collect());
                if relative && a_old.is_none() {
                    let first = tree(None, &mut sent);
                    a_old = Some(first.acc.iter().map(|a| norm(*a)).collect());
                }
                tree(a_old.as_deref(), &mut sent)
            }
        };
        st.scratch.traffic.exported_nodes += sent.nodes;
        st.scratch.traffic.exported_particles += sent.particles;
        st.gravity_done = true;
        let p = &mut st.parts;
        let mut interactions = 0u64;
        for (k, i) in own.enumerate() {
            if !active[k] {
                continue;
            }
            let a = field.acc[k];
            p.grav_acc[i] = a;
            p.potential[i] = field.potential[k];
            p.acc[i] = match self.add {
                true => [0, 1, 2].map(|d| p.acc[i][d] + a[d]),
                false => a,
            };
            p.work[i] += field.interactions[k] as u64;
            interactions += field.interactions[k] as u64;
        }
        st.scratch.computed.gravity += interactions;
        Ok(())
    }
}
