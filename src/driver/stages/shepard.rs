//! The Shepard schemes' stage (`sph.correction = "shepard"` or
//! `"consistent_shepard"`), after the density: the Shepard factors S_a of
//! the active particles, ρ_a ← ρ_a / S_a, ghosts refreshed — one factor
//! for `shepard`, the power iteration of `consistent_shepard`. M0 of a
//! Shepard scheme is reported for the kernel it uses, W/S, with the
//! volumes it uses: Σ_b V_b W_ab / S_a ([`shepard_m0`]).

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::hydro::correction::{kernel_sums, CorrectionKind};
use crate::kernel::Kernel;
use crate::particles::Particles;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// The Shepard factors with kernel `K`.
struct ShepardStage<K>(PhantomData<K>);

/// The stage when the scene's correction is a Shepard scheme.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    let shepard = plan.needs_density() && plan.loaded.scene.sph.correction.shepard();
    shepard.then(|| Box::new(ShepardStage::<K>(PhantomData)) as super::BoxedStage<K, B>)
}

impl<K: Kernel, B: Boundary> Stage<K, B> for ShepardStage<K> {
    fn id(&self) -> StageId {
        StageId::Correction
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        st.scratch.computed.work += shepard_factors::<K, B>(cx, st);
        Ok(())
    }
}

/// The Shepard factors of the active particles and their corrected
/// densities (ghosts refreshed), over the gather tree the density stage
/// left; returns the kernel evaluations.
pub fn shepard_factors<K: Kernel, B: Boundary>(cx: &Ctx<'_, B>, st: &mut State) -> u64 {
    let c = cx.plan.loaded.scene.sph.correction();
    let tree = st.scratch.tree.take().expect("the density stage's tree");
    let active = st.active();
    let groups = st.active_groups(&active);
    let own = st.halo.local.clone();
    let p = &st.parts;
    let v0: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
    let rho0 = p.rho.clone();
    // S⁽¹⁾ = M0 with the summation volumes.
    let (mut s, mut pairs) = kernel_sums::<K, B>(&cx.bnd, p, &v0, &groups, &active, &tree);
    let mut steps = 0;
    if c.kind == CorrectionKind::ConsistentShepard {
        // The scale of S is free (the problem is homogeneous): it is held
        // at the mass-weighted mean of the plain factor S⁽¹⁾ over the
        // active particles, so that the density keeps the plain Shepard
        // scale whichever particles are active.
        let mass_mean = |x: &[f64], p: &Particles| {
            let (mut num, mut den) = (0.0, 0.0);
            for i in own.clone().filter(|&i| active[i]) {
                num += p.mass[i] * x[i];
                den += p.mass[i];
            }
            cx.comm.sum_f64(num) / cx.comm.sum_f64(den).max(f64::MIN_POSITIVE)
        };
        let anchor = mass_mean(&s, &st.parts);
        // Ghosts need their S for the volumes V⁰ S.
        let mut vol = v0.clone();
        loop {
            for i in 0..vol.len() {
                if active[i] {
                    vol[i] = v0[i] * s[i];
                }
            }
            st.halo.refresh(cx.comm, &mut [&mut vol]);
            let p = &st.parts;
            let (m, n) = kernel_sums::<K, B>(&cx.bnd, p, &vol, &groups, &active, &tree);
            pairs += n;
            steps += 1;
            // r = M/S, the corrected partition of unity; λ its mean.
            let r: Vec<f64> = (0..m.len())
                .map(|i| if active[i] { m[i] / s[i] } else { 0.0 })
                .collect();
            let lambda = mass_mean(&r, p);
            let worst = own
                .clone()
                .filter(|&i| active[i])
                .map(|i| (r[i] / lambda - 1.0).abs())
                .fold(0.0, f64::max);
            let worst = cx.comm.max_f64(worst);
            if worst <= c.shepard_tolerance || steps >= c.shepard_iterations {
                break;
            }
            let scale = anchor / mass_mean(&m, p);
            for i in own.clone().filter(|&i| active[i]) {
                s[i] = m[i] * scale;
            }
        }
    }
    let p = &mut st.parts;
    for i in own {
        if active[i] {
            p.rho[i] = rho0[i] / s[i];
        } else {
            s[i] = 1.0;
        }
    }
    st.halo.refresh(cx.comm, &mut [&mut p.rho]);
    let corr = &mut st.scratch.correction;
    corr.shepard = s;
    corr.shepard_steps = steps;
    st.scratch.tree = Some(tree);
    pairs
}

/// M0 of the active particles for the kernel W/S of a Shepard scheme
/// (nothing without one).
pub fn shepard_m0(st: &mut State) {
    if st.scratch.correction.shepard.len() != st.parts.len() {
        return;
    }
    let active = st.active();
    for (i, s) in st.scratch.correction.shepard.iter().enumerate() {
        if active[i] {
            st.parts.m0[i] /= s;
        }
    }
}
