//! consph's one error type: every fallible function returns [`Result`].
//!
//! An error says, in one line, where the fault lies — the file and line,
//! the scene key, or the particles by ID — and what would be accepted;
//! `main` prints it after `error: ` and exits non-zero. Where the place
//! is known it is carried as data (a variant's fields), so that a caller
//! can add to it ([`Error::in_file`]) or test it without parsing text.
//! Ranks agree on an error through [`crate::comm::Comm::all_ok`], which
//! sends its message ([`Error::OnRank`] on the other ranks).

use std::path::{Path, PathBuf};

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input read from a file: `path:line:column: message` (the line
    /// and column where they are known; the message names the key).
    #[error("{}", located(path, *line, *column, msg))]
    File {
        /// The file.
        path: PathBuf,
        /// 1-based line, where known.
        line: Option<usize>,
        /// 1-based column, where known.
        column: Option<usize>,
        /// What is wrong and what would be accepted.
        msg: String,
    },
    /// A scene key with a value it does not accept: `key = value: why`.
    #[error("{key}{}: {msg}", value.as_ref().map_or(String::new(), |v| format!(" = {v}")))]
    Key {
        /// The dotted key, e.g. `sph.neighbours.n`.
        key: String,
        /// The value given, as written, where it helps.
        value: Option<String>,
        /// Why it is refused and what would be accepted.
        msg: String,
    },
    /// Particles at fault: `N particle(s) with <what> (IDs …)`.
    #[error("{} particle{} with {what} (IDs {})", ids.len(), if ids.len() == 1 { "" } else { "s" }, listed(ids))]
    Particles {
        /// Their IDs (all of them; the message lists the first few).
        ids: Vec<u64>,
        /// What is wrong with them.
        what: String,
    },
    /// One particle at fault (the h solve's failures): `particle ID: why`.
    #[error("particle {id}: {msg}")]
    Particle {
        /// Its ID.
        id: u64,
        /// What went wrong and what to change.
        msg: String,
    },
    /// An error another rank met, as that rank said it.
    #[error("rank {rank}: {msg}")]
    OnRank {
        /// The lowest rank that failed.
        rank: u64,
        /// Its message.
        msg: String,
    },
    /// A file that cannot be read, written or made:
    /// `cannot <action> <path>: <why>`.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was tried, e.g. `create`, `read scene file`.
        action: String,
        /// The file or folder.
        path: PathBuf,
        /// Why it failed.
        source: std::io::Error,
    },
    /// Anything else, said in one line.
    #[error("{0}")]
    Msg(String),
}

/// consph's result: [`Error`] unless said otherwise.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error of file `path` (no line known).
    pub fn file(path: &Path, msg: impl Into<String>) -> Self {
        Error::File {
            path: path.to_path_buf(),
            line: None,
            column: None,
            msg: msg.into(),
        }
    }

    /// An error of file `path` at `line` and `column`.
    pub fn at(path: &Path, line: usize, column: usize, msg: impl Into<String>) -> Self {
        Error::File {
            path: path.to_path_buf(),
            line: Some(line),
            column: Some(column),
            msg: msg.into(),
        }
    }

    /// A refused value of scene key `key`.
    pub fn key(key: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Key {
            key: key.into(),
            value: None,
            msg: msg.into(),
        }
    }

    /// A refused value `value` of scene key `key`: `key = value: msg`.
    pub fn key_value(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        msg: impl Into<String>,
    ) -> Self {
        Error::Key {
            key: key.into(),
            value: Some(value.to_string()),
            msg: msg.into(),
        }
    }

    /// Makes an I/O error of `path` (for `map_err`): `cannot <action>
    /// <path>: <why>`.
    pub fn io(action: &str, path: &Path) -> impl FnOnce(std::io::Error) -> Self {
        let (action, path) = (action.to_string(), path.to_path_buf());
        move |source| Error::Io {
            action,
            path,
            source,
        }
    }

    /// This error, said of file `path` when it names no file yet.
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            Error::Msg(msg) => Error::file(path, msg),
            Error::Key { .. } => Error::file(path, self.to_string()),
            e => e,
        }
    }
}

impl From<String> for Error {
    fn from(msg: String) -> Self {
        Error::Msg(msg)
    }
}

impl From<&str> for Error {
    fn from(msg: &str) -> Self {
        Error::Msg(msg.to_string())
    }
}

impl From<hdf5::Error> for Error {
    fn from(e: hdf5::Error) -> Self {
        Error::Msg(e.to_string())
    }
}

/// Lists at most this many IDs in an error message.
pub const MAX_LISTED: usize = 8;

/// At most [`MAX_LISTED`] IDs, then "…".
pub fn listed(ids: &[u64]) -> String {
    let mut s: Vec<String> = ids.iter().take(MAX_LISTED).map(|i| i.to_string()).collect();
    if ids.len() > MAX_LISTED {
        s.push("…".into());
    }
    s.join(", ")
}

/// `path:line:column: msg`, the parts that are known.
fn located(path: &Path, line: Option<usize>, column: Option<usize>, msg: &str) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("{}:{l}:{c}: {msg}", path.display()),
        (Some(l), None) => format!("{}:{l}: {msg}", path.display()),
        _ => format!("{}: {msg}", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_are_said_as_today() {
        let p = Path::new("scene.toml");
        assert_eq!(
            Error::at(p, 3, 7, "sph.kernel: unknown").to_string(),
            "scene.toml:3:7: sph.kernel: unknown"
        );
        assert_eq!(Error::file(p, "empty").to_string(), "scene.toml: empty");
        let k = Error::Key {
            key: "sph.neighbours.n".into(),
            value: Some("0".into()),
            msg: "must be > 0".into(),
        };
        assert_eq!(k.to_string(), "sph.neighbours.n = 0: must be > 0");
        let one = Error::Particles {
            ids: vec![7],
            what: "non-finite masses".into(),
        };
        assert_eq!(one.to_string(), "1 particle with non-finite masses (IDs 7)");
        let io = Error::io("create", p)(std::io::Error::other("full"));
        assert_eq!(io.to_string(), "cannot create scene.toml: full");
        assert_eq!(
            Error::key_value("a.b", 1.5, "too big").to_string(),
            "a.b = 1.5: too big"
        );
        assert_eq!(
            Error::from("plain").in_file(p).to_string(),
            "scene.toml: plain"
        );
    }
}
