//! The hydrodynamic force loop: pressure forces with grad-h terms,
//! artificial viscosity, artificial conductivity, and du/dt.
//!
//! Equations of motion for the support radius H (Springel & Hernquist 2002,
//! eqs. 7 and 8; Price 2012, eqs. 31–32), with f_a = 1/Ω_a:
//!
//!   dv_a/dt = −Σ_b m_b [ f_a P_a/ρ_a² ∇_a W_ab(H_a) + f_b P_b/ρ_b² ∇_a W_ab(H_b) ]
//!             −Σ_b m_b Π_ab ∇_a W̄_ab,
//!   du_a/dt =  f_a P_a/ρ_a² Σ_b m_b v_ab · ∇_a W_ab(H_a)
//!             + ½ Σ_b m_b Π_ab v_ab · ∇_a W̄_ab  + conduction,
//!
//! with W̄ = ½ [W(H_a) + W(H_b)]. Viscosity in the signal-velocity form
//! (Monaghan 1997, eqs. 4.2–4.5): for approaching pairs (w_ab = v_ab · r̂_ab
//! < 0), v_sig = c_a + c_b − β w_ab and Π_ab = −½ ᾱ_ab v_sig w_ab / ρ̄_ab
//! (as written by Springel 2005, eqs. 13–14), with
//! ᾱ_ab = ½(α_a + α_b) · ½(f^B_a + f^B_b) (Balsara 1995 switch f^B).
//! Conductivity (Price 2008, eq. 28): du_a/dt += Σ_b m_b α_u v_sig^u
//! (u_a − u_b) / ρ̄_ab · ∂W̄_ab/∂r, v_sig^u = sqrt(|P_a − P_b| / ρ̄_ab).
//!
//! With adaptive gravitational softening the correction term of Price &
//! Monaghan (2007, eq. 26), −(G/2) Σ_b m_b [ζ_a/Ω_a ∇_a W_ab(H_a) +
//! ζ_b/Ω_b ∇_a W_ab(H_b)], has the shape of the pressure term: it enters as
//! f_a (P_a/ρ_a² + G ζ_a/2) in the acceleration, and not in du/dt.
//!
//! Every pair term is antisymmetric in a ↔ b, bit for bit (the minimum
//! image of −d is −(the minimum image of d)), so momentum is conserved to
//! rounding and energy to the time integration. The loop visits every b
//! with r_ab < max(H_a, H_b) ([`ScatterTree`]), in index order.

mod gathered;
mod moments;
mod params;
mod plain;

pub use params::{AlphaSwitch, ViscosityParams};

use crate::hydro::correction::{Correction, Pair, FLAG};
use crate::hydro::partition_of_unity::Moments;
use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::neighbours::ScatterTree;
use crate::particles::Particles;
use crate::progress::Progress;
use crate::space::Boundary;
use crate::space::Group;
use crate::space::{Images, Separation};
use gathered::{kernel_scales, Gathered};
use rayon::prelude::*;

/// What the force loop gives per particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceOut {
    /// Hydrodynamic acceleration.
    pub acc: Vec3,
    /// du/dt.
    pub du_dt: f64,
    /// The viscous part of du/dt, ½ Σ_b m_b Π_ab v_ab·∇̄W_ab (Monaghan
    /// 1997, eq. 4.15): the heat that viscosity makes, counted apart so
    /// that a barotropic gas, which has no energy equation, can report
    /// what it loses.
    pub du_visc: f64,
    /// The largest signal velocity over the particle's pairs (at least
    /// 2 c_a), for the Courant condition.
    pub v_sig: f64,
    /// Pairs with r < max(H_a, H_b), self excluded.
    pub pairs: u32,
    /// M0, G and M1 (with `MOM`; the nearest separation not yet scaled).
    pub moments: Moments,
}

/// The forces on the members of `groups` (indices into the store `parts`,
/// whose every particle has H, ρ, Ω, P, c, v, α, f^B and u, ghosts
/// included), in group order; members that are not `active` (indexed like
/// the store: with individual time steps, the particles whose step does
/// not end now) get zero and cost nothing. `corr` holds the correction's
/// operators (`FLAG + C::WIDTH` floats per store index; empty when
/// `C::WIDTH` is 0): a's own for every scheme, b's too for a conservative
/// matrix scheme (IAD₀). With `MOM` (no correction: `C::WIDTH` is 0) each
/// particle's partition-of-unity moments come with its forces
/// ([`moments`]); that needs ρ of the whole store.
#[allow(clippy::too_many_arguments)]
pub fn hydro_forces<K: Kernel, B: Boundary, C: Correction, const MOM: bool>(
    bnd: &B,
    parts: &Particles,
    groups: &[Group],
    active: &[bool],
    tree: &ScatterTree,
    visc: &ViscosityParams,
    zeta_factor: f64,
    corr: &[f64],
    progress: &impl Progress,
) -> Vec<ForceOut> {
    // f P / ρ² and f (P/ρ² + (G/2) ζ) per particle, once.
    let pt: Vec<f64> = (0..parts.len())
        .map(|i| parts.pressure[i] / (parts.omega[i] * parts.rho[i] * parts.rho[i]))
        .collect();
    // Without adaptive softening the two are the same array.
    let with_zeta: Vec<f64>;
    let pf: &[f64] = match zeta_factor != 0.0 {
        true => {
            with_zeta = (0..parts.len())
                .map(|i| pt[i] + zeta_factor * parts.zeta[i] / parts.omega[i])
                .collect();
            &with_zeta
        }
        false => &pt,
    };
    let stride = FLAG + C::WIDTH;
    assert!(C::WIDTH == 0 || corr.len() == parts.len() * stride);
    assert!(!MOM || C::WIDTH == 0, "the moments ride on the plain loop");
    // A matrix correction keeps f G ζ / 2 apart, for the plain gradient.
    let zf: Vec<f64> = match C::WIDTH > 0 && zeta_factor != 0.0 {
        true => (0..parts.len())
            .map(|i| zeta_factor * parts.zeta[i] / parts.omega[i])
            .collect(),
        false => Vec::new(),
    };
    // One output, cut into each group's slice: no per-group Vecs to
    // flatten (they held the forces twice at the peak).
    let total = groups.iter().map(|g| g.range().len()).sum();
    let mut out = vec![ForceOut::default(); total];
    let mut slices = Vec::with_capacity(groups.len());
    let mut rest = &mut out[..];
    for g in groups {
        let (mine, more) = rest.split_at_mut(g.range().len());
        slices.push(mine);
        rest = more;
    }
    groups.par_iter().zip(slices).for_each_init(
        Default::default,
        |(gath, buf, images): &mut (Gathered, plain::PairBuf, Images), (g, dst)| {
            if !g.range().any(|i| active[i]) {
                progress.advance(g.range().len() as u64);
                return;
            }
            let g_hmax = g.flagged_h_max(active, &parts.h);
            gath.idx.clear();
            tree.candidates(bnd, g, g_hmax, &parts.pos, &parts.h, &mut gath.idx);
            // The uncorrected loop reads its fields from records; the
            // corrected loops read them as arrays.
            match C::WIDTH {
                0 => gath.fill_plain(parts, pf, K::SIGMA, visc.conductivity > 0.0, MOM),
                _ => gath.fill(parts, pf, K::SIGMA),
            }
            if C::WIDTH > 0 && C::CONSERVATIVE {
                gath.fill_corrections(corr, stride);
            }
            if !zf.is_empty() {
                gath.fill_apart(&pt, &zf);
            }
            // In a periodic box, each candidate's image once for the group
            // where one image serves every member (`space::images`).
            let shifted = match (C::WIDTH, bnd.period()) {
                (0, Some(size)) => {
                    let h2_max = gath.h2.iter().copied().fold(0.0, f64::max);
                    let reach = g_hmax.max(h2_max.sqrt());
                    let bound = g.half.map(|w| w + reach);
                    let [x, y, z] = &gath.x;
                    images.fill(size, g.centre, bound, [x, y, z])
                }
                _ => false,
            };
            let images = &*images;
            let run = Members {
                parts,
                pt: &pt,
                pf,
                corr,
                stride,
                zf: &zf,
                active,
                visc,
                g,
                gath,
            };
            // A plain loop inside the closure, so that the pair loops inline
            // into its AVX2 build (an iterator adapter's own closures would
            // stay in the baseline build).
            crate::simd::best(
                #[inline(always)]
                || match shifted {
                    true => run.forces::<K, B, _, C, MOM>(bnd, images.shifted(), buf, dst),
                    false => run.forces::<K, B, _, C, MOM>(bnd, *bnd, buf, dst),
                },
            );
            progress.advance(g.range().len() as u64);
        },
    );
    out
}

/// What the members' loop of a group reads (see [`hydro_forces`]).
struct Members<'a> {
    parts: &'a Particles,
    pt: &'a [f64],
    pf: &'a [f64],
    corr: &'a [f64],
    stride: usize,
    zf: &'a [f64],
    active: &'a [bool],
    visc: &'a ViscosityParams,
    g: &'a Group,
    gath: &'a Gathered,
}

impl Members<'_> {
    /// The forces on the group's members into `dst`, the plain loop's
    /// separations by `sep` (the corrected loop's by `bnd`).
    #[inline(always)]
    fn forces<K: Kernel, B: Boundary, S: Separation, C: Correction, const MOM: bool>(
        &self,
        bnd: &B,
        sep: S,
        buf: &mut plain::PairBuf,
        dst: &mut [ForceOut],
    ) {
        let (p, gath, visc) = (self.parts, self.gath, self.visc);
        let (pt, pf, stride) = (self.pt, self.pf, self.stride);
        for (k, a) in self.g.range().enumerate() {
            dst[k] = match self.active[a] {
                true if C::WIDTH == 0 && visc.conductivity > 0.0 => {
                    plain::particle_force::<K, S, true, MOM>(sep, p, pt, pf, a, gath, visc, buf)
                }
                true if C::WIDTH == 0 => {
                    plain::particle_force::<K, S, false, MOM>(sep, p, pt, pf, a, gath, visc, buf)
                }
                true => corrected_force::<K, B, C>(
                    bnd,
                    p,
                    pt,
                    &self.corr[a * stride..(a + 1) * stride],
                    a,
                    gath,
                    visc,
                    self.zf,
                ),
                false => ForceOut::default(),
            };
        }
    }
}

/// Lanes of the pair sums (fixed, so the order does not depend on the
/// machine).
const LANES: usize = 4;

/// The force loop of particle a with a matrix correction `C` whose
/// operator for a is `da` (flag first). The kernel gradients of the
/// equations of the module doc are replaced by corrected ones (∇W where a
/// particle fell back):
///
/// * conservative (IAD₀; García-Senz et al. 2012, eqs. 16–19):
///   ∇_a W_ab(H_a) → Ĝ_a(ab) with a's operator and ∇_a W_ab(H_b) → −Ĝ_b(ba)
///   with b's, so every pair term stays antisymmetric: momentum and energy
///   are conserved to rounding;
/// * otherwise (CSPM, FPM, IAD, MSPH, KGF): a's operator on both kernels,
///   ∇_a W_ab(H_{a,b}) → Ĝ_a applied to W(H_{a,b}) — the corrected kernel
///   gradient in the standard equations (Bonet & Lok 1999, eq. 44; Oger et
///   al. 2007). A pair's two ends see different operators, so momentum is
///   conserved only to the accuracy of the correction (exempt from the
///   1e-12 bound), and the energy equation's P dV work with it.
///
/// Viscosity and conduction keep the plain symmetric kernel gradient, and
/// so does adaptive softening's term (f G ζ / 2 in `zf`, empty without
/// it): −(G/2) Σ_b m_b [ζ_a/Ω_a
/// ∇_a W_ab(H_a) + ζ_b/Ω_b ∇_a W_ab(H_b)] is ∂E_pot/∂x_a through the
/// summation density (Price & Monaghan 2007, eq. 26), whose gradient is
/// the plain ∇W; only f P/ρ² meets the corrected gradients.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn corrected_force<K: Kernel, B: Boundary, C: Correction>(
    bnd: &B,
    p: &Particles,
    pt: &[f64],
    da: &[f64],
    a: usize,
    g: &Gathered,
    visc: &ViscosityParams,
    zf: &[f64],
) -> ForceOut {
    let xa = p.pos[a];
    let va = p.vel[a];
    let (ha, pta, ca, rhoa) = (p.h[a], pt[a], p.sound_speed[a], p.rho[a]);
    // Without adaptive softening f P / ρ² is the whole of `pf`.
    let zeta = !zf.is_empty();
    let zfa = if zeta { zf[a] } else { 0.0 };
    let (alpha_a, bal_a, ua, pa) = (p.alpha[a], p.balsara[a], p.u[a], p.pressure[a]);
    let ha2 = ha * ha;
    let (inv_ha, norm_a) = kernel_scales(ha, K::SIGMA);
    let a_ok = da[0] == 1.0;
    let (beta, alpha_u) = (visc.beta, visc.conductivity);
    let stride = FLAG + C::WIDTH;
    let mut acc = [[0.0; LANES]; 3];
    let mut du = [0.0; LANES];
    let mut dq = [0.0; LANES];
    let mut vsig = [2.0 * ca; LANES];
    let mut pairs = 0u32;
    // The pair with d = `d`, kernel support 1/`inv_h` and normalisation
    // `norm` (σ/H⁵), as the operator reads it.
    let pair_of = |d: Vec3, r: f64, inv_h: f64, norm: f64, dw: f64| {
        let q = (r * inv_h).min(1.0);
        Pair {
            d,
            w: if C::NEEDS_W {
                norm / (inv_h * inv_h) * K::f(q)
            } else {
                0.0
            },
            dw,
            d2w: if C::SECOND { norm * K::d2f(q) } else { 0.0 },
        }
    };
    for j in 0..g.idx.len() {
        let dx = bnd.separation(xa[0] - g.x[0][j], 0);
        let dy = bnd.separation(xa[1] - g.x[1][j], 1);
        let dz = bnd.separation(xa[2] - g.x[2][j], 2);
        let r2 = dx * dx + dy * dy + dz * dz;
        if r2 >= ha2.max(g.h2[j]) || g.idx[j] as usize == a {
            continue;
        }
        let l = pairs as usize % LANES;
        pairs += 1;
        let r = r2.sqrt();
        let dwa = norm_a * K::df_over_q((r * inv_ha).min(1.0));
        let dwb = g.f.norm[j] * K::df_over_q((r * g.f.inv_h[j]).min(1.0));
        let m = g.f.m[j];
        let s = [dx, dy, dz];
        let (dvx, dvy, dvz) = (
            va[0] - g.f.v[0][j],
            va[1] - g.f.v[1][j],
            va[2] - g.f.v[2][j],
        );
        let vdx = dvx * dx + dvy * dy + dvz * dz;
        // Ĝ_ab: zero beyond H_a, where W(H_a) and its derivatives vanish.
        let ga = match a_ok {
            true => C::gradient(
                &da[FLAG..],
                &pair_of([-dx, -dy, -dz], r, inv_ha, norm_a, dwa),
            ),
            false => s.map(|x| dwa * x),
        };
        let dwbar = 0.5 * (dwa + dwb);
        let rho_bar = 0.5 * (rhoa + g.f.rho[j]);
        let cc = ca + g.f.c[j];
        // Force per m_b (acc −= m_b f), and du/dt per m_b.
        let mut f = [0.0; 3];
        let mut e;
        if C::CONSERVATIVE {
            let db = &g.corr[j * stride..(j + 1) * stride];
            let gb = match db[0] == 1.0 {
                true => {
                    let pb = pair_of(s, r, g.f.inv_h[j], g.f.norm[j], dwb);
                    C::gradient(&db[FLAG..], &pb).map(|x| -x)
                }
                false => s.map(|x| dwb * x),
            };
            let ptb = if zeta { g.pt[j] } else { g.f.pf[j] };
            for k in 0..3 {
                f[k] = pta * ga[k] + ptb * gb[k];
            }
            e = pta * (dvx * ga[0] + dvy * ga[1] + dvz * ga[2]);
        } else {
            // a's operator on both kernels: ∇_a W_ab(H_b) becomes
            // Ĝ_a applied to b's kernel values.
            let gb = match a_ok {
                true => {
                    let pb = pair_of([-dx, -dy, -dz], r, g.f.inv_h[j], g.f.norm[j], dwb);
                    C::gradient(&da[FLAG..], &pb)
                }
                false => s.map(|x| dwb * x),
            };
            let ptb = if zeta { g.pt[j] } else { g.f.pf[j] };
            for k in 0..3 {
                f[k] = pta * ga[k] + ptb * gb[k];
            }
            e = pta * (dvx * ga[0] + dvy * ga[1] + dvz * ga[2]);
        }
        if zeta {
            let zf = zfa * dwa + g.zf[j] * dwb;
            for k in 0..3 {
                f[k] += zf * s[k];
            }
        }
        if vdx < 0.0 {
            let w = vdx / r;
            let vs = cc - beta * w;
            let alpha = 0.25 * (alpha_a + g.f.alpha[j]) * (bal_a + g.f.bal[j]);
            let pi = -0.5 * alpha * vs * w / rho_bar;
            for k in 0..3 {
                f[k] += pi * dwbar * s[k];
            }
            let q = 0.5 * pi * dwbar * vdx;
            e += q;
            dq[l] += m * q;
            vsig[l] = vsig[l].max(vs);
        } else {
            vsig[l] = vsig[l].max(cc);
        }
        if alpha_u > 0.0 {
            let vu = ((pa - g.f.p[j]).abs() / rho_bar).sqrt();
            e += alpha_u * vu * (ua - g.f.u[j]) / rho_bar * dwbar * r;
        }
        for k in 0..3 {
            acc[k][l] -= m * f[k];
        }
        du[l] += m * e;
    }
    let sum = |v: [f64; LANES]| (v[0] + v[1]) + (v[2] + v[3]);
    let mut acc = [sum(acc[0]), sum(acc[1]), sum(acc[2])];
    // The pair b = a. FPM, KGF and MSPH have W or its second derivatives
    // among their test functions, so their Ĝ_aa is not zero, and the
    // operator reproduces the gradient of a constant, Σ_b V_b Ĝ_ab = 0,
    // only with it: both kernel gradients of the pair become Ĝ_aa, which
    // adds −2 m_a f_a P_a/ρ_a² Ĝ_aa (no viscosity, conduction or work:
    // v_aa = 0). CSPM's and IAD's Ĝ_aa vanish, as does the plain ∇W_aa.
    if a_ok && !C::CONSERVATIVE {
        let g_aa = C::gradient(
            &da[FLAG..],
            &pair_of([0.0; 3], 0.0, inv_ha, norm_a, norm_a * K::df_over_q(0.0)),
        );
        if g_aa != [0.0; 3] {
            let m_a = p.mass[a];
            for k in 0..3 {
                acc[k] -= m_a * (2.0 * pta) * g_aa[k];
            }
        }
    }
    ForceOut {
        acc,
        du_dt: sum(du),
        du_visc: sum(dq),
        v_sig: vsig.iter().copied().fold(0.0, f64::max),
        pairs,
        moments: Moments::default(),
    }
}
