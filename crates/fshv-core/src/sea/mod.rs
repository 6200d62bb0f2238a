//! Irregular sea and wave moments (paper §4, "strip theory and equivalent energy
//! division"; MODEL.md §8).
//!
//! ITTC/Pierson–Moskowitz spectrum `S(ω) = A ω⁻⁵ exp(−B ω⁻⁴)`, `A = 8.1e−3 g²`,
//! `B = 3.11/Hs²`, cumulative energy `E(ω) = m0 exp(−B ω⁻⁴)`, `m0 = A/(4B)`. Dividing E
//! into N bands of equal energy, component j = 1..N sits at its band's energy median
//! `ω_j = (B / ln(N/(j − ½)))^{1/4}` with amplitude `a_j = √(2 m0/N)`, so `Σ a_j²/2 = m0`
//! and `4√m0 = Hs`. Phases are uniform on [0, 2π) from a ChaCha8 stream of the seed.
//!
//! One deviation, by choice: with the printed constants `A/(4B) = 0.06266 Hs²`, not
//! `Hs²/16` (3.11 rounds `4 · 8.1e−3 g² = 3.1183`), so `4√m0` would be 1.0013 Hs. By
//! default the amplitudes are scaled to `m0 = Hs²/16` exactly, keeping the closed-form
//! frequencies; `scale_to_hs = false` keeps `m0 = A/(4B)` as MODEL.md §8 prints it.
//!
//! Seen by the vessel at (X, Y, ψ) and time t (deep water, k_j = ω_j²/g):
//!
//! ```text
//! θ_j = k_j (X cos μ_j + Y sin μ_j) − ω_j t + ε_j,   s_j = sin(μ_j − ψ)
//! α_R = Σ a_j ω_j e^{−k_j d_s} cos θ_j s_j / u0
//! α_A = Σ a_j ω_j e^{−k_j d_f} cos θ_j sin(k_j y_f s_j) / u0
//! τ_w = B · [κ_R α_R, κ_A α_A]
//! ```
//!
//! The directions μ_j of a short-crested sea come from [`spreading`] (MODEL.md §14).
mod components;
mod field;
mod spectrum;
pub mod spreading;
mod trig;

pub use components::{hs_from_amplitudes, Components};
pub(crate) use field::PartialMoment;
pub use field::WaveField;
pub use spectrum::{ittc_ab, ittc_peak_period, Spectrum, JONSWAP_GAMMA, MAX_GAMMA};

use crate::error::{check, Result};
use crate::model::param_struct;

/// Default direction of travel of the waves, deg from north (the Python `Sea`).
pub const DEFAULT_DIRECTION_DEG: f64 = 45.0;
/// Default number of components (the Python `Sea`).
pub const DEFAULT_N_COMPONENTS: usize = 50;
/// Default seed of the wave phases (the Python `Sea`).
pub const DEFAULT_SEED: u64 = 0;
/// Default of `scale_to_hs`: amplitudes scaled so that 4·√(Σa²/2) = Hs exactly.
pub const DEFAULT_SCALE_TO_HS: bool = true;

/// Highest component frequency accepted, rad/s (keeps k = ω²/g and θ finite; far beyond
/// any gravity wave).
pub const MAX_OMEGA: f64 = 1e6;

/// Largest significant wave height accepted, m.
pub const MAX_HS: f64 = 100.0;

/// Checks a significant height: finite, >= 0 and <= [`MAX_HS`] (m).
pub fn check_hs(hs: f64) -> Result<()> {
    check(
        "hs",
        hs,
        (0.0..=MAX_HS).contains(&hs),
        "finite, >= 0 and <= 100 (m)",
    )
}
/// Largest component amplitude accepted, m.
pub const MAX_AMPLITUDE: f64 = 1000.0;

/// Largest number of components a sea may have (keeps memory and run time bounded).
pub const MAX_COMPONENTS: usize = 100_000;

param_struct!(
    /// Where the struts and foils sit, and how strongly the orbital flow acts on them
    /// relative to the flaps (MODEL.md §8). Metres and dimensionless ratios.
    WaveGeometry, 5, {
        /// Depth of the struts' centre of pressure, m.
        d_s,
        /// Depth of the aft foil, m.
        d_f,
        /// Half span of the aft foil's ailerons (lever of the antisymmetric incidence), m.
        y_f,
        /// Lift-slope ratio strut/rudder κ_R.
        kappa_r,
        /// Lift-slope ratio foil/aileron κ_A.
        kappa_a,
    }
);

impl WaveGeometry<f64> {
    /// MODEL.md §8's assumed geometry.
    pub const DEFAULT: WaveGeometry<f64> = WaveGeometry {
        d_s: 1.5,
        d_f: 2.0,
        y_f: 4.0,
        kappa_r: 1.5,
        kappa_a: 2.0,
    };

    /// All finite and ≥ 0; an error names the field as `wave_geometry.<name>`.
    pub fn validate(&self) -> Result<()> {
        Self::NAMES
            .iter()
            .zip(self.to_array())
            .try_for_each(|(name, v)| check(name, v, v >= 0.0, "finite and >= 0"))
            .map_err(|e| e.in_scope("wave_geometry"))
    }
}

impl Default for WaveGeometry<f64> {
    fn default() -> Self {
        Self::DEFAULT
    }
}
