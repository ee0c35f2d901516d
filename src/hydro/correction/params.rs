//! The correction's keys in `[sph]`: `correction`, `correction_max_condition`,
//! `shepard_iterations`, `shepard_tolerance`.

use serde::{Deserialize, Serialize};

/// The consistency correction of a scene (`[sph] correction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionKind {
    /// The standard particle approximation (the default).
    #[default]
    None,
    /// Shepard-normalised volumes (one Shepard factor from the summation
    /// volumes).
    Shepard,
    /// Shepard factors computed with the corrected volumes (power method).
    ConsistentShepard,
    /// Corrective SPH: gradients with a 3×3 matrix (Chen et al. 1999).
    Cspm,
    /// Finite Particle Method: a 4×4 system (Liu & Liu 2006).
    Fpm,
    /// Integral approach to derivatives, full form (García-Senz et al. 2012).
    Iad,
    /// Integral approach to derivatives, conservative form (IAD₀).
    Iad0,
    /// Modified SPH, second order: a 10×10 system (Zhang & Batra 2004).
    Msph,
    /// Kernel-gradient-free SPH: a symmetric 4×4 system from W (Huang et al.
    /// 2016).
    Kgf,
}

impl CorrectionKind {
    /// Every correction, in the order of the docs.
    pub const ALL: [CorrectionKind; 9] = [
        CorrectionKind::None,
        CorrectionKind::Shepard,
        CorrectionKind::ConsistentShepard,
        CorrectionKind::Cspm,
        CorrectionKind::Fpm,
        CorrectionKind::Iad,
        CorrectionKind::Iad0,
        CorrectionKind::Msph,
        CorrectionKind::Kgf,
    ];

    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            CorrectionKind::None => "none",
            CorrectionKind::Shepard => "shepard",
            CorrectionKind::ConsistentShepard => "consistent_shepard",
            CorrectionKind::Cspm => "cspm",
            CorrectionKind::Fpm => "fpm",
            CorrectionKind::Iad => "iad",
            CorrectionKind::Iad0 => "iad0",
            CorrectionKind::Msph => "msph",
            CorrectionKind::Kgf => "kgf",
        }
    }

    /// The scheme corrects the volumes with Shepard factors.
    pub fn shepard(self) -> bool {
        matches!(
            self,
            CorrectionKind::Shepard | CorrectionKind::ConsistentShepard
        )
    }

    /// The pressure force is antisymmetric pair by pair, so momentum is
    /// conserved to rounding; the other schemes are exempt from that bound.
    pub fn conservative(self) -> bool {
        matches!(
            self,
            CorrectionKind::None
                | CorrectionKind::Shepard
                | CorrectionKind::ConsistentShepard
                | CorrectionKind::Iad0
        )
    }

    /// The default bound on the condition estimate κ₁ of the scheme's
    /// matrix (in units of H) above which a particle falls back to ∇W. On
    /// a glass at n = 64 the bulk has κ₁ of a few (3×3, 4×4) to ~10³
    /// (MSPH's 10×10); at free surfaces and in sparse or flattened
    /// neighbourhoods it grows by orders of magnitude.
    pub fn default_max_condition(self) -> f64 {
        match self {
            CorrectionKind::Msph => 1e5,
            _ => 1e3,
        }
    }
}

/// The resolved correction of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrectionParams {
    /// The scheme.
    pub kind: CorrectionKind,
    /// Fallback bound on κ₁.
    pub max_condition: f64,
    /// Cap on the products (Lanczos or power steps) of consistent Shepard.
    pub shepard_iterations: u32,
    /// Convergence test of consistent Shepard: max |r_a/λ − 1|.
    pub shepard_tolerance: f64,
}

impl Default for CorrectionParams {
    fn default() -> Self {
        CorrectionParams {
            kind: CorrectionKind::None,
            max_condition: CorrectionKind::None.default_max_condition(),
            shepard_iterations: 30,
            shepard_tolerance: 1e-6,
        }
    }
}
