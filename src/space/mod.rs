//! Space: the box of a run, its two boundary kinds, the space-filling-curve
//! keys over the box, and the compact groups of key-ordered particles.
//!
//! The geometry both the neighbour search (`neighbours`) and the
//! decomposition (`domain`) stand on: neither of them owns it, so neither
//! needs the other for it.

mod boundary;
mod groups;
mod images;
mod keys;

pub use boundary::{extremes, Boundary, Open, Periodic, SimBox};
pub use groups::{build_groups, chunk_groups, refit_groups, Group};
pub use images::{Images, Separation, Shifted};
pub use keys::{curve_key, sort_by_keys, sort_order, KEY_BITS};
