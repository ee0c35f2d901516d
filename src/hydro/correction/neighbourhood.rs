//! A particle's neighbourhood as the corrections see it: every b with
//! r_ab < H_a (self included), with its displacement, volume and kernel
//! values at H_a.

use crate::math::Vec3;

/// The gather neighbourhood of one particle a, structure of arrays.
#[derive(Debug, Clone, Default)]
pub struct Neighbourhood {
    /// H_a.
    pub h: f64,
    /// x_b − x_a (minimum image), by component.
    pub d: [Vec<f64>; 3],
    /// V_b = m_b / ρ_b.
    pub vol: Vec<f64>,
    /// W(r_ab, H_a).
    pub w: Vec<f64>,
    /// W'(r_ab, H_a) / r_ab (finite at r = 0): ∇_a W_ab = −(W'/r) d.
    pub dw: Vec<f64>,
    /// W''(r_ab, H_a), filled for the second-order schemes.
    pub d2w: Vec<f64>,
    /// The slot of each neighbour in the caller's candidate list.
    pub slot: Vec<u32>,
}

impl Neighbourhood {
    /// Number of neighbours, self included.
    pub fn len(&self) -> usize {
        self.vol.len()
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.vol.is_empty()
    }

    /// Pair j of the neighbourhood.
    #[inline(always)]
    pub fn pair(&self, j: usize) -> Pair {
        Pair {
            d: [self.d[0][j], self.d[1][j], self.d[2][j]],
            w: self.w[j],
            dw: self.dw[j],
            d2w: self.d2w.get(j).copied().unwrap_or(0.0),
        }
    }

    /// Empties it for particle a with support `h`.
    pub fn clear(&mut self, h: f64) {
        self.h = h;
        let [dx, dy, dz] = &mut self.d;
        for v in [
            dx,
            dy,
            dz,
            &mut self.vol,
            &mut self.w,
            &mut self.dw,
            &mut self.d2w,
        ] {
            v.clear();
        }
        self.slot.clear();
    }
}

/// One pair (a, b) as a correction's operator reads it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pair {
    /// x_b − x_a.
    pub d: Vec3,
    /// W(r, H_a).
    pub w: f64,
    /// W'(r, H_a) / r.
    pub dw: f64,
    /// W''(r, H_a) (zero unless the scheme asked for it).
    pub d2w: f64,
}

/// The second derivatives ∂²W/∂x_a,i ∂x_a,j of a radial kernel, in the
/// order xx, yy, zz, xy, xz, yz: (W'' − W'/r) d_i d_j / r² + (W'/r) δ_ij.
#[inline(always)]
pub fn kernel_hessian(p: &Pair) -> [f64; 6] {
    let r2 = p.d[0] * p.d[0] + p.d[1] * p.d[1] + p.d[2] * p.d[2];
    let c = if r2 > 0.0 { (p.d2w - p.dw) / r2 } else { 0.0 };
    let [x, y, z] = p.d;
    [
        c * x * x + p.dw,
        c * y * y + p.dw,
        c * z * z + p.dw,
        c * x * y,
        c * x * z,
        c * y * z,
    ]
}
