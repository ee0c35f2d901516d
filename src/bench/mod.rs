//! `consph bench LOOP`: timings of the hot loops, as rates per core.
//! Benchmarks, not tests: compare the printed ratios within one run.

mod density;
mod force;
mod gravity;

use crate::Result;
use clap::{Args, ValueEnum};

/// Which loop to time.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BenchLoop {
    /// The h solve with density, and the partition-of-unity pass.
    Density,
    /// The hydrodynamic force loop.
    Force,
    /// The gravity tree against direct summation (accuracy and time).
    Gravity,
}

/// Options of `consph bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The loop.
    #[arg(value_enum)]
    pub which: BenchLoop,
    /// Particles (default 64³).
    #[arg(long, default_value_t = 262_144)]
    pub n_particles: u64,
    /// Neighbour numbers, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "64,256,1024")]
    pub neighbours: Vec<f64>,
    /// Particle distribution: random, halton or lattice.
    #[arg(long, default_value = "random")]
    pub distribution: String,
    /// Particles per group sharing one neighbour query.
    #[arg(long, default_value_t = 24)]
    pub group_size: usize,
    /// Open boundaries instead of a periodic box.
    #[arg(long)]
    pub open: bool,
}

/// Runs a benchmark and prints its table.
pub fn run(args: &BenchArgs, threads: usize) -> Result<()> {
    match args.which {
        BenchLoop::Density => density::run(args, threads),
        BenchLoop::Force => force::run(args, threads),
        BenchLoop::Gravity => gravity::run(args, threads),
    }
}
