//! One node of the octree ([`super::octree`]) and what the opening tests
//! read of a node ([`Cube`]), shared by the tree, its threaded layout
//! ([`super::threaded`]) and the target boxes' test
//! ([`super::target_box`]).

use super::multipole::Quadrupole;
use crate::math::Vec3;

/// Marks an absent child.
pub(super) const NO_CHILD: u32 = u32::MAX;

/// One node of the octree.
#[derive(Debug, Clone)]
pub struct Node {
    /// Centre of the node's geometric cube.
    pub centre: Vec3,
    /// Half the side length of the cube.
    pub half: f64,
    /// Total mass.
    pub mass: f64,
    /// Centre of mass (the cube centre for a massless node).
    pub com: Vec3,
    /// Traceless quadrupole about the centre of mass.
    pub quad: Quadrupole,
    /// Largest softening length ε of the particles inside.
    pub eps_max: f64,
    /// First particle (tree order).
    pub start: u32,
    /// One past the last particle (tree order).
    pub end: u32,
    /// Children (indices into the node array); `NO_CHILD` where absent.
    pub(super) children: [u32; 8],
}

impl Node {
    /// True for a leaf (no children).
    pub fn is_leaf(&self) -> bool {
        self.children.iter().all(|&c| c == NO_CHILD)
    }

    /// The children's node indices.
    pub fn children(&self) -> impl Iterator<Item = usize> + '_ {
        self.children
            .iter()
            .filter(|&&c| c != NO_CHILD)
            .map(|&c| c as usize)
    }
}

/// What the opening tests read of a node ([`super::target_box`]).
pub(super) trait Cube {
    /// Centre of the node's geometric cube.
    fn centre(&self) -> Vec3;
    /// Half its side.
    fn half(&self) -> f64;
    /// Centre of mass.
    fn com(&self) -> Vec3;
    /// Total mass.
    fn mass(&self) -> f64;
    /// Largest softening length of its particles.
    fn eps_max(&self) -> f64;
}

/// `impl Cube` for a struct whose fields `centre`, `half`, `com`, `mass`
/// and `eps_max` hold the cube's values ([`Node`] and the walk's copy of
/// it, `threaded::WalkNode`).
macro_rules! cube_from_fields {
    ($t:ty) => {
        impl $crate::gravity::node::Cube for $t {
            #[inline(always)]
            fn centre(&self) -> $crate::math::Vec3 {
                self.centre
            }
            #[inline(always)]
            fn half(&self) -> f64 {
                self.half
            }
            #[inline(always)]
            fn com(&self) -> $crate::math::Vec3 {
                self.com
            }
            #[inline(always)]
            fn mass(&self) -> f64 {
                self.mass
            }
            #[inline(always)]
            fn eps_max(&self) -> f64 {
                self.eps_max
            }
        }
    };
}
pub(super) use cube_from_fields;

cube_from_fields!(Node);
