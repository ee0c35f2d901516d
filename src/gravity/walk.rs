//! The tree walk: accelerations and potentials of a set of targets from an
//! [`Octree`], parallel over targets.
//!
//! For each target the walk starts at the root. A node is accepted, and its
//! monopole + quadrupole far field ([`super::multipole::far_field`]) used,
//! unless one of these opens it:
//!
//! * the opening criterion ([`Opening`]): geometric (Barnes & Hut 1986),
//!   l/r > θ with l the node's side and r the distance to its centre of mass;
//!   or relative (Springel 2005, MNRAS 364, 1105, eq. 18),
//!   G M / r² (l/r)² > α |a_old|, which falls back to geometric θ = 0.5 when
//!   no old accelerations are given (the first step);
//! * the target lies inside the node's cube enlarged by [`BOX_ENLARGEMENT`]
//!   (Springel 2005, §3.1, which guards against large errors when the centre
//!   of mass sits near a face);
//! * the closest point of the node's cube is nearer than the softening of
//!   any pair, max(ε_target, ε_max of the node): then not every pair is
//!   Newtonian and the multipole expansion would be wrong.
//!
//! An opened leaf is summed particle by particle with the softened pair
//! factors of [`super::direct`] (½[g(r, ε_a) + g(r, ε_b)]), so θ → 0
//! reproduces direct summation to rounding.
//!
//! The run uses the group walk of [`super::group_walk`] instead; this
//! per-target walk is the reference it is measured against.

use super::multipole::far_field;
use super::octree::Octree;
use crate::kernel::Kernel;
use crate::kernel::Softening;
use crate::math::Vec3;
use rayon::prelude::*;

/// The node cube is enlarged by this factor for the "target inside" test.
pub const BOX_ENLARGEMENT: f64 = 1.1;

/// θ of the geometric fallback when the relative criterion has no old
/// accelerations.
pub const FALLBACK_THETA: f64 = 0.5;

/// The node-opening criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Opening {
    /// Open when l / r > θ (Barnes & Hut 1986).
    Geometric {
        /// The opening angle θ.
        theta: f64,
    },
    /// Open when G M / r² (l/r)² > α |a_old| (Springel 2005, eq. 18).
    Relative {
        /// The tolerance α.
        tolerance: f64,
    },
}

/// Accelerations and potentials (G Σ m φ) at `targets` with softenings
/// `target_eps`.
///
/// `target_index[i]`, when given, is the index (in the arrays the tree was
/// built from) of the tree particle that target i is, or `usize::MAX` for an
/// outside target; that particle is left out of its own sum. `a_old[i]` is
/// |a| of target i from the previous step, for [`Opening::Relative`].
pub fn accelerations<K: Kernel>(
    tree: &Octree,
    targets: &[Vec3],
    target_eps: &[f64],
    target_index: Option<&[usize]>,
    opening: Opening,
    a_old: Option<&[f64]>,
    g_const: f64,
) -> (Vec<Vec3>, Vec<f64>) {
    let f = field::<K>(
        &[tree],
        targets,
        target_eps,
        target_index,
        opening,
        a_old,
        g_const,
    );
    (f.acc, f.potential)
}

/// The field of several trees at a set of targets, with the work done.
#[derive(Debug, Clone, Default)]
pub struct Field {
    /// Accelerations.
    pub acc: Vec<Vec3>,
    /// Specific potentials (G included).
    pub potential: Vec<f64>,
    /// Interactions per target: accepted nodes plus particle pairs.
    pub interactions: Vec<u32>,
}

/// The summed field of `trees` (walked in order for each target) at
/// `targets`; otherwise as [`accelerations`]. Imported trees hold only
/// foreign particles ([`super::octree::FOREIGN`]), so `target_index`
/// applies to every tree.
pub fn field<K: Kernel>(
    trees: &[&Octree],
    targets: &[Vec3],
    target_eps: &[f64],
    target_index: Option<&[usize]>,
    opening: Opening,
    a_old: Option<&[f64]>,
    g_const: f64,
) -> Field {
    assert_eq!(
        targets.len(),
        target_eps.len(),
        "accelerations: targets and eps lengths differ"
    );
    if let Some(ix) = target_index {
        assert_eq!(
            ix.len(),
            targets.len(),
            "accelerations: target_index length differs"
        );
    }
    if let Some(a) = a_old {
        assert_eq!(
            a.len(),
            targets.len(),
            "accelerations: a_old length differs"
        );
    }
    let soft = Softening::<K>::new();
    let per_target: Vec<(Vec3, f64, u32)> = (0..targets.len())
        .into_par_iter()
        .map_init(
            || Vec::with_capacity(128),
            |stack, i| {
                let criterion = criterion(opening, a_old.map(|a| a[i]), g_const);
                let me = target_index.map_or(usize::MAX, |ix| ix[i]);
                let (mut acc, mut phi, mut count) = ([0.0; 3], 0.0, 0u32);
                for tree in trees {
                    let (a, p, c) =
                        walk(tree, soft, targets[i], target_eps[i], me, criterion, stack);
                    for k in 0..3 {
                        acc[k] += a[k];
                    }
                    phi += p;
                    count += c;
                }
                (acc.map(|x| g_const * x), g_const * phi, count)
            },
        )
        .collect();
    let mut f = Field::default();
    for (a, p, c) in per_target {
        f.acc.push(a);
        f.potential.push(p);
        f.interactions.push(c);
    }
    f
}

/// The criterion of a target whose last |a| was `a_old` (none: the first
/// step, which falls back to geometric θ = [`FALLBACK_THETA`]).
pub(super) fn criterion(opening: Opening, a_old: Option<f64>, g_const: f64) -> Criterion {
    match (opening, a_old) {
        (Opening::Geometric { theta }, _) => Criterion::Geometric(theta * theta),
        (Opening::Relative { tolerance }, Some(a)) => Criterion::Relative(tolerance * a / g_const),
        (Opening::Relative { .. }, None) => Criterion::Geometric(FALLBACK_THETA * FALLBACK_THETA),
    }
}

/// The opening test of one target, in squared or G-free form.
#[derive(Debug, Clone, Copy)]
pub(super) enum Criterion {
    /// θ²: open when l² > θ² r².
    Geometric(f64),
    /// α |a_old| / G: open when M l² > (α |a_old| / G) r⁴.
    Relative(f64),
}

/// Squared distance from x to the closest point of the cube (centre, half).
#[inline(always)]
fn box_distance2(x: Vec3, centre: Vec3, half: f64) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let d = ((x[k] - centre[k]).abs() - half).max(0.0);
        d2 += d * d;
    }
    d2
}

/// Walks the tree for one target; returns (a/G, φ/G, interactions).
fn walk<K: Kernel>(
    tree: &Octree,
    soft: Softening<K>,
    x: Vec3,
    eps: f64,
    me: usize,
    criterion: Criterion,
    stack: &mut Vec<u32>,
) -> (Vec3, f64, u32) {
    let mut acc = [0.0; 3];
    let mut phi = 0.0;
    let mut count = 0u32;
    let nodes = tree.nodes();
    if nodes.is_empty() {
        return (acc, phi, count);
    }
    let (pos, mass, soft_len, index) = (
        tree.positions(),
        tree.masses(),
        tree.softenings(),
        tree.original_indices(),
    );
    stack.clear();
    stack.push(0);
    while let Some(id) = stack.pop() {
        let node = &nodes[id as usize];
        if node.mass == 0.0 {
            continue;
        }
        let d = [x[0] - node.com[0], x[1] - node.com[1], x[2] - node.com[2]];
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let l = 2.0 * node.half;
        let enlarged = BOX_ENLARGEMENT * node.half;
        let inside = (0..3).all(|k| (x[k] - node.centre[k]).abs() <= enlarged);
        let reach = eps.max(node.eps_max);
        let open = inside
            || box_distance2(x, node.centre, node.half) < reach * reach
            || match criterion {
                Criterion::Geometric(theta2) => l * l > theta2 * r2,
                Criterion::Relative(limit) => node.mass * l * l > limit * r2 * r2,
            };
        // A leaf without particles is an imported node that stands for its
        // moments (accepted for every target of this rank by the exporter).
        if !open || (node.start == node.end && node.is_leaf()) {
            count += 1;
            let (a, p) = far_field(d, node.mass, &node.quad);
            for k in 0..3 {
                acc[k] += a[k];
            }
            phi += p;
        } else if node.is_leaf() {
            for j in node.start as usize..node.end as usize {
                if index[j] == me {
                    continue;
                }
                let dj = [x[0] - pos[j][0], x[1] - pos[j][1], x[2] - pos[j][2]];
                let r = (dj[0] * dj[0] + dj[1] * dj[1] + dj[2] * dj[2]).sqrt();
                count += 1;
                let (g, p) = soft.pair(r, eps, soft_len[j]);
                let mg = mass[j] * g;
                for k in 0..3 {
                    acc[k] -= mg * dj[k];
                }
                phi += mass[j] * p;
            }
        } else {
            stack.extend(node.children().map(|c| c as u32));
        }
    }
    (acc, phi, count)
}
