//! The matrix schemes' stage (`sph.correction` = cspm, fpm, iad, iad0,
//! msph, kgf; gas only), after the partition-of-unity pass: every active
//! particle's corrected-gradient operator — every particle's, with the
//! ghosts', when the force loop reads b's (IAD₀) — with the fallbacks of
//! the active ones counted.

use super::Stage;
use crate::diagnostics::StageId;
use crate::driver::{Ctx, State};
use crate::hydro::correction::{build_corrections, Built, Correction};
use crate::kernel::Kernel;
use crate::scene::RunPlan;
use crate::space::Boundary;
use crate::Result;
use std::marker::PhantomData;

/// The operators of scheme `C` with kernel `K`.
struct MatrixStage<K, C>(PhantomData<(K, C)>);

/// The stage of a scene with gas and a matrix scheme.
pub fn of<K: Kernel, B: Boundary>(plan: &RunPlan) -> Option<super::BoxedStage<K, B>> {
    plan.hydro.as_ref()?;
    crate::with_correction!(plan.loaded.scene.sph.correction, C => {
        (C::WIDTH != 0).then(|| {
            Box::new(MatrixStage::<K, C>(PhantomData)) as super::BoxedStage<K, B>
        })
    })
}

impl<K: Kernel, B: Boundary, C: Correction> Stage<K, B> for MatrixStage<K, C> {
    fn id(&self) -> StageId {
        StageId::Correction
    }

    fn run(&mut self, cx: &Ctx<'_, B>, st: &mut State) -> Result<()> {
        let tree = st.scratch.tree.take().expect("a gather tree");
        let own = st.halo.local.clone();
        // IAD₀ reads b's operator: every particle of the rank needs one.
        let need: Vec<bool> = match C::CONSERVATIVE {
            true => (0..st.parts.len()).map(|i| own.contains(&i)).collect(),
            false => st.active(),
        };
        let groups = st.active_groups(&need);
        let max = cx.plan.loaded.scene.sph.correction().max_condition;
        let mut built =
            build_corrections::<K, B, C>(&cx.bnd, &st.parts, &groups, &need, &tree, max);
        st.scratch.tree = Some(tree);
        let stride = Built::stride::<C>();
        if C::CONSERVATIVE && cx.comm.size() > 1 {
            let n = st.parts.len();
            let mut cols: Vec<Vec<f64>> = (0..stride)
                .map(|k| (0..n).map(|i| built.data[i * stride + k]).collect())
                .collect();
            let mut refs: Vec<&mut [f64]> = cols.iter_mut().map(|c| c.as_mut_slice()).collect();
            st.halo.refresh(cx.comm, &mut refs);
            for (k, c) in cols.iter().enumerate() {
                for i in 0..n {
                    built.data[i * stride + k] = c[i];
                }
            }
        }
        // Only the active particles' fallbacks count (IAD₀ builds more).
        let active = st.active();
        built.fallbacks = active
            .iter()
            .enumerate()
            .filter(|&(i, &a)| a && built.data[i * stride] != 1.0)
            .count() as u64;
        let c = &mut st.scratch.computed;
        c.work += built.pairs;
        c.fallbacks = built.fallbacks;
        st.scratch.correction.built = built;
        Ok(())
    }
}
