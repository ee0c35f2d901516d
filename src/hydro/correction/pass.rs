//! The loops of the corrections: a particle's neighbourhood from a group's
//! candidates, the operator of every particle that needs one (with the
//! fallback count), and the kernel sums Σ_b V_b W_ab of the Shepard
//! schemes.

use super::{Correction, Neighbourhood, FLAG};
use crate::hydro::density::{select_within, PairScratch};
use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::neighbours::{Candidates, NeighbourTree};
use crate::particles::Particles;
use crate::space::Group;
use crate::space::{Boundary, Open};
use rayon::prelude::*;

/// Fills `nb` with the neighbours b of a particle at `xa` with r_ab < `h`
/// from the candidates `c` (whose weights are the volumes), with W, W'/r
/// and, when `second`, W''.
#[inline(always)]
pub fn fill_neighbourhood<K: Kernel, B: Boundary>(
    bnd: &B,
    xa: Vec3,
    h: f64,
    c: &Candidates,
    scratch: &mut PairScratch,
    nb: &mut Neighbourhood,
    second: bool,
) {
    let k = select_within(bnd, xa, h, c, scratch, true);
    nb.clear(h);
    let inv_h = 1.0 / h;
    let s3 = K::SIGMA * inv_h * inv_h * inv_h;
    let s5 = s3 * inv_h * inv_h;
    for j in 0..k {
        let q = (scratch.r2[j].sqrt() * inv_h).min(1.0);
        for d in 0..3 {
            nb.d[d].push(scratch.dx[d][j]);
        }
        nb.vol.push(scratch.w[j]);
        nb.w.push(s3 * K::f(q));
        nb.dw.push(s5 * K::df_over_q(q));
        if second {
            nb.d2w.push(s5 * K::d2f(q));
        }
    }
    nb.slot.extend_from_slice(scratch.slots());
}

/// The operators of a run's particles.
#[derive(Debug, Clone, Default)]
pub struct Built {
    /// `FLAG + C::WIDTH` floats per store index: the flag (1 when the
    /// matrix is used, 0 after a fallback or where none was built) and the
    /// operator.
    pub data: Vec<f64>,
    /// Particles whose matrix was ill conditioned.
    pub fallbacks: u64,
    /// Kernel evaluations.
    pub pairs: u64,
}

impl Built {
    /// Floats per particle.
    pub fn stride<C: Correction>() -> usize {
        FLAG + C::WIDTH
    }
}

/// The operator of every particle with `need[i]` (indices into the store),
/// in `groups`, from the neighbours in `tree` with volumes m/ρ. A matrix
/// with condition estimate above `max_condition` (or singular) is not
/// used: the flag stays 0 and the particle counts as a fallback.
pub fn build_corrections<K: Kernel, B: Boundary, C: Correction>(
    bnd: &B,
    parts: &Particles,
    groups: &[Group],
    need: &[bool],
    tree: &NeighbourTree,
    max_condition: f64,
) -> Built {
    let stride = FLAG + C::WIDTH;
    let volume: Vec<f64> = parts
        .mass
        .iter()
        .zip(&parts.rho)
        .map(|(m, r)| m / r)
        .collect();
    let per_group: Vec<(Vec<f64>, u64, u64)> = groups
        .par_iter()
        .map_init(
            || {
                (
                    Candidates::default(),
                    PairScratch::default(),
                    Neighbourhood::default(),
                )
            },
            |(cand, scratch, nb), g| {
                let mut data = vec![0.0; g.range().len() * stride];
                let (mut fallbacks, mut pairs) = (0, 0);
                let h_max = g.flagged_h_max(need, &parts.h);
                if h_max == 0.0 {
                    return (data, 0, 0);
                }
                cand.gather(tree, g.centre, g.extent + h_max, &parts.pos, &volume);
                for (k, i) in g.range().enumerate() {
                    if !need[i] {
                        continue;
                    }
                    let (x, h) = (parts.pos[i], parts.h[i]);
                    if bnd.contains_ball(x, h) {
                        fill_neighbourhood::<K, Open>(&Open, x, h, cand, scratch, nb, C::SECOND);
                    } else {
                        fill_neighbourhood::<K, B>(bnd, x, h, cand, scratch, nb, C::SECOND);
                    }
                    pairs += nb.len() as u64;
                    let out = &mut data[k * stride..(k + 1) * stride];
                    let kappa = C::build(nb, &mut out[FLAG..]);
                    let ok = kappa <= max_condition && out[FLAG..].iter().all(|v| v.is_finite());
                    out[0] = ok as u8 as f64;
                    fallbacks += !ok as u64;
                }
                (data, fallbacks, pairs)
            },
        )
        .collect();
    let mut built = Built {
        data: vec![0.0; parts.len() * stride],
        ..Built::default()
    };
    for (g, (data, fallbacks, pairs)) in groups.iter().zip(per_group) {
        let r = g.range();
        built.data[r.start * stride..r.end * stride].copy_from_slice(&data);
        built.fallbacks += fallbacks;
        built.pairs += pairs;
    }
    built
}

/// Σ_b V_b W(r_ab, H_a) for every particle with `need[i]` (0 for the
/// others), with the volumes `volume`, and the kernel evaluations.
pub fn kernel_sums<K: Kernel, B: Boundary>(
    bnd: &B,
    parts: &Particles,
    volume: &[f64],
    groups: &[Group],
    need: &[bool],
    tree: &NeighbourTree,
) -> (Vec<f64>, u64) {
    let per_group: Vec<(Vec<f64>, u64)> = groups
        .par_iter()
        .map_init(
            || (Candidates::default(), PairScratch::default()),
            |(cand, scratch), g| {
                let mut out = vec![0.0; g.range().len()];
                let h_max = g.flagged_h_max(need, &parts.h);
                if h_max == 0.0 {
                    return (out, 0);
                }
                cand.gather(tree, g.centre, g.extent + h_max, &parts.pos, volume);
                let mut pairs = 0;
                for (k, i) in g.range().enumerate() {
                    if !need[i] {
                        continue;
                    }
                    let (x, h) = (parts.pos[i], parts.h[i]);
                    let n = match bnd.contains_ball(x, h) {
                        true => select_within(&Open, x, h, cand, scratch, false),
                        false => select_within(bnd, x, h, cand, scratch, false),
                    };
                    pairs += n as u64;
                    let inv_h2 = 1.0 / (h * h);
                    let mut s = 0.0;
                    for j in 0..n {
                        s += scratch.w[j] * K::f((scratch.r2[j] * inv_h2).sqrt().min(1.0));
                    }
                    out[k] = K::SIGMA / (h * h * h) * s;
                }
                (out, pairs)
            },
        )
        .collect();
    let mut sums = vec![0.0; parts.len()];
    let mut pairs = 0;
    for (g, (out, p)) in groups.iter().zip(per_group) {
        sums[g.range()].copy_from_slice(&out);
        pairs += p;
    }
    (sums, pairs)
}
