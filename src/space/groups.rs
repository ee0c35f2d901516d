//! Compact groups: the leaves of the octree implied by sorted curve keys.

use crate::math::{norm, Vec3};

/// A run of consecutive particles (in key order) that share one neighbour
/// query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Group {
    /// First particle index.
    pub start: usize,
    /// One past the last particle index.
    pub end: usize,
    /// Centre of the members' bounding box.
    pub centre: Vec3,
    /// Largest distance of a member from `centre`.
    pub extent: f64,
    /// Half-widths of the members' bounding box (centred on `centre`).
    pub half: Vec3,
}

impl Group {
    /// Index range of the members.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.start..self.end
    }

    /// The largest `h` among the members flagged in `flags` (0 when none
    /// is): the support a group query must add to the group's extent.
    pub fn flagged_h_max(&self, flags: &[bool], h: &[f64]) -> f64 {
        self.range()
            .filter(|&i| flags[i])
            .map(|i| h[i])
            .fold(0.0, f64::max)
    }
}

/// Splits particles sorted by key into leaves of at most `max_size`
/// members (more only where keys coincide to the last bit). Each split
/// halves a key range at its next bit, so the leaves are the cells of a
/// binary space partition that cycles through x, y and z: boxes of aspect
/// ratio at most 2, and group sizes controlled to a factor 2 rather than
/// the octree's 8.
pub fn build_groups(keys: &[u64], pos: &[Vec3], max_size: usize) -> Vec<Group> {
    let mut groups = Vec::with_capacity(keys.len() / max_size.max(1) * 2 + 1);
    split(keys, 0, keys.len(), 63, max_size.max(1), &mut groups, pos);
    groups
}

/// Recursive binary split of `keys[start..end]`, all of which agree above
/// bit `shift`.
fn split(
    keys: &[u64],
    start: usize,
    end: usize,
    shift: u32,
    max_size: usize,
    out: &mut Vec<Group>,
    pos: &[Vec3],
) {
    if start == end {
        return;
    }
    if end - start <= max_size || shift == 0 {
        out.push(make_group(start, end, pos));
        return;
    }
    let bit = shift - 1;
    let mid = start + keys[start..end].partition_point(|&k| (k >> bit) & 1 == 0);
    split(keys, start, mid, bit, max_size, out, pos);
    split(keys, mid, end, bit, max_size, out, pos);
}

/// The same runs over particles that have moved since the groups were
/// cut: each group's box and extent from its members' positions now.
/// Between sorts the particles keep their places (see
/// `driver/stages/domain.rs`), so the runs stay valid and nearly compact.
pub fn refit_groups(groups: &mut [Group], pos: &[Vec3]) {
    for g in groups.iter_mut() {
        *g = make_group(g.start, g.end, pos);
    }
}

/// Runs of `size` consecutive particles (the last one shorter): the groups
/// of particles in the order of an earlier sort, whose keys now are not
/// sorted. On a Hilbert curve consecutive particles stay neighbours in
/// space, so the runs are compact as long as the order is recent.
pub fn chunk_groups(pos: &[Vec3], size: usize) -> Vec<Group> {
    let size = size.max(1);
    (0..pos.len())
        .step_by(size)
        .map(|start| make_group(start, (start + size).min(pos.len()), pos))
        .collect()
}

fn make_group(start: usize, end: usize, pos: &[Vec3]) -> Group {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &pos[start..end] {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let centre = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let extent = pos[start..end]
        .iter()
        .map(|p| norm([p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]]))
        .fold(0.0, f64::max);
    Group {
        start,
        end,
        centre,
        extent,
        half: [
            0.5 * (hi[0] - lo[0]),
            0.5 * (hi[1] - lo[1]),
            0.5 * (hi[2] - lo[2]),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::sort_order;
    use crate::space::SimBox;

    /// `n` points uniform in the unit cube (xorshift from `seed`).
    fn uniform(n: usize, seed: u64) -> Vec<Vec3> {
        let mut s = seed;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| [rnd(), rnd(), rnd()]).collect()
    }

    #[test]
    fn groups_cover_all_particles_once_and_are_compact() {
        let n = 5000;
        let pos = uniform(n, 12345);
        let ids: Vec<u64> = (0..n as u64).collect();
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        let (keys, order) = sort_order(&pos, &ids, &b);
        let sorted: Vec<Vec3> = order.iter().map(|&i| pos[i]).collect();
        let groups = build_groups(&keys, &sorted, 32);
        let mut next = 0;
        for g in &groups {
            assert_eq!(g.start, next);
            assert!(g.end - g.start <= 32);
            next = g.end;
            for p in &sorted[g.range()] {
                let d = norm([p[0] - g.centre[0], p[1] - g.centre[1], p[2] - g.centre[2]]);
                assert!(d <= g.extent);
            }
            // A leaf of ≤ 32 of 5000 uniform points is a small cell.
            assert!(g.extent < 0.25, "extent {}", g.extent);
        }
        assert_eq!(next, n);
    }

    #[test]
    fn chunks_and_refitted_groups_cover_every_particle_and_bound_it() {
        let mut pos = uniform(1000, 99);
        let mut groups = chunk_groups(&pos, 24);
        assert_eq!(groups.len(), 42); // 41 runs of 24 and one of 16
        for p in pos.iter_mut() {
            p[0] += 0.3 * p[1]; // a shear: the runs keep their members
        }
        refit_groups(&mut groups, &pos);
        let mut next = 0;
        for g in &groups {
            assert_eq!(g.start, next);
            next = g.end;
            for p in &pos[g.range()] {
                let d = norm([p[0] - g.centre[0], p[1] - g.centre[1], p[2] - g.centre[2]]);
                assert!(d <= g.extent);
                for k in 0..3 {
                    assert!((p[k] - g.centre[k]).abs() <= g.half[k] + 1e-15);
                }
            }
        }
        assert_eq!(next, pos.len());
        assert!(chunk_groups(&[], 24).is_empty());
    }
}
