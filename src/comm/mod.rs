//! The thin layer over rsmpi (MPICH) that every global quantity goes through.
//!
//! The binary always initialises MPI: run as a plain process it is an MPI
//! singleton of one rank, under `mpirun -n P` it is one of P ranks. Physics
//! code never calls rsmpi directly; it asks this module for reductions, so
//! that adding ranks does not touch the physics.

use crate::{Error, Result};
use mpi::collective::SystemOperation;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;

/// `$comm.world.$blocking(args)`; on an oversubscribed node its
/// non-blocking form `$immediate`, waited for by [`wait_yielding`]. The
/// two are the same collective (the integer, min and max reductions and the
/// exchanges give the same bits either way; an f64 sum, which only the
/// diagnostics take, may differ in its last bits on such a node).
macro_rules! collective {
    ($comm:expr, $blocking:ident / $immediate:ident ($($arg:expr),* $(,)?)) => {
        if $comm.oversubscribed {
            mpi::request::scope(|scope| {
                $crate::comm::wait_yielding($comm.world.$immediate(scope, $($arg),*))
            })
        } else {
            $comm.world.$blocking($($arg),*)
        }
    };
}

mod exact;
mod exchange;

/// The MPI world of this run.
pub struct Comm {
    world: SimpleCommunicator,
    /// Bytes this rank has sent point to point (all-to-all exchanges), for
    /// the per-step traffic figure.
    bytes_sent: std::cell::Cell<u64>,
    /// Ranks on this node (shared-memory split), found once at start.
    on_node: usize,
    /// More ranks on this node than it has cores: each collective then
    /// waits by testing and yielding its core ([`wait_yielding`]).
    oversubscribed: bool,
    // Dropped last: finalises MPI.
    _universe: mpi::environment::Universe,
}

impl Comm {
    /// Initialises MPI. Panics only if MPI was already initialised, which
    /// would be a programming error (there is one `Comm` per process).
    pub fn init() -> Comm {
        let universe = mpi::initialize().expect("MPI initialised twice");
        let world = universe.world();
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let on_node = world.split_shared(world.rank()).size() as usize;
        Comm {
            world,
            bytes_sent: std::cell::Cell::new(0),
            on_node,
            oversubscribed: on_node > cores,
            _universe: universe,
        }
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    /// Number of ranks.
    pub fn size(&self) -> usize {
        self.world.size() as usize
    }

    /// True on rank 0, which writes diagnostics and talks to the terminal.
    pub fn is_root(&self) -> bool {
        self.rank() == 0
    }

    /// Number of ranks on this node (shared-memory split), for choosing the
    /// threads per rank.
    pub fn ranks_on_node(&self) -> usize {
        self.on_node
    }

    /// Global sums of a slice of f64, element by element.
    pub fn sum_f64s(&self, local: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; local.len()];
        collective!(
            self,
            all_reduce_into
                / immediate_all_reduce_into(local, &mut out[..], SystemOperation::sum())
        );
        out
    }

    /// Global sum.
    pub fn sum_f64(&self, x: f64) -> f64 {
        self.sum_f64s(&[x])[0]
    }

    /// Element-wise global sums of integers (exact, so independent of the
    /// reduction order).
    pub fn sum_u64s(&self, local: &[u64]) -> Vec<u64> {
        let mut out = vec![0u64; local.len()];
        collective!(
            self,
            all_reduce_into
                / immediate_all_reduce_into(local, &mut out[..], SystemOperation::sum())
        );
        out
    }

    /// Global sum of integers.
    pub fn sum_u64(&self, x: u64) -> u64 {
        let mut out = 0u64;
        collective!(
            self,
            all_reduce_into / immediate_all_reduce_into(&x, &mut out, SystemOperation::sum())
        );
        out
    }

    /// Global minimum.
    pub fn min_f64(&self, x: f64) -> f64 {
        let mut out = 0.0;
        collective!(
            self,
            all_reduce_into / immediate_all_reduce_into(&x, &mut out, SystemOperation::min())
        );
        out
    }

    /// Global maximum.
    pub fn max_f64(&self, x: f64) -> f64 {
        let mut out = 0.0;
        collective!(
            self,
            all_reduce_into / immediate_all_reduce_into(&x, &mut out, SystemOperation::max())
        );
        out
    }

    /// Global minimum of integers.
    pub fn min_u64(&self, x: u64) -> u64 {
        let mut out = 0;
        collective!(
            self,
            all_reduce_into / immediate_all_reduce_into(&x, &mut out, SystemOperation::min())
        );
        out
    }

    /// Global maximum of integers.
    pub fn max_u64(&self, x: u64) -> u64 {
        let mut out = 0;
        collective!(
            self,
            all_reduce_into / immediate_all_reduce_into(&x, &mut out, SystemOperation::max())
        );
        out
    }

    /// Runs `f` on rank 0 alone (file work that one process does for all)
    /// and makes every rank agree on its result ([`all_ok`](Self::all_ok)).
    pub fn root_ok<E: Into<Error>>(
        &self,
        f: impl FnOnce() -> std::result::Result<(), E>,
    ) -> Result<()> {
        let local = if self.is_root() { f() } else { Ok(()) };
        self.all_ok(local)
    }

    /// Makes every rank agree on failure: if any rank holds an error, every
    /// rank returns the error of the lowest failing rank (its message is
    /// broadcast), so no rank goes on to wait for one that stopped.
    pub fn all_ok<E: Into<Error>>(&self, local: std::result::Result<(), E>) -> Result<()> {
        self.agree(local.map_err(Into::into))
    }

    /// [`all_ok`](Self::all_ok) for a result with a value: the lowest
    /// failing rank keeps its own error; every other rank gets it as
    /// [`Error::OnRank`]; with no failure each rank keeps its value.
    pub fn agree<T>(&self, local: Result<T>) -> Result<T> {
        let size = self.size() as u64;
        let mine = if local.is_err() {
            self.rank() as u64
        } else {
            size
        };
        let first = self.min_u64(mine);
        if first == size {
            return local;
        }
        let own = self.rank() as u64 == first;
        let mut bytes = match (&local, own) {
            (Err(e), true) => e.to_string().into_bytes(),
            _ => Vec::new(),
        };
        let root = self.world.process_at_rank(first as i32);
        let mut len = bytes.len() as u64;
        root.broadcast_into(&mut len);
        bytes.resize(len as usize, 0);
        root.broadcast_into(&mut bytes[..]);
        match own {
            true => local,
            false => Err(Error::OnRank {
                rank: first,
                msg: String::from_utf8_lossy(&bytes).into_owned(),
            }),
        }
    }

    /// Concatenation, in rank order, of every rank's slice (all-gather with
    /// counts), on every rank.
    pub fn all_gather_f64(&self, local: &[f64]) -> Vec<f64> {
        if self.size() == 1 {
            return local.to_vec();
        }
        let counts = self.all_counts(local.len());
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let displs = displacements(&counts);
        let mut out = vec![0.0; total];
        {
            let mut part = mpi::datatype::PartitionMut::new(&mut out[..], &counts[..], &displs[..]);
            collective!(
                self,
                all_gather_varcount_into / immediate_all_gather_varcount_into(local, &mut part)
            );
        }
        out
    }

    fn all_counts(&self, n: usize) -> Vec<i32> {
        let mut counts = vec![0i32; self.size()];
        let n = n as i32;
        collective!(
            self,
            all_gather_into / immediate_all_gather_into(&n, &mut counts[..])
        );
        counts
    }

    /// Blocks until every rank arrives.
    pub fn barrier(&self) {
        match self.oversubscribed {
            true => wait_yielding(self.world.immediate_barrier()),
            false => self.world.barrier(),
        }
    }
}

/// Waits for `request` by testing it and yielding the core between tests.
/// MPICH's blocking calls wait by polling: on a node with more ranks than
/// cores a polling rank holds the core that the rank it waits for needs,
/// until the scheduler's time slice ends (a 2 000-particle Evrard run took
/// 14 s on 3 ranks of 2 cores against 0.4 s on 2).
fn wait_yielding<'a, D: ?Sized, S: mpi::request::Scope<'a>>(
    mut request: mpi::request::Request<'a, D, S>,
) {
    loop {
        match request.test() {
            Ok(_) => return,
            Err(pending) => {
                request = pending;
                std::thread::yield_now();
            }
        }
    }
}

fn displacements(counts: &[i32]) -> Vec<i32> {
    let mut d = Vec::with_capacity(counts.len());
    let mut acc = 0;
    for &c in counts {
        d.push(acc);
        acc += c;
    }
    d
}
