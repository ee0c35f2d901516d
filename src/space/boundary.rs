//! The simulation box and the two boundary kinds. The pair loops are
//! generic over [`Boundary`], so an open box pays nothing for periodic wrap.

use crate::math::{min_image, Vec3};

/// The box of a run: `[lo, lo + size)`; periodic or open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBox {
    /// Lower corner.
    pub lo: Vec3,
    /// Edge lengths.
    pub size: Vec3,
    /// Periodic in all three directions, or open (vacuum) boundaries.
    pub periodic: bool,
}

impl SimBox {
    /// Volume.
    pub fn volume(&self) -> f64 {
        self.size[0] * self.size[1] * self.size[2]
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        crate::math::norm(self.size)
    }

    /// The smallest edge.
    pub fn min_edge(&self) -> f64 {
        self.size[0].min(self.size[1]).min(self.size[2])
    }

    /// True for a cube (`BoxSize` is then written as a scalar).
    pub fn is_cube(&self) -> bool {
        self.size[0] == self.size[1] && self.size[1] == self.size[2]
    }

    /// The bounding box of a set of positions (open boundaries), padded by a
    /// relative `1e-9` so that every particle lies strictly inside.
    pub fn bounding(pos: &[Vec3]) -> SimBox {
        let (lo, hi) = extremes(pos);
        SimBox::around(lo, hi)
    }

    /// The open box of [`bounding`](SimBox::bounding) for the extremes
    /// `lo`, `hi` of the coordinates.
    pub fn around(mut lo: Vec3, hi: Vec3) -> SimBox {
        let mut size = [0.0; 3];
        for d in 0..3 {
            let span = (hi[d] - lo[d]).max(1e-300);
            let pad = 1e-9 * span.max(lo[d].abs()).max(hi[d].abs()).max(1e-300);
            size[d] = hi[d] + pad - (lo[d] - pad);
            lo[d] -= pad;
        }
        SimBox {
            lo,
            size,
            periodic: false,
        }
    }
}

/// The smallest and largest coordinate in each dimension (infinities for
/// no positions).
pub fn extremes(pos: &[Vec3]) -> (Vec3, Vec3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pos {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    (lo, hi)
}

/// How a coordinate difference x_b − x_a becomes a pair separation.
pub trait Boundary: Copy + Send + Sync {
    /// The separation along dimension `d` of a difference `dx` of two
    /// positions inside the box.
    fn separation(&self, dx: f64, d: usize) -> f64;

    /// True when the ball of radius `r` about `c` stays inside the box, so
    /// that every point closer than `r` to `c` is closer as a plain
    /// difference too: loops over such a ball may use [`Open`], which
    /// gives the same bits without the wrap.
    fn contains_ball(&self, c: Vec3, r: f64) -> bool;

    /// The box edges when periodic, `None` when open.
    fn period(&self) -> Option<Vec3>;
}

/// Open (vacuum) boundaries: the difference itself.
#[derive(Debug, Clone, Copy)]
pub struct Open;

impl Boundary for Open {
    #[inline(always)]
    fn separation(&self, dx: f64, _d: usize) -> f64 {
        dx
    }

    #[inline(always)]
    fn contains_ball(&self, _c: Vec3, _r: f64) -> bool {
        true
    }

    #[inline(always)]
    fn period(&self) -> Option<Vec3> {
        None
    }
}

/// Periodic box: the minimum image of the difference.
#[derive(Debug, Clone, Copy)]
pub struct Periodic {
    /// Box edge lengths.
    pub size: Vec3,
}

impl Boundary for Periodic {
    #[inline(always)]
    fn separation(&self, dx: f64, d: usize) -> f64 {
        min_image(dx, self.size[d])
    }

    #[inline(always)]
    fn contains_ball(&self, c: Vec3, r: f64) -> bool {
        (0..3).all(|d| c[d] - r >= 0.0 && c[d] + r < self.size[d])
    }

    #[inline(always)]
    fn period(&self) -> Option<Vec3> {
        Some(self.size)
    }
}
