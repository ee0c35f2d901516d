//! One HDF5 file written from every rank with serial HDF5: rank 0 creates
//! it under its temporary name, each rank in turn writes its rows after
//! those of the ranks before it, and rank 0 moves the finished file into
//! place. Snapshots and checkpoints are written this way.

use super::{atomic_path, commit_atomic, discard_atomic};
use crate::comm::Comm;
use crate::Result;
use std::path::Path;

/// How a file is laid out and filled.
pub struct Turns<'a> {
    /// What the file is, for messages ("snapshot", "checkpoint").
    pub what: &'a str,
    /// The fault-injection site of a rank's write (`crate::fault`).
    pub fault_site: &'a str,
}

impl Turns<'_> {
    /// Writes `path` from every rank: `create(tmp, total_rows)` on rank 0,
    /// then `rows(tmp, offset)` on each rank in turn, `n_local` rows each.
    /// Every rank returns the same result; a failed write on any rank
    /// stops all of them and leaves no file (an older file at `path`
    /// stays as it was).
    pub fn write(
        &self,
        comm: &Comm,
        path: &Path,
        n_local: usize,
        create: impl FnOnce(&Path, u64) -> hdf5::Result<()>,
        rows: impl FnOnce(&Path, usize) -> hdf5::Result<()>,
    ) -> Result<()> {
        let counts: Vec<u64> = comm
            .all_gather_u64(&[n_local as u64])
            .iter()
            .map(|c| c[0])
            .collect();
        let total: u64 = counts.iter().sum();
        let offset: u64 = counts[..comm.rank()].iter().sum();
        let tmp = atomic_path(path);
        let shown = path.display();
        let (mut create, mut rows) = (Some(create), Some(rows));
        let mut status = Ok(());
        for turn in 0..comm.size() {
            let mine = if turn == comm.rank() {
                let made = match (turn, create.take()) {
                    (0, Some(c)) => c(&tmp, total),
                    _ => Ok(()),
                };
                let written =
                    made.and_then(|()| rows.take().expect("one turn")(&tmp, offset as usize));
                match written {
                    Err(e) => Err(format!(
                        "cannot write {} {shown}: {}",
                        self.what,
                        super::h5::message(&e)
                    )),
                    Ok(()) if crate::fault::injected(self.fault_site, turn) => Err(format!(
                        "cannot write {} {shown}: injected fault (CONSPH_FAULT)",
                        self.what
                    )),
                    Ok(()) => Ok(()),
                }
            } else {
                Ok(())
            };
            status = comm.all_ok(mine);
            if status.is_err() {
                break;
            }
        }
        if comm.is_root() {
            match &status {
                Ok(()) => status = commit_atomic(path),
                Err(_) => discard_atomic(path),
            }
        }
        comm.all_ok(status)
    }
}
