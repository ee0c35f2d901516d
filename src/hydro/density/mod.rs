//! Density by summation with the smoothing length solved per particle.
//!
//! ρ_a = Σ_b m_b W(r_ab, H_a), self term included, with H_a fixed by the
//! mass-weighted neighbour number (4π/3) H_a³ ρ_a = n m_a (Springel &
//! Hernquist 2002, eq. 6, written for the support radius H). See
//! [`solve_density`] for the iteration and [`density_sums`] for the pair
//! sums.

mod guess;
mod solve;
mod sums;
mod velocity;

pub use guess::{first_guess, first_guess_distributed};
pub use solve::{
    solve_density, solve_density_within, DensityError, DensityParams, DensityReport, SolveOutcome,
    Within,
};
pub use sums::{
    add_block, density_sums, lane_sum, select_within, DensitySums, PairScratch, BLOCK, LANES,
};
pub use velocity::{velocity_sums, VelocityGradients, VelocitySums};
