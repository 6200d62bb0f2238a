//! Sensor model (std; MODEL.md §13): what the controllers measure instead of the states.
//!
//! Channels, in this order everywhere ([`CHANNELS`]): slow `roll` φ, `yaw` ψ, `roll_rate`
//! p, `yaw_rate` r (rad, rad/s), sampled at each slow tick; fast `delta_r`, `delta_a`,
//! `delta_rate_r`, `delta_rate_a` (δ_R, δ_A, δ̇_R, δ̇_A), sampled at each servo substep.
//! Each channel c has an optional bias b_c, noise σ_c, quantisation step q_c and an
//! integer delay d_c ≥ 0 in its own samples. At sample n:
//!
//! ```text
//! y_n = q_c · round((x_{max(n − d_c, 0)} + b_c + σ_c z_n) / q_c)     (round: half away from 0)
//! ```
//!
//! true value → delay → + bias + noise → quantise. One standard normal z_n is drawn per
//! channel per sample, in channel order, whether or not σ_c is zero, so changing one σ
//! never shifts another channel's noise. z = √(−2 ln(1 − u1)) cos(2π u2), Box–Muller
//! (cosine branch only, unclamped) from two uniforms u1 then u2 = `rng.random::<f64>()`
//! (rand's 53-bit `(next_u64 >> 11) · 2⁻⁵³`). The slow and fast channels have their own
//! streams: `ChaCha8Rng::seed_from_u64(noise_seed)` with `set_stream(`[`SLOW_STREAM`]`)`
//! and `set_stream(`[`FAST_STREAM`]`)`. These stream numbers (2⁶³, 2⁶³ + 1) differ from
//! the sea's phases (stream 0) and from a batch's run streams (index < 2⁴⁰), so a number
//! used both as a noise seed and as a sea or batch seed never gives the same draws.
//! A zero or absent bias or σ is not added (a zero added to −0.0 would change its sign
//! bit), so a neutral channel measures its state bit for bit. Two shortcuts change no
//! value: a channel whose σ is zero advances its stream by the two uniforms without the
//! transform, and a group (slow or fast) whose channels are all neutral draws nothing,
//! its stream being read by nothing else.
use super::faults::{FaultLine, FaultList};
use crate::control::EstimatorParams;
use crate::error::{check, Result};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Channel names, slow (0..4) then fast (4..8): the keys of the Python `Sensors` dicts.
pub const CHANNELS: [&str; 8] = [
    "roll",
    "yaw",
    "roll_rate",
    "yaw_rate",
    "delta_r",
    "delta_a",
    "delta_rate_r",
    "delta_rate_a",
];
/// Number of slow channels (the first ones of [`CHANNELS`]).
pub const N_SLOW: usize = 4;
/// ChaCha8 stream of the slow channels' noise.
pub const SLOW_STREAM: u64 = 1 << 63;
/// ChaCha8 stream of the fast channels' noise.
pub const FAST_STREAM: u64 = (1 << 63) + 1;
/// Longest delay accepted, samples (bounds the delay lines' memory).
pub const MAX_DELAY: usize = 1_000_000;

const DEG: f64 = core::f64::consts::PI / 180.0;

macro_rules! field_names {
    ($kind:literal) => {
        [
            concat!($kind, ".roll"),
            concat!($kind, ".yaw"),
            concat!($kind, ".roll_rate"),
            concat!($kind, ".yaw_rate"),
            concat!($kind, ".delta_r"),
            concat!($kind, ".delta_a"),
            concat!($kind, ".delta_rate_r"),
            concat!($kind, ".delta_rate_a"),
        ]
    };
}

/// The sensor configuration, per channel in [`CHANNELS`] order, SI units (None: not set).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorSpec {
    /// White Gaussian noise σ_c ≥ 0 (rad, rad/s).
    pub noise: [Option<f64>; 8],
    /// Constant bias b_c (rad, rad/s).
    pub bias: [Option<f64>; 8],
    /// Quantisation step q_c > 0 (rad, rad/s).
    pub quantum: [Option<f64>; 8],
    /// Delay d_c in the channel's own samples (slow: ticks; fast: substeps).
    pub delay: [Option<usize>; 8],
    /// Faults of the slow channels after the chain above (MODEL.md §18; none by default).
    pub faults: FaultList,
}

impl SensorSpec {
    /// No sensor model: the measurements are the states.
    pub const NONE: SensorSpec = SensorSpec {
        noise: [None; 8],
        bias: [None; 8],
        quantum: [None; 8],
        delay: [None; 8],
        faults: FaultList::NONE,
    };

    /// MODEL.md §13's \[assumed\] "typical" sensors: σ_φ = σ_ψ = 0.05°, σ_p = σ_r =
    /// 0.1°/s, encoders q_δ = 0.05° on both flaps, σ_δ̇ = 0.5°/s on both, no bias, a
    /// delay of 1 tick on every slow channel.
    pub const TYPICAL: SensorSpec = SensorSpec {
        noise: [
            Some(0.05 * DEG),
            Some(0.05 * DEG),
            Some(0.1 * DEG),
            Some(0.1 * DEG),
            None,
            None,
            Some(0.5 * DEG),
            Some(0.5 * DEG),
        ],
        bias: [None; 8],
        quantum: [
            None,
            None,
            None,
            None,
            Some(0.05 * DEG),
            Some(0.05 * DEG),
            None,
            None,
        ],
        delay: [Some(1), Some(1), Some(1), Some(1), None, None, None, None],
        faults: FaultList::NONE,
    };

    /// Index of a channel by its name in [`CHANNELS`] (for dicts keyed by channel).
    pub fn channel_index(name: &str) -> Option<usize> {
        CHANNELS.iter().position(|c| *c == name)
    }

    /// noise finite and ≥ 0, bias finite, quantum finite and > 0, delay ≤ [`MAX_DELAY`];
    /// the error names the field bare, e.g. `noise.roll`; the simulator scopes it as
    /// `sensors.noise.roll` ([`Error::in_scope`](crate::Error::in_scope)).
    pub fn validate(&self) -> Result<()> {
        const NOISE: [&str; 8] = field_names!("noise");
        const BIAS: [&str; 8] = field_names!("bias");
        const QUANTUM: [&str; 8] = field_names!("quantum");
        const DELAY: [&str; 8] = field_names!("delay");
        for c in 0..8 {
            if let Some(s) = self.noise[c] {
                check(NOISE[c], s, s >= 0.0, "finite and >= 0 (SI units)")?;
            }
            if let Some(b) = self.bias[c] {
                check(BIAS[c], b, true, "finite (SI units)")?;
            }
            if let Some(q) = self.quantum[c] {
                check(QUANTUM[c], q, q > 0.0, "finite and > 0 (SI units)")?;
            }
            if let Some(d) = self.delay[c] {
                check(
                    DELAY[c],
                    d as f64,
                    d <= MAX_DELAY,
                    "at most 1000000 samples",
                )?;
            }
        }
        self.faults.validate()
    }

    /// Every channel neutral (σ, b absent or 0, no quantum, delay absent or 0): the
    /// measurements are the states exactly, and the simulator may skip the model (no
    /// [`Sensors`], no random numbers drawn).
    pub fn is_identity(&self) -> bool {
        (0..8).all(|c| self.is_neutral(c)) && self.faults.is_empty()
    }

    /// Channel c measures its state bit for bit.
    fn is_neutral(&self, c: usize) -> bool {
        let zero = |v: Option<f64>| v.is_none_or(|x| x == 0.0);
        zero(self.noise[c])
            && zero(self.bias[c])
            && self.quantum[c].is_none()
            && self.delay[c].is_none_or(|d| d == 0)
    }
}

/// The sensors of one run: the noise streams and the delay lines (allocated once by
/// [`Sensors::new`]; sampling never allocates).
#[derive(Debug, Clone)]
pub struct Sensors {
    spec: SensorSpec,
    slow_rng: ChaCha8Rng,
    fast_rng: ChaCha8Rng,
    /// Delay lines of all channels, channel c at `start[c]..start[c] + d_c + 1`.
    line: Vec<f64>,
    start: [usize; 8],
    /// Slot of each channel's latest value: n mod (d + 1) at sample n.
    pos: [usize; 8],
    /// Samples taken so far, slow and fast.
    n: [u64; 2],
    /// Every channel of the group (slow, fast) is neutral: its stream, which nothing
    /// else reads, need not be drawn.
    neutral: [bool; 2],
    /// The slow channels' faults in ticks (MODEL.md §18), None without any.
    faults: Option<FaultLine>,
}

/// A standard normal from two uniforms (Box–Muller, cosine branch).
#[inline]
fn std_normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
}

/// Draws [`std_normal`]'s two uniforms without the transform (for a channel whose σ is
/// zero: the stream advances exactly as if the normal were drawn).
#[inline]
fn skip_normal(rng: &mut ChaCha8Rng) {
    rng.random::<f64>();
    rng.random::<f64>();
}

fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

impl Sensors {
    /// The sensors of `spec` (validated) for a run whose noise is keyed by `noise_seed`,
    /// sampled every `slow_dt` s at the slow rate (the faults' windows are in s).
    pub fn new(spec: &SensorSpec, noise_seed: u64, slow_dt: f64) -> Result<Self> {
        spec.validate()?;
        let mut start = [0; 8];
        let mut len = 0;
        for (first, d) in start.iter_mut().zip(spec.delay) {
            *first = len;
            len += d.unwrap_or(0) + 1;
        }
        Ok(Self {
            spec: *spec,
            slow_rng: stream(noise_seed, SLOW_STREAM),
            fast_rng: stream(noise_seed, FAST_STREAM),
            line: vec![0.0; len],
            start,
            pos: [0; 8],
            n: [0; 2],
            neutral: [
                (0..N_SLOW).all(|c| spec.is_neutral(c)),
                (N_SLOW..8).all(|c| spec.is_neutral(c)),
            ],
            faults: (!spec.faults.is_empty()).then(|| FaultLine::new(&spec.faults, slow_dt)),
        })
    }

    /// Starts over, as [`Sensors::new`] with the same spec and `noise_seed` (no allocation).
    pub fn reset(&mut self, noise_seed: u64) {
        self.slow_rng = stream(noise_seed, SLOW_STREAM);
        self.fast_rng = stream(noise_seed, FAST_STREAM);
        self.n = [0; 2];
        if let Some(f) = self.faults.as_mut() {
            f.reset();
        }
    }

    /// The configuration.
    pub fn spec(&self) -> &SensorSpec {
        &self.spec
    }

    /// Measures the slow states at a slow tick: `true_y` = [φ, ψ, p, r] → measured, a
    /// faulty channel's sample as its fault makes it (MODEL.md §18: NaN for a dropout).
    #[inline]
    pub fn slow(&mut self, true_y: [f64; 4]) -> [f64; 4] {
        let k = self.n[0];
        let mut y = self.sample(0, true_y);
        if let Some(f) = self.faults.as_mut() {
            f.apply(k, &mut y);
        }
        y
    }

    /// Measures the servo states at a substep: `true_z` = [δ_R, δ_A, δ̇_R, δ̇_A] → measured.
    #[inline]
    pub fn fast(&mut self, true_z: [f64; 4]) -> [f64; 4] {
        self.sample(1, true_z)
    }

    fn sample(&mut self, group: usize, x: [f64; 4]) -> [f64; 4] {
        let n = self.n[group];
        self.n[group] += 1;
        if self.neutral[group] {
            return x;
        }
        let mut y = [0.0; 4];
        for (i, &xi) in x.iter().enumerate() {
            let c = N_SLOW * group + i;
            // delay line of d + 1 values; the first sample fills it, so that samples
            // n < d read sample 0, and slot (n + 1) mod (d + 1) holds sample n − d
            let len = self.spec.delay[c].unwrap_or(0) + 1;
            let line = &mut self.line[self.start[c]..self.start[c] + len];
            let next = |p: usize| if p + 1 == len { 0 } else { p + 1 };
            if n == 0 {
                line.fill(xi);
                self.pos[c] = 0;
            } else {
                self.pos[c] = next(self.pos[c]);
                line[self.pos[c]] = xi;
            }
            let mut v = line[next(self.pos[c])];
            let rng = if group == 0 {
                &mut self.slow_rng
            } else {
                &mut self.fast_rng
            };
            if let Some(b) = self.spec.bias[c].filter(|b| *b != 0.0) {
                v += b;
            }
            match self.spec.noise[c].filter(|s| *s != 0.0) {
                Some(s) => v += s * std_normal(rng),
                None => skip_normal(rng),
            }
            if let Some(q) = self.spec.quantum[c] {
                v = q * (v / q).round();
            }
            y[i] = v;
        }
        y
    }
}

impl SensorSpec {
    /// The slow estimator's parameters for these sensors' slow channels (MODEL.md §17:
    /// R from each channel's noise σ and quantum q, absent: 0; the one delay d), the rest
    /// (T_s, τ_b, σ_b, §18's gate) from `base`. The four slow delays must be equal: the
    /// estimator takes one delay for all four channels.
    pub fn estimator_params(&self, base: &EstimatorParams<f64>) -> Result<EstimatorParams<f64>> {
        let slow =
            |v: &[Option<f64>; 8]| -> [f64; 4] { core::array::from_fn(|i| v[i].unwrap_or(0.0)) };
        let d = self.delay[0].unwrap_or(0);
        // the estimator's own check would name estimator.delay: the user set the sensors'
        check(
            "sensors.delay.roll",
            d as f64,
            d <= crate::control::estimator::MAX_DELAY,
            "at most 16 ticks with an estimator (its delay history is a fixed array)",
        )?;
        for (i, name) in [
            "sensors.delay.yaw",
            "sensors.delay.roll_rate",
            "sensors.delay.yaw_rate",
        ]
        .into_iter()
        .enumerate()
        {
            let di = self.delay[i + 1].unwrap_or(0);
            check(
                name,
                di as f64,
                di == d,
                "equal to sensors.delay.roll: the estimator takes one delay for all four slow channels",
            )?;
        }
        let par = EstimatorParams {
            noise: slow(&self.noise),
            quantum: slow(&self.quantum),
            delay: d,
            ..*base
        };
        par.validate()?;
        Ok(par)
    }
}
