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
//! Every member of a group iterates on the group's shared candidates, from
//! which it cuts its near list (the candidates within 1.1 H); the iterations
//! rerun only the kernel over the near list until H outgrows it. The group
//! re-queries only when a member's sphere leaves the candidates' sphere.

use super::sums::{density_sums, displacements_within, select_within, tighten, PairScratch};
use super::velocity::{velocity_sums, VelocitySums};
use crate::kernel::{Kernel, Softening};
use crate::neighbours::{Candidates, NeighbourTree};
use crate::particles::Particles;
use crate::progress::Progress;
use crate::space::Group;
use crate::space::{Boundary, Open};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::fmt;

/// A near list more than this factor beyond H is cut down to…
const TIGHTEN_ABOVE: f64 = 1.08;
/// …this factor beyond H (taken from the list itself, which costs a pass
/// over the list, not over the candidates).
const TIGHT_MARGIN: f64 = 1.04;
/// Iterations after which the solve falls back to pure bisection.
const NEWTON_ITERATIONS: u32 = 30;
/// Iterations after which a particle is declared unconverged.
const MAX_ITERATIONS: u32 = 200;
/// Groups solved in one parallel batch before their results are stored.
const SOLVE_BATCH: usize = 4096;
/// Relative margin added to the group's query radius.
const QUERY_MARGIN: f64 = 1.05;
/// The near list of a particle reaches this factor beyond its H, so that
/// the iterations after the first (which change H by a few per cent) reuse
/// it.
const NEAR_MARGIN: f64 = 1.1;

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
    /// Near lists cut from the full candidate sets.
    pub near_lists: u64,
    /// Largest iteration count of a particle.
    pub max_iterations: u32,
    /// Sum over particles of their iteration counts.
    pub total_iterations: u64,
}

impl DensityReport {
    /// The sum of two reports (the largest iteration count of both).
    pub fn merge(mut self, o: DensityReport) -> DensityReport {
        self.pair_interactions += o.pair_interactions;
        self.candidates += o.candidates;
        self.queries += o.queries;
        self.near_lists += o.near_lists;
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

impl From<DensityError> for crate::Error {
    /// The particle's ID, and the rest of the message.
    fn from(e: DensityError) -> Self {
        let id = match e {
            DensityError::TooFewNeighbours { id, .. } | DensityError::NoConvergence { id, .. } => {
                id
            }
        };
        let full = e.to_string();
        let msg = full
            .strip_prefix(&format!("particle {id}: "))
            .unwrap_or(&full)
            .to_string();
        crate::Error::Particle { id, msg }
    }
}

/// Per-particle iteration state.
#[derive(Debug, Clone, Copy)]
struct Member {
    h: f64,
    lo: f64,
    hi: f64,
    iterations: u32,
}

/// The results of one group.
struct GroupResult {
    h: Vec<f64>,
    rho: Vec<f64>,
    omega: Vec<f64>,
    count: Vec<u32>,
    /// Kernel evaluations per member.
    work: Vec<u64>,
    report: DensityReport,
    /// Per member: solved, skipped, or short of neighbours.
    state: Vec<MemberState>,
    /// The velocity sums at the final H (when asked for).
    velocity: Vec<VelocitySums>,
}

/// What became of one member.
#[derive(Debug, Clone, Copy, PartialEq)]
enum MemberState {
    /// Not asked for.
    Skipped,
    /// Converged; its results are valid.
    Solved,
    /// Needed a near list of this radius, beyond its reach.
    Short(f64),
}

/// Which members to solve, and how far the store is complete around each:
/// it holds every particle within `reach[i]` of particle i (infinite on
/// one rank).
#[derive(Debug, Clone, Copy)]
pub struct Within<'a> {
    /// Radius around each particle of the store inside which the store
    /// holds every particle.
    pub reach: &'a [f64],
    /// The particles to solve.
    pub pending: &'a [bool],
}

/// What [`solve_density_within`] did.
#[derive(Debug, Clone, Default)]
pub struct SolveOutcome {
    /// The work done, including that of short groups.
    pub report: DensityReport,
    /// Members (indices into the store) that needed neighbours beyond
    /// their reach, with the radius they needed; their results are not
    /// stored.
    pub short: Vec<(usize, f64)>,
    /// With velocity sums: the raw |∇×v| sum of each solved member at its
    /// final H (by store index; 0 elsewhere), whose raw ∇·v and ζ sums are
    /// in its `div_v` and `zeta` ([`VelocitySums`]); empty without.
    pub curl: Vec<f64>,
}

/// Solves H, ρ, Ω and the neighbour count of every particle, in parallel
/// over groups, when every particle is within reach (one rank). Each
/// particle starts from its `h` (the previous step's, the IC file's, or
/// [`first_guess`](super::first_guess)); one without starts from `h_max`.
/// `progress` advances by the particles of each finished group.
pub fn solve_density<K: Kernel, B: Boundary>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    tree: &NeighbourTree,
    params: &DensityParams,
    progress: &impl Progress,
) -> Result<DensityReport, DensityError> {
    let reach = vec![f64::INFINITY; parts.len()];
    let pending = vec![true; parts.len()];
    let within = Within {
        reach: &reach,
        pending: &pending,
    };
    let out = solve_density_within::<K, B, false, false>(
        bnd, parts, groups, within, tree, params, progress,
    )?;
    debug_assert!(out.short.is_empty());
    Ok(out.report)
}

/// As [`solve_density`], for the pending members of `groups` only, where
/// the store holds every particle within `reach[i]` of particle i and
/// perhaps no more (a halo): a member that needs a near list beyond its
/// reach is reported short and left unsolved, for a wider halo. A member's
/// result depends only on the particles within its near lists and their
/// order, so a member solved here gives the same bits as on one rank.
///
/// With `VEL` each solved member's velocity sums at its final H are taken
/// too (the near list within H, which they share with the
/// partition-of-unity pass: [`crate::hydro::density::velocity_sums`]), ζ's
/// with `ZETA`; that needs the velocities of the whole store. They are
/// left raw, for [`VelocitySums::finish`]: ∇·v's and ζ's in the member's
/// `div_v` and `zeta`, |∇×v|'s in [`SolveOutcome::curl`] (no array of
/// sums of their own: this is the h solve's peak of memory).
pub fn solve_density_within<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    parts: &mut Particles,
    groups: &[Group],
    within: Within,
    tree: &NeighbourTree,
    params: &DensityParams,
    progress: &impl Progress,
) -> Result<SolveOutcome, DensityError> {
    assert_eq!(within.reach.len(), parts.len());
    assert_eq!(within.pending.len(), parts.len());
    let soft = Softening::<K>::new();
    let mut out = SolveOutcome::default();
    if VEL {
        out.curl = vec![0.0; parts.len()];
    }
    // In batches of groups, each stored before the next is solved: the
    // per-group results (about 80 bytes per member) are never held for
    // the whole store at once.
    for batch in groups.chunks(SOLVE_BATCH) {
        let p: &Particles = parts;
        let results: Vec<GroupResult> = batch
            .par_iter()
            .map_init(
                || (Candidates::default(), PairScratch::default()),
                |(cand, near), g| {
                    // Compiled for AVX2 when the CPU has it (no FMA: same bits).
                    let res = crate::simd::best(
                        #[inline(always)]
                        || {
                            solve_group::<K, B, VEL, ZETA>(
                                bnd, p, g, within, tree, params, cand, near, soft,
                            )
                        },
                    );
                    progress.advance(g.range().len() as u64);
                    res
                },
            )
            .collect::<Result<_, _>>()?;
        store_results::<VEL, ZETA>(parts, batch, results, &mut out);
    }
    Ok(out)
}

/// Stores the results of the groups `batch` in `parts` and `out`.
fn store_results<const VEL: bool, const ZETA: bool>(
    parts: &mut Particles,
    batch: &[Group],
    results: Vec<GroupResult>,
    out: &mut SolveOutcome,
) {
    for (g, r) in batch.iter().zip(results) {
        out.report = out.report.merge(r.report);
        for (k, i) in g.range().enumerate() {
            match r.state[k] {
                MemberState::Skipped => {}
                MemberState::Short(needed) => out.short.push((i, needed)),
                MemberState::Solved => {
                    parts.h[i] = r.h[k];
                    parts.rho[i] = r.rho[k];
                    parts.omega[i] = r.omega[k];
                    parts.neighbours[i] = r.count[k];
                    parts.work[i] = r.work[k];
                    if VEL {
                        let s = r.velocity[k];
                        parts.div_v[i] = s.div;
                        out.curl[i] = s.curl;
                        if ZETA {
                            parts.zeta[i] = s.zeta;
                        }
                    }
                }
            }
        }
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve_group<K: Kernel, B: Boundary, const VEL: bool, const ZETA: bool>(
    bnd: &B,
    p: &Particles,
    g: &Group,
    within: Within,
    tree: &NeighbourTree,
    params: &DensityParams,
    cand: &mut Candidates,
    near: &mut PairScratch,
    soft: Softening<K>,
) -> Result<GroupResult, DensityError> {
    let n = g.end - g.start;
    near.keep_slots = VEL;
    let mut out = GroupResult {
        h: vec![0.0; n],
        rho: vec![0.0; n],
        omega: vec![0.0; n],
        count: vec![0; n],
        work: vec![0; n],
        report: DensityReport::default(),
        state: vec![MemberState::Skipped; n],
        velocity: vec![VelocitySums::default(); if VEL { n } else { 0 }],
    };
    let start_h = |i: usize| {
        // No start given: from above, where a bracket is found at once.
        let h0 = if p.h[i] > 0.0 { p.h[i] } else { params.h_max };
        h0.min(params.h_max)
    };
    let todo = || g.range().filter(|&i| within.pending[i]);
    if todo().next().is_none() {
        return Ok(out);
    }
    let h_first = todo().map(start_h).fold(0.0, f64::max);
    cand.gather(
        tree,
        g.centre,
        (g.extent + h_first * NEAR_MARGIN) * QUERY_MARGIN,
        &p.pos,
        &p.mass,
    );
    out.report.queries += 1;
    let norm = 4.0 * PI / 3.0 * K::SIGMA;
    'members: for k in 0..n {
        let i = g.start + k;
        if !within.pending[i] {
            continue;
        }
        let xa = p.pos[i];
        let offset = crate::math::norm([
            bnd.separation(xa[0] - g.centre[0], 0),
            bnd.separation(xa[1] - g.centre[1], 1),
            bnd.separation(xa[2] - g.centre[2], 2),
        ]);
        let mut m = Member {
            h: start_h(i),
            lo: 0.0,
            hi: f64::INFINITY,
            iterations: 0,
        };
        let mut near_radius = 0.0;
        loop {
            if m.h <= near_radius && near_radius > TIGHTEN_ABOVE * m.h {
                // H settled well inside the list: cut a tighter one from it.
                near_radius = (TIGHT_MARGIN * m.h).min(near_radius);
                tighten(near, near_radius);
            }
            if m.h > near_radius {
                // A new near list, a little beyond H (never past the
                // bracket's upper end), from candidates that cover it.
                near_radius = (m.h * NEAR_MARGIN).min(m.hi).max(m.h);
                if near_radius > within.reach[i] {
                    out.state[k] = MemberState::Short(near_radius);
                    out.report.total_iterations += m.iterations as u64;
                    continue 'members;
                }
                if offset + near_radius > cand.radius {
                    let r = (offset.max(g.extent) + near_radius) * QUERY_MARGIN;
                    cand.gather(tree, g.centre, r, &p.pos, &p.mass);
                    out.report.queries += 1;
                }
                if bnd.contains_ball(xa, near_radius) {
                    select_within(&Open, xa, near_radius, cand, near, false);
                } else {
                    select_within(bnd, xa, near_radius, cand, near, false);
                }
                out.report.candidates += near.scanned as u64;
                out.report.near_lists += 1;
            }
            let s = density_sums::<K>(near, m.h);
            m.iterations += 1;
            out.report.candidates += near.len as u64;
            out.report.pair_interactions += s.count as u64;
            out.work[k] += s.count as u64;
            let n_eff = norm * s.s0 / p.mass[i];
            let residual = n_eff - params.n_target;
            if residual.abs() <= params.tolerance * params.n_target {
                out.h[k] = m.h;
                out.rho[k] = K::SIGMA * s.s0 / (m.h * m.h * m.h);
                out.omega[k] = -s.s2 / (3.0 * s.s0);
                out.count[k] = s.count;
                out.state[k] = MemberState::Solved;
                if VEL {
                    // The list within the final H, in candidate order, cut
                    // from the near list (spent: the next member cuts its
                    // own).
                    match bnd.contains_ball(xa, m.h) {
                        true => displacements_within(&Open, xa, m.h, cand, near),
                        false => displacements_within(bnd, xa, m.h, cand, near),
                    };
                    out.velocity[k] =
                        velocity_sums::<K, ZETA>(p.vel[i], m.h, cand, near, &p.vel, &p.mass, soft);
                }
                break;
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
            m.h = next_h(&m, n_eff, params.n_target, norm * s.s2 / p.mass[i]).min(params.h_max);
        }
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
