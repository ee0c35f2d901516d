//! Neighbour search: a tree of boxes over the compact particle groups
//! (periodic images through the boundaries of `crate::space`), and
//! candidate sets shared by those groups (docs/design.md §3:
//! one query per group, then dense loops over the shared candidates).

mod candidates;
mod group_boxes;
mod scatter;
mod tree;

#[cfg(test)]
mod tests;

pub use candidates::Candidates;
pub use scatter::ScatterTree;
pub use tree::{NeighbourTree, Segment};
