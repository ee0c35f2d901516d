//! Candidates for symmetric pair loops: every b with r_ab < max(H_a, H_b).
//!
//! A radius query around a group with its largest H finds the gather side
//! (r < H_a) only. When H varies by orders of magnitude (a collapse) the
//! scatter side — a particle b far from the group whose own H_b reaches it —
//! would need a query radius of the largest H anywhere. Instead, a binary
//! tree over the groups (contiguous runs in key order, so compact boxes)
//! keeps per node its bounding box and its largest H: a node is opened
//! when the box distance to the target group is below max(H of the target
//! group, H of the node). Leaves are groups; their particles b are kept
//! when their distance to the target group's box is below max(target's
//! largest H, H_b). The candidates come in index order, like the gather
//! side's, so sums over them keep the canonical order. (The gravity tree of
//! a later issue carries the same per-node bound.)

use super::group_boxes::{box_gap2, build_boxes, BoxNode};
use crate::math::Vec3;
use crate::space::Boundary;
use crate::space::Group;

/// A node of the tree of group boxes with the largest H under it (side by
/// side: a visit reads both).
#[derive(Debug, Clone, Copy)]
struct Node {
    boxed: BoxNode,
    hmax: f64,
}

impl std::ops::Deref for Node {
    type Target = BoxNode;
    fn deref(&self) -> &BoxNode {
        &self.boxed
    }
}

/// The smallest and largest of a per-particle value over each node of a
/// [`ScatterTree`] ([`ScatterTree::ranges`]), indexed by node.
#[derive(Debug, Clone, Default)]
pub struct NodeRanges {
    /// Smallest value under each node.
    pub lo: Vec<f64>,
    /// Largest value under each node.
    pub hi: Vec<f64>,
}

/// The relative margin of [`ScatterTree::groups_reaching`] on its radii:
/// far above the rounding of a box (1e-16 of the coordinates), far below
/// any H's share of them.
const REACH_MARGIN: f64 = 1e-6;

/// Depth of a descent's stack: the tree halves its runs of groups, so its
/// depth is at most 33 for u32 group indices.
const STACK: usize = 64;

/// The tree over all groups of a store, with per-node largest H.
#[derive(Debug, Clone, Default)]
pub struct ScatterTree {
    nodes: Vec<Node>,
    groups: Vec<Group>,
    /// Largest H of each group's members.
    pub group_hmax: Vec<f64>,
}

/// The largest squared distance from a point of box b to box a (centres
/// c, half-widths w), minimum image: an upper bound of [`box_gap2`] over
/// the points of b (the minimum-image distance is a metric on the torus).
#[inline]
fn box_far2<B: Boundary>(bnd: &B, ca: Vec3, wa: Vec3, cb: Vec3, wb: Vec3) -> f64 {
    let mut d2 = 0.0;
    for d in 0..3 {
        let far = (bnd.separation(cb[d] - ca[d], d).abs() + wb[d] - wa[d]).max(0.0);
        d2 += far * far;
    }
    d2
}

impl ScatterTree {
    /// Builds the tree over `groups` (all groups of the store, in index
    /// order, covering it) with the particles' H.
    pub fn build(groups: &[Group], h: &[f64]) -> ScatterTree {
        let group_hmax: Vec<f64> = groups
            .iter()
            .map(|g| h[g.range()].iter().copied().fold(0.0, f64::max))
            .collect();
        let boxes = build_boxes(groups);
        // Children come after their parent: a reverse sweep meets them first.
        let mut hmax = vec![0.0f64; boxes.len()];
        for (at, n) in boxes.iter().enumerate().rev() {
            hmax[at] = match n.is_leaf() {
                true => group_hmax[n.first as usize],
                false => hmax[n.left as usize].max(hmax[n.right as usize]),
            };
        }
        let nodes = boxes
            .into_iter()
            .zip(hmax)
            .map(|(boxed, hmax)| Node { boxed, hmax })
            .collect();
        ScatterTree {
            nodes,
            groups: groups.to_vec(),
            group_hmax,
        }
    }

    /// Appends to `out`, in index order, every particle b that may pair
    /// with a member of `g` in a symmetric loop: its distance to g's box is
    /// below max(g's largest H `g_hmax`, H_b). A superset of the pairs with
    /// r_ab < max(H_a, H_b); the caller tests each pair.
    pub fn candidates<B: Boundary>(
        &self,
        bnd: &B,
        g: &Group,
        g_hmax: f64,
        pos: &[Vec3],
        h: &[f64],
        out: &mut Vec<u32>,
    ) {
        self.candidates_pruned(bnd, g, g_hmax, pos, h, |_| false, out);
    }

    /// [`ScatterTree::candidates`] without the particles of every node for
    /// which `skip(node)` holds (a node of [`NodeRanges`]): the caller's
    /// proof that none of that node's particles can matter to it. The rest
    /// come in index order, as from `candidates`.
    #[allow(clippy::too_many_arguments)]
    pub fn candidates_pruned<B: Boundary>(
        &self,
        bnd: &B,
        g: &Group,
        g_hmax: f64,
        pos: &[Vec3],
        h: &[f64],
        skip: impl Fn(usize) -> bool,
        out: &mut Vec<u32>,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let reach_g = g_hmax * (1.0 + 1e-12);
        // Depth first, left before right (an explicit stack, so that
        // `skip` inlines): the candidates in index order.
        let mut stack = [0u32; STACK];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let at = stack[depth];
            let n = &self.nodes[at as usize];
            let (c, w) = n.centre_half();
            let reach = g_hmax.max(n.hmax) * (1.0 + 1e-12);
            if box_gap2(bnd, g.centre, g.half, c, w) >= reach * reach || skip(at as usize) {
                continue;
            }
            if !n.is_leaf() {
                stack[depth] = n.right;
                stack[depth + 1] = n.left;
                depth += 2;
                continue;
            }
            let leaf = self.groups[n.first as usize].range();
            // A leaf whose farthest point lies within g's own reach is
            // taken whole: its members pass the test below (up to its
            // rounding; a candidate more changes nothing, as every caller
            // tests its pairs).
            if box_far2(bnd, g.centre, g.half, c, w) < reach_g * reach_g {
                out.extend(leaf.start as u32..leaf.end as u32);
                continue;
            }
            // Every member is written and the length moves past the kept
            // ones only: no branch on the test, which a collapse's mixed H
            // makes unpredictable.
            let start = out.len();
            out.resize(start + leaf.len(), 0);
            let mut k = start;
            for b in leaf {
                let r = g_hmax.max(h[b]) * (1.0 + 1e-12);
                out[k] = b as u32;
                k += (box_gap2(bnd, g.centre, g.half, pos[b], [0.0; 3]) < r * r) as usize;
            }
            out.truncate(k);
        }
    }

    /// The smallest and largest of `value` (indexed like the store) over
    /// each node's particles, for [`ScatterTree::candidates_pruned`].
    pub fn ranges(&self, value: &[f64]) -> NodeRanges {
        let mut r = NodeRanges {
            lo: vec![f64::INFINITY; self.nodes.len()],
            hi: vec![f64::NEG_INFINITY; self.nodes.len()],
        };
        // Children come after their parent (the tree is built depth
        // first), so a reverse sweep meets them first.
        for at in (0..self.nodes.len()).rev() {
            let n = &self.nodes[at];
            let (lo, hi) = if n.is_leaf() {
                let v = &value[self.groups[n.first as usize].range()];
                v.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                        (lo.min(x), hi.max(x))
                    })
            } else {
                let (a, b) = (n.left as usize, n.right as usize);
                (r.lo[a].min(r.lo[b]), r.hi[a].max(r.hi[b]))
            };
            r.lo[at] = lo;
            r.hi[at] = hi;
        }
        r
    }

    /// The groups (indices into the tree's groups, ascending) that may
    /// hold a particle b whose ball of radius H_b (1 + `slack`) reaches a
    /// group of `theirs`: a node of this tree is passed over when no group
    /// of `theirs` lies within its largest H of its box, compared with a
    /// relative margin of [`REACH_MARGIN`] on the radius (so that no
    /// rounding of a box can drop a particle). The caller tests the
    /// particles of the groups returned exactly.
    pub fn groups_reaching<B: Boundary>(
        &self,
        bnd: &B,
        theirs: &ScatterTree,
        slack: f64,
    ) -> Vec<usize> {
        let f = (1.0 + slack) * (1.0 + REACH_MARGIN);
        let mut out = Vec::new();
        let mut stack = match self.nodes.is_empty() {
            true => Vec::new(),
            false => vec![0u32],
        };
        while let Some(at) = stack.pop() {
            let n = &self.nodes[at as usize];
            let (c, w) = n.centre_half();
            if !theirs.any_box_within(bnd, c, w, n.hmax * f) {
                continue;
            }
            match n.is_leaf() {
                true => out.push(n.first as usize),
                false => {
                    // Left on top: the groups come in index order.
                    stack.push(n.right);
                    stack.push(n.left);
                }
            }
        }
        out
    }

    /// Whether any group lies within `radius` of the box (centre `c`,
    /// half-widths `w`), box to box.
    pub fn any_box_within<B: Boundary>(&self, bnd: &B, c: Vec3, w: Vec3, radius: f64) -> bool {
        let r2 = radius * radius;
        let mut stack = match self.nodes.is_empty() {
            true => Vec::new(),
            false => vec![0u32],
        };
        while let Some(at) = stack.pop() {
            let n = &self.nodes[at as usize];
            let (cn, wn) = n.centre_half();
            if box_gap2(bnd, c, w, cn, wn) >= r2 {
                continue;
            }
            if n.is_leaf() {
                return true;
            }
            stack.push(n.left);
            stack.push(n.right);
        }
        false
    }

    /// Whether any group lies within `radius` of `x` (box distance): used
    /// to find the particles whose own H reaches another rank's groups.
    pub fn any_within<B: Boundary>(&self, bnd: &B, x: Vec3, radius: f64) -> bool {
        self.any_box_within(bnd, x, [0.0; 3], radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{build_groups, sort_order};
    use crate::space::{Open, Periodic, SimBox};

    /// Against brute force on a set whose H varies a hundredfold: every
    /// pair with r < max(H_a, H_b) is among the candidates, in index order.
    #[test]
    fn finds_every_pair_within_the_larger_support() {
        let mut s = 2024u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 3000;
        let pos: Vec<Vec3> = (0..n).map(|_| [rnd(), rnd(), rnd()]).collect();
        // H from 0.004 to 0.4 (log-uniform), larger towards one corner.
        let h: Vec<f64> = pos
            .iter()
            .map(|p| 0.004 * 100f64.powf((p[0] + p[1] + p[2]) / 3.0 * 0.5 + 0.5 * rnd()))
            .collect();
        for periodic in [false, true] {
            let b = SimBox {
                lo: [0.0; 3],
                size: [1.0; 3],
                periodic,
            };
            let ids: Vec<u64> = (0..n as u64).collect();
            let (keys, order) = sort_order(&pos, &ids, &b);
            let p: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
            let hh: Vec<f64> = order.iter().map(|&i| h[i]).collect();
            let groups = build_groups(&keys, &p, 16);
            let tree = ScatterTree::build(&groups, &hh);
            let per = Periodic { size: [1.0; 3] };
            let sep = |d: f64, k: usize| {
                if periodic {
                    per.separation(d, k)
                } else {
                    Open.separation(d, k)
                }
            };
            let mut hits = Vec::new();
            let mut pairs = 0;
            for (gi, g) in groups.iter().enumerate() {
                hits.clear();
                if periodic {
                    tree.candidates(&per, g, tree.group_hmax[gi], &p, &hh, &mut hits);
                } else {
                    tree.candidates(&Open, g, tree.group_hmax[gi], &p, &hh, &mut hits);
                }
                assert!(hits.windows(2).all(|w| w[0] < w[1]), "index order");
                for a in g.range() {
                    let want: Vec<u32> = (0..n)
                        .filter(|&bb| {
                            let r2: f64 = (0..3).map(|k| sep(p[bb][k] - p[a][k], k).powi(2)).sum();
                            r2 < hh[a].max(hh[bb]).powi(2)
                        })
                        .map(|bb| bb as u32)
                        .collect();
                    let got: Vec<u32> = hits
                        .iter()
                        .copied()
                        .filter(|&bb| {
                            let bb = bb as usize;
                            let r2: f64 = (0..3).map(|k| sep(p[bb][k] - p[a][k], k).powi(2)).sum();
                            r2 < hh[a].max(hh[bb]).powi(2)
                        })
                        .collect();
                    assert_eq!(got, want, "periodic {periodic}, particle {a}");
                    pairs += want.len();
                }
            }
            assert!(pairs > 5 * n, "too few pairs to test: {pairs}");
        }
    }

    /// `groups_reaching` against the test it stands in for (a particle
    /// whose ball (x_b, H_b (1 + slack)) reaches one of the other rank's
    /// group boxes, `any_within` over their tree, as the halo asks): every
    /// such particle lies in a group returned, the groups come in index
    /// order, and the far side of the set is left out. H varies
    /// tenfold; their groups fill one corner, as another rank's
    /// active groups would.
    #[test]
    fn groups_reaching_keep_every_particle_that_reaches_theirs() {
        let mut rng = crate::problems::Rng::new(11);
        let n = 3000;
        let raw: Vec<Vec3> = (0..n)
            .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
            .collect();
        let h_raw: Vec<f64> = raw
            .iter()
            .map(|x| 0.004 * 10f64.powf(0.5 * x[0] + 0.5 * rng.uniform()))
            .collect();
        let their_raw: Vec<Vec3> = (0..400)
            .map(|_| [0.25 * rng.uniform(), 0.3 * rng.uniform(), rng.uniform()])
            .collect();
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: false,
        };
        let grouped = |x: &[Vec3]| {
            let ids: Vec<u64> = (0..x.len() as u64).collect();
            let (keys, order) = sort_order(x, &ids, &b);
            let p: Vec<Vec3> = order.iter().map(|&i| x[i]).collect();
            (build_groups(&keys, &p, 16), p, order)
        };
        let (groups, p, order) = grouped(&raw);
        let h: Vec<f64> = order.iter().map(|&i| h_raw[i]).collect();
        let mine = ScatterTree::build(&groups, &h);
        // Their groups as they arrive: boxes without members here.
        let (theirs, _, _) = grouped(&their_raw);
        let boxes: Vec<Group> = theirs
            .iter()
            .map(|g| Group {
                start: 0,
                end: 0,
                ..*g
            })
            .collect();
        let tree = ScatterTree::build(&boxes, &[]);
        let slack = 1e-9;
        fn check<B: Boundary>(
            bnd: &B,
            mine: &ScatterTree,
            tree: &ScatterTree,
            groups: &[Group],
            p: &[Vec3],
            h: &[f64],
            slack: f64,
        ) -> (usize, usize) {
            let got = mine.groups_reaching(bnd, tree, slack);
            assert!(got.windows(2).all(|w| w[0] < w[1]), "index order");
            let kept: Vec<bool> = {
                let mut k = vec![false; p.len()];
                for &g in &got {
                    k[groups[g].range()].fill(true);
                }
                k
            };
            let mut reaching = 0;
            for i in 0..p.len() {
                if tree.any_within(bnd, p[i], h[i] * (1.0 + slack)) {
                    reaching += 1;
                    assert!(
                        kept[i],
                        "particle {i} reaches their groups but was left out"
                    );
                }
            }
            (got.len(), reaching)
        }
        let (open_groups, open_reaching) = check(&Open, &mine, &tree, &groups, &p, &h, slack);
        let per = Periodic { size: [1.0; 3] };
        let (per_groups, per_reaching) = check(&per, &mine, &tree, &groups, &p, &h, slack);
        // Measured: 165 of the 3000 reach their groups in the open box and
        // 180 in the periodic one (through the images), kept in 38 and 61
        // of the 271 groups: something to find, and most groups left out.
        assert!(open_reaching > 50 && per_reaching >= open_reaching);
        assert!(
            open_groups < 115 && per_groups < 183,
            "{open_groups}, {per_groups}"
        );
    }

    /// A pruned query is the full query less particles of skipped nodes
    /// only (every particle a skipped node cannot hold is kept), in the
    /// same order; the root's range is the whole set's.
    #[test]
    fn pruning_drops_only_the_skipped_nodes() {
        let mut rng = crate::problems::Rng::new(3);
        let n = 3000;
        let raw: Vec<Vec3> = (0..n)
            .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
            .collect();
        let sim_box = SimBox::bounding(&raw);
        let ids: Vec<u64> = (0..n as u64).collect();
        let (keys, order) = sort_order(&raw, &ids, &sim_box);
        let p: Vec<Vec3> = order.iter().map(|&i| raw[i]).collect();
        let h = vec![0.08; n];
        let v: Vec<f64> = p
            .iter()
            .map(|x| (6.0 * x[0]).floor() + 0.1 * x[1])
            .collect();
        let groups = build_groups(&keys, &p, 16);
        let tree = ScatterTree::build(&groups, &h);
        let r = tree.ranges(&v);
        assert_eq!(
            (r.lo[0], r.hi[0]),
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (
                    a.min(x),
                    b.max(x)
                ))
        );
        // Skip the nodes wholly below 3: exactly the particles with v < 3.
        let skip = |k: usize| r.hi[k] < 3.0;
        let (mut all, mut pruned) = (Vec::new(), Vec::new());
        let mut dropped = 0;
        for (gi, g) in groups.iter().enumerate() {
            all.clear();
            pruned.clear();
            tree.candidates(&Open, g, tree.group_hmax[gi], &p, &h, &mut all);
            tree.candidates_pruned(&Open, g, tree.group_hmax[gi], &p, &h, skip, &mut pruned);
            // Same order, nothing new, nothing needed dropped.
            let kept: std::collections::HashSet<u32> = pruned.iter().copied().collect();
            let in_order: Vec<u32> = all.iter().copied().filter(|b| kept.contains(b)).collect();
            assert_eq!(pruned, in_order);
            assert_eq!(kept.len(), pruned.len());
            for &b in &all {
                assert!(kept.contains(&b) || v[b as usize] < 3.0, "{b} was needed");
            }
            dropped += all.len() - pruned.len();
        }
        assert!(dropped > 0, "nothing pruned");
    }
}
