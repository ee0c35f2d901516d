//! Columns of records: the force loop's pack of its pairs' neighbour
//! fields, `out[f][m] = rec[slot[m]].0[f]`.
//!
//! A field-by-field copy costs a load and a store per field and pair (the
//! pack was a third of the force loop's time, `docs/hydrodynamics.md`).
//! With a candidate's fields side by side in one 96-byte [`Record`], the
//! AVX2 form loads four pairs' records as three 4-wide quads each and
//! turns every block of 4 × 4 into four columns with eight shuffles (the
//! usual unpack and lane swap), then stores each column once: three loads,
//! six shuffles and three stores per pair for eleven fields. A copy
//! computes nothing: every form gives the sources' bits.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The fields that [`columns`] spreads: one candidate's, in three quads
/// of four (the last entry is padding). Aligned to the AVX2 loads.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Record(pub [f64; 12]);

/// Fields of a [`Record`] that [`columns`] writes (the twelfth is
/// padding).
pub const RECORD_FIELDS: usize = 11;

/// `out[f][m] = rec[slot[m]].0[f]` for every field f < 11 and every
/// m < `slot.len()`, each `out[f]` grown to hold them ([`super::prefix`]: its
/// first `slot.len()` entries are written). Panics
/// when a slot is outside `rec`.
#[inline(always)]
pub fn columns(rec: &[Record], slot: &[u32], out: [&mut Vec<f64>; RECORD_FIELDS]) {
    let k = slot.len();
    let out = out.map(|d| super::prefix(d, k));
    // One test for every slot (a max that vectorises), not one per load.
    let top = slot.iter().copied().fold(0, u32::max) as usize;
    assert!(
        k == 0 || top < rec.len(),
        "slot {top} outside {} records",
        rec.len()
    );
    #[cfg(target_arch = "x86_64")]
    if super::use_avx2() {
        // SAFETY: the CPU has AVX2 (`use_avx2`), and every slot is a
        // record (just checked).
        return unsafe { columns_avx2(rec, slot, out) };
    }
    columns_tail(rec, slot, out, 0);
}

/// The copy from slot `from` on, one field at a time.
#[inline(always)]
fn columns_tail(rec: &[Record], slot: &[u32], out: [&mut [f64]; RECORD_FIELDS], from: usize) {
    for (f, o) in out.into_iter().enumerate() {
        for m in from..slot.len() {
            o[m] = rec[slot[m] as usize].0[f];
        }
    }
}

/// The AVX2 form of [`columns`], the outputs cut to the slots' number.
///
/// # Safety
/// The CPU has AVX2, and every slot indexes `rec`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn columns_avx2(rec: &[Record], slot: &[u32], out: [&mut [f64]; RECORD_FIELDS]) {
    let k = slot.len();
    let blocks = k / 4 * 4;
    let base = rec.as_ptr() as *const f64;
    let mut m = 0;
    while m < blocks {
        // SAFETY: m + 4 ≤ k, the length of every output, and the four
        // slots index `rec` (the caller's check), whose records are 12
        // f64 each.
        unsafe {
            let r0 = base.add(*slot.get_unchecked(m) as usize * 12);
            let r1 = base.add(*slot.get_unchecked(m + 1) as usize * 12);
            let r2 = base.add(*slot.get_unchecked(m + 2) as usize * 12);
            let r3 = base.add(*slot.get_unchecked(m + 3) as usize * 12);
            for q in 0..3 {
                let f = 4 * q;
                let [c0, c1, c2, c3] = transpose(
                    _mm256_loadu_pd(r0.add(f)),
                    _mm256_loadu_pd(r1.add(f)),
                    _mm256_loadu_pd(r2.add(f)),
                    _mm256_loadu_pd(r3.add(f)),
                );
                _mm256_storeu_pd(out[f].as_mut_ptr().add(m), c0);
                _mm256_storeu_pd(out[f + 1].as_mut_ptr().add(m), c1);
                _mm256_storeu_pd(out[f + 2].as_mut_ptr().add(m), c2);
                // The third quad's fourth column is the padding.
                if q < 2 {
                    _mm256_storeu_pd(out[f + 3].as_mut_ptr().add(m), c3);
                }
            }
        }
        m += 4;
    }
    columns_tail(rec, slot, out, blocks);
}

/// The columns of four rows of four: [c0, c1, c2, c3] with c_j[i] =
/// r_i[j].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn transpose(r0: __m256d, r1: __m256d, r2: __m256d, r3: __m256d) -> [__m256d; 4] {
    let t0 = _mm256_unpacklo_pd(r0, r1); // r0.0 r1.0 r0.2 r1.2
    let t1 = _mm256_unpackhi_pd(r0, r1); // r0.1 r1.1 r0.3 r1.3
    let t2 = _mm256_unpacklo_pd(r2, r3);
    let t3 = _mm256_unpackhi_pd(r2, r3);
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
        _mm256_permute2f128_pd::<0x31>(t1, t3),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns a plain copy gives.
    fn copied(rec: &[Record], slot: &[u32]) -> Vec<Vec<f64>> {
        (0..RECORD_FIELDS)
            .map(|f| slot.iter().map(|&j| rec[j as usize].0[f]).collect())
            .collect()
    }

    #[test]
    fn columns_are_the_records_fields_in_slot_order_at_every_level() {
        let rec: Vec<Record> = (0..37)
            .map(|j| Record(std::array::from_fn(|f| (100 * j + f) as f64 + 0.25)))
            .collect();
        // Every length through a few blocks and a tail, repeated slots,
        // the last record.
        for k in 0..19 {
            let slot: Vec<u32> = (0..k).map(|m| (m * 11 % 37) as u32).collect();
            let mut out: [Vec<f64>; RECORD_FIELDS] = Default::default();
            let [a, b, c, d, e, f, g, h, i, j, l] = &mut out;
            columns(&rec, &slot, [a, b, c, d, e, f, g, h, i, j, l]);
            assert_eq!(out.to_vec(), copied(&rec, &slot), "k = {k}");
            // The scalar form, which the baseline build runs.
            let mut out: [Vec<f64>; RECORD_FIELDS] = Default::default();
            let cut = out.each_mut().map(|v| {
                v.resize(slot.len(), 0.0);
                &mut v[..]
            });
            columns_tail(&rec, &slot, cut, 0);
            assert_eq!(out.to_vec(), copied(&rec, &slot), "k = {k}, scalar");
        }
        // Buffers reused from a longer list, as the force loop's are
        // (they only grow): the first k entries are the new columns.
        let mut out: [Vec<f64>; RECORD_FIELDS] = std::array::from_fn(|_| vec![-1.0; 40]);
        for k in (0..19).rev() {
            let slot: Vec<u32> = (0..k).map(|m| (m * 7 % 37) as u32).collect();
            let [a, b, c, d, e, f, g, h, i, j, l] = &mut out;
            columns(&rec, &slot, [a, b, c, d, e, f, g, h, i, j, l]);
            let got: Vec<Vec<f64>> = out.iter().map(|o| o[..k as usize].to_vec()).collect();
            assert_eq!(got, copied(&rec, &slot), "k = {k}, reused");
            assert!(out.iter().all(|o| o.len() == 40), "a buffer shrank");
        }
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn a_slot_outside_the_records_is_refused() {
        let rec = vec![Record::default(); 4];
        let mut out: [Vec<f64>; RECORD_FIELDS] = Default::default();
        let [a, b, c, d, e, f, g, h, i, j, l] = &mut out;
        columns(&rec, &[0, 4], [a, b, c, d, e, f, g, h, i, j, l]);
    }
}
