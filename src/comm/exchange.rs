//! Variable-count exchanges of 64-bit words: the all-to-all that carries
//! migrating particles, halos and ghost refreshes, and the all-gather of
//! small per-rank tables. Particles travel as records of u64 words
//! (`f64::to_bits`), so one MPI datatype serves every field.

use super::{displacements, Comm};
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;

impl Comm {
    /// Sends `send[r]` to rank `r` (the entry for this rank is copied
    /// locally) and returns what every rank sent here, indexed by source.
    pub fn all_to_all_u64(&self, send: &[Vec<u64>]) -> Vec<Vec<u64>> {
        let size = self.size();
        assert_eq!(send.len(), size, "one send buffer per rank");
        if size == 1 {
            return vec![send[0].clone()];
        }
        let send_counts: Vec<i32> = send.iter().map(|v| count_i32(v.len())).collect();
        let mut recv_counts = vec![0i32; size];
        collective!(
            self,
            all_to_all_into / immediate_all_to_all_into(&send_counts[..], &mut recv_counts[..])
        );
        let me = self.rank();
        let sent: usize = send
            .iter()
            .enumerate()
            .filter(|(r, _)| *r != me)
            .map(|(_, v)| v.len())
            .sum();
        self.bytes_sent.set(self.bytes_sent.get() + 8 * sent as u64);
        let flat: Vec<u64> = send.iter().flatten().copied().collect();
        let send_displs = displacements(&send_counts);
        let recv_displs = displacements(&recv_counts);
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u64; total];
        {
            let sp = Partition::new(&flat[..], &send_counts[..], &send_displs[..]);
            let mut rp = PartitionMut::new(&mut recv[..], &recv_counts[..], &recv_displs[..]);
            collective!(
                self,
                all_to_all_varcount_into / immediate_all_to_all_varcount_into(&sp, &mut rp)
            );
        }
        split_by(&recv, &recv_counts)
    }

    /// Every rank's `local`, indexed by rank.
    pub fn all_gather_u64(&self, local: &[u64]) -> Vec<Vec<u64>> {
        if self.size() == 1 {
            return vec![local.to_vec()];
        }
        let counts = self.all_counts(local.len());
        let displs = displacements(&counts);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut out = vec![0u64; total];
        {
            let mut part = PartitionMut::new(&mut out[..], &counts[..], &displs[..]);
            collective!(
                self,
                all_gather_varcount_into / immediate_all_gather_varcount_into(local, &mut part)
            );
        }
        let sent = local.len() * (self.size() - 1);
        self.bytes_sent.set(self.bytes_sent.get() + 8 * sent as u64);
        split_by(&out, &counts)
    }

    /// Bytes this rank has sent to other ranks since the start.
    pub fn bytes_sent(&self) -> u64 {
        self.bytes_sent.get()
    }
}

fn count_i32(n: usize) -> i32 {
    i32::try_from(n).expect("an exchange of more than 2^31 words per rank pair")
}

fn split_by(flat: &[u64], counts: &[i32]) -> Vec<Vec<u64>> {
    let mut out = Vec::with_capacity(counts.len());
    let mut at = 0;
    for &c in counts {
        out.push(flat[at..at + c as usize].to_vec());
        at += c as usize;
    }
    out
}
