//! Gravity across ranks: the tree with locally essential trees
//! ([`super::essential`]), and direct summation over every rank's
//! particles.
//!
//! Both take the targets as `active` flags (`None`: every particle). With
//! individual (block) time steps only the particles on the current
//! sub-step need new forces, and the usual practice is to compute forces
//! for those alone while every particle, drifted to the current time,
//! stays a source (Springel 2005, MNRAS 364, 1105, §5, GADGET-2: the tree
//! of all particles is walked for the active ones only). The result still
//! has an entry per particle; those of inactive particles are zero.

use super::direct::direct_sum_at;
use super::essential::{export, import, target_boxes};
use super::group_walk::field_grouped;
use super::octree::Octree;
use super::target_box::TargetBox;
use super::walk::{Field, Opening};
use crate::comm::Comm;
use crate::kernel::Kernel;
use crate::math::Vec3;

/// What one rank's essential trees sent to the other ranks: nodes and
/// particles summed over the destinations (counts for the decomposition's
/// diagnostics; they change no result).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Exported {
    /// Tree nodes exported (moments, and the opened nodes' headers).
    pub nodes: u64,
    /// Particles of opened leaves exported.
    pub particles: u64,
}

/// The field at this rank's particles from every rank's: this rank's tree
/// walked in full, then the essential trees of the other ranks in rank
/// order, one walk per group of targets ([`field_grouped`]). `a_old` is
/// |a| of the last step (relative criterion).
///
/// `active[i]` (`None`: every particle) says whether particle i is a
/// target (block time steps: on the current sub-step). The local tree and
/// the trees exported to other ranks hold every particle; the walk groups
/// and the target boxes sent to other ranks are cut over the active
/// particles only (their counts, bounding boxes, softenings and |a_old|),
/// so past the tree build the cost follows the number of active targets,
/// and a rank without active particles sends no boxes (it still takes
/// part in every collective). Entries of inactive particles are zero
/// acceleration, potential and interactions. With `None` every particle
/// is a target, as if every flag were set, to the bit.
///
/// Also returns what this rank exported ([`Exported`]; zero on one rank).
#[allow(clippy::too_many_arguments)]
pub fn tree_field<K: Kernel>(
    comm: &Comm,
    pos: &[Vec3],
    mass: &[f64],
    eps: &[f64],
    a_old: Option<&[f64]>,
    opening: Opening,
    g_const: f64,
    active: Option<&[bool]>,
) -> (Field, Exported) {
    if let Some(a) = active {
        assert_eq!(
            a.len(),
            pos.len(),
            "tree_field: one active flag per particle"
        );
    }
    let local = Octree::build(pos, mass, eps);
    let mut trees = vec![local];
    let mut counts = Exported::default();
    if comm.size() > 1 {
        let mine = TargetBox::to_words(&target_boxes(&trees[0], a_old, active));
        let boxes = comm.all_gather_u64(&mine);
        let me = comm.rank();
        // A rank without targets sent no boxes and is sent nothing.
        let sends: Vec<Vec<u64>> = boxes
            .iter()
            .enumerate()
            .map(|(r, w)| match r == me || w.is_empty() {
                true => Vec::new(),
                false => export(&trees[0], &TargetBox::from_words(w), opening, g_const),
            })
            .collect();
        // Each export begins with its node and particle counts.
        for w in sends.iter().filter(|w| !w.is_empty()) {
            counts.nodes += w[0];
            counts.particles += w[1];
        }
        let received = comm.all_to_all_u64(&sends);
        for (r, words) in received.iter().enumerate() {
            if r != me && !words.is_empty() {
                trees.push(import(words));
            }
        }
    }
    let refs: Vec<&Octree> = trees.iter().collect();
    let field = field_grouped::<K>(&trees[0], &refs, opening, a_old, g_const, active);
    (field, counts)
}

/// Direct summation at this rank's particles over every rank's, in global
/// order (rank by rank, which is the one-rank order), so the result is the
/// same bit for bit on any number of ranks.
///
/// `active[i]` (`None`: every particle) says whether particle i is a
/// target; the sources are always every particle of every rank. An active
/// particle's entry is the one the call without flags gives it, to the
/// bit; an inactive one's is zero (acceleration, potential and
/// interactions).
pub fn direct_field<K: Kernel>(
    comm: &Comm,
    pos: &[Vec3],
    mass: &[f64],
    eps: &[f64],
    g_const: f64,
    active: Option<&[bool]>,
) -> Field {
    if let Some(a) = active {
        assert_eq!(
            a.len(),
            pos.len(),
            "direct_field: one active flag per particle"
        );
    }
    let mut mine = Vec::with_capacity(5 * pos.len());
    for i in 0..pos.len() {
        mine.extend(pos[i].iter().map(|x| x.to_bits()));
        mine.push(mass[i].to_bits());
        mine.push(eps[i].to_bits());
    }
    let all = comm.all_gather_u64(&mine);
    let offset: usize = all[..comm.rank()].iter().map(|w| w.len() / 5).sum();
    let f = f64::from_bits;
    let (mut p, mut m, mut e) = (Vec::new(), Vec::new(), Vec::new());
    for c in all.iter().flat_map(|w| w.chunks_exact(5)) {
        p.push([f(c[0]), f(c[1]), f(c[2])]);
        m.push(f(c[3]));
        e.push(f(c[4]));
    }
    let targets: Vec<usize> = (0..pos.len())
        .filter(|&i| active.is_none_or(|a| a[i]))
        .collect();
    let global: Vec<usize> = targets.iter().map(|&i| offset + i).collect();
    let (acc, potential) = direct_sum_at::<K>(&p, &m, &e, &global, g_const);
    let per = (p.len().saturating_sub(1)) as u32;
    let mut field = Field {
        acc: vec![[0.0; 3]; pos.len()],
        potential: vec![0.0; pos.len()],
        interactions: vec![0; pos.len()],
    };
    for (k, &i) in targets.iter().enumerate() {
        field.acc[i] = acc[k];
        field.potential[i] = potential[k];
        field.interactions[i] = per;
    }
    field
}
