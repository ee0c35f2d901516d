//! `consph run --restart DIR`: the checkpoint in a run's output folder,
//! and the plan to go on with (the checkpoint's own scene, or one the user
//! gives, which must resolve to the same parameters unless forced).

use crate::comm::Comm;
use crate::io::checkpoint::{checkpoint_path, read_checkpoint, Checkpoint};
use crate::io::{ParamValue, RESTART_FREE_KEYS};
use crate::scene::{load_scene, resolve_plan, scene_from_text, RunPlan};
use crate::Result;
use std::path::{Path, PathBuf};

/// What the user gave besides `--restart DIR`.
pub struct RestartArgs<'a> {
    /// A scene file to go on with instead of the checkpoint's.
    pub scene: Option<&'a Path>,
    /// `--set` overrides (on the given scene, or on the checkpoint's).
    pub sets: &'a [String],
    /// Go on even when the parameters differ from the checkpoint's.
    pub force: bool,
}

/// This rank's share of the checkpoint in `dir`, and the plan to go on
/// with. Every rank returns the same verdict.
pub fn restart_plan(comm: &Comm, dir: &Path, args: &RestartArgs) -> Result<(RunPlan, Checkpoint)> {
    let read = read_checkpoint(&checkpoint_path(dir), comm.rank(), comm.size());
    let cp = comm.agree(read)?;
    let st = &cp.state;
    let path = PathBuf::from(&st.scene_path);
    let saved = resolve_plan(scene_from_text(
        &path,
        st.scene_text.clone(),
        &st.scene_sets,
    )?)
    .map_err(|e| format!("the checkpoint's scene no longer resolves: {e}"))?;
    let plan = match args.scene {
        Some(scene) => load_scene(scene, args.sets).and_then(resolve_plan)?,
        None => {
            let sets: Vec<String> = st.scene_sets.iter().chain(args.sets).cloned().collect();
            scene_from_text(&path, st.scene_text.clone(), &sets).and_then(resolve_plan)?
        }
    };
    let changed = changed_params(&saved.params, &plan.params);
    if !changed.is_empty() && !args.force {
        return Err(format!(
            "the scene differs from the one checkpoint {} was written with:\n{}\n\
             a restart goes on with the same scene (only {} may change); \
             give --force to go on with the new values",
            checkpoint_path(dir).display(),
            changed.join("\n"),
            RESTART_FREE_KEYS.join(" and ")
        )
        .into());
    }
    Ok((plan, cp))
}

/// "key: old → new" for each parameter that differs, besides those free
/// to change at a restart.
fn changed_params(old: &[(String, ParamValue)], new: &[(String, ParamValue)]) -> Vec<String> {
    let find = |list: &[(String, ParamValue)], k: &str| {
        list.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    let mut keys: Vec<&String> = old.iter().chain(new).map(|(k, _)| k).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| !RESTART_FREE_KEYS.contains(&k.as_str()))
        .filter_map(|k| {
            let (a, b) = (find(old, k), find(new, k));
            (a != b).then(|| format!("  {k}: {} → {}", shown(&a), shown(&b)))
        })
        .collect()
}

fn shown(v: &Option<ParamValue>) -> String {
    match v {
        None => "(unset)".into(),
        Some(ParamValue::Str(s)) | Some(ParamValue::Other(s)) => format!("{s:?}"),
        Some(ParamValue::Float(x)) => format!("{x}"),
        Some(ParamValue::Int(i)) => format!("{i}"),
        Some(ParamValue::Bool(b)) => format!("{b}"),
        Some(ParamValue::Floats(v)) => format!("{v:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_params_names_each_difference_and_skips_free_keys() {
        let old = vec![
            ("time.end".to_string(), ParamValue::Float(1.0)),
            ("output.checkpoint_every_steps".into(), ParamValue::Int(10)),
            ("sph.kernel".into(), ParamValue::Str("wendland_c4".into())),
        ];
        let new = vec![
            ("time.end".to_string(), ParamValue::Float(2.0)),
            ("output.checkpoint_every_steps".into(), ParamValue::Int(5)),
            ("sph.kernel".into(), ParamValue::Str("wendland_c4".into())),
            ("time.max_dt".into(), ParamValue::Float(0.1)),
        ];
        let c = changed_params(&old, &new);
        assert_eq!(c, vec!["  time.end: 1 → 2", "  time.max_dt: (unset) → 0.1"]);
        assert!(changed_params(&old, &old).is_empty());
    }
}
