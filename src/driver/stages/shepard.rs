//! The Shepard schemes' stage (`sph.correction = "shepard"` or
//! `"consistent_shepard"`), after the density: the Shepard factors S_a of
//! the active particles, ρ_a ← ρ_a / S_a, ghosts refreshed — one factor
//! for `shepard`, the power iteration of `consistent_shepard`. M0 of a
//! Shepard scheme is reported for the kernel it uses, W/S, with the
//! volumes it uses: Σ_b V_b W_ab / S_a ([`shepard_m0`]).

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::hydro::correction::consistent_shepard::{lanczos, power, Problem, Space};
use crate::hydro::correction::{kernel_sums, CorrectionKind};
use crate::kernel::Kernel;
use crate::neighbours::NeighbourTree;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::space::Group;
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
        let (n_steps, n_pairs) = consistent::<K, B>(cx, st, &v0, &mut s, &active, &groups, &tree);
        steps = n_steps;
        pairs += n_pairs;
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
    // Kept for the own particles only, in their order: the scatter halo
    // that comes before the partition-of-unity stage adds ghosts in front
    // of them as well as behind, so store indices do not last.
    let own = st.halo.local.clone();
    let corr = &mut st.scratch.correction;
    corr.shepard = s[own].to_vec();
    corr.shepard_steps = steps;
    st.scratch.tree = Some(tree);
    pairs
}

/// M0 of the active particles for the kernel W/S of a Shepard scheme
/// (nothing without one).
pub fn shepard_m0(st: &mut State) {
    let own = st.halo.local.clone();
    if st.scratch.correction.shepard.len() != own.len() {
        return;
    }
    let active = st.active();
    for (k, s) in st.scratch.correction.shepard.iter().enumerate() {
        let i = own.start + k;
        if active[i] {
            st.parts.m0[i] /= s;
        }
    }
}

/// The rank's own active particles (indices `idx`) as the space of the
/// consistent Shepard iteration: a product is one kernel sum with the
/// volumes V⁰ x (inactive particles and ghosts keep theirs; ghosts are
/// refreshed from their owners).
struct Particles<'s, 'c, K, B> {
    cx: &'s Ctx<'c, B>,
    st: &'s mut State,
    idx: &'s [usize],
    v0: &'s [f64],
    vol: Vec<f64>,
    active: &'s [bool],
    groups: &'s [Group],
    tree: &'s NeighbourTree,
    pairs: u64,
    kernel: PhantomData<K>,
}

impl<K: Kernel, B: Boundary> Space for Particles<'_, '_, K, B> {
    fn apply(&mut self, x: &[f64]) -> Vec<f64> {
        for (k, &i) in self.idx.iter().enumerate() {
            self.vol[i] = self.v0[i] * x[k];
        }
        self.st.halo.refresh(self.cx.comm, &mut [&mut self.vol]);
        let p = &self.st.parts;
        let (m, n) = kernel_sums::<K, B>(
            &self.cx.bnd,
            p,
            &self.vol,
            self.groups,
            self.active,
            self.tree,
        );
        self.pairs += n;
        self.idx.iter().map(|&i| m[i]).collect()
    }

    fn sums(&self, terms: &[Vec<f64>]) -> Vec<f64> {
        self.cx.comm.exact_sums(terms)
    }

    fn max(&self, x: f64) -> f64 {
        self.cx.comm.max_f64(x)
    }
}

/// The consistent factors of the own active particles, written over the
/// plain ones in `s` (store index); returns the products and the kernel
/// evaluations:
/// Lanczos when every particle of every rank is active (A linear), else
/// the normalised power method (the inactive neighbours make A affine).
/// The scale of S is free (the problem is homogeneous): it is held at the
/// mass-weighted mean of the plain factor over the active particles, so
/// that the density keeps the plain Shepard scale.
fn consistent<K: Kernel, B: Boundary>(
    cx: &Ctx<'_, B>,
    st: &mut State,
    v0: &[f64],
    s: &mut [f64],
    active: &[bool],
    groups: &[Group],
    tree: &NeighbourTree,
) -> (u32, u64) {
    let c = cx.plan.loaded.scene.sph.correction();
    let own = st.halo.local.clone();
    let idx: Vec<usize> = own.clone().filter(|&i| active[i]).collect();
    let inactive = cx.comm.sum_u64((own.len() - idx.len()) as u64);
    let volume: Vec<f64> = idx.iter().map(|&i| v0[i]).collect();
    let mass: Vec<f64> = idx.iter().map(|&i| st.parts.mass[i]).collect();
    let start: Vec<f64> = idx.iter().map(|&i| s[i]).collect();
    let pb = Problem {
        volume: &volume,
        mass: &mass,
        cap: c.shepard_iterations,
        tolerance: c.shepard_tolerance,
    };
    let mut sp = Particles::<K, B> {
        cx,
        st,
        idx: &idx,
        v0,
        vol: v0.to_vec(),
        active,
        groups,
        tree,
        pairs: 0,
        kernel: PhantomData,
    };
    let (x, steps) = match inactive {
        0 => lanczos(&mut sp, &pb, &start),
        _ => power(&mut sp, &pb, &start),
    };
    let num: Vec<f64> = mass.iter().zip(&x).map(|(m, x)| m * x).collect();
    let anchor: Vec<f64> = mass.iter().zip(&start).map(|(m, x)| m * x).collect();
    let sums = sp.sums(&[num, anchor]);
    let scale = sums[1] / sums[0];
    for (&i, x) in idx.iter().zip(&x) {
        s[i] = x * scale;
    }
    (steps, sp.pairs)
}
