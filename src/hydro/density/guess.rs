//! A first smoothing length for particles that have none, from the mass in
//! their Morton cell: a few passes over the sorted keys, no neighbour
//! search.
//!
//! Each particle takes the finest cell of the implied octree that still
//! holds at least n/2 particles; the cell's mass over its volume estimates
//! the density, and (4π/3) H³ ρ = n m gives H. In clustered sets this starts
//! every particle near its own H instead of the box average's, which in a
//! dense core would make the first iteration scan far too many candidates.
//! The guess depends only on the global key set, not on threads, groups or
//! ranks.

use crate::domain::KEY_BITS;
use crate::neighbours::SimBox;
use std::f64::consts::PI;

/// First H per particle (in key order), capped at `h_max`.
pub fn first_guess(keys: &[u64], mass: &[f64], sim_box: &SimBox, n: f64, h_max: f64) -> Vec<f64> {
    let target = (0.5 * n).ceil().max(1.0) as usize;
    let mut guess = vec![h_max; keys.len()];
    // Coarse to fine: a finer cell that is still full enough overwrites.
    for level in 0..=KEY_BITS {
        let shift = 3 * (KEY_BITS - level);
        let cell_volume = sim_box.volume() / 8f64.powi(level as i32);
        let mut any = false;
        let mut start = 0;
        while start < keys.len() {
            let cell = keys[start] >> shift;
            let mut end = start + 1;
            while end < keys.len() && keys[end] >> shift == cell {
                end += 1;
            }
            if end - start >= target {
                any = true;
                let rho = mass[start..end].iter().sum::<f64>() / cell_volume;
                for i in start..end {
                    guess[i] = (3.0 * n * mass[i] / (4.0 * PI * rho)).cbrt().min(h_max);
                }
            }
            start = end;
        }
        if !any {
            break;
        }
    }
    guess
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_box_gets_the_uniform_h() {
        let b = SimBox {
            lo: [0.0; 3],
            size: [1.0; 3],
            periodic: true,
        };
        // 4096 particles, one per level-4 cell: keys k << (3 · 17). With
        // n = 16 the finest cells holding n/2 = 8 are those of level 3.
        let keys: Vec<u64> = (0..4096u64).map(|k| k << (3 * 17)).collect();
        let mass = vec![1.0 / 4096.0; 4096];
        let g = first_guess(&keys, &mass, &b, 16.0, 0.5);
        let want = (3.0 * 16.0 / (4.0 * PI * 4096.0)).cbrt();
        assert!(g.iter().all(|&h| (h / want - 1.0).abs() < 1e-12));
    }
}
