//! Reproducible global sums of f64 terms: each sum in the fixed point of
//! [`crate::sinks::exact_sum::FixedSum`] (quantum from the global largest
//! term), so the result has the same bits on any number of ranks and for
//! any split of the terms among them (Demmel & Nguyen 2015, IEEE Trans.
//! Comput. 64, 2060). A plain MPI sum of per-rank partial sums does not:
//! its rounding depends on the split.

use super::Comm;
use crate::sinks::exact_sum::{quantum_for, FixedSum};

impl Comm {
    /// The global sum of each list of this rank's terms, in two collective
    /// calls whatever the number of lists.
    pub fn exact_sums(&self, terms: &[Vec<f64>]) -> Vec<f64> {
        let local_max: Vec<f64> = terms
            .iter()
            .map(|t| t.iter().fold(0.0f64, |m, x| m.max(x.abs())))
            .collect();
        let every = self.all_gather_f64(&local_max);
        let k = terms.len();
        let quanta: Vec<f64> = (0..k)
            .map(|s| {
                quantum_for(
                    every
                        .iter()
                        .skip(s)
                        .step_by(k.max(1))
                        .fold(0.0f64, |a, &b| a.max(b)),
                )
            })
            .collect();
        let mut words = Vec::with_capacity(2 * k);
        for (t, &q) in terms.iter().zip(&quanta) {
            let mut f = FixedSum::new(q);
            t.iter().for_each(|&x| f.add(x));
            words.extend_from_slice(&f.to_words());
        }
        let gathered = self.all_gather_u64(&words);
        (0..k)
            .map(|s| {
                let mut total = FixedSum::new(quanta[s]);
                for rank in &gathered {
                    total.merge(&FixedSum::from_words(
                        quanta[s],
                        [rank[2 * s], rank[2 * s + 1]],
                    ));
                }
                total.value()
            })
            .collect()
    }
}
