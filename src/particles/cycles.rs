//! A permutation as its cycles, applied to the store's fields in place.
//!
//! A sort of particles that barely moved since the last one (most sorts
//! of a run: the order changes where particles crossed a key boundary)
//! is close to the identity. Applied as cycles, a field is touched only
//! at the entries that move, and no copy of it is allocated: a fresh
//! `Vec` per field costs a page fault per 4 KiB on first touch, which
//! made the reorder the largest part of the domain stage.

/// The cycles of length two or more of a permutation, back to back.
#[derive(Debug, Default)]
pub struct Cycles {
    /// Each cycle's indices s, order[s], order[order[s]], ...
    idx: Vec<usize>,
    /// Where each cycle ends in `idx`.
    ends: Vec<usize>,
}

impl Cycles {
    /// The cycles of `order`, a permutation of `0..order.len()` (new
    /// entry k is old entry `order[k]`); fixed points are left out.
    ///
    /// # Panics
    /// If `order` is not a permutation.
    pub fn of(order: &[usize]) -> Cycles {
        let n = order.len();
        let mut seen = vec![false; n];
        let mut c = Cycles::default();
        for s in 0..n {
            if seen[s] || order[s] == s {
                continue;
            }
            let mut j = s;
            loop {
                assert!(!seen[j], "not a permutation: {j} reached twice");
                seen[j] = true;
                c.idx.push(j);
                j = order[j];
                if j == s {
                    break;
                }
            }
            c.ends.push(c.idx.len());
        }
        c
    }

    /// `v[k] = old v[order[k]]` for every k, in place: along each cycle
    /// s → order[s] → ..., each entry takes the next one's value before
    /// that one is overwritten, and the last takes the first's.
    pub fn apply<T: Copy>(&self, v: &mut [T]) {
        let mut start = 0;
        for &end in &self.ends {
            let cycle = &self.idx[start..end];
            let first = v[cycle[0]];
            for w in cycle.windows(2) {
                v[w[0]] = v[w[1]];
            }
            v[cycle[cycle.len() - 1]] = first;
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every permutation of five entries, and a few longer ones, against
    /// the gather `new[k] = old[order[k]]`.
    #[test]
    fn cycles_apply_the_permutation() {
        fn check(order: &[usize]) {
            let old: Vec<u64> = (0..order.len() as u64).map(|k| 100 + 7 * k).collect();
            let want: Vec<u64> = order.iter().map(|&i| old[i]).collect();
            let mut v = old.clone();
            let c = Cycles::of(order);
            c.apply(&mut v);
            assert_eq!(v, want, "order {order:?}");
            // Fixed points are left out: the identity has no cycle.
            let moved = order.iter().enumerate().filter(|(k, &i)| *k != i).count();
            assert_eq!(c.idx.len(), moved, "order {order:?}");
        }
        fn all(prefix: &mut Vec<usize>, n: usize) {
            if prefix.len() == n {
                return check(prefix);
            }
            for i in 0..n {
                if !prefix.contains(&i) {
                    prefix.push(i);
                    all(prefix, n);
                    prefix.pop();
                }
            }
        }
        for n in 0..=5 {
            all(&mut Vec::new(), n);
        }
        let n = 1000;
        check(&(0..n).rev().collect::<Vec<_>>());
        check(&(0..n).map(|k| (k * 379) % n).collect::<Vec<_>>());
        check(&(0..n).map(|k| k ^ 1).collect::<Vec<_>>());
    }

    #[test]
    #[should_panic(expected = "not a permutation")]
    fn a_repeated_index_is_refused() {
        Cycles::of(&[1, 2, 1]);
    }
}
