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
//! never shifts another channel's noise. The slow and fast channels have their own
//! streams of normals, [`SLOW_STREAM`] and [`FAST_STREAM`] of the noise seed: sample n of
//! a group takes its stream's normals 4n … 4n + 3, one per channel in channel order. How a
//! stream is made (four xoshiro256++ lanes, Box–Muller with both branches, eight normals
//! a block) is in the `noise` module's documentation; its generators are unrelated to the
//! ChaCha8 streams of the sea's phases and of a batch's draws, so a number used both as a
//! noise seed and as a sea or batch seed never gives related draws.
//! A zero or absent bias or σ is not added (a zero added to −0.0 would change its sign
//! bit), so a neutral channel measures its state bit for bit. Two shortcuts change no
//! value: a channel whose σ is zero takes its normal without using it, and a group (slow
//! or fast) whose channels are all neutral draws nothing, its stream being read by
//! nothing else.
use super::faults::{FaultLine, FaultList};
use super::noise::Normals;
use super::quantise::{quotient_rounded, quotient_rounded_exact, reciprocal};
use crate::control::EstimatorParams;
use crate::error::{check, Result};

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
/// Stream of the slow channels' noise: the noise seed's xoshiro256++ state, long-jumped
/// this many times (2¹⁹² steps each).
pub const SLOW_STREAM: u32 = 0;
/// Stream of the fast channels' noise (see [`SLOW_STREAM`]).
pub const FAST_STREAM: u32 = 1;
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
    /// The slow and the fast channels' normals.
    normals: [Normals; 2],
    /// What the slow and the fast group's channels add, from `spec`.
    chain: [Chain; 2],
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

/// One group's (slow or fast) chains after the delay, channel by channel: + bias, + σ z,
/// then quantised; laid out so that the four channels are one vector operation each
/// (the choices per channel are bit masks, not branches).
#[derive(Debug, Clone, Copy)]
struct Chain {
    /// b, or −0.0 where absent or zero: x + (−0.0) is x bit for bit, −0.0 included.
    bias: [f64; 4],
    sigma: [f64; 4],
    /// All ones where σ is set and not zero; elsewhere −0.0 is added instead of σ z
    /// (σ·z = ±0 could flip a −0.0).
    noisy: [u64; 4],
    /// q, or 1 where absent (the quotient is then computed and not used).
    quantum: [f64; 4],
    /// fl(1/q) for [`quotient_rounded`], NaN where it is not a normal float (the exact
    /// path is then always taken).
    inv_quantum: [f64; 4],
    /// All ones where a quantum is set.
    quantised: [u64; 4],
    /// d + 1 of each channel: its delay line's length (1: no delay).
    len: [usize; 4],
    /// Some channel of the group has a delay.
    delayed: bool,
    /// Per pair of channels (0–1, 2–3: one SSE2 register each), whether some channel of
    /// the pair has a bias, noise, a quantum: a pair skips what none of its two has.
    pair: [[bool; 3]; 2],
}

/// a where `mask` is all ones, b where it is zero.
#[inline(always)]
fn select(mask: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

impl Chain {
    /// The chains of channels `first .. first + 4` of `spec`.
    fn of(spec: &SensorSpec, first: usize) -> Self {
        let ch = |i: usize| first + i;
        let mask = |on: bool| if on { u64::MAX } else { 0 };
        let len = core::array::from_fn(|i| spec.delay[ch(i)].unwrap_or(0) + 1);
        let quantum: [f64; 4] = core::array::from_fn(|i| spec.quantum[ch(i)].unwrap_or(1.0));
        Self {
            bias: core::array::from_fn(|i| spec.bias[ch(i)].filter(|b| *b != 0.0).unwrap_or(-0.0)),
            sigma: core::array::from_fn(|i| spec.noise[ch(i)].unwrap_or(0.0)),
            noisy: core::array::from_fn(|i| mask(spec.noise[ch(i)].is_some_and(|s| s != 0.0))),
            quantum,
            inv_quantum: core::array::from_fn(|i| reciprocal(quantum[i])),
            quantised: core::array::from_fn(|i| mask(spec.quantum[ch(i)].is_some())),
            len,
            delayed: len.iter().any(|l| *l > 1),
            pair: core::array::from_fn(|p| {
                let any = |f: &dyn Fn(usize) -> bool| f(ch(2 * p)) || f(ch(2 * p + 1));
                [
                    any(&|c| spec.bias[c].is_some_and(|b| b != 0.0)),
                    any(&|c| spec.noise[c].is_some_and(|s| s != 0.0)),
                    any(&|c| spec.quantum[c].is_some()),
                ]
            }),
        }
    }

    /// The delayed values `v` with normals `z` through the rest of the chain.
    #[inline(always)]
    fn apply(&self, mut v: [f64; 4], z: [f64; 4]) -> [f64; 4] {
        // loops, not `array::from_fn`: LLVM keeps that out of line, and the engine's
        // substep then stores the four values to read them back as vectors
        for (p, [bias, noisy, quantised]) in self.pair.into_iter().enumerate() {
            let pair = 2 * p..2 * p + 2;
            if bias {
                for i in pair.clone() {
                    v[i] += self.bias[i];
                }
            }
            if noisy {
                for i in pair.clone() {
                    v[i] += select(self.noisy[i], self.sigma[i] * z[i], -0.0);
                }
            }
            if quantised {
                // round(v / q) by a product, off the substep's chain of dependent
                // operations the division was on; where the product may round otherwise
                // (never, in practice) a call divides, and being a call it keeps LLVM
                // from folding the two paths into selects (which would wait for both)
                let (mut r, mut sure) = ([0.0; 2], [false; 2]);
                for (k, i) in pair.clone().enumerate() {
                    (r[k], sure[k]) = quotient_rounded(v[i], self.inv_quantum[i]);
                }
                if !(sure[0] & sure[1]) {
                    for (k, i) in pair.clone().enumerate() {
                        r[k] = quotient_rounded_exact(v[i], self.quantum[i]);
                    }
                }
                for (k, i) in pair.enumerate() {
                    v[i] = select(self.quantised[i], self.quantum[i] * r[k], v[i]);
                }
            }
        }
        v
    }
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
            normals: Self::streams(spec, noise_seed),
            chain: [Chain::of(spec, 0), Chain::of(spec, N_SLOW)],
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
        self.normals = Self::streams(&self.spec, noise_seed);
        self.n = [0; 2];
        if let Some(f) = self.faults.as_mut() {
            f.reset();
        }
    }

    /// The two streams of `noise_seed`, each computing its noisy channels' normals only.
    fn streams(spec: &SensorSpec, noise_seed: u64) -> [Normals; 2] {
        let noisy = |first: usize| {
            core::array::from_fn(|i| spec.noise[first + i].is_some_and(|s| s != 0.0))
        };
        [
            Normals::new(noise_seed, SLOW_STREAM, noisy(0)),
            Normals::new(noise_seed, FAST_STREAM, noisy(N_SLOW)),
        ]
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
    #[inline(always)] // every substep
    pub fn fast(&mut self, true_z: [f64; 4]) -> [f64; 4] {
        self.sample(1, true_z)
    }

    #[inline(always)]
    fn sample(&mut self, group: usize, x: [f64; 4]) -> [f64; 4] {
        let n = self.n[group];
        self.n[group] += 1;
        if self.neutral[group] {
            return x;
        }
        let z = self.normals[group].next4();
        let chain = &self.chain[group];
        let mut v = x;
        if chain.delayed {
            for (i, vi) in v.iter_mut().enumerate() {
                let c = N_SLOW * group + i;
                let len = chain.len[i];
                if len > 1 {
                    let line = &mut self.line[self.start[c]..self.start[c] + len];
                    *vi = delayed(line, &mut self.pos[c], *vi, n);
                }
            }
        }
        chain.apply(v, z)
    }
}

/// A channel's value d = `line.len()` − 1 samples ago, after storing sample n's `x` at
/// the slot after `pos`. The line holds d + 1 values; the first sample fills it, so that
/// samples n < d read sample 0, and slot (n + 1) mod (d + 1) holds sample n − d.
#[inline(always)]
fn delayed(line: &mut [f64], pos: &mut usize, x: f64, n: u64) -> f64 {
    let len = line.len();
    let next = |p: usize| if p + 1 == len { 0 } else { p + 1 };
    if n == 0 {
        line.fill(x);
        *pos = 0;
    } else {
        *pos = next(*pos);
        line[*pos] = x;
    }
    line[next(*pos)]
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
