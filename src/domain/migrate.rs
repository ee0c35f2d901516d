//! Migration: every particle goes to the rank that owns its key, carrying
//! all its fields bit for bit (an all-to-all of full records).

use super::KeySplit;
use crate::comm::Comm;
use crate::particles::Particles;

/// What a migration moved.
#[derive(Debug, Clone, Copy, Default)]
pub struct Migration {
    /// Particles this rank sent away.
    pub sent: u64,
    /// Particles this rank received.
    pub received: u64,
}

/// Sends each particle whose key (`keys[i]`, aligned with `parts`) another
/// rank owns to that rank. Returns this rank's particles afterwards, the
/// ones it kept first (in their order) and then those received, by source
/// rank, and the keys of the kept ones (the first of them, in order; the
/// received ones' keys the caller computes); the caller restores key
/// order.
pub fn migrate(
    comm: &Comm,
    parts: Particles,
    keys: &[u64],
    split: &KeySplit,
) -> (Particles, Vec<u64>, Migration) {
    let me = comm.rank();
    let mut send = vec![Vec::new(); comm.size()];
    let mut keep = Vec::with_capacity(parts.len());
    for (i, &k) in keys.iter().enumerate() {
        let to = split.owner(k);
        if to == me {
            keep.push(i);
        } else {
            parts.pack_record(i, &mut send[to]);
        }
    }
    let sent = (parts.len() - keep.len()) as u64;
    if comm.size() == 1 {
        return (parts, keys.to_vec(), Migration::default());
    }
    let kept_keys = keep.iter().map(|&i| keys[i]).collect();
    let mut out = parts.select(&keep);
    drop(parts);
    let received = comm.all_to_all_u64(&send);
    let mut n_in = 0;
    for words in &received {
        out.push_records(words);
        n_in += words.len() / out.record_words();
    }
    (
        out,
        kept_keys,
        Migration {
            sent,
            received: n_in as u64,
        },
    )
}
