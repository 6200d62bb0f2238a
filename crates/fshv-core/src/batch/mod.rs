//! Monte Carlo batches (std): many closed-loop runs over drawn sea states and plant
//! uncertainty, in parallel on a local rayon pool.
//!
//! Run `i` of a batch draws everything it needs from its own ChaCha8 stream,
//! `ChaCha8Rng::seed_from_u64(seed)` with `set_stream(i)`, in a fixed order:
//!
//! 1. Hs: `lo + (hi − lo) u`, u uniform on [0, 1);
//! 2. the direction of travel of the waves, deg, likewise;
//! 3. the seed of the run's wave phases (a `u64`, handed to
//!    [`Components::equal_energy`](crate::sea::Components::equal_energy));
//! 4. one unit deviate per vessel field ([`Vessel::NAMES`] order), then per servo entry
//!    (a2 rudder, a2 aileron, b2 rudder, b2 aileron), then per surface of the extra servo
//!    bias: uniform on [−1, 1), or standard normal (Box–Muller from two uniforms) clamped
//!    to ±3;
//! 5. with a wind-sea spreading drawn from a range ([`SeaSpreading::Cos2sRange`]): s,
//!    `lo + (hi − lo) u`;
//! 6. with a swell ([`SwellDistribution`]): its Hs, peak period and direction, each
//!    `lo + (hi − lo) u`, then the seed of its phases (a `u64`).
//!
//! 7. the seed of the run's sensor noise (a `u64`, MODEL.md §13), always drawn and last.
//!
//! Steps 5 and 6 are taken only when the batch has those features, and nothing reads
//! step 7 without sensors, so a batch without them draws exactly what it drew before
//! they existed (and its runs are bitwise the same).
//!
//! Every draw is taken whether or not it is used, so a run's values depend on
//! (seed, index) alone: not on the thread count, the chunking or the other runs. The
//! plant is the configuration's plant times (1 + rel · deviate) field by field; the
//! controllers keep the configuration's nominal `vessel` and `servo`.
mod distributions;
#[cfg(test)]
mod tests;

pub use distributions::{
    Distribution, SeaDistribution, SeaSpectrum, SeaSpreading, SwellDistribution, Uncertainty,
};

use crate::control::CourseSteps;
use crate::error::{check, Error, Result};
use crate::metrics::Metrics;
use crate::model::{Servo, Vessel, AILERON, RUDDER};
use crate::sea::spreading::Spreading;
use crate::sea::{Components, Spectrum};
use crate::sim::{Log, RunOptions, ServoDisturbance, SimConfig, Simulator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Names of the servo entries an uncertainty can perturb, in draw order.
pub const SERVO_FIELDS: [&str; 4] = ["a2_r", "a2_a", "b2_r", "b2_a"];
/// Names of the extra servo bias per surface, in draw order.
pub const BIAS_FIELDS: [&str; 2] = ["d2_bias_r", "d2_bias_a"];
/// Most runs one batch may index (run indices are below this).
pub const MAX_RUNS: u64 = 1 << 40;
/// Most threads of a batch pool.
pub const MAX_WORKERS: usize = 1024;
/// Threads of a batch when none are asked for.
pub const DEFAULT_WORKERS: usize = 1;
/// Seed of a batch when none is given.
pub const DEFAULT_SEED: u64 = 0;
/// Slow samples kept per run when trajectories are asked for without a `decimate`
/// (the Python `monte_carlo(keep="trajectories")`): every 10th, 10 Hz at T_s = 10 ms.
pub const DEFAULT_TRAJECTORY_DECIMATE: usize = 10;

/// Everything a batch needs; plain data, cheap to copy to every thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchSpec {
    /// The closed loop: controllers, gains, rates, nominal model; its plant is the centre
    /// of the uncertainty.
    pub config: SimConfig,
    /// Sea states (None: calm water).
    pub sea: Option<SeaDistribution>,
    /// Plant uncertainty.
    pub uncertainty: Uncertainty,
    /// Course command, rad.
    pub course: f64,
    /// Later course commands of every run ([`RunOptions::course_steps`]; none by default).
    pub course_steps: CourseSteps,
    /// Simulated time per run, s.
    pub duration: f64,
    /// Servo disturbance of every run (the drawn bias adds to its bias).
    pub disturbance: ServoDisturbance,
    /// Seed of the batch.
    pub seed: u64,
    /// Keep every `decimate`-th slow sample of each run (0: metrics only).
    pub decimate: usize,
}

/// What run `index` of a batch draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// Significant height, m.
    pub hs: f64,
    /// Direction of travel of the waves, deg.
    pub direction_deg: f64,
    /// Seed of the wave phases.
    pub phase_seed: u64,
    /// The run's plant vessel.
    pub vessel: Vessel,
    /// The run's plant servo.
    pub servo: Servo,
    /// The run's servo disturbance (the batch's plus the drawn bias).
    pub disturbance: ServoDisturbance,
    /// The wind sea's spreading (None: long-crested).
    pub spreading: Option<Spreading>,
    /// The swell's draws (None: no swell).
    pub swell: Option<SwellDraw>,
    /// Seed of the run's sensor noise (unused when the configuration has no sensors).
    pub noise_seed: u64,
}

/// What run `index` draws for its swell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwellDraw {
    /// Significant height, m.
    pub hs: f64,
    /// JONSWAP peak period, s.
    pub tp: f64,
    /// Direction of travel, deg from north towards east (absolute, the relative offset
    /// added when the distribution's is relative).
    pub direction_deg: f64,
    /// Seed of the swell's phases.
    pub phase_seed: u64,
}

impl Draw {
    /// The drawn value called `name`: `hs`, `direction_deg`, a vessel field
    /// ([`Vessel::NAMES`]), a servo entry ([`SERVO_FIELDS`]) or a bias
    /// ([`BIAS_FIELDS`]), or a short-crested/combined sea's draw (`spreading_s`,
    /// `swell_hs`, `swell_tp`, `swell_direction_deg`; NaN when the run has none); None for
    /// another name.
    pub fn value(&self, name: &str) -> Option<f64> {
        let s = &self.servo;
        let servo = [s.a2[RUDDER], s.a2[AILERON], s.b2[RUDDER], s.b2[AILERON]];
        let bias = self.disturbance.bias;
        let find = |names: &[&str], values: &[f64]| {
            names.iter().position(|n| *n == name).map(|i| values[i])
        };
        match name {
            "hs" => Some(self.hs),
            "direction_deg" => Some(self.direction_deg),
            // the short-crested and combined seas' draws: NaN where the run has none
            "spreading_s" => Some(match self.spreading {
                Some(Spreading::Cos2s(s)) => s,
                _ => f64::NAN,
            }),
            "swell_hs" => Some(self.swell.map_or(f64::NAN, |s| s.hs)),
            "swell_tp" => Some(self.swell.map_or(f64::NAN, |s| s.tp)),
            "swell_direction_deg" => Some(self.swell.map_or(f64::NAN, |s| s.direction_deg)),
            _ => find(&Vessel::<f64>::NAMES, &self.vessel.to_array())
                .or_else(|| find(&SERVO_FIELDS, &servo))
                .or_else(|| find(&BIAS_FIELDS, &bias)),
        }
    }
}

/// The outcome of one run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Run index in the batch.
    pub index: u64,
    /// Its draws.
    pub draw: Draw,
    /// Its metrics (NaN, duration 0, when the drawn plant was refused).
    pub metrics: Metrics,
    /// When it diverged, if it did (0 when the drawn plant was refused).
    pub diverged_at: Option<f64>,
    /// Why.
    pub reason: Option<String>,
    /// The decimated log, when the batch keeps trajectories.
    pub log: Option<Log>,
}

impl BatchSpec {
    /// The keys of the Python batch-spec dict (`servo_disturbance` is
    /// [`disturbance`](Self::disturbance)).
    pub const KEYS: [&'static str; 9] = [
        "config",
        "sea",
        "uncertainty",
        "course",
        "course_steps",
        "duration",
        "servo_disturbance",
        "seed",
        "decimate",
    ];

    /// A batch of runs to `course` (rad) for `duration` (s) of `config`, in calm water,
    /// without uncertainty or disturbance, seed [`DEFAULT_SEED`], metrics only.
    pub fn new(config: SimConfig, course: f64, duration: f64) -> Self {
        Self {
            config,
            sea: None,
            uncertainty: Uncertainty::default(),
            course,
            course_steps: CourseSteps::NONE,
            duration,
            disturbance: ServoDisturbance::default(),
            seed: DEFAULT_SEED,
            decimate: 0,
        }
    }

    /// The drawn parameters worth reporting, in [`Draw::value`]'s names: Hs, direction,
    /// and each field the uncertainty moves (non-zero width and, for relative ones, a
    /// non-zero centre).
    pub fn reported_fields(&self) -> Vec<&'static str> {
        let u = &self.uncertainty;
        let centre = self.config.plant_vessel.to_array();
        let vessel = Vessel::<f64>::NAMES
            .iter()
            .zip(centre.iter().zip(u.vessel))
            .filter(|(_, (&c, rel))| *rel > 0.0 && c != 0.0);
        let servo = SERVO_FIELDS.iter().zip(u.servo).filter(|(_, r)| *r > 0.0);
        let bias = BIAS_FIELDS.iter().zip(u.bias).filter(|(_, w)| *w > 0.0);
        // the short-crested and combined seas' draws, only when the batch has them
        let spread = self.sea.as_ref().and_then(|sea| match sea.spreading {
            Some(SeaSpreading::Cos2sRange { .. }) => Some("spreading_s"),
            _ => None,
        });
        let swell = self
            .sea
            .as_ref()
            .filter(|sea| sea.swell.is_some())
            .map(|_| ["swell_hs", "swell_tp", "swell_direction_deg"]);
        ["hs", "direction_deg"]
            .into_iter()
            .chain(vessel.map(|(n, _)| *n))
            .chain(servo.map(|(n, _)| *n))
            .chain(bias.map(|(n, _)| *n))
            .chain(spread)
            .chain(swell.into_iter().flatten())
            .collect()
    }

    /// Checks the configuration, the run options, the sea and the uncertainty.
    pub fn validate(&self) -> Result<()> {
        let sim = Simulator::new(self.config)?;
        sim.check_options(&self.options(self.disturbance, 0))?;
        if let Some(sea) = &self.sea {
            sea.validate()?;
        }
        self.uncertainty.validate()
    }

    fn options(&self, disturbance: ServoDisturbance, noise_seed: u64) -> RunOptions {
        RunOptions {
            course: self.course,
            course_steps: self.course_steps,
            duration: self.duration,
            disturbance,
            decimate: self.decimate,
            noise_seed,
            ..Default::default()
        }
    }

    /// The draws of run `index` (see the module documentation for the order).
    pub fn draw(&self, index: u64) -> Draw {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(index);
        let (u_hs, u_dir) = (rng.random::<f64>(), rng.random::<f64>());
        let phase_seed = rng.random::<u64>();
        let (hs, direction_deg) = match &self.sea {
            Some(s) => (
                s.hs.0 + (s.hs.1 - s.hs.0) * u_hs,
                s.direction_deg.0 + (s.direction_deg.1 - s.direction_deg.0) * u_dir,
            ),
            None => (0.0, 0.0),
        };
        let u = &self.uncertainty;
        let dist = u.distribution;
        let mut v = self.config.plant_vessel.to_array();
        for (x, rel) in v.iter_mut().zip(u.vessel) {
            *x *= 1.0 + rel * dist.deviate(&mut rng);
        }
        let base = self.config.plant_servo;
        let mut s = [
            base.a2[RUDDER],
            base.a2[AILERON],
            base.b2[RUDDER],
            base.b2[AILERON],
        ];
        for (x, rel) in s.iter_mut().zip(u.servo) {
            *x *= 1.0 + rel * dist.deviate(&mut rng);
        }
        let mut disturbance = self.disturbance;
        for (b, width) in disturbance.bias.iter_mut().zip(u.bias) {
            *b += width * dist.deviate(&mut rng);
        }
        // the draws of short-crested and combined seas: after every earlier one, and only
        // when used, so batches without them are unchanged
        let uniform =
            |(lo, hi): (f64, f64), rng: &mut ChaCha8Rng| lo + (hi - lo) * rng.random::<f64>();
        let spreading = self.sea.and_then(|s| s.spreading).map(|sp| match sp {
            SeaSpreading::Fixed(f) => f,
            SeaSpreading::Cos2sRange { .. } => sp.at(rng.random::<f64>()),
        });
        let swell = self.sea.and_then(|s| s.swell).map(|sw| {
            let hs = uniform(sw.hs, &mut rng);
            let tp = uniform(sw.tp, &mut rng);
            let offset = uniform(sw.direction_deg, &mut rng);
            SwellDraw {
                hs,
                tp,
                direction_deg: if sw.relative {
                    direction_deg + offset
                } else {
                    offset
                },
                phase_seed: rng.random::<u64>(),
            }
        });
        // the seed of the run's sensor noise: always drawn, and last
        let noise_seed = rng.random::<u64>();
        Draw {
            hs,
            direction_deg,
            phase_seed,
            vessel: Vessel::from_array(v),
            servo: Servo {
                a2: [s[0], s[1]], // SERVO_FIELDS order
                b2: [s[2], s[3]],
            },
            disturbance,
            spreading,
            swell,
            noise_seed,
        }
    }

    /// The sea of a draw (calm water for Hs = 0 or no sea distribution): the wind sea,
    /// spread when the distribution spreads it, then its swell's components.
    pub fn components(&self, d: &Draw) -> Result<Components> {
        let wind = match &self.sea {
            Some(s) if d.hs > 0.0 => Components::equal_energy_spread(
                s.spectrum.at(d.hs),
                d.hs,
                s.n_components,
                d.direction_deg.to_radians(),
                d.phase_seed,
                s.scale_to_hs,
                d.spreading,
            )?,
            _ => Components::default(),
        };
        match (self.sea.and_then(|s| s.swell), d.swell) {
            (Some(sw), Some(x)) if x.hs > 0.0 => {
                let swell = Components::equal_energy_spread(
                    Spectrum::Jonswap {
                        tp: x.tp,
                        gamma: sw.gamma,
                    },
                    x.hs,
                    sw.n_components,
                    x.direction_deg.to_radians(),
                    x.phase_seed,
                    true,
                    sw.spreading,
                )
                .map_err(|e| e.in_scope("swell"))?;
                Components::combine(&[wind, swell])
            }
            _ => Ok(wind),
        }
    }

    /// Runs run `index` (its draws, its sea, its plant). A refused plant or sea is an
    /// outcome (diverged at t = 0 with the reason), not an error.
    pub fn run_one(&self, index: u64) -> RunOutcome {
        self.run_one_with(index, &AtomicBool::new(false))
            .expect("never cancelled")
    }

    /// [`run_one`](Self::run_one), giving up (None) soon after `cancel` is set.
    pub fn run_one_with(&self, index: u64, cancel: &AtomicBool) -> Option<RunOutcome> {
        let draw = self.draw(index);
        let cfg = SimConfig {
            plant_vessel: draw.vessel,
            plant_servo: draw.servo,
            ..self.config
        };
        let result = Simulator::new(cfg).and_then(|sim| {
            let sea = self.components(&draw)?;
            sim.run_with::<f64>(
                &self.options(draw.disturbance, draw.noise_seed),
                &sea,
                &mut || cancel.load(Ordering::Relaxed),
            )
        });
        Some(match result {
            Err(Error::Cancelled) => return None,
            Ok(mut log) => {
                let (metrics, diverged_at, reason) =
                    (log.metrics, log.diverged_at, log.diverged_reason.take());
                let log = if self.decimate > 0 { Some(log) } else { None };
                RunOutcome {
                    index,
                    draw,
                    metrics,
                    diverged_at,
                    reason,
                    log,
                }
            }
            Err(e) => RunOutcome {
                index,
                draw,
                metrics: crate::metrics::MetricsAcc::new(0.0, 0.0).finish(), // NaN, duration 0
                diverged_at: Some(0.0),
                reason: Some(format!("refused draw: {e}")),
                log: if self.decimate > 0 {
                    Some(Log::default())
                } else {
                    None
                },
            },
        })
    }
}

/// Runs `start..end` of the batch on a local pool of `workers` threads (not rayon's
/// global pool, so the count is honoured), in index order. The results do not depend
/// on `workers`.
pub fn run_range(
    spec: &BatchSpec,
    range: core::ops::Range<u64>,
    workers: usize,
) -> Result<Vec<RunOutcome>> {
    run_range_with(spec, range, workers, &AtomicBool::new(false))
}

/// [`run_range`] that stops soon after `cancel` is set (each run polls it every
/// [`CANCEL_EVERY`](crate::sim::CANCEL_EVERY) ticks) and then returns
/// [`Error::Cancelled`]; its worker threads have ended when it returns.
pub fn run_range_with(
    spec: &BatchSpec,
    range: core::ops::Range<u64>,
    workers: usize,
    cancel: &AtomicBool,
) -> Result<Vec<RunOutcome>> {
    spec.validate()?;
    check(
        "start",
        range.start as f64,
        range.start <= range.end,
        "<= stop",
    )?;
    check(
        "stop",
        range.end as f64,
        range.end <= MAX_RUNS,
        "at most 2**40",
    )?;
    check(
        "workers",
        workers as f64,
        (1..=MAX_WORKERS).contains(&workers),
        "between 1 and 1024",
    )?;
    if workers == 1 {
        return range
            .map(|i| spec.run_one_with(i, cancel))
            .collect::<Option<Vec<_>>>()
            .ok_or(Error::Cancelled);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .map_err(|_| {
            Error::invalid(
                "workers",
                workers as f64,
                "a thread count the system can start",
            )
        })?;
    let (start, end) = (range.start as usize, range.end as usize); // an indexed (ordered) range
    let out = pool.install(|| {
        (start..end)
            .into_par_iter()
            .map(|i| spec.run_one_with(i as u64, cancel))
            .collect::<Option<Vec<_>>>()
    });
    drop(pool); // its threads end here, before the caller hears of a cancellation
    out.ok_or(Error::Cancelled)
}
