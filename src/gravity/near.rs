//! The softened pairs of the group walk ([`super::group_walk`]) as a dense
//! pass: the pairs of one target inside either softening, gathered into
//! structures of arrays, their pair factors (g, φ) of Price & Monaghan
//! (2007, MNRAS 374, 1347, eqs. 9–10, the mean over the two softenings;
//! `crate::kernel::Softening::pair`) computed without branches (both sides
//! of every test evaluated, the result picked by a bit mask), then added in
//! list order. Each value is the expression of `Softening::pair`, so the
//! sums have its bits.

use crate::kernel::{Kernel, Softening};
use crate::math::Vec3;

/// One target's softened pairs (structure of arrays), reused across
/// targets.
#[derive(Default)]
pub(super) struct Near {
    /// List positions of the pairs inside a softening, and of the target
    /// itself, in list order (filled by the Newtonian pass).
    pub list: Vec<u32>,
    /// Separation target − source.
    d: [Vec<f64>; 3],
    r: Vec<f64>,
    /// The source's softening and mass.
    eps: Vec<f64>,
    m: Vec<f64>,
    g: Vec<f64>,
    p: Vec<f64>,
}

/// `yes` where `c`, else `no`, without a branch.
#[inline(always)]
fn pick(c: bool, yes: f64, no: f64) -> f64 {
    let m = (c as u64).wrapping_neg();
    f64::from_bits((yes.to_bits() & m) | (no.to_bits() & !m))
}

impl Near {
    /// Starts a target's pairs.
    #[inline(always)]
    pub fn clear(&mut self) {
        for d in &mut self.d {
            d.clear();
        }
        self.r.clear();
        self.eps.clear();
        self.m.clear();
    }

    /// Adds a pair: separation `d` (target − source), source softening and
    /// mass.
    #[inline(always)]
    pub fn push(&mut self, d: Vec3, eps: f64, m: f64) {
        for c in 0..3 {
            self.d[c].push(d[c]);
        }
        self.r
            .push((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt());
        self.eps.push(eps);
        self.m.push(m);
    }

    /// The pairs' field at a target of softening `eps` (a/G, φ/G), added
    /// to `acc`, `phi` in the order the pairs were pushed.
    #[inline(always)]
    pub fn add_to<K: Kernel>(
        &mut self,
        soft: Softening<K>,
        eps: f64,
        acc: &mut Vec3,
        phi: &mut f64,
    ) {
        let n = self.r.len();
        let t = soft.table();
        self.g.resize(n, 0.0);
        self.p.resize(n, 0.0);
        let (r, eps_b) = (&self.r[..n], &self.eps[..n]);
        let (g, p) = (&mut self.g[..n], &mut self.p[..n]);
        // `Softening::pair` with both branches of each test evaluated.
        for k in 0..n {
            let (r, b) = (r[k], eps_b[k]);
            let inv = 1.0 / r;
            let newton = 1.0 / (r * r * r);
            let (qa, qb) = (r / eps, r / b);
            let fa = pick(r >= eps, newton, t.force_shape(qa) / (eps * eps * eps));
            let fb = pick(r >= b, newton, t.force_shape(qb) / (b * b * b));
            let pa = pick(r >= eps, -1.0 / r, t.potential_shape(qa) / eps);
            let pb = pick(r >= b, -1.0 / r, t.potential_shape(qb) / b);
            let outside = (r >= eps) & (r >= b);
            g[k] = pick(outside, inv * inv * inv, 0.5 * (fa + fb));
            p[k] = pick(outside, -inv, 0.5 * (pa + pb));
        }
        for k in 0..n {
            let mg = self.m[k] * g[k];
            for c in 0..3 {
                acc[c] -= mg * self.d[c][k];
            }
            *phi += self.m[k] * p[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC4;

    /// Each pair's contribution is `Softening::pair`'s to the bit: inside
    /// both softenings, inside one, outside both, and on the boundaries.
    #[test]
    fn pairs_are_softening_pair_to_the_bit() {
        let soft = Softening::<WendlandC4>::new();
        let mut near = Near::default();
        for (r, eps_a, eps_b) in [
            (0.01, 0.1, 0.2),
            (0.15, 0.1, 0.2),
            (0.15, 0.2, 0.1),
            (0.3, 0.1, 0.2),
            (0.1, 0.1, 0.2),
            (0.2, 0.1, 0.2),
            (0.2, 0.2, 0.2),
            (1e-7, 0.05, 0.05),
        ] {
            let (g, p) = soft.pair(r, eps_a, eps_b);
            near.clear();
            near.push([r, 0.0, 0.0], eps_b, 1.5);
            let (mut acc, mut phi) = ([0.0; 3], 0.0);
            near.add_to(soft, eps_a, &mut acc, &mut phi);
            let want = (0.0 - (1.5 * g) * r, 0.0 + 1.5 * p);
            assert_eq!(
                (acc[0].to_bits(), phi.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "r {r}, eps {eps_a}, {eps_b}"
            );
        }
    }
}
