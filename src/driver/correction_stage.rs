//! The stages of the consistency corrections (`[sph] correction`,
//! `hydro::correction`):
//!
//! * after the density, for the Shepard schemes: the Shepard factors S_a,
//!   ρ_a ← ρ_a / S_a, ghosts refreshed (one factor for `shepard`, the power
//!   iteration of `consistent_shepard`);
//! * after the partition-of-unity pass, for the matrix schemes: every
//!   active particle's operator (every particle's, with the ghosts', when
//!   the force loop reads b's: IAD₀), with the fallbacks counted.
//!
//! M0 of a Shepard scheme is reported for the kernel it uses, W/S, with
//! the volumes it uses: Σ_b V_b W_ab / S_a.

use super::Simulation;
use crate::hydro::correction::{build_corrections, kernel_sums, Built, Correction};
use crate::kernel::Kernel;
use crate::neighbours::NeighbourTree;
use crate::space::Boundary;
use std::time::Instant;

/// What the corrections hold between the stages of a step.
#[derive(Debug, Clone, Default)]
pub struct CorrectionState {
    /// S_a of the active particles (store index; 1 elsewhere), for the
    /// Shepard schemes.
    pub shepard: Vec<f64>,
    /// The operators of the matrix schemes (store index).
    pub built: Built,
    /// Power steps of consistent Shepard in the last step.
    pub shepard_steps: u32,
}

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    /// The Shepard factors of the active particles and their corrected
    /// densities (ghosts refreshed); returns the kernel evaluations.
    pub(super) fn shepard_stage(&mut self, tree: &NeighbourTree) -> u64 {
        let c = self.plan.loaded.scene.sph.correction();
        let t = Instant::now();
        let active = self.active();
        let groups = self.active_groups(&active);
        let own = self.halo.local.clone();
        let p = &self.parts;
        let v0: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
        let rho0 = p.rho.clone();
        // S⁽¹⁾ = M0 with the summation volumes.
        let (mut s, mut pairs) = kernel_sums::<K, B>(&self.bnd, p, &v0, &groups, &active, tree);
        let mut steps = 0;
        let consistent = c.kind == crate::hydro::correction::CorrectionKind::ConsistentShepard;
        if consistent {
            // The scale of S is free (the problem is homogeneous): it is
            // held at the mass-weighted mean of the plain factor S⁽¹⁾ over
            // the active particles, so that the density keeps the plain
            // Shepard scale whichever particles are active.
            let mass_mean = |x: &[f64], p: &crate::particles::Particles| {
                let (mut num, mut den) = (0.0, 0.0);
                for i in own.clone().filter(|&i| active[i]) {
                    num += p.mass[i] * x[i];
                    den += p.mass[i];
                }
                self.comm.sum_f64(num) / self.comm.sum_f64(den).max(f64::MIN_POSITIVE)
            };
            let anchor = mass_mean(&s, &self.parts);
            // Ghosts need their S for the volumes V⁰ S.
            let mut vol = v0.clone();
            loop {
                for i in 0..vol.len() {
                    if active[i] {
                        vol[i] = v0[i] * s[i];
                    }
                }
                self.halo.refresh(self.comm, &mut [&mut vol]);
                let p = &self.parts;
                let (m, n) = kernel_sums::<K, B>(&self.bnd, p, &vol, &groups, &active, tree);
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
                let worst = self.comm.max_f64(worst);
                if worst <= c.shepard_tolerance || steps >= c.shepard_iterations {
                    break;
                }
                let scale = anchor / mass_mean(&m, p);
                for i in own.clone().filter(|&i| active[i]) {
                    s[i] = m[i] * scale;
                }
            }
        }
        let p = &mut self.parts;
        for i in own.clone() {
            if active[i] {
                p.rho[i] = rho0[i] / s[i];
            } else {
                s[i] = 1.0;
            }
        }
        self.halo.refresh(self.comm, &mut [&mut p.rho]);
        self.correction.shepard = s;
        self.correction.shepard_steps = steps;
        self.timers.add("correction", t.elapsed().as_secs_f64());
        pairs
    }

    /// M0 of the active particles for the kernel W/S of a Shepard scheme.
    pub(super) fn shepard_m0(&mut self) {
        if self.correction.shepard.len() != self.parts.len() {
            return;
        }
        let active = self.active();
        for (i, s) in self.correction.shepard.iter().enumerate() {
            if active[i] {
                self.parts.m0[i] /= s;
            }
        }
    }

    /// The operators of a matrix scheme `C`; returns the kernel
    /// evaluations.
    pub(super) fn correction_stage<C: Correction>(&mut self, tree: &NeighbourTree) -> u64 {
        if C::WIDTH == 0 {
            return 0;
        }
        let t = Instant::now();
        let own = self.halo.local.clone();
        // IAD₀ reads b's operator: every particle of the rank needs one.
        let need: Vec<bool> = match C::CONSERVATIVE {
            true => (0..self.parts.len()).map(|i| own.contains(&i)).collect(),
            false => self.active(),
        };
        let groups = self.active_groups(&need);
        let max = self.plan.loaded.scene.sph.correction().max_condition;
        let mut built =
            build_corrections::<K, B, C>(&self.bnd, &self.parts, &groups, &need, tree, max);
        if C::CONSERVATIVE && self.comm.size() > 1 {
            let stride = Built::stride::<C>();
            let n = self.parts.len();
            let mut cols: Vec<Vec<f64>> = (0..stride)
                .map(|k| (0..n).map(|i| built.data[i * stride + k]).collect())
                .collect();
            let mut refs: Vec<&mut [f64]> = cols.iter_mut().map(|c| c.as_mut_slice()).collect();
            self.halo.refresh(self.comm, &mut refs);
            for (k, c) in cols.iter().enumerate() {
                for i in 0..n {
                    built.data[i * stride + k] = c[i];
                }
            }
        }
        // Only the active particles' fallbacks count (IAD₀ builds more).
        let stride = Built::stride::<C>();
        let active = self.active();
        built.fallbacks = active
            .iter()
            .enumerate()
            .filter(|&(i, &a)| a && built.data[i * stride] != 1.0)
            .count() as u64;
        let pairs = built.pairs;
        self.correction.built = built;
        self.timers.add("correction", t.elapsed().as_secs_f64());
        pairs
    }
}
