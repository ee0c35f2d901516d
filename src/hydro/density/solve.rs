//! The per-particle smoothing-length solve, run group by group.
//!
//! For each particle, find H with n_eff(H) = (4π/3) H³ ρ(H) / m = n, where
//! n_eff is the mass-weighted neighbour number (Springel & Hernquist 2002,
//! eq. 6). n_eff grows monotonically with H (f decreases in q), from the
//! kernel's self-contribution at H → 0, so a bracket [lo, hi] always closes
//! on the root. Each iteration takes the Newton step, with
//! dn_eff/dH = −(4π/3) σ s2 / (m H), when it falls inside the bracket and
//! changes H by at most a factor two; otherwise it bisects (or, with no
//! upper bound yet, grows H by (n / n_eff)^{1/3}, at most doubling).
//! Converged when |n_eff / n − 1| ≤ `h_tolerance`; ρ, Ω and the neighbour
//! count are those of the final H.
//!
//! Every member of a group iterates on the group's shared candidates; the
//! set is re-queried only when a member's H outgrows it.

use super::sums::{density_sums, PairScratch};
use crate::domain::Group;
use crate::kernel::Kernel;
use crate::neighbours::{Boundary, Candidates, NeighbourTree};
use crate::particles::Particles;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::fmt;

/// Iterations after which the solve falls back to pure bisection.
const NEWTON_ITERATIONS: u32 = 30;
/// Iterations after which a particle is declared unconverged.
const MAX_ITERATIONS: u32 = 200;
/// Relative margin added to the query radius, so that a growing H does not
/// force a new query at every iteration.
const QUERY_MARGIN: f64 = 1.1;

/// Parameters of the solve.
#[derive(Debug, Clone, Copy)]
pub struct DensityParams {
    /// Target mass-weighted neighbour number n.
    pub n_target: f64,
    /// Relative tolerance on n_eff / n.
    pub tolerance: f64,
    /// Largest H allowed: just under half the smallest periodic box edge (the
    /// minimum image must be unique), or twice the open box's diagonal (all
    /// particles are then inside every kernel).
    pub h_max: f64,
    /// First guess for particles that have no H yet.
    pub h_guess: f64,
}

/// What the solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DensityReport {
    /// Kernel evaluations inside the support, over all iterations.
    pub pair_interactions: u64,
    /// Candidate pairs examined (inside or outside the support).
    pub candidates: u64,
    /// Tree queries.
    pub queries: u64,
    /// Largest iteration count of a particle.
    pub max_iterations: u32,
    /// Sum over particles of their iteration counts.
    pub total_iterations: u64,
}

impl DensityReport {
    fn merge(mut self, o: DensityReport) -> DensityReport {
        self.pair_interactions += o.pair_interactions;
        self.candidates += o.candidates;
        self.queries += o.queries;
        self.max_iterations = self.max_iterations.max(o.max_iterations);
        self.total_iterations += o.total_iterations;
        self
    }
}

/// A particle whose H could not be found.
#[derive(Debug, Clone, PartialEq)]
pub enum DensityError {
    /// Even at `h_max` the kernel holds fewer than n (mass-weighted)
    /// neighbours.
    TooFewNeighbours {
        /// Particle ID.
        id: u64,
        /// The H limit.
        h_max: f64,
        /// n_eff reached at `h_max`.
        n_eff: f64,
        /// The target n.
        n_target: f64,
    },
    /// No convergence within the iteration cap.
    NoConvergence {
        /// Particle ID.
        id: u64,
        /// Last H.
        h: f64,
        /// Last n_eff.
        n_eff: f64,
    },
}

impl fmt::Display for DensityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DensityError::TooFewNeighbours {
                id,
                h_max,
                n_eff,
                n_target,
            } => write!(
                f,
                "particle {id}: even at the largest allowed smoothing length H = {h_max:.6e} \
                 (half the smallest periodic box edge, or twice an open box's diagonal) its \
                 kernel holds only n_eff = {n_eff:.1} of the n = {n_target} neighbours asked \
                 for; lower sph.neighbours.n or use more particles"
            ),
            DensityError::NoConvergence { id, h, n_eff } => write!(
                f,
                "particle {id}: smoothing length did not converge in {MAX_ITERATIONS} \
                 iterations (H = {h:.6e}, n_eff = {n_eff:.6}); loosen sph.h_tolerance"
            ),
        }
    }
}

impl std::error::Error for DensityError {}

/// Per-member iteration state.
#[derive(Debug, Clone, Copy)]
struct Member {
    h: f64,
    lo: f64,
    hi: f64,
    iterations: u32,
    done: bool,
}

/// The results of one group.
struct GroupResult {
    h: Vec<f64>,
    rho: Vec<f64>,
    omega: Vec<f64>,
    count: Vec<u32>,
    report: DensityReport,
}

/// Solves H, ρ, Ω and the neighbour count of every particle, in parallel
/// over groups. Particles with `h > 0` start from it.
pub fn solve_density<K: Kernel, B: Boundary>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    tree: &NeighbourTree,
    params: &DensityParams,
) -> Result<DensityReport, DensityError> {
    let p: &Particles = parts;
    let results: Vec<GroupResult> = groups
        .par_iter()
        .map_init(
            || (Candidates::default(), PairScratch::default()),
            |(cand, scratch), g| solve_group::<K, B>(bnd, p, g, tree, params, cand, scratch),
        )
        .collect::<Result<_, _>>()?;
    let mut report = DensityReport::default();
    for (g, r) in groups.iter().zip(results) {
        parts.h[g.range()].copy_from_slice(&r.h);
        parts.rho[g.range()].copy_from_slice(&r.rho);
        parts.omega[g.range()].copy_from_slice(&r.omega);
        parts.neighbours[g.range()].copy_from_slice(&r.count);
        report = report.merge(r.report);
    }
    Ok(report)
}

fn solve_group<K: Kernel, B: Boundary>(
    bnd: &B,
    p: &Particles,
    g: &Group,
    tree: &NeighbourTree,
    params: &DensityParams,
    cand: &mut Candidates,
    scratch: &mut PairScratch,
) -> Result<GroupResult, DensityError> {
    let n = g.end - g.start;
    let mut members: Vec<Member> = g
        .range()
        .map(|i| {
            let h0 = if p.h[i] > 0.0 { p.h[i] } else { params.h_guess };
            Member {
                h: h0.min(params.h_max),
                lo: 0.0,
                hi: f64::INFINITY,
                iterations: 0,
                done: false,
            }
        })
        .collect();
    let mut out = GroupResult {
        h: vec![0.0; n],
        rho: vec![0.0; n],
        omega: vec![0.0; n],
        count: vec![0; n],
        report: DensityReport::default(),
    };
    let norm = 4.0 * PI / 3.0 * K::SIGMA;
    cand.radius = -1.0;
    cand.index.clear();
    loop {
        let h_needed = members
            .iter()
            .filter(|m| !m.done)
            .map(|m| m.h)
            .fold(0.0, f64::max);
        if h_needed == 0.0 {
            break;
        }
        let need = g.extent + h_needed;
        if need > cand.radius || need * QUERY_MARGIN * QUERY_MARGIN < cand.radius {
            let radius = need * QUERY_MARGIN;
            cand.gather(tree, g.centre, radius, &p.pos, &p.mass);
            out.report.queries += 1;
        }
        for (k, m) in members.iter_mut().enumerate() {
            if m.done {
                continue;
            }
            let i = g.start + k;
            let s = density_sums::<K, B>(bnd, p.pos[i], m.h, cand, scratch);
            m.iterations += 1;
            out.report.candidates += cand.len() as u64;
            out.report.pair_interactions += s.count as u64;
            let n_eff = norm * s.s0 / p.mass[i];
            let residual = n_eff - params.n_target;
            if residual.abs() <= params.tolerance * params.n_target {
                m.done = true;
                let h3 = m.h * m.h * m.h;
                out.h[k] = m.h;
                out.rho[k] = K::SIGMA * s.s0 / h3;
                out.omega[k] = -s.s2 / (3.0 * s.s0);
                out.count[k] = s.count;
                continue;
            }
            if residual < 0.0 {
                m.lo = m.h;
            } else {
                m.hi = m.h;
            }
            if residual < 0.0 && m.h >= params.h_max {
                return Err(DensityError::TooFewNeighbours {
                    id: p.id[i],
                    h_max: params.h_max,
                    n_eff,
                    n_target: params.n_target,
                });
            }
            if m.iterations >= MAX_ITERATIONS {
                return Err(DensityError::NoConvergence {
                    id: p.id[i],
                    h: m.h,
                    n_eff,
                });
            }
            m.h = next_h(m, n_eff, params.n_target, norm * s.s2 / p.mass[i]).min(params.h_max);
        }
    }
    for m in &members {
        out.report.max_iterations = out.report.max_iterations.max(m.iterations);
        out.report.total_iterations += m.iterations as u64;
    }
    Ok(out)
}

/// The next H from the bracket and a Newton step. `h_dn_dh` is
/// H · dn_eff/dH = −(4π/3) σ s2 / m ≥ 0.
fn next_h(m: &Member, n_eff: f64, n_target: f64, minus_h_dn_dh: f64) -> f64 {
    let h_dn_dh = -minus_h_dn_dh;
    if m.iterations <= NEWTON_ITERATIONS && h_dn_dh > 0.0 {
        let newton = m.h * (1.0 - (n_eff - n_target) / h_dn_dh);
        let in_bracket = newton > m.lo && newton < m.hi;
        if in_bracket && newton < 2.0 * m.h && newton > 0.5 * m.h {
            return newton;
        }
    }
    if m.hi.is_finite() {
        0.5 * (m.lo + m.hi)
    } else {
        m.h * (n_target / n_eff.max(1e-300)).cbrt().min(2.0)
    }
}
