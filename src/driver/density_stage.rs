//! The h solve over halos, the density stage of a step: each round
//! builds the halo for the groups' reaches and solves the groups whose
//! particles end their step now and are still pending, and H, ρ and Ω are
//! refreshed on the ghosts at the end.

use super::{shifted, Simulation, Traffic};
use crate::hydro::density::{
    first_guess_distributed, solve_density_within, DensityParams, DensityReport, Within,
};
use crate::kernel::Kernel;
use crate::neighbours::NeighbourTree;
use crate::space::Boundary;
use crate::space::{build_groups, curve_key, Group};
use std::time::Instant;

/// A particle's halo first reaches this factor times its starting H: room
/// for the solve's near lists (1.1 H) and for H to grow by a quarter
/// before the halo must be widened.
const HALO_REACH: f64 = 1.4;
/// A particle that outgrew its halo asks for this factor beyond the near
/// list it needed.
const HALO_WIDEN: f64 = 1.25;

impl<K: Kernel, B: Boundary> Simulation<'_, K, B> {
    fn h_max(&self) -> f64 {
        if self.sim_box.periodic {
            0.5 * self.sim_box.min_edge() * (1.0 - 1e-12)
        } else {
            2.0 * self.sim_box.diagonal()
        }
    }

    /// The h solve over halos: each round builds the halo for the groups'
    /// reaches and solves the groups still pending; a group whose member
    /// outgrew its reach asks for more, and the round repeats for it alone.
    /// Then H, ρ and Ω are refreshed on the ghosts. Returns the work and the tree over
    /// the final store.
    pub(super) fn density(
        &mut self,
        traffic: &mut Traffic,
    ) -> Result<(DensityReport, NeighbourTree), String> {
        let n = self.plan.n_neighbours;
        let h_max = self.h_max();
        // Particles without an H (from the IC file) start from their cell's.
        if self
            .comm
            .max_u64(self.parts.h.iter().any(|&h| h <= 0.0) as u64)
            == 1
        {
            let keys: Vec<u64> = self
                .parts
                .pos
                .iter()
                .map(|&x| curve_key(x, &self.sim_box))
                .collect();
            let guess = first_guess_distributed(self.comm, &keys, &self.sim_box, n, h_max);
            for (h, g) in self.parts.h.iter_mut().zip(guess) {
                if *h <= 0.0 {
                    *h = g;
                }
            }
        }
        let params = DensityParams {
            n_target: n,
            tolerance: self.plan.loaded.scene.sph.h_tolerance,
            h_max,
        };
        // Each particle's halo reach: room for its near lists beyond H.
        let one_rank = self.comm.size() == 1;
        let mut reach: Vec<f64> = self
            .parts
            .h
            .iter()
            .map(|&h| {
                if one_rank {
                    f64::INFINITY
                } else {
                    HALO_REACH * h.min(h_max)
                }
            })
            .collect();
        // Groups with members still to solve, and those members: the
        // particles whose step ends now.
        let tick = self.clock.tick;
        let mut todo: Vec<bool> = self.parts.tick_end.iter().map(|&t| t == tick).collect();
        let mut pending: Vec<usize> = (0..self.groups.len())
            .filter(|&k| self.groups[k].range().any(|i| todo[i]))
            .collect();
        let mut report = DensityReport::default();
        let bar = self.stage_bar("density: h solve");
        let t = Instant::now();
        let local_tree = NeighbourTree::build(&self.groups, &self.sim_box);
        self.timers.add("tree", t.elapsed().as_secs_f64());
        loop {
            traffic.halo_rounds += 1;
            let tree = self.widen_halo(&reach, &pending, &local_tree);
            let own = self.halo.local.clone();
            let groups: Vec<Group> = pending
                .iter()
                .map(|&k| shifted(&self.groups[k], own.start))
                .collect();
            let mut store_reach = vec![0.0; self.parts.len()];
            store_reach[own.clone()].copy_from_slice(&reach);
            let mut store_todo = vec![false; self.parts.len()];
            store_todo[own.clone()].copy_from_slice(&todo);
            let within = Within {
                reach: &store_reach,
                pending: &store_todo,
            };
            let out = solve_density_within::<K, B>(
                &self.bnd,
                &mut self.parts,
                &groups,
                within,
                &tree,
                &params,
                &bar,
            )
            .map_err(|e| e.to_string());
            self.comm
                .all_ok(out.as_ref().map(|_| ()).map_err(|e| e.clone()))?;
            let out = out?;
            report = report.merge(out.report);
            // A member short of neighbours asks for what it lacked, and a
            // margin; it alone is solved again.
            todo.fill(false);
            for &(i, needed) in &out.short {
                reach[i - own.start] = needed * HALO_WIDEN;
                todo[i - own.start] = true;
            }
            pending.retain(|&k| self.groups[k].range().any(|i| todo[i]));
            if self.comm.max_u64(pending.len() as u64) == 0 {
                bar.finish_and_clear();
                let t = Instant::now();
                // What the density loop computed, for the loops that read
                // it from neighbours (the M0 pass reads ρ; symmetric force
                // loops will read H and Ω too).
                let p = &mut self.parts;
                self.halo
                    .refresh(self.comm, &mut [&mut p.h, &mut p.rho, &mut p.omega]);
                self.timers.add("halo", t.elapsed().as_secs_f64());
                return Ok((report, tree));
            }
        }
    }

    /// Widens the halo to hold every particle within `reach[a]` of each
    /// member a of the groups `pending`, and returns the tree over ghosts
    /// and particles.
    fn widen_halo(
        &mut self,
        reach: &[f64],
        pending: &[usize],
        local_tree: &NeighbourTree,
    ) -> NeighbourTree {
        let groups: Vec<Group> = pending.iter().map(|&k| self.groups[k]).collect();
        let t = Instant::now();
        let store = std::mem::take(&mut self.parts);
        self.parts = self.halo.widen(
            self.comm,
            &self.bnd,
            &self.sim_box,
            store,
            &groups,
            reach,
            local_tree,
        );
        self.timers.add("halo", t.elapsed().as_secs_f64());
        let t = Instant::now();
        let tree = NeighbourTree::build(&self.store_groups(), &self.sim_box);
        self.timers.add("tree", t.elapsed().as_secs_f64());
        tree
    }

    /// Groups over the whole store in index order: the ghosts' runs are
    /// cut like the rank's own.
    pub(super) fn store_groups(&self) -> Vec<Group> {
        let size = self.plan.loaded.scene.sph.group_size;
        let own = self.halo.local.clone();
        let mut all = self.ghost_groups(0..own.start, size);
        all.extend(self.groups.iter().map(|g| shifted(g, own.start)));
        all.extend(self.ghost_groups(own.end..self.parts.len(), size));
        all
    }

    /// Groups of the ghosts in `range` of the store.
    fn ghost_groups(&self, range: std::ops::Range<usize>, size: usize) -> Vec<Group> {
        let pos = &self.parts.pos[range.clone()];
        let keys: Vec<u64> = pos.iter().map(|&x| curve_key(x, &self.sim_box)).collect();
        build_groups(&keys, pos, size)
            .iter()
            .map(|g| shifted(g, range.start))
            .collect()
    }
}
