//! Interpolation of a given function with a correction: the accuracy
//! tests and the accuracy-cost study. The function is sampled at each
//! neighbour's image nearest to the particle, x_a + (x_b − x_a)_min-image,
//! so that in a periodic box f_b − f_a is that of the minimum-image
//! displacement even for a function that is not periodic.

use super::pass::fill_neighbourhood;
use super::{shepard_interpolant, Built, Correction, Interpolant, Neighbourhood, FLAG};
use crate::hydro::density::PairScratch;
use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::neighbours::{Candidates, NeighbourTree};
use crate::particles::Particles;
use crate::space::Boundary;
use crate::space::Group;
use rayon::prelude::*;

/// The interpolant of `field` at every member of `groups` (in group
/// order), with the operators `built` (a particle whose flag is 0 gets the
/// Shepard value and gradient).
pub fn interpolate_field<K: Kernel, B: Boundary, C: Correction>(
    bnd: &B,
    parts: &Particles,
    groups: &[Group],
    tree: &NeighbourTree,
    built: &Built,
    field: &(impl Fn(Vec3) -> f64 + Sync),
) -> Vec<Interpolant> {
    let stride = Built::stride::<C>();
    let volume: Vec<f64> = parts
        .mass
        .iter()
        .zip(&parts.rho)
        .map(|(m, r)| m / r)
        .collect();
    let per_group: Vec<Vec<Interpolant>> = groups
        .par_iter()
        .map_init(
            || {
                (
                    Candidates::default(),
                    PairScratch::default(),
                    Neighbourhood::default(),
                    Vec::new(),
                )
            },
            |(cand, scratch, nb, f), g| {
                let h_max = parts.h[g.range()].iter().copied().fold(0.0, f64::max);
                cand.gather(tree, g.centre, g.extent + h_max, &parts.pos, &volume);
                g.range()
                    .map(|i| {
                        let (x, h) = (parts.pos[i], parts.h[i]);
                        fill_neighbourhood::<K, B>(bnd, x, h, cand, scratch, nb, C::SECOND);
                        f.clear();
                        for j in 0..nb.len() {
                            f.push(field([0, 1, 2].map(|d| x[d] + nb.d[d][j])));
                        }
                        let fa = field(x);
                        let data = &built.data[i * stride..(i + 1) * stride];
                        match data[0] == 1.0 || C::WIDTH == 0 {
                            true => C::interpolate(nb, &data[FLAG..], f, fa),
                            false => shepard_interpolant(nb, f, fa),
                        }
                    })
                    .collect()
            },
        )
        .collect();
    per_group.into_iter().flatten().collect()
}
