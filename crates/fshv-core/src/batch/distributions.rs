//! What a batch draws from (the Monte Carlo study of docs/montecarlo.md): the sea-state
//! ranges, the spectrum, the plant's relative uncertainty and the distribution of the
//! deviates, each with its one `validate`.
use super::SERVO_FIELDS;
use crate::error::{check, Error, Result};
use crate::model::Vessel;
use crate::sea::spreading::{Spreading, MAX_S};
use crate::sea::{ittc_peak_period, Components, Spectrum};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// How the unit deviates are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// Uniform on [−1, 1): `rel` is the half-width.
    Uniform,
    /// Standard normal clamped to ±3: `rel` is the standard deviation.
    Normal,
}

impl Distribution {
    pub(super) fn deviate(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Distribution::Uniform => 2.0 * rng.random::<f64>() - 1.0,
            Distribution::Normal => {
                let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
                let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos();
                z.clamp(-3.0, 3.0)
            }
        }
    }
}

impl Distribution {
    /// The names the Python API uses, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["uniform", "normal"];

    /// This distribution's name (the default's is what Python shows).
    pub fn name(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }
}

impl core::str::FromStr for Distribution {
    type Err = ();
    fn from_str(s: &str) -> core::result::Result<Self, ()> {
        match s {
            "uniform" => Ok(Distribution::Uniform),
            "normal" => Ok(Distribution::Normal),
            _ => Err(()),
        }
    }
}

/// The spectrum of a sea distribution (JONSWAP's peak period may follow Hs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeaSpectrum {
    /// ITTC / Pierson–Moskowitz.
    Ittc,
    /// JONSWAP with peak period `tp` (None: the ITTC peak period of each run's Hs).
    Jonswap {
        /// Peak period, s.
        tp: Option<f64>,
        /// Peakedness γ ≥ 1.
        gamma: f64,
    },
}

impl SeaSpectrum {
    /// JONSWAP with what was given: `tp` None follows each Hs, `gamma` None is
    /// [`JONSWAP_GAMMA`](crate::sea::JONSWAP_GAMMA).
    pub fn jonswap(tp: Option<f64>, gamma: Option<f64>) -> Self {
        SeaSpectrum::Jonswap {
            tp,
            gamma: gamma.unwrap_or(crate::sea::JONSWAP_GAMMA),
        }
    }

    /// The names the Python API uses (`"pm"` is accepted for `"ittc"` too).
    pub const NAMES: [&'static str; 2] = ["ittc", "jonswap"];
    /// The spectrum when none is named.
    pub const DEFAULT: SeaSpectrum = SeaSpectrum::Ittc;

    /// This spectrum's name (the default's is what Python shows).
    pub fn name(&self) -> &'static str {
        match self {
            SeaSpectrum::Ittc => Self::NAMES[0],
            SeaSpectrum::Jonswap { .. } => Self::NAMES[1],
        }
    }

    /// This spectrum with JONSWAP's `tp`/`gamma` where given (None: not given). Given
    /// with the ITTC spectrum, which has Hs alone, they are refused.
    pub fn with_parameters(self, tp: Option<f64>, gamma: Option<f64>) -> Result<Self> {
        const ONLY: &str =
            "None: it applies to spectrum=\"jonswap\" only; the ITTC spectrum has Hs alone";
        match (self, tp, gamma) {
            (SeaSpectrum::Ittc, Some(tp), _) => Err(Error::invalid("tp", tp, ONLY)),
            (SeaSpectrum::Ittc, _, Some(gamma)) => Err(Error::invalid("gamma", gamma, ONLY)),
            (SeaSpectrum::Ittc, None, None) => Ok(SeaSpectrum::Ittc),
            (SeaSpectrum::Jonswap { .. }, tp, gamma) => Ok(SeaSpectrum::jonswap(tp, gamma)),
        }
    }

    /// The spectrum of a run of significant height `hs`.
    pub fn at(&self, hs: f64) -> Spectrum {
        match *self {
            SeaSpectrum::Ittc => Spectrum::Ittc,
            SeaSpectrum::Jonswap { tp, gamma } => Spectrum::Jonswap {
                // the default within the range `Spectrum::validate` takes: at Hs ≈ 0 (a calm
                // sea, or a few nm) the ITTC peak period tends to 0
                tp: tp.unwrap_or_else(|| ittc_peak_period(hs).clamp(1e-3, 1e4)),
                gamma,
            },
        }
    }
}

impl core::str::FromStr for SeaSpectrum {
    type Err = ();
    /// A spectrum by name, JONSWAP with its defaults (see [`SeaSpectrum::with_parameters`]).
    fn from_str(s: &str) -> core::result::Result<Self, ()> {
        match s {
            "ittc" | "pm" => Ok(SeaSpectrum::Ittc),
            "jonswap" => Ok(SeaSpectrum::jonswap(None, None)),
            _ => Err(()),
        }
    }
}

/// Sea states of a batch: Hs and direction uniform on their ranges (lo = hi: fixed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaDistribution {
    /// Significant height range (lo, hi), m.
    pub hs: (f64, f64),
    /// Direction of travel range (lo, hi), deg from north towards east.
    pub direction_deg: (f64, f64),
    /// Spectrum.
    pub spectrum: SeaSpectrum,
    /// Components per run.
    pub n_components: usize,
    /// Amplitudes scaled to m0 = Hs²/16 exactly.
    pub scale_to_hs: bool,
    /// Directional spreading of the wind sea (None: long-crested, as before).
    pub spreading: Option<SeaSpreading>,
    /// A swell on top of the wind sea (None: none).
    pub swell: Option<SwellDistribution>,
}

impl SeaDistribution {
    /// The keys of the Python `sea` dict: the fields, with the spectrum given as its name,
    /// `tp` and `gamma`.
    pub const KEYS: [&'static str; 9] = [
        "hs",
        "direction_deg",
        "spectrum",
        "n_components",
        "tp",
        "gamma",
        "scale_to_hs",
        "spreading",
        "swell",
    ];

    /// Hs and direction ranges with every other field at its default.
    pub fn new(hs: (f64, f64), direction_deg: (f64, f64)) -> Self {
        Self {
            hs,
            direction_deg,
            spectrum: SeaSpectrum::DEFAULT,
            n_components: crate::sea::DEFAULT_N_COMPONENTS,
            scale_to_hs: crate::sea::DEFAULT_SCALE_TO_HS,
            spreading: None,
            swell: None,
        }
    }

    /// Checks the ranges, the component count and the spectrum; every draw's sea is then
    /// one the sea module accepts.
    pub fn validate(&self) -> Result<()> {
        let (lo, hi) = self.hs;
        check("sea.hs (low)", lo, lo >= 0.0, "finite and >= 0 (m)")?;
        check(
            "sea.hs (high)",
            hi,
            hi >= lo,
            "finite and >= the low end (m)",
        )?;
        let (lo, hi) = self.direction_deg;
        check("sea.direction_deg (low)", lo, true, "finite (deg)")?;
        check(
            "sea.direction_deg (high)",
            hi,
            hi >= lo,
            "finite and >= the low end (deg)",
        )?;
        n_components("sea.n_components", self.n_components)?;
        if let SeaSpectrum::Jonswap { tp, gamma } = self.spectrum {
            if let Some(tp) = tp {
                check("sea.tp", tp, tp > 0.0, "finite and > 0 (s)")?;
            }
            check(
                "sea.gamma",
                gamma,
                (1.0..=crate::sea::MAX_GAMMA).contains(&gamma),
                "finite and between 1 and 1000",
            )?;
        }
        check(
            "sea.hs (high)",
            self.hs.1,
            self.hs.1 <= crate::sea::MAX_HS,
            "<= 100 (m)",
        )?;
        // Every draw's sea must be one the sea module accepts: try both ends of the range.
        for hs in [self.hs.0, self.hs.1] {
            if hs > 0.0 {
                Components::equal_energy(
                    self.spectrum.at(hs),
                    hs,
                    self.n_components,
                    0.0,
                    0,
                    self.scale_to_hs,
                )?;
            }
        }
        if let Some(sp) = &self.spreading {
            sp.validate()
                .map_err(|e| e.in_scope("spreading").in_scope("sea"))?;
        }
        if let Some(sw) = &self.swell {
            sw.validate()
                .map_err(|e| e.in_scope("swell").in_scope("sea"))?;
        }
        Ok(())
    }
}

/// The spreading of a batch's wind sea (MODEL.md §14): fixed, or `cos2s` with s drawn
/// uniformly per run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeaSpreading {
    /// Every run spreads its waves with this function.
    Fixed(Spreading),
    /// `cos2s` with s = lo + (hi − lo) u per run (one draw, even when lo = hi).
    Cos2sRange {
        /// Range (lo, hi) of the exponent s, 0 < lo ≤ hi ≤ [`MAX_S`](crate::sea::spreading::MAX_S).
        s: (f64, f64),
    },
}

impl SeaSpreading {
    /// The spreading of a run, from its uniform draw `u` (unused when fixed).
    pub fn at(&self, u: f64) -> Spreading {
        match *self {
            SeaSpreading::Fixed(sp) => sp,
            SeaSpreading::Cos2sRange { s: (lo, hi) } => Spreading::Cos2s(lo + (hi - lo) * u),
        }
    }

    /// Fields `s` (fixed), `s (low)` and `s (high)` (the caller scopes them).
    pub fn validate(&self) -> Result<()> {
        match *self {
            SeaSpreading::Fixed(sp) => sp.validate(),
            SeaSpreading::Cos2sRange { s } => range(
                ("s (low)", "s (high)"),
                s,
                s.0 > 0.0,
                MAX_S,
                ("finite and > 0", "finite, >= the low end and <= 10000"),
            ),
        }
    }
}

/// A swell added to every run's wind sea (MODEL.md §14's combined sea): a JONSWAP sea
/// of its own Hs, peak period and direction, each drawn uniformly per run (lo = hi:
/// fixed), with its own phase seed drawn from the run's stream.
///
/// The direction is what a seakeeping engineer states: by default the angle between
/// swell and wind sea (`direction_deg` relative to the run's wind-sea direction, so
/// "swell 30°–90° off the wind sea" holds while the wind sea's direction is drawn);
/// `relative = false` makes it absolute (deg from north towards east, where the swell
/// travels to).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwellDistribution {
    /// Significant height range (lo, hi), m.
    pub hs: (f64, f64),
    /// JONSWAP peak period range (lo, hi), s.
    pub tp: (f64, f64),
    /// JONSWAP peakedness γ ≥ 1.
    pub gamma: f64,
    /// Direction of travel range (lo, hi), deg: relative to the wind sea or absolute.
    pub direction_deg: (f64, f64),
    /// Whether `direction_deg` is relative to the run's wind-sea direction.
    pub relative: bool,
    /// Components of the swell.
    pub n_components: usize,
    /// Directional spreading of the swell (None: long-crested, the usual swell).
    pub spreading: Option<Spreading>,
}

impl SwellDistribution {
    /// The defaults a swell takes for what is not given: [`JONSWAP_GAMMA`], direction
    /// 0° relative to the wind sea (the swell follows it), [`DEFAULT_N_COMPONENTS`]
    /// components, long-crested.
    ///
    /// [`JONSWAP_GAMMA`]: crate::sea::JONSWAP_GAMMA
    /// [`DEFAULT_N_COMPONENTS`]: crate::sea::DEFAULT_N_COMPONENTS
    pub fn new(hs: (f64, f64), tp: (f64, f64)) -> Self {
        Self {
            hs,
            tp,
            gamma: crate::sea::JONSWAP_GAMMA,
            direction_deg: (0.0, 0.0),
            relative: true,
            n_components: crate::sea::DEFAULT_N_COMPONENTS,
            spreading: None,
        }
    }

    /// Ranges, γ, the count and the spreading, with bare field names (the caller
    /// scopes them, `sea.swell.tp (low)`); every drawn swell is one the sea module
    /// accepts.
    pub fn validate(&self) -> Result<()> {
        range(
            ("hs (low)", "hs (high)"),
            self.hs,
            self.hs.0 >= 0.0,
            crate::sea::MAX_HS,
            (
                "finite and >= 0 (m)",
                "finite, >= the low end and <= 100 (m)",
            ),
        )?;
        range(
            ("tp (low)", "tp (high)"),
            self.tp,
            self.tp.0 >= 1e-3,
            1e4,
            (
                "finite and >= 0.001 (s)",
                "finite, >= the low end and <= 10000 (s)",
            ),
        )?;
        let (lo, hi) = self.direction_deg;
        check("direction_deg (low)", lo, true, "finite (deg)")?;
        check(
            "direction_deg (high)",
            hi,
            hi >= lo,
            "finite and >= the low end (deg)",
        )?;
        check(
            "gamma",
            self.gamma,
            (1.0..=crate::sea::MAX_GAMMA).contains(&self.gamma),
            "finite and between 1 and 1000",
        )?;
        n_components("n_components", self.n_components)?;
        if let Some(sp) = &self.spreading {
            sp.validate().map_err(|e| e.in_scope("spreading"))?;
        }
        Ok(())
    }
}

/// A component count between 1 and [`MAX_COMPONENTS`](crate::sea::MAX_COMPONENTS).
fn n_components(field: &'static str, n: usize) -> Result<()> {
    check(
        field,
        n as f64,
        (1..=crate::sea::MAX_COMPONENTS).contains(&n),
        "between 1 and 100000",
    )
}

/// A (lo, hi) range: `lo_ok(lo)`, `hi >= lo` and `hi <= max`; the names and
/// messages are static (the error keeps `&'static str`).
fn range(
    (low, high): (&'static str, &'static str),
    (lo, hi): (f64, f64),
    lo_ok: bool,
    max: f64,
    (lo_msg, hi_msg): (&'static str, &'static str),
) -> Result<()> {
    check(low, lo, lo_ok, lo_msg)?;
    check(high, hi, hi >= lo && hi <= max, hi_msg)
}

/// Relative uncertainty of the plant, field by field, and an extra random servo bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertainty {
    /// Relative half-width (uniform) or standard deviation (normal) per vessel field,
    /// [`Vessel::NAMES`](crate::model::Vessel::NAMES) order.
    pub vessel: [f64; 20],
    /// The same per servo entry, [`SERVO_FIELDS`](super::SERVO_FIELDS) order.
    pub servo: [f64; 4],
    /// Half-width / standard deviation of an extra d2 bias per surface, rad/s².
    pub bias: [f64; 2],
    /// Distribution of the deviates.
    pub distribution: Distribution,
}

impl Default for Uncertainty {
    /// No uncertainty: the plant of the configuration.
    fn default() -> Self {
        Self {
            vessel: [0.0; 20],
            servo: [0.0; 4],
            bias: [0.0; 2],
            distribution: Distribution::Uniform,
        }
    }
}

impl Uncertainty {
    /// The keys of the Python `uncertainty` dict (`servo_disturbance` is [`Self::bias`]).
    pub const KEYS: [&'static str; 4] = ["vessel", "servo", "servo_disturbance", "distribution"];

    /// Checks every width: the factor 1 + rel · deviate stays > 0.
    pub fn validate(&self) -> Result<()> {
        // the factor 1 + rel · deviate must stay > 0
        let (ok, expected) = match self.distribution {
            Distribution::Uniform => (1.0, "finite, >= 0 and < 1 (relative half-width)"),
            Distribution::Normal => (
                1.0 / 3.0,
                "finite, >= 0 and < 1/3 (relative standard deviation, clamped at 3 sigma)",
            ),
        };
        let relative = Vessel::<f64>::NAMES
            .iter()
            .zip(self.vessel)
            .chain(SERVO_FIELDS.iter().zip(self.servo));
        (|| {
            for (name, r) in relative {
                check(name, r, (0.0..ok).contains(&r), expected)?;
            }
            const BIAS: [&str; 2] = ["servo_disturbance[0]", "servo_disturbance[1]"];
            for (name, r) in BIAS.iter().zip(self.bias) {
                check(name, r, r >= 0.0, "finite and >= 0 (rad/s^2)")?;
            }
            Ok(())
        })()
        .map_err(|e: crate::Error| e.in_scope("uncertainty"))
    }
}
