//! The neighbours' fields that the force loops read, gathered once per
//! group from the store: per candidate as structure of arrays
//! ([`Gathered`]), and for the uncorrected loop as one record per
//! candidate, which its pack turns into the pairs' columns.

use crate::particles::Particles;
use crate::simd::{Record, RECORD_FIELDS};

/// The fields of the neighbours b that the force loops read, as structure
/// of arrays: per candidate in [`Gathered`], per pair in the dense loop's
/// buffer.
#[derive(Debug, Default, Clone)]
pub(super) struct Fields {
    pub(super) v: [Vec<f64>; 3],
    pub(super) m: Vec<f64>,
    /// 1/H and σ/H⁵.
    pub(super) inv_h: Vec<f64>,
    pub(super) norm: Vec<f64>,
    /// f (P / ρ² + G ζ / 2), the factor of the acceleration.
    pub(super) pf: Vec<f64>,
    pub(super) c: Vec<f64>,
    pub(super) rho: Vec<f64>,
    pub(super) alpha: Vec<f64>,
    pub(super) bal: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) p: Vec<f64>,
}

/// Neighbour fields, gathered per group: as structure of arrays for the
/// corrected loops ([`Gathered::fill`]), as records for the uncorrected
/// one ([`Gathered::fill_plain`]).
#[derive(Debug, Default, Clone)]
pub(super) struct Gathered {
    pub(super) idx: Vec<u32>,
    pub(super) x: [Vec<f64>; 3],
    /// H² of each candidate.
    pub(super) h2: Vec<f64>,
    pub(super) f: Fields,
    /// f P / ρ² and f G ζ / 2 apart, the two parts of `pf` (filled only
    /// for a matrix correction with adaptive softening, whose corrected
    /// gradients act on the first but not on the second).
    pub(super) pt: Vec<f64>,
    pub(super) zf: Vec<f64>,
    /// The correction's operator of each candidate (`FLAG + C::WIDTH`
    /// floats), when the scheme reads b's.
    pub(super) corr: Vec<f64>,
    /// m/ρ of each candidate, for the moments (filled only with them, by
    /// [`Gathered::fill_plain`]).
    pub(super) vol: Vec<f64>,
    /// The uncorrected loop's eleven neighbour fields of each candidate
    /// side by side (v, m, pf, 1/H, σ/H⁵, c, ρ, α, f^B: the order of
    /// [`Gathered::fill_plain`]), which its pack spreads into columns.
    pub(super) rec: Vec<Record>,
}

impl Gathered {
    pub(super) fn fill(&mut self, p: &Particles, pf: &[f64], sigma: f64) {
        let (n, len) = (self.idx.len(), p.len());
        let idx = &self.idx[..];
        // A few fields per pass: with all of them in one loop their
        // pointers spill to the stack.
        let [x, y, z] = &mut self.x;
        let [vx, vy, vz] = &mut self.f.v;
        for v in [&mut *x, y, z, vx, vy, vz] {
            v.resize(n, 0.0);
        }
        let (pos, vel) = (&p.pos[..len], &p.vel[..len]);
        let [x, y, z] = self.x.each_mut().map(|v| &mut v[..n]);
        let [vx, vy, vz] = self.f.v.each_mut().map(|v| &mut v[..n]);
        for (m, &i) in idx.iter().enumerate() {
            let (r, v) = (pos[i as usize], vel[i as usize]);
            (x[m], y[m], z[m]) = (r[0], r[1], r[2]);
            (vx[m], vy[m], vz[m]) = (v[0], v[1], v[2]);
        }
        let f = &mut self.f;
        for v in [&mut self.h2, &mut f.inv_h, &mut f.norm] {
            v.resize(n, 0.0);
        }
        let (h2, inv_h, norm) = (&mut self.h2[..n], &mut f.inv_h[..n], &mut f.norm[..n]);
        let h = &p.h[..len];
        for (m, &i) in idx.iter().enumerate() {
            let h = h[i as usize];
            let (ih, nm) = kernel_scales(h, sigma);
            (h2[m], inv_h[m], norm[m]) = (h * h, ih, nm);
        }
        let (m, pfs, c, rho) = (&mut f.m, &mut f.pf, &mut f.c, &mut f.rho);
        gather(
            [m, pfs, c, rho],
            [&p.mass, pf, &p.sound_speed, &p.rho],
            idx,
            len,
        );
        let (alpha, bal, u, pr) = (&mut f.alpha, &mut f.bal, &mut f.u, &mut f.p);
        gather(
            [alpha, bal, u, pr],
            [&p.alpha, &p.balsara, &p.u, &p.pressure],
            idx,
            len,
        );
    }

    /// The uncorrected loop's fields straight from the store: positions
    /// and H² as arrays, the pack's eleven as one record per candidate, u
    /// and P with conduction (`cond`), the volumes m/ρ with the moments
    /// (`mom`). The expressions are [`Gathered::fill`]'s, so the bits are
    /// the same; the fields that only the records hold are not copied
    /// twice.
    pub(super) fn fill_plain(
        &mut self,
        p: &Particles,
        pf: &[f64],
        sigma: f64,
        cond: bool,
        mom: bool,
    ) {
        let (n, len) = (self.idx.len(), p.len());
        let idx = &self.idx[..];
        let [x, y, z] = &mut self.x;
        for v in [&mut *x, y, z, &mut self.h2] {
            v.resize(n, 0.0);
        }
        let [x, y, z] = self.x.each_mut().map(|v| &mut v[..n]);
        let h2 = &mut self.h2[..n];
        let (pos, h) = (&p.pos[..len], &p.h[..len]);
        for (m, &i) in idx.iter().enumerate() {
            let (r, h) = (pos[i as usize], h[i as usize]);
            (x[m], y[m], z[m], h2[m]) = (r[0], r[1], r[2], h * h);
        }
        let (vel, mass, pf) = (&p.vel[..len], &p.mass[..len], &pf[..len]);
        let (c, rho) = (&p.sound_speed[..len], &p.rho[..len]);
        let (alpha, bal) = (&p.alpha[..len], &p.balsara[..len]);
        self.rec.clear();
        self.rec.extend(idx.iter().map(|&i| {
            let i = i as usize;
            let (v, (inv_h, norm)) = (vel[i], kernel_scales(h[i], sigma));
            // The order of `Fields::record_columns`.
            Record([
                v[0], v[1], v[2], mass[i], pf[i], inv_h, norm, c[i], rho[i], alpha[i], bal[i], 0.0,
            ])
        }));
        if cond {
            let f = &mut self.f;
            gather([&mut f.u, &mut f.p], [&p.u, &p.pressure], idx, len);
        }
        if mom {
            self.vol.clear();
            self.vol
                .extend(idx.iter().map(|&i| mass[i as usize] / rho[i as usize]));
        }
    }

    /// The candidates' f P / ρ² (`pt`) and f G ζ / 2 (`zf`) apart.
    pub(super) fn fill_apart(&mut self, pt: &[f64], zf: &[f64]) {
        self.pt.clear();
        self.pt.extend(self.idx.iter().map(|&i| pt[i as usize]));
        self.zf.clear();
        self.zf.extend(self.idx.iter().map(|&i| zf[i as usize]));
    }

    /// The candidates' operators, `stride` floats each.
    pub(super) fn fill_corrections(&mut self, corr: &[f64], stride: usize) {
        self.corr.clear();
        for &i in &self.idx {
            let i = i as usize;
            self.corr
                .extend_from_slice(&corr[i * stride..(i + 1) * stride]);
        }
    }
}

/// 1/H and σ/H⁵ of a particle with support `h` (σ the kernel's
/// normalisation): one expression for both ends of every pair, so that a
/// pair sees the same kernel values from either.
#[inline(always)]
pub(super) fn kernel_scales(h: f64, sigma: f64) -> (f64, f64) {
    (1.0 / h, sigma / h.powi(5))
}

impl Fields {
    /// The fields a [`Record`] holds, in its order (the order
    /// [`Gathered::fill_plain`] writes): the destinations of the pack's
    /// `simd::columns`.
    #[inline(always)]
    pub(super) fn record_columns(&mut self) -> [&mut Vec<f64>; RECORD_FIELDS] {
        let [vx, vy, vz] = &mut self.v;
        let (m, pf, inv_h, norm) = (&mut self.m, &mut self.pf, &mut self.inv_h, &mut self.norm);
        let (c, rho, alpha, bal) = (&mut self.c, &mut self.rho, &mut self.alpha, &mut self.bal);
        [vx, vy, vz, m, pf, inv_h, norm, c, rho, alpha, bal]
    }
}

/// `dst[f][m] = src[f][slot[m]]` for the `m < slot.len()`, every slot
/// below `n` (the sources' length): the fields of the entries of a list,
/// side by side.
#[inline(always)]
pub(super) fn gather<const N: usize>(
    dst: [&mut Vec<f64>; N],
    src: [&[f64]; N],
    slot: &[u32],
    n: usize,
) {
    let k = slot.len();
    let dst = dst.map(|d| crate::simd::prefix(d, k));
    let src = src.map(|s| &s[..n]);
    for (m, &j) in slot.iter().enumerate() {
        let j = j as usize;
        assert!(j < n);
        for f in 0..N {
            dst[f][m] = src[f][j];
        }
    }
}
