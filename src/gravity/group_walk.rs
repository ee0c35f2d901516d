//! The group walk the run uses (Barnes 1990, ApJ 362, 581): the tree is
//! walked once per group of at most [`GROUP_SIZE`] targets, the nodes where
//! a walk down the targets' own tree first meets that many active
//! particles (the targets: all particles, or with individual time steps
//! those on the current sub-step; see [`field_grouped`]). The
//! three opening tests of [`super::walk`] are applied to the group's
//! particle bounding box, made conservative as for the essential trees
//! (`TargetBox::may_open`), so a group opens at least what each member
//! would; the accepted nodes and the particles of opened leaves form one
//! interaction list, summed for every member in [`LANES`] independent
//! lanes. At the same setting this is about twice as accurate as the
//! per-target walk and faster (`consph bench gravity`).

use super::multipole::{far_field, Quadrupole};
use super::octree::Octree;
use super::target_box::{cut_boxes, TargetBox};
use super::walk::{Field, Opening};
use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::Vec3;
use rayon::prelude::*;

/// Independent partial sums of a group member's node list.
pub const LANES: usize = 4;

/// Targets per walk group of [`field_grouped`]: the nodes where a walk
/// down the target tree first meets at most this many active particles.
pub const GROUP_SIZE: usize = 32;

/// What one group's walk found: the accepted nodes' moments and the
/// particles of the opened leaves, as structures of arrays.
#[derive(Default)]
struct Lists {
    com: [Vec<f64>; 3],
    mass: Vec<f64>,
    /// The quadrupoles, component by component ([xx, yy, zz, xy, xz, yz]).
    quad: [Vec<f64>; 6],
    x: [Vec<f64>; 3],
    m: Vec<f64>,
    eps: Vec<f64>,
    index: Vec<usize>,
    stack: Vec<u32>,
}

impl Lists {
    fn clear(&mut self) {
        for d in 0..3 {
            self.com[d].clear();
            self.x[d].clear();
        }
        self.mass.clear();
        for q in &mut self.quad {
            q.clear();
        }
        self.m.clear();
        self.eps.clear();
        self.index.clear();
    }

    /// Walks `tree` for every target in `group` at once: a node the box
    /// test ([`TargetBox::may_open`], the per-target tests made
    /// conservative over the box) accepts goes to the node list, an opened
    /// leaf's particles to the particle list.
    fn collect(&mut self, tree: &Octree, group: &TargetBox, opening: Opening, g_const: f64) {
        let nodes = tree.nodes();
        if nodes.is_empty() {
            return;
        }
        let (pos, mass, eps, index) = (
            tree.positions(),
            tree.masses(),
            tree.softenings(),
            tree.original_indices(),
        );
        self.stack.clear();
        self.stack.push(0);
        while let Some(id) = self.stack.pop() {
            let node = &nodes[id as usize];
            if node.mass == 0.0 {
                continue;
            }
            let pseudo = node.start == node.end && node.is_leaf();
            if pseudo || !group.may_open(node, opening, g_const) {
                for d in 0..3 {
                    self.com[d].push(node.com[d]);
                }
                self.mass.push(node.mass);
                for (q, v) in self.quad.iter_mut().zip(node.quad) {
                    q.push(v);
                }
            } else if node.is_leaf() {
                for j in node.start as usize..node.end as usize {
                    for d in 0..3 {
                        self.x[d].push(pos[j][d]);
                    }
                    self.m.push(mass[j]);
                    self.eps.push(eps[j]);
                    self.index.push(index[j]);
                }
            } else {
                self.stack.extend(node.children().map(|c| c as u32));
            }
        }
    }

    /// The field (a/G, φ/G) of the lists at target x with softening `eps`,
    /// leaving out the particle `me`.
    #[inline(always)]
    fn sum<K: Kernel>(
        &self,
        soft: Softening<K>,
        x: Vec3,
        eps: f64,
        me: usize,
        near_list: &mut Vec<u32>,
    ) -> (Vec3, f64) {
        // The nodes in LANES independent sums (k mod LANES), so that the
        // compiler can evaluate LANES far fields at once.
        let mut lane_acc = [[0.0; LANES]; 3];
        let mut lane_phi = [0.0; LANES];
        let n = self.mass.len();
        let full = n / LANES * LANES;
        let q = &self.quad;
        for base in (0..full).step_by(LANES) {
            // Element-wise over the lanes, written out so that the compiler
            // keeps each quantity in one vector register (the far field of
            // `multipole::far_field`, lane by lane).
            let lane = |v: &[f64]| -> [f64; LANES] { std::array::from_fn(|l| v[base + l]) };
            let (cx, cy, cz, m) = (
                lane(&self.com[0]),
                lane(&self.com[1]),
                lane(&self.com[2]),
                lane(&self.mass),
            );
            let (qxx, qyy, qzz) = (lane(&q[0]), lane(&q[1]), lane(&q[2]));
            let (qxy, qxz, qyz) = (lane(&q[3]), lane(&q[4]), lane(&q[5]));
            let dx: [f64; LANES] = std::array::from_fn(|l| x[0] - cx[l]);
            let dy: [f64; LANES] = std::array::from_fn(|l| x[1] - cy[l]);
            let dz: [f64; LANES] = std::array::from_fn(|l| x[2] - cz[l]);
            for l in 0..LANES {
                let r2 = dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l];
                let inv_r2 = 1.0 / r2;
                let inv_r = inv_r2.sqrt();
                let inv_r3 = inv_r * inv_r2;
                let inv_r5 = inv_r3 * inv_r2;
                let qdx = qxx[l] * dx[l] + qxy[l] * dy[l] + qxz[l] * dz[l];
                let qdy = qxy[l] * dx[l] + qyy[l] * dy[l] + qyz[l] * dz[l];
                let qdz = qxz[l] * dx[l] + qyz[l] * dy[l] + qzz[l] * dz[l];
                let dqd = dx[l] * qdx + dy[l] * qdy + dz[l] * qdz;
                let radial = -m[l] * inv_r3 - 2.5 * dqd * inv_r5 * inv_r2;
                lane_acc[0][l] += radial * dx[l] + qdx * inv_r5;
                lane_acc[1][l] += radial * dy[l] + qdy * inv_r5;
                lane_acc[2][l] += radial * dz[l] + qdz * inv_r5;
                lane_phi[l] += -m[l] * inv_r - 0.5 * dqd * inv_r5;
            }
        }
        for k in full..n {
            let d = [
                x[0] - self.com[0][k],
                x[1] - self.com[1][k],
                x[2] - self.com[2][k],
            ];
            let quad: Quadrupole = [q[0][k], q[1][k], q[2][k], q[3][k], q[4][k], q[5][k]];
            let (a, p) = far_field(d, self.mass[k], &quad);
            for c in 0..3 {
                lane_acc[c][0] += a[c];
            }
            lane_phi[0] += p;
        }
        let sum = |v: [f64; LANES]| (v[0] + v[1]) + (v[2] + v[3]);
        let mut acc = [sum(lane_acc[0]), sum(lane_acc[1]), sum(lane_acc[2])];
        let mut phi = sum(lane_phi);
        // Particles: the Newtonian pairs in lanes without branches (a pair
        // inside either softening, or the target itself, weighs 0 there),
        // then the softened pairs one by one.
        let np = self.m.len();
        let full = np / LANES * LANES;
        let mut lane_acc = [[0.0; LANES]; 3];
        let mut lane_phi = [0.0; LANES];
        near_list.clear();
        let newtonian = |j: usize| {
            let d = [
                x[0] - self.x[0][j],
                x[1] - self.x[1][j],
                x[2] - self.x[2][j],
            ];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let reach = eps.max(self.eps[j]);
            let near = r2 < reach * reach || self.index[j] == me;
            let (w, r2) = if near { (0.0, 1.0) } else { (self.m[j], r2) };
            let inv = 1.0 / r2.sqrt();
            (d, w * inv * inv * inv, -w * inv, near)
        };
        for base in (0..full).step_by(LANES) {
            for l in 0..LANES {
                let (d, mg, p, near) = newtonian(base + l);
                for c in 0..3 {
                    lane_acc[c][l] -= mg * d[c];
                }
                lane_phi[l] += p;
                if near {
                    near_list.push((base + l) as u32);
                }
            }
        }
        for j in full..np {
            let (d, mg, p, near) = newtonian(j);
            for c in 0..3 {
                lane_acc[c][0] -= mg * d[c];
            }
            lane_phi[0] += p;
            if near {
                near_list.push(j as u32);
            }
        }
        for c in 0..3 {
            acc[c] += sum(lane_acc[c]);
        }
        phi += sum(lane_phi);
        for &j in near_list.iter() {
            let j = j as usize;
            if self.index[j] == me {
                continue;
            }
            let d = [
                x[0] - self.x[0][j],
                x[1] - self.x[1][j],
                x[2] - self.x[2][j],
            ];
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let (g, p) = soft.pair(r, eps, self.eps[j]);
            let mg = self.m[j] * g;
            for c in 0..3 {
                acc[c] -= mg * d[c];
            }
            phi += self.m[j] * p;
        }
        (acc, phi)
    }
}

/// The field at the particles of `local` (each with its own softening)
/// from `trees` (`local` among them, its particles left out of their own
/// sums), walked once per group of at most [`GROUP_SIZE`] targets with the
/// box test of [`TargetBox`] (Barnes 1990, ApJ 362, 581: the interaction
/// list of a group serves all its members). The box test opens at least
/// what each member's own test would, so the group walk is at least as
/// accurate as [`field`] at the same setting and costs fewer tree
/// traversals. `a_old` is indexed like the arrays `local` was built from,
/// and so is the result.
///
/// `active` (`None`: every particle) marks the targets, indexed like
/// `a_old`: the groups are cut from `local` counting active particles
/// only, each group's box, largest softening and smallest |a_old| are its
/// active members', and only they are summed; every particle of `trees`
/// stays a source. An inactive particle's entry is zero (acceleration,
/// potential and interactions), and costs nothing beyond the O(N) prefix
/// sum of the flags. This is the usual block-time-step practice (Springel
/// 2005, MNRAS 364, 1105, §5: forces for the active particles only, from
/// the tree of all particles at their drifted positions).
///
/// [`field`]: super::walk::field
pub fn field_grouped<K: Kernel>(
    local: &Octree,
    trees: &[&Octree],
    opening: Opening,
    a_old: Option<&[f64]>,
    g_const: f64,
    active: Option<&[bool]>,
) -> Field {
    let cut = cut_boxes(local, a_old, active, GROUP_SIZE as u32);
    let (groups, members) = (&cut.groups, &cut.members);
    let soft = Softening::<K>::new();
    let (pos, eps, index) = (
        local.positions(),
        local.softenings(),
        local.original_indices(),
    );
    let per_group: Vec<Vec<(usize, Vec3, f64, u32)>> = groups
        .par_iter()
        .map_init(<(Lists, Vec<u32>)>::default, |lists, (group, range)| {
            lists.0.clear();
            for tree in trees {
                lists.0.collect(tree, group, opening, g_const);
            }
            let listed = (lists.0.mass.len() + lists.0.m.len()) as u32;
            let members = &members[range.clone()];
            let mut out = Vec::with_capacity(members.len());
            let (lists, near_list) = (&lists.0, &mut lists.1);
            crate::simd::best(
                #[inline(always)]
                || {
                    // A plain loop, so that the sums inline into the AVX2
                    // instance.
                    for &j in members {
                        let j = j as usize;
                        let (a, p) = lists.sum(soft, pos[j], eps[j], index[j], near_list);
                        let a = [g_const * a[0], g_const * a[1], g_const * a[2]];
                        out.push((index[j], a, g_const * p, listed.saturating_sub(1)));
                    }
                },
            );
            out
        })
        .collect();
    let n = local.len();
    let mut f = Field {
        acc: vec![[0.0; 3]; n],
        potential: vec![0.0; n],
        interactions: vec![0; n],
    };
    for (i, a, p, c) in per_group.into_iter().flatten() {
        f.acc[i] = a;
        f.potential[i] = p;
        f.interactions[i] = c;
    }
    f
}
