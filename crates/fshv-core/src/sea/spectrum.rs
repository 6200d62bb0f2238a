//! Wave spectra (paper §4; MODEL.md §8): the ITTC/Pierson–Moskowitz spectrum of Hs and
//! JONSWAP, their scaled densities, and the cumulative energy the numerical division uses.
use crate::error::{check, Result};
use crate::model::GRAVITY;

/// JONSWAP's peakedness γ when none is given (the JONSWAP experiment's mean).
pub const JONSWAP_GAMMA: f64 = 3.3;

/// Largest γ accepted (measured seas: 1–7): beyond it γ^r overflows the density at long
/// peak periods.
pub const MAX_GAMMA: f64 = 1e3;

/// Wave spectra.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spectrum {
    /// ITTC / Pierson–Moskowitz, Hs only (closed-form division).
    Ittc,
    /// JONSWAP with peak period `tp` (s) and peakedness `gamma`, scaled to m0 = Hs²/16
    /// (numerical division).
    Jonswap {
        /// Peak period, s.
        tp: f64,
        /// Peak enhancement γ ≥ 1.
        gamma: f64,
    },
}

impl Spectrum {
    /// S(ω) in m²·s for significant height `hs` (m), before any scaling.
    pub fn density(&self, hs: f64, omega: f64) -> f64 {
        if omega <= 0.0 || hs <= 0.0 {
            return 0.0;
        }
        match *self {
            Spectrum::Ittc => {
                let (a, b) = ittc_ab(hs);
                a * omega.powi(-5) * (-b * omega.powi(-4)).exp()
            }
            Spectrum::Jonswap { tp, gamma } => {
                let wp = 2.0 * core::f64::consts::PI / tp;
                let sigma = if omega <= wp { 0.07 } else { 0.09 };
                let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
                // PM shape with the same peak, times γ^r; scaled to Hs afterwards.
                let b = 1.25 * wp.powi(4);
                omega.powi(-5) * (-b * omega.powi(-4)).exp() * gamma.powf(r)
            }
        }
    }
}

impl Spectrum {
    /// Checks the parameters: JONSWAP's `tp` within 0.001–10,000 s (20 ω_p, the
    /// division's grid end, stays below 1e6 rad/s) and `gamma` within 1–[`MAX_GAMMA`].
    pub fn validate(&self) -> Result<()> {
        if let Spectrum::Jonswap { tp, gamma } = *self {
            check(
                "tp",
                tp,
                (1e-3..=1e4).contains(&tp),
                "finite and between 0.001 and 10000 (s)",
            )?;
            check(
                "gamma",
                gamma,
                (1.0..=MAX_GAMMA).contains(&gamma),
                "finite and between 1 and 1000",
            )?;
        }
        Ok(())
    }

    /// The spectrum the components are drawn from, S(ω) in m²·s, scaled as
    /// [`Components::equal_energy`](super::Components::equal_energy) scales it (m0 = Hs²/16 if `scale_to_hs`; JONSWAP always).
    /// Errors: the spectrum's parameters ([`validate`](Self::validate)), a non-finite ω.
    pub fn scaled_density(&self, hs: f64, omega: &[f64], scale_to_hs: bool) -> Result<Vec<f64>> {
        self.validate()?;
        for &w in omega {
            check("omega", w, w.is_finite(), "finite (rad/s)")?;
        }
        let scale = match self {
            _ if hs <= 0.0 => 0.0,
            Spectrum::Ittc if !scale_to_hs => 1.0,
            Spectrum::Ittc => {
                let (a, b) = ittc_ab(hs);
                (hs * hs / 16.0) / (a / (4.0 * b))
            }
            Spectrum::Jonswap { .. } => (hs * hs / 16.0) / cumulative(self, hs).1,
        };
        Ok(omega.iter().map(|&w| scale * self.density(hs, w)).collect())
    }
}

/// Quadrature grid of the numerical division, scaled to the spectrum's peak ω_p:
/// (ω_lo, step, steps) over [ω_p/4, 20 ω_p]. Below it the density is < e^-300 of the peak;
/// above it the ω⁻⁵ tail holds < 1e-5 of m0 (the components divide what the grid holds).
pub(super) fn grid(spectrum: &Spectrum) -> (f64, f64, usize) {
    let wp = match *spectrum {
        Spectrum::Jonswap { tp, .. } => 2.0 * core::f64::consts::PI / tp,
        Spectrum::Ittc => 1.0,
    };
    const STEPS: usize = 200_000;
    (0.25 * wp, (20.0 - 0.25) * wp / STEPS as f64, STEPS)
}

/// Cumulative energy of the (unscaled) density on [`grid`], and its total.
pub(super) fn cumulative(spectrum: &Spectrum, hs: f64) -> (Vec<f64>, f64) {
    // Fine enough for 1e-6 relative frequencies.
    let (lo, h, steps) = grid(spectrum);
    let mut cum = Vec::with_capacity(steps + 1);
    let mut acc = 0.0;
    let mut prev = spectrum.density(hs, lo);
    cum.push(0.0);
    for i in 1..=steps {
        let s = spectrum.density(hs, lo + i as f64 * h);
        acc += 0.5 * h * (prev + s);
        cum.push(acc);
        prev = s;
    }
    (cum, acc)
}

/// A and B of the ITTC spectrum.
pub fn ittc_ab(hs: f64) -> (f64, f64) {
    (8.1e-3 * GRAVITY * GRAVITY, 3.11 / (hs * hs))
}

/// Peak period of the ITTC spectrum at significant height `hs` (m), s: the JONSWAP
/// default when no peak period is given (ω_p = (0.8 B)^{1/4}).
pub fn ittc_peak_period(hs: f64) -> f64 {
    let (_, b) = ittc_ab(hs.max(1e-9));
    2.0 * core::f64::consts::PI / (0.8 * b).powf(0.25)
}
