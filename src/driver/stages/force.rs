//! The force stage (gas only): the hydrodynamic force loop over this
//! rank's active particles (pressure with grad-h terms, viscosity, and
//! adaptive softening's ζ term), storing a, du/dt and each one's step from
//! the hydrodynamic criteria in `dt_target`: C H / v_sig, and C u / |du/dt|
//! where u falls (an ideal gas). The acceleration criterion comes after
//! gravity (`step_limits.rs`). With no correction the loop also gives M0,
//! G and M1 of the active particles, and the step's partition-of-unity
//! statistics ([`RunPlan::fused_moments`]; else `partition.rs`).

use super::Stage;
use crate::diagnostics::{pou_stats, StageId};
use crate::driver::{Ctx, State};
use crate::hydro::correction::{self as c, Correction, CorrectionKind};
use crate::hydro::force::{hydro_forces, ViscosityParams};
use crate::hydro::partition_of_unity::store_moments;
use crate::kernel::Kernel;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// The force loop with kernel `K` and the gradients of scheme `C`; with
/// `MOM` it carries the partition-of-unity moments.
struct ForceStage<K, C, const MOM: bool> {
    visc: ViscosityParams,
    /// (G/2) with adaptive softening, else 0.
    zeta_factor: f64,
    /// The gas has an energy equation.
    energy: bool,
    _types: PhantomData<(K, C)>,
}

/// The stage of a scene with gas. The Shepard schemes change the
/// densities, not the loop: they share the uncorrected one (no compiled
/// loop of their own).
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    let hydro = plan.hydro.as_ref()?;
    // Adaptive softening's correction: −(G/2) Σ m_b [ζ_a/Ω_a ∇W(H_a) +
    // ζ_b/Ω_b ∇W(H_b)] (Price & Monaghan 2007, eq. 26), the shape of the
    // pressure term.
    let zeta_factor = match (plan.adaptive_softening(), &plan.gravity) {
        (true, Some(g)) => 0.5 * g.g_const,
        _ => 0.0,
    };
    let visc = hydro.viscosity.clone();
    let energy = hydro.eos.has_energy_equation();
    macro_rules! with {
        ($C:ty, $mom:expr) => {
            Box::new(ForceStage::<K, $C, $mom> {
                visc,
                zeta_factor,
                energy,
                _types: PhantomData,
            }) as super::BoxedStage<K, B>
        };
    }
    Some(match plan.loaded.scene.sph.correction {
        CorrectionKind::Cspm => with!(c::Cspm, false),
        CorrectionKind::Fpm => with!(c::Fpm, false),
        CorrectionKind::Iad => with!(c::Iad, false),
        CorrectionKind::Iad0 => with!(c::Iad0, false),
        CorrectionKind::Msph => with!(c::Msph, false),
        CorrectionKind::Kgf => with!(c::Kgf, false),
        // The loop carries the moments exactly when the plan has no pass
        // for them (one rule: `RunPlan::fused_moments`).
        CorrectionKind::None | CorrectionKind::Shepard | CorrectionKind::ConsistentShepard => {
            match plan.fused_moments() {
                true => with!(c::NoCorrection, true),
                false => with!(c::NoCorrection, false),
            }
        }
    })
}

impl<K: Kernel, B: Boundary, C: Correction, const MOM: bool> Stage<K, B> for ForceStage<K, C, MOM> {
    fn id(&self) -> StageId {
        StageId::Force
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        // The gather tree has served its last loop.
        st.scratch.tree = None;
        let own = st.halo.local.clone();
        let active = st.active();
        let groups = st.active_groups(&active);
        let bar = cx.stage_bar("forces", own.len());
        let corr = match C::WIDTH {
            0 => &[][..],
            _ => &st.scratch.correction.built.data[..],
        };
        let scatter = st.scratch.scatter.as_ref().expect("the scatter tree");
        let out = hydro_forces::<K, B, C, MOM>(
            &cx.bnd,
            &st.parts,
            &groups,
            &active,
            scatter,
            &self.visc,
            self.zeta_factor,
            corr,
            &bar,
        );
        bar.finish_and_clear();
        let courant = cx.plan.loaded.scene.time.courant;
        // Test hook (`CONSPH_FAULT=nan_force:RANK`): a NaN on step 2.
        let poison = st.step == 2 && crate::fault::injected("nan_force", cx.comm.rank());
        if cx.plan.loaded.scene.output.force_fields {
            st.scratch.hydro_acc = vec![[f64::NAN; 3]; own.len()];
        }
        let p = &mut st.parts;
        if poison && !own.is_empty() {
            p.acc[own.start][0] = f64::NAN;
        }
        let mut pairs = 0u64;
        let members = groups.iter().flat_map(|g| g.range());
        for (i, f) in members.zip(&out) {
            let k = i - own.start;
            if !active[i] || (poison && i == own.start) {
                continue;
            }
            p.acc[i] = f.acc;
            if let Some(a) = st.scratch.hydro_acc.get_mut(k) {
                *a = f.acc;
            }
            p.du_dt[i] = if self.energy { f.du_dt } else { 0.0 };
            p.du_visc[i] = f.du_visc;
            p.work[i] += f.pairs as u64;
            pairs += f.pairs as u64;
            let mut dt = courant * p.h[i] / f.v_sig;
            if self.energy && p.du_dt[i] < 0.0 {
                dt = dt.min(courant * p.u[i] / -p.du_dt[i]);
            }
            st.dt_target[k] = dt;
            if MOM {
                store_moments(p, i, &f.moments);
                pairs += f.moments.count as u64;
            }
        }
        st.scratch.computed.work += pairs;
        if MOM {
            st.scratch.computed.pou = pou_stats(cx.comm, &st.parts, own);
        }
        Ok(())
    }
}
