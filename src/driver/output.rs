//! The figures of a step that go into `diagnostics.csv`.

use crate::diagnostics::{Conserved, PouStats};

/// The work and traffic of a step, over all ranks.
#[derive(Debug, Clone, Copy, Default)]
pub struct Work {
    /// Kernel evaluations inside the support, all loops, all ranks.
    pub pair_interactions: u64,
    /// Gravity interactions (accepted tree nodes and particle pairs), all
    /// ranks.
    pub gravity_interactions: u64,
    /// The most loaded rank's kernel evaluations over the mean.
    pub imbalance: f64,
    /// Ghosts held, summed over ranks.
    pub ghosts: u64,
    /// Ghosts held by the rank that holds the most.
    pub ghosts_max: u64,
    /// Halo builds in the h solve (1 unless H outgrew the halo).
    pub halo_rounds: u64,
    /// Particles that changed rank.
    pub migrated: u64,
    /// Bytes sent between ranks (migration, halos, refreshes, tables).
    pub bytes_sent: u64,
    /// Bytes sent by the rank that sent the most.
    pub bytes_sent_max: u64,
    /// Tree nodes of the essential trees sent to other ranks, all ranks.
    pub exported_nodes: u64,
    /// Particles of the essential trees sent to other ranks, all ranks.
    pub exported_particles: u64,
    /// The domain stage sorted the particles by key (else they kept the
    /// last sort's places; the same on every rank).
    pub sorted: bool,
}

/// The columns of docs/design.md §5, then those of the decomposition
/// (`gravity_interactions`, `imbalance`, `ghosts`, `halo_rounds`, `migrated`, `bytes_sent`,
/// then the per-rank maxima `ghosts_max`, `bytes_sent_max` and the essential
/// trees' `exported_nodes`, `exported_particles`),
/// `min_separation` (the pairing diagnostic), `synchronised` (1 where
/// every particle's step ended, 0 elsewhere) and `sorted` (1 where the
/// domain stage sorted by key), before the timers. Where the
/// particles are not `synchronised`, `e_pot` and `e_tot` are NaN: the
/// inactive particles' potentials are of their last force computation, so
/// a sum over them mixes times (`docs/time_steps.md`).
pub fn diagnostics_row(
    step: u64,
    time: f64,
    dt: f64,
    c: &Conserved,
    p: &PouStats,
    w: &Work,
    synchronised: bool,
) -> Vec<(String, f64)> {
    let (e_pot, e_tot) = match synchronised {
        true => (c.e_pot, c.e_tot()),
        false => (f64::NAN, f64::NAN),
    };
    let cols: [(&str, f64); 40] = [
        ("step", step as f64),
        ("time", time),
        ("dt", dt),
        ("n_particles", c.n_particles as f64),
        ("e_kin", c.e_kin),
        ("e_int", c.e_int),
        ("e_pot", e_pot),
        ("e_tot", e_tot),
        ("px", c.p[0]),
        ("py", c.p[1]),
        ("pz", c.p[2]),
        ("lx", c.l[0]),
        ("ly", c.l[1]),
        ("lz", c.l[2]),
        ("rho_max", c.rho_max),
        ("m0_mean", p.m0_mean),
        ("m0_std", p.m0_std),
        ("m0_min", p.m0_min),
        ("m0_max", p.m0_max),
        ("m1_mean", p.m1_mean),
        ("m1_max", p.m1_max),
        ("grad_m0_mean", p.grad_m0_mean),
        ("grad_m0_max", p.grad_m0_max),
        ("neighbours_mean", c.neighbours_mean),
        ("neighbours_min", c.neighbours_min as f64),
        ("neighbours_max", c.neighbours_max as f64),
        ("pair_interactions", w.pair_interactions as f64),
        ("gravity_interactions", w.gravity_interactions as f64),
        ("imbalance", w.imbalance),
        ("ghosts", w.ghosts as f64),
        ("halo_rounds", w.halo_rounds as f64),
        ("migrated", w.migrated as f64),
        ("bytes_sent", w.bytes_sent as f64),
        ("ghosts_max", w.ghosts_max as f64),
        ("bytes_sent_max", w.bytes_sent_max as f64),
        ("exported_nodes", w.exported_nodes as f64),
        ("exported_particles", w.exported_particles as f64),
        ("min_separation", p.min_separation),
        ("synchronised", synchronised as u8 as f64),
        ("sorted", w.sorted as u8 as f64),
    ];
    cols.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}
