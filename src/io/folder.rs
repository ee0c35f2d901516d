//! The output folder of a run: made, and checked for a file to be created
//! in it, before the run computes anything; removed again when the run
//! fails with nothing written into it, so that a refused run leaves no
//! folder behind.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// What [`prepare_output_folder`] made.
#[derive(Debug, Clone, Default)]
pub struct MadeFolder {
    /// The outermost folder it created (None: the folder existed).
    pub outermost: Option<PathBuf>,
}

/// Makes `dir` (with any missing parents) and checks that a file can be
/// created in it. As root, permissions are no obstacle, but a read-only
/// mount, a full disk or a path through a regular file are.
pub fn prepare_output_folder(dir: &Path) -> Result<MadeFolder> {
    let shown = dir.display();
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "output folder {shown} is a file, not a folder: give --out a folder (new or \
             existing)"
        )
        .into());
    }
    let outermost = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
        .last()
        .map(Path::to_path_buf);
    let made = MadeFolder { outermost };
    std::fs::create_dir_all(dir).map_err(|e| {
        made.remove_if_empty(dir);
        Error::io("create output folder", dir)(e)
    })?;
    let probe = dir.join(".consph-write-test");
    std::fs::write(&probe, b"")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| {
            let _ = std::fs::remove_file(&probe);
            made.remove_if_empty(dir);
            Error::io("write in output folder", dir)(e)
        })?;
    Ok(made)
}

impl MadeFolder {
    /// Removes the folders made for `dir` (its `checkpoint` folder, `dir`
    /// and the parents made with it) as far as they are empty.
    pub fn remove_if_empty(&self, dir: &Path) {
        let Some(outer) = &self.outermost else {
            return;
        };
        let _ = std::fs::remove_dir(dir.join("checkpoint"));
        for d in dir.ancestors() {
            if std::fs::remove_dir(d).is_err() || d == outer {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn made_folders_are_removed_when_empty_and_kept_otherwise() {
        let base = std::env::temp_dir().join(format!("consph_folder_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let dir = base.join("a/b/out");
        let made = prepare_output_folder(&dir).unwrap();
        assert_eq!(made.outermost.as_deref(), Some(base.join("a").as_path()));
        made.remove_if_empty(&dir);
        assert!(!base.join("a").exists() && base.exists());
        let made = prepare_output_folder(&dir).unwrap();
        std::fs::write(dir.join("x"), "x").unwrap();
        made.remove_if_empty(&dir);
        assert!(dir.join("x").exists());
        // An existing folder is never removed.
        std::fs::remove_file(dir.join("x")).unwrap();
        let again = prepare_output_folder(&dir).unwrap();
        again.remove_if_empty(&dir);
        assert!(dir.exists());
        let file = base.join("file");
        std::fs::write(&file, "x").unwrap();
        let err = prepare_output_folder(&file.join("out")).unwrap_err();
        assert!(
            err.to_string().starts_with("cannot create output folder"),
            "{err}"
        );
        let err = prepare_output_folder(&file).unwrap_err();
        assert!(err.to_string().contains("is a file"), "{err}");
        std::fs::remove_dir_all(&base).unwrap();
    }
}
