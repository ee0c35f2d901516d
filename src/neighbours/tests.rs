//! Tree neighbour search against brute force, periodic and open, with
//! query points near edges and corners.

use super::*;
use crate::math::{norm2, Vec3};
use crate::space::{build_groups, sort_order, Boundary, Open, Periodic, SimBox};

fn xorshift(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn brute<B: Boundary>(bnd: &B, pos: &[Vec3], c: Vec3, r: f64) -> Vec<u32> {
    (0..pos.len() as u32)
        .filter(|&i| {
            let p = pos[i as usize];
            let d = [
                bnd.separation(p[0] - c[0], 0),
                bnd.separation(p[1] - c[1], 1),
                bnd.separation(p[2] - c[2], 2),
            ];
            norm2(d) <= r * r
        })
        .collect()
}

fn queries(size: Vec3) -> Vec<Vec3> {
    let mut q = vec![
        [0.0, 0.0, 0.0],
        [size[0] * 0.999, size[1] * 0.999, size[2] * 0.999],
        [0.0, size[1] * 0.5, size[2] * 0.999],
        [size[0] * 0.5, 0.001, size[2] * 0.5],
    ];
    let mut rnd = xorshift(99);
    for _ in 0..40 {
        q.push([rnd() * size[0], rnd() * size[1], rnd() * size[2]]);
    }
    q
}

/// Positions in key order, and the tree over their groups.
fn sorted_tree(pos: &[Vec3], sim_box: &SimBox, group_size: usize) -> (Vec<Vec3>, NeighbourTree) {
    let ids: Vec<u64> = (0..pos.len() as u64).collect();
    let (keys, order) = sort_order(pos, &ids, sim_box);
    let sorted: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
    let groups = build_groups(&keys, &sorted, group_size);
    (sorted, NeighbourTree::build(&groups, sim_box))
}

fn compare<B: Boundary>(bnd: &B, sim_box: SimBox, pos: &[Vec3]) {
    for group_size in [1, 7, 32] {
        let (pos, tree) = sorted_tree(pos, &sim_box, group_size);
        compare_tree(bnd, &sim_box, &pos, &tree);
    }
}

fn compare_tree<B: Boundary>(bnd: &B, sim_box: &SimBox, pos: &[Vec3], tree: &NeighbourTree) {
    for c in queries(sim_box.size) {
        for &r in &[0.01, 0.07, 0.2, 0.24] {
            let mut got = Vec::new();
            tree.within(c, r, pos, &mut got);
            assert!(got.windows(2).all(|w| w[0] < w[1]), "not in index order");
            let want = brute(bnd, pos, c, r);
            // The tree may add points exactly on the sphere (inclusive
            // bound); none may be missing and none may be far outside.
            for w in &want {
                assert!(got.binary_search(w).is_ok(), "missing {w} at {c:?} r {r}");
            }
            assert_eq!(got.len(), want.len(), "at {c:?} r {r}");
        }
    }
}

/// `n` random points in a periodic box of edges `size`, and the box.
fn periodic_points(seed: u64, n: usize, size: Vec3) -> (Vec<Vec3>, SimBox) {
    let mut rnd = xorshift(seed);
    let pos = (0..n)
        .map(|_| [rnd() * size[0], rnd() * size[1], rnd() * size[2]])
        .collect();
    let sim_box = SimBox {
        lo: [0.0; 3],
        size,
        periodic: true,
    };
    (pos, sim_box)
}

#[test]
fn tree_matches_brute_force_periodic() {
    let size = [1.0, 0.5, 0.5];
    let (pos, sim_box) = periodic_points(7, 4000, size);
    compare(&Periodic { size }, sim_box, &pos);
}

#[test]
fn tree_matches_brute_force_open() {
    let mut rnd = xorshift(11);
    let pos: Vec<Vec3> = (0..4000).map(|_| [rnd(), rnd(), rnd()]).collect();
    let sim_box = SimBox::bounding(&pos);
    compare(&Open, sim_box, &pos);
}

/// A radius past half the box: the particles within it by minimum image,
/// each once; past the half-diagonal, every particle.
#[test]
fn radius_past_half_box_counts_minimum_images_once() {
    let mut rnd = xorshift(3);
    let pos: Vec<Vec3> = (0..500).map(|_| [rnd(), rnd(), rnd()]).collect();
    let sim_box = SimBox {
        lo: [0.0; 3],
        size: [1.0; 3],
        periodic: true,
    };
    let (pos, tree) = sorted_tree(&pos, &sim_box, 16);
    let bnd = Periodic { size: [1.0; 3] };
    for (c, r) in [([0.5; 3], 0.6), ([0.1, 0.9, 0.3], 0.75), ([0.5; 3], 0.87)] {
        let mut got = Vec::new();
        tree.within(c, r, &pos, &mut got);
        assert_eq!(got, brute(&bnd, &pos, c, r), "at {c:?} r {r}");
    }
    let mut got = Vec::new();
    tree.within([0.5; 3], 0.87, &pos, &mut got);
    assert_eq!(got, (0..500).collect::<Vec<u32>>());
}

/// A dense core inside a diffuse envelope (a collapse's clustering): the
/// groups' extents span a factor of about 1000, so the boxes of the
/// envelope's nodes enclose the core's; none may lose a neighbour, in the
/// core or outside it.
#[test]
fn tree_matches_brute_force_clustered() {
    let mut rnd = xorshift(5);
    let mut pos: Vec<Vec3> = (0..2000).map(|_| [rnd(), rnd(), rnd()]).collect();
    pos.extend((0..2000).map(|_| [0.5, 0.5, 0.5].map(|c| c + 1e-3 * (rnd() - 0.5))));
    let sim_box = SimBox::bounding(&pos);
    let (pos, tree) = sorted_tree(&pos, &sim_box, 16);
    let mut centres = queries([1.0; 3]);
    centres.extend((0..40).map(|_| [0.5, 0.5, 0.5].map(|c| c + 1e-3 * (rnd() - 0.5))));
    for c in centres {
        for &r in &[1e-4, 3e-4, 0.01, 0.2] {
            let mut got = Vec::new();
            tree.within(c, r, &pos, &mut got);
            assert_eq!(got, brute(&Open, &pos, c, r), "at {c:?} r {r}");
        }
    }
}

/// A thin periodic slab (the quasi-2D tests' box): the radius plus a
/// group's extent passes half the thin edge, so the descent meets nodes
/// and groups at minimum-image distances past half that edge.
/// Candidates and their runs must be those of a scan over every group.
#[test]
fn thin_slab_matches_brute_force_and_full_scan() {
    let size = [1.0, 1.0, 0.0625];
    let (pos, sim_box) = periodic_points(13, 6000, size);
    let bnd = Periodic { size };
    for group_size in [7, 24, 64] {
        let (pos, tree) = sorted_tree(&pos, &sim_box, group_size);
        for c in queries(size) {
            // Up to past half the thin edge (a group query's H + extent).
            for &r in &[0.01, 0.02, 0.031, 0.04, 0.06] {
                let (mut got, mut segs) = (Vec::new(), Vec::new());
                tree.within_segments(c, r, &pos, &mut got, &mut segs);
                assert_eq!(got, brute(&bnd, &pos, c, r), "at {c:?} r {r}");
                let all = tree.scan_every_group(c, r, &pos);
                assert_eq!((got, segs), all, "at {c:?} r {r}");
            }
        }
    }
}

/// Against an independent tree: kiddo's k-d tree over the particles
/// themselves (its periodic query is a minimum-image query), on 60 000
/// points of a periodic box holding a dense clump, at radii from inside a
/// group to a tenth of the box: the same particles, the tree's in index
/// order.
#[test]
fn tree_matches_a_kiddo_tree_over_the_particles() {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    let size = [1.0, 0.75, 0.5];
    let (mut pos, sim_box) = periodic_points(21, 40000, size);
    let mut rnd = xorshift(8);
    // A clump of 20 000 at the box corner, wrapped through three faces.
    pos.extend((0..20000).map(|_| [0, 1, 2].map(|d| (1e-2 * (rnd() - 0.5) + size[d]) % size[d])));
    let (pos, tree) = sorted_tree(&pos, &sim_box, 24);
    let kd: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&pos).expect("k-d tree");
    let mut centres = queries(size);
    centres.extend((0..20).map(|_| [0, 1, 2].map(|d| (2e-3 * (rnd() - 0.5) + size[d]) % size[d])));
    let mut checked = 0;
    for c in centres {
        for &r in &[1e-3, 4e-3, 0.02, 0.05, 0.1] {
            let mut got = Vec::new();
            tree.within(c, r, &pos, &mut got);
            let mut want: Vec<u32> = kd
                .query(&c)
                .periodic_boundary_condition(&size)
                .within::<SquaredEuclidean<f64>>(r * r)
                .unsorted()
                .execute()
                .into_iter()
                .map(|n| n.item)
                .collect();
            want.sort_unstable();
            // kiddo's bound is inclusive, as the tree's filter is.
            assert_eq!(got, want, "at {c:?} r {r}");
            checked += want.len();
        }
    }
    assert!(checked > 100_000, "too few neighbours compared: {checked}");
}
