//! `consph interpolate`: the accuracy of a correction on a scene's
//! initial particles (a glass, random or low-discrepancy set): the
//! interpolation error of a linear, a quadratic and a sine function and of
//! their gradients (and second derivatives, where the scheme has them), and
//! the partition of unity, with the cost of the correction's passes.

use crate::driver::stages::{shepard_factors, shepard_m0, DensityStage, DomainStage, Stage};
use crate::driver::Simulation;
use crate::hydro::correction::{
    build_corrections, interpolate_field, Correction, CorrectionKind, Interpolant,
};
use crate::hydro::partition_of_unity::partition_of_unity;
use crate::kernel::Kernel;
use crate::math::Vec3;
use crate::space::Boundary;
use crate::Result;
use std::f64::consts::PI;
use std::time::Instant;

/// One function's figures.
#[derive(Debug, Clone)]
pub struct InterpolationRow {
    /// "linear", "quadratic" or "sine".
    pub function: &'static str,
    /// RMS relative error of the value, over the interior particles.
    pub err_f: f64,
    /// RMS relative error of the gradient.
    pub err_grad: f64,
    /// Largest relative error of the gradient.
    pub max_err_grad: f64,
    /// RMS relative error of the second derivatives (MSPH), else NaN.
    pub err_hess: f64,
    /// Largest relative error of the second derivatives (MSPH), else NaN.
    pub max_err_hess: f64,
}

/// What `consph interpolate` measures on one particle set.
#[derive(Debug, Clone)]
pub struct InterpolationReport {
    /// Particles.
    pub n_particles: usize,
    /// Particles away from boundaries (all in a periodic box).
    pub n_interior: usize,
    /// Mean of M0 (of the kernel the scheme uses, with the volumes it
    /// uses), over the interior.
    pub m0_mean: f64,
    /// Its standard deviation.
    pub sigma_m0: f64,
    /// σ(M0) of the uncorrected kernel with the summation volumes.
    pub sigma_m0_plain: f64,
    /// Particles whose matrix fell back.
    pub fallbacks: u64,
    /// Power steps of consistent Shepard.
    pub shepard_steps: u32,
    /// Wall seconds of the correction's passes (Shepard factors or the
    /// matrices).
    pub correction_seconds: f64,
    /// Mean neighbours per particle.
    pub neighbours_mean: f64,
    /// The three functions.
    pub rows: Vec<InterpolationRow>,
}

/// A test function on a box of lower corner `lo` and size `size`, in the
/// box's own units x' = (x − centre) / L: value, gradient and second
/// derivatives (xx, yy, zz, xy, xz, yz).
#[derive(Debug, Clone, Copy)]
pub struct TestFunction {
    name: &'static str,
    centre: Vec3,
    size: Vec3,
}

const G: Vec3 = [0.3, -0.7, 0.5];
const Q: [[f64; 3]; 3] = [[0.4, 0.1, -0.2], [0.1, -0.3, 0.15], [-0.2, 0.15, 0.25]];

impl TestFunction {
    /// The three functions of the study on a box.
    pub fn all(lo: Vec3, size: Vec3) -> [TestFunction; 3] {
        let centre = [0, 1, 2].map(|d| lo[d] + 0.5 * size[d]);
        ["linear", "quadratic", "sine"].map(|name| TestFunction { name, centre, size })
    }

    fn scaled(&self, x: Vec3) -> Vec3 {
        [0, 1, 2].map(|d| (x[d] - self.centre[d]) / self.size[d])
    }

    /// The value at x.
    pub fn value(&self, x: Vec3) -> f64 {
        let s = self.scaled(x);
        let lin = 1.0 + G[0] * s[0] + G[1] * s[1] + G[2] * s[2];
        match self.name {
            "linear" => lin,
            "quadratic" => {
                let mut q = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        q += s[i] * Q[i][j] * s[j];
                    }
                }
                lin + q
            }
            _ => 2.0 + (2.0 * PI * (s[0] + s[1] + s[2])).sin(),
        }
    }

    /// The gradient at x.
    pub fn gradient(&self, x: Vec3) -> Vec3 {
        let s = self.scaled(x);
        let l = self.size;
        match self.name {
            "linear" => [0, 1, 2].map(|d| G[d] / l[d]),
            "quadratic" => {
                [0, 1, 2].map(|d| (G[d] + 2.0 * (0..3).map(|j| Q[d][j] * s[j]).sum::<f64>()) / l[d])
            }
            _ => {
                let c = 2.0 * PI * (2.0 * PI * (s[0] + s[1] + s[2])).cos();
                [0, 1, 2].map(|d| c / l[d])
            }
        }
    }

    /// The second derivatives at x.
    pub fn hessian(&self, x: Vec3) -> [f64; 6] {
        let s = self.scaled(x);
        let l = self.size;
        let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        match self.name {
            "linear" => [0.0; 6],
            "quadratic" => pairs.map(|(i, j)| 2.0 * Q[i][j] / (l[i] * l[j])),
            _ => {
                let c = -4.0 * PI * PI * (2.0 * PI * (s[0] + s[1] + s[2])).sin();
                pairs.map(|(i, j)| c / (l[i] * l[j]))
            }
        }
    }
}

/// RMS and largest relative error of `got` against `want` over `sel`:
/// sqrt(Σ|got − want|² / Σ|want|²) and max |got − want| / rms |want|.
fn errors<const N: usize>(got: &[[f64; N]], want: &[[f64; N]], sel: &[bool]) -> (f64, f64) {
    let (mut e2, mut w2, mut emax, mut n) = (0.0, 0.0, 0.0f64, 0.0);
    for ((g, w), &s) in got.iter().zip(want).zip(sel) {
        if !s {
            continue;
        }
        let e: f64 = (0..N).map(|k| (g[k] - w[k]).powi(2)).sum();
        e2 += e;
        w2 += (0..N).map(|k| w[k] * w[k]).sum::<f64>();
        emax = emax.max(e.sqrt());
        n += 1.0;
    }
    let rms_w = (w2 / n).sqrt();
    ((e2 / w2).sqrt(), emax / rms_w)
}

/// The figures of [`InterpolationReport`] with kernel `K` and the
/// correction `C`, on the particles of `sim` (its initial state).
pub fn interpolation<K: Kernel, B: Boundary, C: Correction>(
    sim: &mut Simulation<'_, K, B>,
) -> Result<InterpolationReport> {
    let (cx, st) = sim.parts_mut();
    // Every particle is at the end of its step: all are computed.
    let tick = st.clock.tick;
    st.parts.tick_end.fill(tick);
    Stage::<K, B>::run(&mut DomainStage, cx, st)?;
    Stage::<K, B>::run(&mut DensityStage::<K>::new(), cx, st)?;
    let tree = st.scratch.tree.take().expect("the density stage's tree");
    let all = st.active();
    let groups = st.active_groups(&all);
    let p = &mut st.parts;
    partition_of_unity::<K, B, false, false>(&cx.bnd, p, &groups, &all, &tree, &());
    let plain_m0 = p.m0.clone();
    let t = Instant::now();
    let tree = match C::SHEPARD {
        true => {
            st.scratch.tree = Some(tree);
            shepard_factors::<K, B>(cx, st);
            let tree = st.scratch.tree.take().expect("the tree, given back");
            let p = &mut st.parts;
            partition_of_unity::<K, B, false, false>(&cx.bnd, p, &groups, &all, &tree, &());
            shepard_m0(st);
            tree
        }
        false => tree,
    };
    let max = cx.plan.loaded.scene.sph.correction().max_condition;
    let built = build_corrections::<K, B, C>(&cx.bnd, &st.parts, &groups, &all, &tree, max);
    let correction_seconds = t.elapsed().as_secs_f64();
    let p = &st.parts;
    let order: Vec<usize> = groups.iter().flat_map(|g| g.range()).collect();
    // Away from boundaries: every particle of a periodic box, else
    // those farther than H from the particles' bounding box.
    let b = &st.sim_box;
    let interior: Vec<bool> = order
        .iter()
        .map(|&i| {
            b.periodic
                || (0..3).all(|d| {
                    let x = p.pos[i][d];
                    x - b.lo[d] > p.h[i] && b.lo[d] + b.size[d] - x > p.h[i]
                })
        })
        .collect();
    let n_interior = interior.iter().filter(|&&s| s).count();
    if n_interior == 0 {
        return Err(crate::Error::Msg(format!(
            "no particle lies farther than H from the boundary ({} particles, periodic: {})",
            order.len(),
            b.periodic
        )));
    }
    let stat = |m: &[f64]| {
        let vals: Vec<f64> = order
            .iter()
            .zip(&interior)
            .filter(|(_, &s)| s)
            .map(|(&i, _)| m[i])
            .collect();
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64;
        (mean, var.sqrt())
    };
    let (m0_mean, sigma_m0) = stat(&p.m0);
    let (_, sigma_m0_plain) = stat(&plain_m0);
    let mut rows = Vec::new();
    for tf in TestFunction::all(b.lo, b.size) {
        let out: Vec<Interpolant> =
            interpolate_field::<K, B, C>(&cx.bnd, p, &groups, &tree, &built, &|x| tf.value(x));
        let xs: Vec<Vec3> = order.iter().map(|&i| p.pos[i]).collect();
        let f: Vec<[f64; 1]> = out.iter().map(|o| [o.f]).collect();
        let fw: Vec<[f64; 1]> = xs.iter().map(|&x| [tf.value(x)]).collect();
        let g: Vec<Vec3> = out.iter().map(|o| o.grad).collect();
        let gw: Vec<Vec3> = xs.iter().map(|&x| tf.gradient(x)).collect();
        let (err_f, _) = errors(&f, &fw, &interior);
        let (err_grad, max_err_grad) = errors(&g, &gw, &interior);
        let (err_hess, max_err_hess) = match out.first().and_then(|o| o.hess) {
            Some(_) if tf.name != "linear" => {
                let h: Vec<[f64; 6]> = out.iter().map(|o| o.hess.unwrap_or([0.0; 6])).collect();
                let hw: Vec<[f64; 6]> = xs.iter().map(|&x| tf.hessian(x)).collect();
                errors(&h, &hw, &interior)
            }
            _ => (f64::NAN, f64::NAN),
        };
        rows.push(InterpolationRow {
            function: tf.name,
            err_f,
            err_grad,
            max_err_grad,
            err_hess,
            max_err_hess,
        });
    }
    let neighbours_mean =
        order.iter().map(|&i| p.neighbours[i] as f64).sum::<f64>() / order.len() as f64;
    let fallbacks = built.fallbacks;
    debug_assert!(C::KIND != CorrectionKind::None || fallbacks == 0);
    Ok(InterpolationReport {
        n_particles: order.len(),
        n_interior,
        m0_mean,
        sigma_m0,
        sigma_m0_plain,
        fallbacks,
        shepard_steps: st.scratch.correction.shepard_steps,
        correction_seconds,
        neighbours_mean,
        rows,
    })
}

/// The header of `consph interpolate --out`.
pub const INTERPOLATION_HEADER: &str = "kernel,correction,n,n_particles,n_interior,distribution,\
function,err_f,err_grad,max_err_grad,err_hess,max_err_hess,sigma_m0,sigma_m0_plain,m0_mean,\
correction_fallbacks,shepard_iterations,correction_seconds,neighbours_mean";

/// The CSV rows of a report (without the header).
pub fn interpolation_csv(plan: &crate::scene::RunPlan, r: &InterpolationReport) -> Vec<String> {
    let sph = &plan.loaded.scene.sph;
    let dist = plan.loaded.scene.initial_conditions.generator.name();
    let num = |x: f64| match x.is_nan() {
        true => String::new(),
        false => format!("{x:e}"),
    };
    r.rows
        .iter()
        .map(|row| {
            [
                sph.kernel.name().to_string(),
                sph.correction.name().to_string(),
                format!("{}", plan.n_neighbours),
                r.n_particles.to_string(),
                r.n_interior.to_string(),
                dist.to_string(),
                row.function.to_string(),
                num(row.err_f),
                num(row.err_grad),
                num(row.max_err_grad),
                num(row.err_hess),
                num(row.max_err_hess),
                num(r.sigma_m0),
                num(r.sigma_m0_plain),
                num(r.m0_mean),
                r.fallbacks.to_string(),
                r.shepard_steps.to_string(),
                num(r.correction_seconds),
                format!("{:.2}", r.neighbours_mean),
            ]
            .join(",")
        })
        .collect()
}

/// Appends `rows` to the CSV file `path` (with the header when the file is
/// new), in one write.
pub fn append_interpolation_csv(path: &std::path::Path, rows: &[String]) -> Result<()> {
    use std::io::Write;
    let new = !path.exists();
    let mut text = String::new();
    if new {
        text.push_str(INTERPOLATION_HEADER);
        text.push('\n');
    }
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| crate::Error::file(path, e.to_string()))?;
    f.write_all(text.as_bytes())
        .map_err(|e| crate::Error::file(path, e.to_string()))
}
