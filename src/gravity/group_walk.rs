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

use super::lanes::{Wide, V4};
#[cfg(target_arch = "x86_64")]
use super::lanes::{Xmm2, Ymm};
use super::multipole::{far_field, Quadrupole};
use super::near::Near;
use super::newtonian::{newtonian_lanes, ParticleBlock};
use super::octree::Octree;
use super::target_box::{cut_boxes, TargetBox};
use super::walk::{Field, Opening};
use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::Vec3;
use rayon::prelude::*;

pub use super::lanes::LANES;

/// Targets per walk group of [`field_grouped`]: the nodes where a walk
/// down the target tree first meets at most this many active particles.
pub const GROUP_SIZE: usize = 32;

/// [`LANES`] consecutive entries of the node list (list position k sits in
/// block k / LANES, lane k mod LANES), each quantity as one lane vector.
#[derive(Clone, Copy, Default)]
struct NodeBlock {
    com: [V4; 3],
    mass: V4,
    /// The quadrupoles, component by component ([xx, yy, zz, xy, xz, yz]).
    quad: [V4; 6],
}

/// What one group's walk found: the accepted nodes' moments and the
/// particles of the opened leaves, in blocks of [`LANES`] (structures of
/// arrays, one block per vector of lanes).
#[derive(Default)]
struct Lists {
    nodes: Vec<NodeBlock>,
    n_nodes: usize,
    particles: Vec<ParticleBlock>,
    n_particles: usize,
}

/// The block and lane of list position `k`, a new block when `k` opens one.
#[inline(always)]
fn slot<B: Default>(blocks: &mut Vec<B>, k: usize) -> (&mut B, usize) {
    if k.is_multiple_of(LANES) {
        blocks.push(B::default());
    }
    (&mut blocks[k / LANES], k % LANES)
}

/// The far field at x of whole node blocks, lane by lane (the far field
/// of `multipole::far_field`, one lane per list position mod [`LANES`]):
/// the lanes of a/G (three) and φ/G.
#[inline(always)]
fn far_blocks<W: Wide>(nodes: &[NodeBlock], x: Vec3) -> [V4; 4] {
    let zero = W::splat(0.0);
    let (mut acc, mut phi) = ([zero; 3], zero);
    let (half, one, two_and_half) = (W::splat(0.5), W::splat(1.0), W::splat(2.5));
    let xs = [W::splat(x[0]), W::splat(x[1]), W::splat(x[2])];
    for b in nodes {
        let q = &b.quad;
        let q = [
            W::load(q[0]),
            W::load(q[1]),
            W::load(q[2]),
            W::load(q[3]),
            W::load(q[4]),
            W::load(q[5]),
        ];
        let m = W::load(b.mass);
        let c = [W::load(b.com[0]), W::load(b.com[1]), W::load(b.com[2])];
        let (dx, dy, dz) = (xs[0] - c[0], xs[1] - c[1], xs[2] - c[2]);
        let r2 = dx * dx + dy * dy + dz * dz;
        let inv_r2 = one / r2;
        let inv_r = inv_r2.sqrt();
        let inv_r3 = inv_r * inv_r2;
        let inv_r5 = inv_r3 * inv_r2;
        let qdx = q[0] * dx + q[3] * dy + q[4] * dz;
        let qdy = q[3] * dx + q[1] * dy + q[5] * dz;
        let qdz = q[4] * dx + q[5] * dy + q[2] * dz;
        let dqd = dx * qdx + dy * qdy + dz * qdz;
        let radial = -m * inv_r3 - two_and_half * dqd * inv_r5 * inv_r2;
        acc[0] = acc[0] + (radial * dx + qdx * inv_r5);
        acc[1] = acc[1] + (radial * dy + qdy * inv_r5);
        acc[2] = acc[2] + (radial * dz + qdz * inv_r5);
        phi = phi + (-m * inv_r - half * dqd * inv_r5);
    }
    [acc[0].store(), acc[1].store(), acc[2].store(), phi.store()]
}

/// [`far_blocks`] in AVX2 vectors.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn far_blocks_avx2(nodes: &[NodeBlock], x: Vec3) -> [V4; 4] {
    far_blocks::<Ymm>(nodes, x)
}

/// [`far_blocks`] in the widest vectors the CPU has (the same bits in
/// any: `CONSPH_SIMD=baseline` picks SSE2).
#[inline(always)]
fn far_blocks_best(nodes: &[NodeBlock], x: Vec3) -> [V4; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::simd::use_avx2() {
            // SAFETY: `use_avx2` is true only when the CPU has AVX2.
            return unsafe { far_blocks_avx2(nodes, x) };
        }
        far_blocks::<Xmm2>(nodes, x)
    }
    #[cfg(not(target_arch = "x86_64"))]
    far_blocks::<V4>(nodes, x)
}

/// The sum of the lanes, in a fixed order.
#[inline(always)]
fn lane_sum(v: V4) -> f64 {
    let v = v.0;
    (v[0] + v[1]) + (v[2] + v[3])
}

/// The lane sums of an acceleration and a potential.
#[inline(always)]
fn lane_sums(acc: [V4; 3], phi: V4) -> (Vec3, f64) {
    (
        [lane_sum(acc[0]), lane_sum(acc[1]), lane_sum(acc[2])],
        lane_sum(phi),
    )
}

impl Lists {
    fn clear(&mut self) {
        self.nodes.clear();
        self.particles.clear();
        self.n_nodes = 0;
        self.n_particles = 0;
    }

    /// Entries listed (nodes and particles).
    fn len(&self) -> usize {
        self.n_nodes + self.n_particles
    }

    /// Walks `tree` for every target in `group` at once: a node the box
    /// test ([`TargetBox::may_open`], the per-target tests made
    /// conservative over the box) accepts goes to the node list, an opened
    /// leaf's particles to the particle list. The walk runs forward through
    /// the tree's threaded layout ([`super::threaded`]): an opened node's
    /// first child is the next entry, and an accepted, empty or leaf node's
    /// subtree ends at its `skip`.
    fn collect(&mut self, tree: &Octree, group: &TargetBox, opening: Opening, g_const: f64) {
        let threaded = tree.threaded();
        let (walk, quads) = (&threaded.nodes[..], &threaded.quad[..]);
        let (pos, mass, eps, index) = (
            tree.positions(),
            tree.masses(),
            tree.softenings(),
            tree.original_indices(),
        );
        let mut at = 0;
        while let Some(node) = walk.get(at) {
            if node.mass == 0.0 {
                at = node.skip as usize;
                continue;
            }
            let pseudo = node.start == node.end && node.leaf;
            if pseudo || !group.may_open(node, opening, g_const) {
                let (b, l) = slot(&mut self.nodes, self.n_nodes);
                self.n_nodes += 1;
                for d in 0..3 {
                    b.com[d].0[l] = node.com[d];
                }
                b.mass.0[l] = node.mass;
                for (q, v) in b.quad.iter_mut().zip(quads[at]) {
                    q.0[l] = v;
                }
                at = node.skip as usize;
            } else if node.leaf {
                for j in node.start as usize..node.end as usize {
                    let (b, l) = slot(&mut self.particles, self.n_particles);
                    self.n_particles += 1;
                    for d in 0..3 {
                        b.x[d].0[l] = pos[j][d];
                    }
                    b.m.0[l] = mass[j];
                    b.eps.0[l] = eps[j];
                    b.index[l] = index[j];
                }
                at = node.skip as usize;
            } else {
                at += 1;
            }
        }
    }

    /// The far field of the node list at x: (a/G, φ/G). List position k
    /// goes to lane k mod [`LANES`], except the last partial block, whose
    /// entries all go to lane 0 in order; the lanes are then summed by
    /// [`lane_sum`].
    #[inline(always)]
    fn far(&self, x: Vec3) -> (Vec3, f64) {
        let full = self.n_nodes / LANES;
        let [a0, a1, a2, mut phi] = far_blocks_best(&self.nodes[..full], x);
        let mut acc = [a0, a1, a2];
        if let Some(b) = self.nodes.get(full) {
            for l in 0..self.n_nodes % LANES {
                let c = |v: V4| v.0[l];
                let d = [x[0] - c(b.com[0]), x[1] - c(b.com[1]), x[2] - c(b.com[2])];
                let q = &b.quad;
                let quad: Quadrupole = [c(q[0]), c(q[1]), c(q[2]), c(q[3]), c(q[4]), c(q[5])];
                let (a, p) = far_field(d, c(b.mass), &quad);
                for k in 0..3 {
                    acc[k].0[0] += a[k];
                }
                phi.0[0] += p;
            }
        }
        lane_sums(acc, phi)
    }

    /// The Newtonian pairs of the particle list at x with softening `eps`
    /// (a/G, φ/G), lanes as in [`Lists::far`]; the pairs inside either
    /// softening, and the target `me` itself, go to `near`
    /// ([`newtonian_lanes`]).
    #[inline(always)]
    fn newtonian(&self, x: Vec3, eps: f64, me: usize, near: &mut Vec<u32>) -> (Vec3, f64) {
        let [a0, a1, a2, phi] =
            newtonian_lanes(&self.particles, self.n_particles, x, eps, me, near);
        lane_sums([a0, a1, a2], phi)
    }

    /// The field (a/G, φ/G) of the lists at target x with softening `eps`,
    /// leaving out the particle `me`: the far field, the Newtonian pairs,
    /// then the softened pairs in list order (a dense pass, [`Near`]).
    #[inline(always)]
    fn sum<K: Kernel>(
        &self,
        soft: Softening<K>,
        x: Vec3,
        eps: f64,
        me: usize,
        near: &mut Near,
    ) -> (Vec3, f64) {
        let (mut acc, mut phi) = self.far(x);
        let (a, p) = self.newtonian(x, eps, me, &mut near.list);
        for c in 0..3 {
            acc[c] += a[c];
        }
        phi += p;
        near.clear(near.list.len());
        for i in 0..near.list.len() {
            let j = near.list[i] as usize;
            let (b, l) = (&self.particles[j / LANES], j % LANES);
            let d = [x[0] - b.x[0].0[l], x[1] - b.x[1].0[l], x[2] - b.x[2].0[l]];
            near.push(d, b.eps.0[l], b.m.0[l], b.index[l] != me);
        }
        near.add_to(soft, eps, &mut acc, &mut phi);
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
        .map_init(<(Lists, Near)>::default, |lists, (group, range)| {
            lists.0.clear();
            for tree in trees {
                lists.0.collect(tree, group, opening, g_const);
            }
            let listed = lists.0.len() as u32;
            let members = &members[range.clone()];
            let mut out = Vec::with_capacity(members.len());
            let (lists, near) = (&lists.0, &mut lists.1);
            crate::simd::best(
                #[inline(always)]
                || {
                    // A plain loop, so that the sums inline into the AVX2
                    // instance.
                    for &j in members {
                        let j = j as usize;
                        let (a, p) = lists.sum(soft, pos[j], eps[j], index[j], near);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::Rng;

    /// Each lane of the vectorised far field is the scalar
    /// `multipole::far_field` summed over that lane's list positions in
    /// order, bit for bit, in every vector width.
    #[test]
    fn far_field_lanes_are_the_scalar_sums() {
        let mut rng = Rng::new(11);
        let mut u = || rng.uniform() - 0.5;
        let mut nodes = vec![NodeBlock::default(); 37];
        for b in &mut nodes {
            for l in 0..LANES {
                for d in 0..3 {
                    b.com[d].0[l] = u();
                }
                b.mass.0[l] = u() + 1.0;
                for q in &mut b.quad {
                    q.0[l] = 1e-2 * u();
                }
            }
        }
        let x = [2.1, -1.7, 0.9];
        let mut want = [V4::default(); 4];
        for b in &nodes {
            for l in 0..LANES {
                let c = |v: V4| v.0[l];
                let d = [x[0] - c(b.com[0]), x[1] - c(b.com[1]), x[2] - c(b.com[2])];
                let quad = b.quad.map(c);
                let (a, p) = far_field(d, c(b.mass), &quad);
                for k in 0..3 {
                    want[k].0[l] += a[k];
                }
                want[3].0[l] += p;
            }
        }
        assert_eq!(far_blocks::<V4>(&nodes, x), want);
        assert_eq!(far_blocks_best(&nodes, x), want);
        #[cfg(target_arch = "x86_64")]
        assert_eq!(far_blocks::<Xmm2>(&nodes, x), want);
    }
}
