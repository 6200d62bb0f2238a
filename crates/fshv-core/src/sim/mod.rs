//! The multi-rate closed loop of MODEL.md §9 and its logging (std).
//!
//! One slow tick, t_k = k T_s, m even, T_f = T_s/m:
//! 1. the slow controller samples the vessel and gives δ_cmd, held for the tick;
//! 2. for j = 0..m−1 the fast controller samples (δ, δ̇) at t_k + j T_f and gives u_c,
//!    held; one RK4 step of T_f advances the servo, d2 at the stage times;
//! 3. one RK4 step of T_s advances the vessel, its stages using δ at t_k, t_k + T_s/2
//!    (twice) and t_k + T_s from step 2, the waves evaluated at every stage;
//! 4. one RK4 step advances the reference model.
//!
//! Sample k of the log holds the states at t_k, what the controllers computed at t_k
//! (δ_cmd, the tick's first u_c and its f̂2, k1, ψ_d) and τ_w at t_k. A run stops at the
//! first tick whose state is non-finite, rolls past 90° or makes B̄ singular: the log
mod config;
mod engine;
mod log;
mod plant;
#[cfg(test)]
mod tests;

pub use config::*;
pub use engine::Engine;
// the HIL server and client run the configured controllers outside `Engine`
pub(crate) use engine::{measure_fast, Fast, Slow};
pub use log::{
    Column, Estimated, EstimatedLog, FastLog, Log, Sample, Stop, BYTES_PER_FAST_SAMPLE,
    BYTES_PER_SAMPLE, FAST_LOG_COLUMNS, LOG_COLUMNS,
};
pub use plant::Plant;

use crate::control::{EstimatorMatrices, EstimatorParams};
use crate::error::{check, Error, Result};
use crate::metrics::MetricsAcc;
use crate::model::VesselModel;
use crate::real::Real;
use crate::sea::{Components, WaveField};

/// A validated closed loop, reusable for any number of runs (and shareable across threads).
#[derive(Debug, Clone)]
pub struct Simulator {
    cfg: SimConfig,
    plant: VesselModel<f64>,
    /// The slow estimator's parameters and matrices (A_d, Q_d, R, P∞ computed once, at
    /// construction: each run starts its filter from them without a DARE).
    estimator: Option<(EstimatorParams<f64>, EstimatorMatrices<f64>)>,
}

impl Simulator {
    /// Validates every part of the configuration; the error names the field and value.
    pub fn new(cfg: SimConfig) -> Result<Self> {
        // Sanity bounds, not stability limits (whether a T_s is stable is the gains' matter,
        // MODEL.md §10): T_s ≤ 10 s is a thousand times the default 0.01 s, so a larger one
        // is a unit mistake (ms given as s); m ≤ 1e5 keeps one tick's work bounded (one
        // servo RK4 step per substep) and T_f = T_s/m well above rounding of t_k + j T_f.
        check(
            "slow_dt",
            cfg.slow_dt,
            cfg.slow_dt > 0.0 && cfg.slow_dt <= 10.0,
            "finite, > 0 and <= 10 (s)",
        )?;
        let m = cfg.fast_substeps;
        check(
            "fast_substeps",
            m as f64,
            m >= 2 && m % 2 == 0 && m <= 100_000,
            "an even integer >= 2 (and <= 100000)",
        )?;
        // Each check once: the controllers' `new` (what firmware calls) check the gains,
        // nominal vessel and servo they use; then the gains of the other pair, so that a
        // configuration is valid whichever pair it names.
        Self::controllers_of::<f64>(&cfg)?;
        engine::check_other_gains(&cfg)?;
        let plant = VesselModel::new_in(cfg.plant_vessel, "plant_vessel")?;
        cfg.plant_servo.validate_in("plant_servo")?;
        cfg.wave_geometry.validate()?;
        cfg.plant_limits
            .validate()
            .map_err(|e| e.in_scope("plant_limits"))?;
        cfg.sensors.validate().map_err(|e| e.in_scope("sensors"))?;
        let estimator = match &cfg.estimator {
            Some(e) => {
                let par = e.params(&cfg)?;
                Some((par, EstimatorMatrices::compute(&par, &cfg.vessel)?))
            }
            None => None,
        };
        Ok(Self {
            cfg,
            plant,
            estimator,
        })
    }

    /// The slow estimator's parameters and matrices (MODEL.md §17), None without one.
    pub fn estimator(&self) -> Option<&(EstimatorParams<f64>, EstimatorMatrices<f64>)> {
        self.estimator.as_ref()
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The simulated vessel (the plant's model, not the controllers').
    pub fn plant_model(&self) -> &VesselModel<f64> {
        &self.plant
    }

    /// The wave moments of the sea `sea` on this plant (for [`Plant::new`]).
    pub fn wave_field(&self, sea: &Components) -> Result<WaveField> {
        WaveField::new(sea, &self.cfg.wave_geometry, &self.plant)
    }

    /// Checks the options of a run against this configuration.
    pub fn check_options(&self, o: &RunOptions) -> Result<usize> {
        check("course", o.course, true, "finite (rad)")?;
        check(
            "duration",
            o.duration,
            o.duration > 0.0,
            "finite and > 0 (s)",
        )?;
        o.course_steps.before(o.duration)?;
        let n = ticks(o.duration, self.cfg.slow_dt);
        check(
            "duration",
            o.duration,
            n <= MAX_TICKS,
            "at most 200 million slow ticks (duration / slow_dt)",
        )?;
        let substeps = n as f64 * self.cfg.fast_substeps as f64;
        check(
            "duration",
            o.duration,
            substeps <= MAX_SUBSTEPS,
            "at most 1e10 fast substeps (duration / slow_dt * fast_substeps)",
        )?;
        o.disturbance.validate()?;
        let i = &o.initial;
        check(
            "initial.roll",
            i.roll,
            i.roll.abs() < core::f64::consts::FRAC_PI_2,
            "finite and within ±90° (rad)",
        )?;
        check("initial.yaw", i.yaw, true, "finite (rad)")?;
        check("initial.roll_rate", i.roll_rate, true, "finite (rad/s)")?;
        check("initial.yaw_rate", i.yaw_rate, true, "finite (rad/s)")?;
        if let Some(logged) = n.checked_div(o.decimate).map(|k| k + 1) {
            check(
                "duration",
                o.duration,
                logged <= MAX_LOGGED,
                "short enough to log at most 5 million samples: pass a larger decimate",
            )?;
        }
        if o.fast_log {
            let fast = n.saturating_mul(self.cfg.fast_substeps) + 1;
            check("duration", o.duration, fast <= MAX_FAST_LOGGED, "short enough for at most 10 million fast-log samples: turn fast_log off or shorten the run")?;
        }
        Ok(n)
    }

    /// Runs the closed loop in the sea `sea` (empty: calm water).
    pub fn run(&self, o: &RunOptions, sea: &Components) -> Result<Log> {
        self.run_with::<f64>(o, sea, &mut || false)
    }

    /// [`run`](Self::run) with the controllers in precision `T` (e.g. `f32`, as on a
    /// single-precision FPU) while the plant stays in `f64`: measurements are rounded to
    /// `T` on the way in, commands widened on the way out. `run_in::<f64>` is `run`.
    pub fn run_in<T: Real>(&self, o: &RunOptions, sea: &Components) -> Result<Log> {
        self.run_with::<T>(o, sea, &mut || false)
    }

    /// [`run_in`](Self::run_in), asking `cancel()` every [`CANCEL_EVERY`] ticks whether to
    /// give up (e.g. on Ctrl-C); a cancelled run returns [`Error::Cancelled`].
    pub fn run_with<T: Real>(
        &self,
        o: &RunOptions,
        sea: &Components,
        cancel: &mut dyn FnMut() -> bool,
    ) -> Result<Log> {
        let field = self.wave_field(sea)?;
        self.run_field::<T>(o, &field, cancel)
    }

    /// [`run_with`](Self::run_with) in a prepared wave field (of this plant).
    pub(crate) fn run_field<T: Real>(
        &self,
        o: &RunOptions,
        field: &WaveField,
        cancel: &mut dyn FnMut() -> bool,
    ) -> Result<Log> {
        let mut eng = Engine::<T>::new(self, field, o)?; // checks `o`, once per run
        let n = ticks(o.duration, self.cfg.slow_dt);
        let cap = n.checked_div(o.decimate).map_or(0, |k| k + 1);
        let mut log = Log::with_capacity(cap);
        if o.fast_log {
            let nf = n * self.cfg.fast_substeps + 1;
            log.fast = Some(FastLog {
                t: Vec::with_capacity(nf),
                delta: Vec::with_capacity(nf),
                delta_rate: Vec::with_capacity(nf),
                u_c: Vec::with_capacity(nf),
                measured_delta: Vec::with_capacity(nf),
                measured_delta_rate: Vec::with_capacity(nf),
            });
        }
        if self.estimator.is_some() {
            log.estimated = Some(EstimatedLog {
                x: Vec::with_capacity(cap),
                rejected: Vec::with_capacity(cap),
            });
        }
        let mut acc = MetricsAcc::new(o.course, n as f64 * self.cfg.slow_dt);
        for k in 0..=n {
            if k % CANCEL_EVERY == CANCEL_EVERY - 1 && cancel() {
                return Err(Error::Cancelled);
            }
            let res = eng.tick(k == n, log.fast.as_mut());
            let stop = match res {
                Ok((s, stop)) => {
                    if let Some(course) = s.course_step {
                        acc.step_to(course);
                    }
                    acc.push(
                        s.t,
                        [s.x[0], s.x[1], s.x[2]],
                        s.reference.yaw,
                        [s.z1[0], s.z1[1]],
                        [s.z2[0], s.z2[1]],
                        [s.fast.u_c[0], s.fast.u_c[1]],
                    );
                    if o.decimate > 0 && k % o.decimate == 0 {
                        log.push(&s);
                    }
                    stop
                }
                Err(stop) => Some(stop),
            };
            match stop {
                None => {}
                Some(stop) => {
                    log.diverged_at = Some(stop.t);
                    log.diverged_reason = Some(stop.reason);
                    break;
                }
            }
        }
        if let (Some(t_stop), Some(fl)) = (log.diverged_at, log.fast.as_mut()) {
            // keep the fast log to the slow samples kept
            let keep = fl.t.iter().take_while(|&&t| t < t_stop - 1e-12).count();
            fl.t.truncate(keep);
            fl.delta.truncate(keep);
            fl.delta_rate.truncate(keep);
            fl.u_c.truncate(keep);
            fl.measured_delta.truncate(keep);
            fl.measured_delta_rate.truncate(keep);
        }
        log.metrics = acc.finish();
        log.metrics.limits = eng.limit_metrics();
        log.metrics.max_u_c = eng.max_u_c();
        log.metrics.rms_u_c_fast = eng.rms_u_c_fast();
        log.metrics.rms_delta_rate_fast_deg_s = eng.rms_delta_rate_fast_deg_s();
        let (held, rejected) = eng.fault_counts();
        log.metrics.held_ticks_slow = held as f64;
        log.metrics.rejected = rejected.map(|n| n as f64);
        if log.diverged_at.is_some() {
            // a run that stopped early has not settled, whatever its last samples did
            log.metrics.settling_time_s = f64::NAN;
        }
        Ok(log)
    }
}
