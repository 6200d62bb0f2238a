//! Run metrics, accumulated tick by tick so that a batch needs no stored trajectory.
//! Angles in degrees, times in seconds. Every metric uses the slow-rate samples of
//! MODEL.md §9's logging rule, so it can be recomputed from a [`Log`](crate::sim::Log)
//! and the run's course commands.
//!
//! ψ_c below is the command in force at each sample: the run's `course`, and with
//! [`CourseSteps`] the course of the last step whose t_s has come (the engine's rule,
//! [`CourseSchedule`], which hands each step to [`MetricsAcc::step_to`] at the sample it
//! takes effect), so every metric that compares with the command compares with the one
//! the vessel was steering to at that sample.
//!
//! - heading error: ψ_d − ψ wrapped to [−180°, 180°) (tracking of the reference);
//! - settling time: first sample time after which |ψ_c − ψ| stays within
//!   [`SETTLING_BAND_DEG`] (1°) of the command (NaN if it is outside at the end); with
//!   course steps, a sample at or after the last step's time: a step starts the settling
//!   anew, and the time is still counted from t = 0 (subtract the last t_s for the time
//!   the last manoeuvre took);
//! - final heading error: ψ_c − ψ at the last sample, against the command then in force;
//! - steady-state heading error: rms of ψ_c − ψ over the last quarter of the run, each
//!   sample against the command in force at it (a step inside the last quarter brings its
//!   turn into it);
//! - the flap-limit metrics of MODEL.md §12 ([`LimitMetrics`], per servo substep: the
//!   fast-rate log's samples after the first), after the twelve above;
//! - seakeeping and autopilot measures, appended after those (slow samples unless said):
//!   `rms_roll_rate_deg_s`/`max_roll_rate_deg_s` (φ̇); `rms_delta_rate_r_deg_s`/`_a_`
//!   (δ̇ of each surface at t_k); `rms_delta_r_deg`/`_a_` (δ); `max_u_c_r`/`_a` (max |u_c|
//!   over *every* fast substep, not only the logged first of each tick: the "control
//!   amplitude" of the paper's claims, MODEL.md §15); `max_roll_turn_deg` (max |φ| over the
//!   samples at which the reference is still turning, |ψ_d − ψ_c| > [`TURN_BAND_DEG`]; 0
//!   if it never is, e.g. course keeping); `koyama_cost`, a Koyama-type autopilot cost
//!   J = mean over the samples of (e_ψ² + λ δ_R² + λ_φ φ²), deg², with e_ψ = ψ_d − ψ
//!   wrapped as the heading error above, λ = [`KOYAMA_LAMBDA`] and λ_φ =
//!   [`KOYAMA_ROLL_WEIGHT`] (the mean of J = (1/T)∫(e² + λδ²)dt of Koyama (1967), as used
//!   in the ship-autopilot literature, e.g. Fossen, *Handbook of Marine Craft
//!   Hydrodynamics and Motion Control*, ch. 12); `rms_u_c_fast_r`/`_a` (rms u_c over
//!   *every* fast substep: the control energy of the paper's claim 4b, which `rms_u_c_r`
//!   from each tick's first u_c overstates under a zero-order hold, MODEL.md §15);
//! - the faults' counts of MODEL.md §18: `held_ticks_slow` (ticks whose faulty
//!   sample the slow controller refused, holding its last δ_cmd; without an estimator)
//!   and `rejected_roll`/`_yaw`/`_roll_rate`/`_yaw_rate` (samples the slow estimator left
//!   out, non-finite or gated); 0 when there is nothing to count;
//! - `rms_delta_rate_deg_s`, the flap activity of both surfaces at the slow samples:
//!   √((rms_delta_rate_r_deg_s² + rms_delta_rate_a_deg_s²)/2);
//! - last, `rms_delta_rate_fast_deg_s`, the same rms of δ̇ over both surfaces taken at
//!   *every* fast substep (the engine fills it in): a fast loop can move its flaps inside
//!   each tick and have them at rest at t_k, which the slow samples cannot see (each
//!   metric is appended at the end, so that every older column keeps its position).

#[cfg(doc)]
use crate::control::{CourseSchedule, CourseSteps};
use crate::plant::flap_limits::{LimitMetrics, LIMIT_METRIC_NAMES};

/// Start of the steady-state window as a fraction of the run: samples with
/// t ≥ `STEADY_WINDOW` · duration (the last quarter).
pub const STEADY_WINDOW: f64 = 0.75;

/// Settling band, deg: a run has settled once |ψ_c − ψ| stays within it for good.
pub const SETTLING_BAND_DEG: f64 = 1.0;

/// Band of the turn, deg: `max_roll_turn_deg` takes the samples with |ψ_d − ψ_c| above it.
pub const TURN_BAND_DEG: f64 = 1.0;

/// λ of the Koyama-type cost, weight of δ_R² against e_ψ² (both deg²). \[assumed\] 0.1:
/// the value usually quoted with Koyama's (1967) criterion in the autopilot literature
/// (which could not be checked against the original here); it makes 1° of rudder cost as
/// much as 0.32° of heading error, a rudder that works about three times as hard as the
/// heading wanders.
pub const KOYAMA_LAMBDA: f64 = 0.1;

/// λ_φ of the Koyama-type cost, weight of φ² (deg²): 0, Koyama's criterion has no roll
/// term; a roll-sensitive cost (the hydrofoil's comfort) can be formed from the metrics
/// in Python as `koyama_cost + λ_φ · rms_roll_deg²`.
pub const KOYAMA_ROLL_WEIGHT: f64 = 0.0;

/// How many metrics a run has.
pub const N_METRICS: usize = 37;

/// Names of the metrics, in [`Metrics::to_array`] order ([`LIMIT_METRIC_NAMES`] from the
/// 13th, then the seakeeping and autopilot measures, the faults' counts, and the newest
/// last).
pub const METRIC_NAMES: [&str; N_METRICS] = [
    "rms_heading_error_deg",
    "max_heading_error_deg",
    "rms_roll_deg",
    "max_roll_deg",
    "max_delta_r_deg",
    "max_delta_a_deg",
    "rms_u_c_r",
    "rms_u_c_a",
    "settling_time_s",
    "final_heading_error_deg",
    "steady_rms_heading_error_deg",
    "duration_s",
    LIMIT_METRIC_NAMES[0],
    LIMIT_METRIC_NAMES[1],
    LIMIT_METRIC_NAMES[2],
    LIMIT_METRIC_NAMES[3],
    LIMIT_METRIC_NAMES[4],
    LIMIT_METRIC_NAMES[5],
    "rms_roll_rate_deg_s",
    "max_roll_rate_deg_s",
    "rms_delta_rate_r_deg_s",
    "rms_delta_rate_a_deg_s",
    "rms_delta_r_deg",
    "rms_delta_a_deg",
    "max_u_c_r",
    "max_u_c_a",
    "max_roll_turn_deg",
    "koyama_cost",
    "rms_u_c_fast_r",
    "rms_u_c_fast_a",
    "held_ticks_slow",
    "rejected_roll",
    "rejected_yaw",
    "rejected_roll_rate",
    "rejected_yaw_rate",
    "rms_delta_rate_deg_s",
    "rms_delta_rate_fast_deg_s",
];

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// rms of ψ_d − ψ, deg.
    pub rms_heading_error_deg: f64,
    /// max |ψ_d − ψ|, deg.
    pub max_heading_error_deg: f64,
    /// rms roll, deg.
    pub rms_roll_deg: f64,
    /// max |roll|, deg.
    pub max_roll_deg: f64,
    /// max |δ_R|, deg.
    pub max_delta_r_deg: f64,
    /// max |δ_A|, deg.
    pub max_delta_a_deg: f64,
    /// rms u_c rudder.
    pub rms_u_c_r: f64,
    /// rms u_c aileron.
    pub rms_u_c_a: f64,
    /// Settling time to within 1° of the command, s (NaN if not settled).
    pub settling_time_s: f64,
    /// ψ_c − ψ at the last sample, deg.
    pub final_heading_error_deg: f64,
    /// rms of ψ_c − ψ over the last quarter, deg.
    pub steady_rms_heading_error_deg: f64,
    /// Simulated time covered, s (shorter than asked when the run diverged).
    pub duration_s: f64,
    /// The flap-limit metrics of MODEL.md §12 (0 fractions without limits).
    pub limits: LimitMetrics,
    /// rms roll rate, deg/s.
    pub rms_roll_rate_deg_s: f64,
    /// max |roll rate|, deg/s.
    pub max_roll_rate_deg_s: f64,
    /// rms δ̇_R, δ̇_A at the slow samples, deg/s.
    pub rms_delta_rate_deg_s: [f64; 2],
    /// rms δ_R, δ_A, deg.
    pub rms_delta_deg: [f64; 2],
    /// max |u_c| of each surface over every fast substep (the engine fills them in).
    pub max_u_c: [f64; 2],
    /// max |roll| while |ψ_d − ψ_c| > [`TURN_BAND_DEG`], deg (0 if never).
    pub max_roll_turn_deg: f64,
    /// mean of e_ψ² + [`KOYAMA_LAMBDA`] δ_R² + [`KOYAMA_ROLL_WEIGHT`] φ², deg².
    pub koyama_cost: f64,
    /// rms u_c of each surface over every fast substep (the engine fills them in).
    pub rms_u_c_fast: [f64; 2],
    /// Ticks whose faulty sample the slow controller refused (MODEL.md §18; the engine
    /// fills it in).
    pub held_ticks_slow: f64,
    /// Samples of [φ, ψ, p, r] the slow estimator left out (§18; the engine fills them in).
    pub rejected: [f64; 4],
    /// rms δ̇ over both surfaces at every fast substep, deg/s (the engine fills it in).
    pub rms_delta_rate_fast_deg_s: f64,
}

impl Metrics {
    /// Values in [`METRIC_NAMES`] order.
    pub fn to_array(&self) -> [f64; N_METRICS] {
        let l = self.limits.to_array();
        [
            self.rms_heading_error_deg,
            self.max_heading_error_deg,
            self.rms_roll_deg,
            self.max_roll_deg,
            self.max_delta_r_deg,
            self.max_delta_a_deg,
            self.rms_u_c_r,
            self.rms_u_c_a,
            self.settling_time_s,
            self.final_heading_error_deg,
            self.steady_rms_heading_error_deg,
            self.duration_s,
            l[0],
            l[1],
            l[2],
            l[3],
            l[4],
            l[5],
            self.rms_roll_rate_deg_s,
            self.max_roll_rate_deg_s,
            self.rms_delta_rate_deg_s[0],
            self.rms_delta_rate_deg_s[1],
            self.rms_delta_deg[0],
            self.rms_delta_deg[1],
            self.max_u_c[0],
            self.max_u_c[1],
            self.max_roll_turn_deg,
            self.koyama_cost,
            self.rms_u_c_fast[0],
            self.rms_u_c_fast[1],
            self.held_ticks_slow,
            self.rejected[0],
            self.rejected[1],
            self.rejected[2],
            self.rejected[3],
            self.rms_delta_rate_both_deg_s(),
            self.rms_delta_rate_fast_deg_s,
        ]
    }

    /// `rms_delta_rate_deg_s`: the rms flap rate over both surfaces' slow samples,
    /// √((δ̇_R,rms² + δ̇_A,rms²)/2), deg/s (derived, so that it is never out of step with the
    /// two it is made of).
    pub fn rms_delta_rate_both_deg_s(&self) -> f64 {
        let [r, a] = self.rms_delta_rate_deg_s;
        ((r * r + a * a) / 2.0).sqrt()
    }
}

/// Streaming accumulator of [`Metrics`].
#[derive(Debug, Clone)]
pub struct MetricsAcc {
    /// ψ_c in force, rad.
    command: f64,
    steady_from: f64,
    n: usize,
    sum_e2: f64,
    max_e: f64,
    sum_roll2: f64,
    max_roll: f64,
    max_delta: [f64; 2],
    sum_u2: [f64; 2],
    settled_since: Option<f64>,
    last_err: f64,
    last_t: f64,
    n_steady: usize,
    sum_steady2: f64,
    sum_rate2: f64,
    max_rate: f64,
    sum_delta_rate2: [f64; 2],
    sum_delta2: [f64; 2],
    max_roll_turn: f64,
    sum_koyama: f64,
}

impl MetricsAcc {
    /// For a run towards `command` (rad) lasting `duration` (s).
    pub fn new(command: f64, duration: f64) -> Self {
        Self {
            command,
            steady_from: STEADY_WINDOW * duration,
            n: 0,
            sum_e2: 0.0,
            max_e: 0.0,
            sum_roll2: 0.0,
            max_roll: 0.0,
            max_delta: [0.0; 2],
            sum_u2: [0.0; 2],
            settled_since: None,
            last_err: f64::NAN,
            last_t: 0.0,
            n_steady: 0,
            sum_steady2: 0.0,
            sum_rate2: 0.0,
            max_rate: 0.0,
            sum_delta_rate2: [0.0; 2],
            sum_delta2: [0.0; 2],
            max_roll_turn: 0.0,
            sum_koyama: 0.0,
        }
    }

    /// From the next sample on, the command is `course` (rad): a course step took effect
    /// there ([`Sample::course_step`](crate::sim::Sample::course_step)). Settling is
    /// judged after the last step, so a step starts it anew, even one to the course
    /// already in force.
    #[inline]
    pub fn step_to(&mut self, course: f64) {
        self.command = course;
        self.settled_since = None;
    }

    /// One logged sample with the rates the seakeeping measures need: time, (roll, heading,
    /// roll rate) (rad, rad/s), reference heading (rad), δ (rad), δ̇ (rad/s), u_c.
    #[inline]
    pub fn push(
        &mut self,
        t: f64,
        [roll, yaw, roll_rate]: [f64; 3],
        yaw_ref: f64,
        delta: [f64; 2],
        delta_rate: [f64; 2],
        u_c: [f64; 2],
    ) {
        let e = crate::real::wrap_pi(yaw_ref - yaw).to_degrees();
        self.n += 1;
        self.sum_e2 += e * e;
        self.max_e = self.max_e.max(e.abs());
        let r = roll.to_degrees();
        self.sum_roll2 += r * r;
        self.max_roll = self.max_roll.max(r.abs());
        for i in 0..2 {
            self.max_delta[i] = self.max_delta[i].max(delta[i].to_degrees().abs());
            self.sum_u2[i] += u_c[i] * u_c[i];
            let (d, dr) = (delta[i].to_degrees(), delta_rate[i].to_degrees());
            self.sum_delta2[i] += d * d;
            self.sum_delta_rate2[i] += dr * dr;
        }
        let p = roll_rate.to_degrees();
        self.sum_rate2 += p * p;
        self.max_rate = self.max_rate.max(p.abs());
        if crate::real::wrap_pi(yaw_ref - self.command)
            .to_degrees()
            .abs()
            > TURN_BAND_DEG
        {
            self.max_roll_turn = self.max_roll_turn.max(r.abs());
        }
        let dr = delta[0].to_degrees();
        self.sum_koyama += e * e + KOYAMA_LAMBDA * dr * dr + KOYAMA_ROLL_WEIGHT * r * r;
        let ec = (self.command - yaw).to_degrees();
        if ec.abs() <= SETTLING_BAND_DEG {
            if self.settled_since.is_none() {
                self.settled_since = Some(t);
            }
        } else {
            self.settled_since = None;
        }
        if t >= self.steady_from - 1e-9 {
            self.n_steady += 1;
            self.sum_steady2 += ec * ec;
        }
        self.last_err = ec;
        self.last_t = t;
    }

    /// The metrics so far (NaN everywhere for no samples).
    pub fn finish(&self) -> Metrics {
        if self.n == 0 {
            return Metrics {
                rms_heading_error_deg: f64::NAN,
                max_heading_error_deg: f64::NAN,
                rms_roll_deg: f64::NAN,
                max_roll_deg: f64::NAN,
                max_delta_r_deg: f64::NAN,
                max_delta_a_deg: f64::NAN,
                rms_u_c_r: f64::NAN,
                rms_u_c_a: f64::NAN,
                settling_time_s: f64::NAN,
                final_heading_error_deg: f64::NAN,
                steady_rms_heading_error_deg: f64::NAN,
                duration_s: 0.0,
                limits: LimitMetrics {
                    stop_fraction_r: f64::NAN,
                    stop_fraction_a: f64::NAN,
                    rate_limit_fraction_r: f64::NAN,
                    rate_limit_fraction_a: f64::NAN,
                    max_delta_rate_r_deg_s: f64::NAN,
                    max_delta_rate_a_deg_s: f64::NAN,
                },
                rms_roll_rate_deg_s: f64::NAN,
                max_roll_rate_deg_s: f64::NAN,
                rms_delta_rate_deg_s: [f64::NAN; 2],
                rms_delta_deg: [f64::NAN; 2],
                max_u_c: [f64::NAN; 2],
                max_roll_turn_deg: f64::NAN,
                koyama_cost: f64::NAN,
                rms_u_c_fast: [f64::NAN; 2],
                held_ticks_slow: 0.0,
                rejected: [0.0; 4],
                rms_delta_rate_fast_deg_s: f64::NAN,
            };
        }
        let n = self.n as f64;
        Metrics {
            rms_heading_error_deg: (self.sum_e2 / n).sqrt(),
            max_heading_error_deg: self.max_e,
            rms_roll_deg: (self.sum_roll2 / n).sqrt(),
            max_roll_deg: self.max_roll,
            max_delta_r_deg: self.max_delta[0],
            max_delta_a_deg: self.max_delta[1],
            rms_u_c_r: (self.sum_u2[0] / n).sqrt(),
            rms_u_c_a: (self.sum_u2[1] / n).sqrt(),
            settling_time_s: self.settled_since.unwrap_or(f64::NAN),
            final_heading_error_deg: self.last_err,
            steady_rms_heading_error_deg: if self.n_steady > 0 {
                (self.sum_steady2 / self.n_steady as f64).sqrt()
            } else {
                f64::NAN
            },
            duration_s: self.last_t,
            limits: LimitMetrics::default(), // the plant's counters fill them in
            rms_roll_rate_deg_s: (self.sum_rate2 / n).sqrt(),
            max_roll_rate_deg_s: self.max_rate,
            rms_delta_rate_deg_s: self.sum_delta_rate2.map(|s| (s / n).sqrt()),
            rms_delta_deg: self.sum_delta2.map(|s| (s / n).sqrt()),
            max_u_c: [0.0; 2], // the engine's substeps fill them in
            max_roll_turn_deg: self.max_roll_turn,
            koyama_cost: self.sum_koyama / n,
            rms_u_c_fast: [0.0; 2], // the engine's substeps fill them in
            held_ticks_slow: 0.0,   // the engine fills it in
            rejected: [0.0; 4],     // the engine fills them in
            rms_delta_rate_fast_deg_s: 0.0, // the engine's substeps fill it in
        }
    }
}
