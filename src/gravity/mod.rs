//! Self-gravity: softened kernels, direct summation, an octree with
//! quadrupole moments, and the tree walk (docs/design.md §1 and §4).
//!
//! The pieces, each in its own file:
//!
//! * [`crate::kernel::softening`] (outside this folder, since the hydro
//!   side needs it too): the force and potential of a point mass spread
//!   over the SPH kernel (Price & Monaghan 2007), Newtonian beyond the
//!   softening length ε (the kernel's support radius), with ∂φ/∂ε for
//!   adaptive softening and the Plummer-equivalent length (Dehnen 2001);
//! * [`direct`]: O(N²) direct summation with the symmetrised pair softening,
//!   the reference the tree is tested against;
//! * [`multipole`]: monopole and traceless quadrupole moments and their far
//!   field (Hernquist 1987);
//! * `node`: one node of the tree, and what the opening tests read of it;
//! * [`octree`]: the tree, built by recursive subdivision, each node with its
//!   cube, moments and largest softening;
//! * `threaded`: the octree's nodes in the group walk's order, each with
//!   the position after its subtree, so that the walk needs no stack;
//! * [`walk`]: the walk with the geometric or relative (Springel 2005)
//!   opening criterion, parallel over targets;
//! * [`group_walk`]: the walk the run uses, once per group of targets;
//! * [`lanes`]: four f64 lanes as one value, for the group walk's sums;
//! * `newtonian`: the group walk's Newtonian pairs, without branches;
//! * `near`: the group walk's softened pairs as a dense pass;
//! * [`target_box`]: the boxes that describe a set of targets (a cut
//!   through a tree) and the opening test made conservative over a box;
//! * [`essential`]: the locally essential tree another rank needs, made
//!   from that rank's target boxes (docs/design.md §4);
//! * [`distributed`]: the field at a rank's particles from every rank's,
//!   by the tree with essential trees, or by direct summation;
//! * [`params`]: the `[gravity]` section.
//!
//! G is always a parameter (`g_const`), so the same code runs in any units.
//! The stage of a step is `driver/stages/gravity.rs`; adaptive softening's
//! correction term (Price & Monaghan 2007) is summed in the velocity-
//! gradient pass (ζ) and applied in the SPH force loop. Design and figures:
//! `docs/gravity.md`.

pub mod direct;
pub mod distributed;
pub mod essential;
pub mod group_walk;
pub mod lanes;
pub mod multipole;
mod near;
mod newtonian;
mod node;
pub mod octree;
pub mod params;
pub mod target_box;
mod threaded;
pub mod walk;

#[cfg(test)]
mod tests;

pub use direct::{direct_sum, direct_sum_at, potential_energy};
pub use distributed::{direct_field, tree_field, Exported};
pub use group_walk::{field_grouped, GROUP_SIZE};
pub use octree::{Node, Octree, DEFAULT_LEAF_SIZE};
pub use params::{GravityParams, OpeningKind, SofteningKind, SolverKind};
pub use walk::{accelerations, field, Field, Opening};
