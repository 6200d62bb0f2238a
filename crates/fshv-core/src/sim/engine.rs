//! One slow tick of MODEL.md §9 with the controllers: the RISE/DOB pair (eqs. (22)–(25),
//! (37)–(44)) or the state-feedback baseline (MODEL.md §6), dispatched here, and the
//! reference model of MODEL.md §7 (with §16's optional turn limits); the controllers
//! measure through the optional sensor model of MODEL.md §13, with §18's faults, and the
//! slow controller through §17's optional estimator. Without an estimator a slow
//! controller that refuses a faulty (non-finite) sample holds its last δ_cmd (§18).
use super::plant::Ahead;
use super::{
    ControllerKind, Estimated, FastLog, Plant, RunOptions, Sample, SimConfig, Simulator, Stop,
};
use crate::control::{
    cast2, CommandHold, CourseSchedule, Dob, FastOutput, FastParams, Gains, Reference,
    ReferenceModel, Rise, RiseParams, ServoFeedback, SlowEstimator, SlowOutput, StateFeedback,
    StepFast, TurnLimits, VesselMeasurement,
};
use crate::error::Result;
use crate::plant::flap_limits::LimitMetrics;
use crate::plant::sensors::Sensors;
use crate::real::{c, to_f64, Real};
use crate::sea::WaveField;
use nalgebra::Vector2;

pub(crate) enum Slow<T: Real> {
    Rise(Rise<T>),
    Sf(StateFeedback<T>),
}

impl<T: Real> Slow<T> {
    #[inline]
    pub(crate) fn step(
        &mut self,
        y: &VesselMeasurement<T>,
        r: &Reference<T>,
    ) -> Result<SlowOutput<T>> {
        match self {
            Slow::Rise(c) => c.step(y, r),
            Slow::Sf(c) => c.step(y, r),
        }
    }
}

pub(crate) enum Fast<T: Real> {
    Dob(Dob<T>),
    Fb(ServoFeedback<T>),
}

/// Either law behind the same trait: the HIL plant's loop dispatches per substep (the
/// simulator's substeps call each law's own, [`substeps_measured`]).
impl<T: Real> StepFast<T> for Fast<T> {
    #[inline(always)]
    fn step_fast(
        &mut self,
        cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>> {
        match self {
            Fast::Dob(c) => c.step_fast(cmd, z1, z2),
            Fast::Fb(c) => c.step_fast(cmd, z1, z2),
        }
    }
}

impl Simulator {
    /// The controllers of this configuration in precision `T`; for `f64` the casts are
    /// exact, so they are the configured controllers themselves.
    pub(crate) fn controllers<T: Real>(&self) -> Result<(Slow<T>, Fast<T>, ReferenceModel<T>)> {
        Self::controllers_of(&self.cfg)
    }

    /// [`controllers`](Self::controllers) of `cfg`: their `new` check the gains, nominal
    /// vessel and servo they use, the reference model and the limits.
    pub(super) fn controllers_of<T: Real>(
        cfg: &SimConfig,
    ) -> Result<(Slow<T>, Fast<T>, ReferenceModel<T>)> {
        let tf = cfg.slow_dt / cfg.fast_substeps as f64;
        let gains: Gains<T> = cfg.gains.cast();
        let limits = |l: Option<[f64; 2]>| l.map(|l| [c::<T>(l[0]), c::<T>(l[1])]);
        let delta_max = limits(cfg.delta_max);
        let mut fp = FastParams::from_gains(&gains, cfg.servo.cast(), c(tf));
        fp.u_max = limits(cfg.u_max);
        let (slow, fast) = match cfg.controller {
            ControllerKind::RiseDob => {
                let mut rp = RiseParams::from_gains(&gains, c(cfg.slow_dt));
                rp.delta_max = delta_max;
                (
                    Slow::Rise(Rise::new(rp, cfg.vessel.cast())?),
                    Fast::Dob(Dob::new(&fp)?),
                )
            }
            ControllerKind::StateFeedback => (
                Slow::Sf(StateFeedback::new(
                    gains.kp_sf,
                    gains.kd_sf,
                    cfg.vessel.cast(),
                    delta_max,
                )?),
                Fast::Fb(ServoFeedback::new(&fp)?),
            ),
        };
        let turn = TurnLimits {
            r_max: cfg.reference_r_max,
            a_max: cfg.reference_a_max,
        };
        let refm = ReferenceModel::new(c(cfg.reference_wn), c(cfg.reference_zeta), c(cfg.slow_dt))?
            .with_limits(turn.cast())?;
        Ok((slow, fast, refm))
    }
}

impl Simulator {
    /// The sensor model of a run of `o` (MODEL.md §13), its noise keyed by
    /// [`RunOptions::noise_seed`]; None without one (the states are measured exactly and
    /// no random number is drawn). The engine and the HIL plant both take theirs here.
    pub(crate) fn sensors(&self, o: &RunOptions) -> Result<Option<Sensors>> {
        let spec = &self.cfg.sensors;
        if spec.is_identity() {
            return Ok(None);
        }
        Sensors::new(spec, o.noise_seed, self.cfg.slow_dt)
            .map(Some)
            .map_err(|e| e.in_scope("sensors"))
    }

    /// The slow estimator of a run in precision `T`, from the matrices computed at
    /// construction (MODEL.md §17); None without one.
    pub(crate) fn slow_estimator<T: Real>(&self) -> Result<Option<SlowEstimator<T>>> {
        self.estimator
            .as_ref()
            .map(|(par, m)| {
                SlowEstimator::from_matrices(&par.cast(), self.cfg.vessel.cast(), &m.cast())
            })
            .transpose()
    }
}

/// What the fast sensors read of the true (δ, δ̇) at a substep (MODEL.md §13).
#[inline(always)] // called every substep: out of line, its four values went through memory
pub(crate) fn measure_fast(
    sensors: &mut Sensors,
    z1: Vector2<f64>,
    z2: Vector2<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let z = sensors.fast([z1[0], z1[1], z2[0], z2[1]]);
    (Vector2::new(z[0], z[1]), Vector2::new(z[2], z[3]))
}

/// The gains of the controller pair `cfg` does not name (the pair it names checks its
/// own in [`Simulator::controllers_of`]).
pub(super) fn check_other_gains(cfg: &SimConfig) -> Result<()> {
    use crate::control::{check_baseline_gains, check_observer_gain, check_slow_gains};
    let g = &cfg.gains;
    match cfg.controller {
        ControllerKind::RiseDob => check_baseline_gains(g.kp_sf, g.kd_sf),
        ControllerKind::StateFeedback => {
            check_slow_gains(g.alpha1, g.alpha2, g.alpha3, g.beta, g.k1_0, g.k1_max)?;
            check_observer_gain(&g.l)
        }
    }
}

/// The state of one run in progress: the [`Plant`] and the controllers, these in
/// precision `T` (`f64` by default). [`Engine::tick`] is one slow tick of MODEL.md §9.
pub struct Engine<'a, T: Real = f64> {
    plant: Plant<'a>,
    slow: Slow<T>,
    fast: Fast<T>,
    refm: ReferenceModel<T>,
    /// ψ_c in force, rad.
    course: T,
    /// The steps still to come of ψ_c (none: its next time is +∞, one comparison a tick).
    schedule: CourseSchedule,
    /// The sensor model (None: the controllers see the states exactly).
    sensors: Option<Sensors>,
    /// No tick taken yet (the reference then starts at the first measured heading).
    first: bool,
    /// max |u_c| and Σ u_c² of each surface over the substeps taken so far.
    u_c_stats: UcStats,
    /// δ_cmd of each substep (MODEL.md §15).
    hold: CommandHold<T>,
    /// The slow estimator (MODEL.md §17; None: the slow controller sees the measurements).
    estimator: Option<SlowEstimator<T>>,
    /// The slow controller's last output, held on a tick whose sample it refused (§18).
    last_slow: Option<SlowOutput<T>>,
    /// Ticks whose sample the slow controller refused (MODEL.md §18; without an estimator).
    held_ticks: u64,
    /// Samples of each slow channel the estimator left out (non-finite or gated, §18).
    rejected: [u64; 4],
}

impl<'a, T: Real> Engine<'a, T> {
    /// A run from the initial state of `o`.
    pub fn new(sim: &'a Simulator, field: &'a WaveField, o: &RunOptions) -> Result<Self> {
        let (slow, fast, mut refm) = sim.controllers::<T>()?;
        refm.reset(c(o.initial.yaw))?;
        let sensors = sim.sensors(o)?;
        Ok(Self {
            estimator: sim.slow_estimator()?,
            last_slow: None,
            held_ticks: 0,
            rejected: [0; 4],
            plant: Plant::new(sim, field, o)?,
            slow,
            fast,
            refm,
            course: c(o.course),
            schedule: CourseSchedule::new(&o.course_steps, sim.cfg.slow_dt),
            sensors,
            first: true,
            u_c_stats: UcStats::default(),
            hold: CommandHold::new(sim.cfg.command_hold, sim.cfg.fast_substeps),
        })
    }

    /// Ticks so far whose faulty sample the slow controller refused, holding its last
    /// δ_cmd (MODEL.md §18), and the samples of each slow channel [φ, ψ, p, r] the
    /// estimator left out.
    pub fn fault_counts(&self) -> (u64, [u64; 4]) {
        (self.held_ticks, self.rejected)
    }

    /// MODEL.md §12's limit metrics over the substeps taken so far.
    pub fn limit_metrics(&self) -> LimitMetrics {
        self.plant.limit_metrics()
    }

    /// max |u_c| of each surface over every fast substep taken so far (the log keeps only
    /// each tick's first u_c).
    pub fn max_u_c(&self) -> [f64; 2] {
        self.u_c_stats.max
    }

    /// rms u_c of each surface over every fast substep taken so far (NaN before the
    /// first): the control energy the servos receive, where the log's per-tick samples
    /// see each tick's first u_c only (under a zero-order hold, the peak of its spike,
    /// MODEL.md §15).
    pub fn rms_u_c_fast(&self) -> [f64; 2] {
        let n = self.u_c_stats.n as f64;
        self.u_c_stats.sum_sq.map(|s| (s / n).sqrt())
    }

    /// rms δ̇ of both surfaces over every fast substep taken so far, deg/s (NaN before
    /// the first): the flap activity including what the flaps do between the ticks,
    /// which the slow samples of `rms_delta_rate_deg_s` do not see.
    pub fn rms_delta_rate_fast_deg_s(&self) -> f64 {
        let n = self.u_c_stats.n as f64;
        (self.u_c_stats.sum_sq_rate / (2.0 * n)).sqrt().to_degrees()
    }

    /// One slow tick at t_k: controllers, then (unless `last`) the plant and the
    /// reference advance to t_{k+1}. Returns what was computed at t_k, and a [`Stop`] if
    /// the state at t_{k+1} is non-finite or capsized; `Err` if the controllers could
    /// not act at t_k (the sample is then lost).
    #[inline]
    pub fn tick(
        &mut self,
        last: bool,
        fast_log: Option<&mut FastLog>,
    ) -> core::result::Result<(Sample, Option<Stop>), Stop> {
        let plant = &mut self.plant;
        let t = plant.tick_time();
        let course_step = self.schedule.switch(t);
        if let Some(course) = course_step {
            // the reference steps towards the command in force at t_k
            self.course = c(course);
        }
        let x = *plant.state();
        let truth = [x[0], x[1], x[2], x[3]];
        let measured = match self.sensors.as_mut() {
            Some(s) => {
                let y = s.slow(truth);
                if self.first {
                    // MODEL.md §13: the reference starts at the first measured heading
                    self.refm.reset(c(y[1])).map_err(|e| Stop {
                        t,
                        reason: format!("reference model: {e}"),
                    })?;
                }
                y
            }
            None => truth,
        };
        self.first = false;
        let reference = self.refm.output();
        let y = VesselMeasurement {
            roll: measured[0],
            yaw: measured[1],
            roll_rate: measured[2],
            yaw_rate: measured[3],
        }
        .cast::<T>();
        let (y, estimated) = match self.estimator.as_mut() {
            Some(est) => {
                let out = est.correct_and_predict(&y).map_err(|e| Stop {
                    t,
                    reason: format!("estimator: {e}"),
                })?;
                for (n, r) in self.rejected.iter_mut().zip(out.rejected) {
                    *n += r as u64;
                }
                let e = out.estimate.cast::<f64>();
                let b = out.bias;
                let x = [
                    e.roll,
                    e.yaw,
                    e.roll_rate,
                    e.yaw_rate,
                    to_f64(b[0]),
                    to_f64(b[1]),
                ];
                (
                    out.estimate,
                    Some(Estimated {
                        x,
                        rejected: out.rejected,
                    }),
                )
            }
            None => (y, None),
        };
        let slow = match self.slow.step(&y, &reference) {
            Ok(s) => {
                self.last_slow = Some(s);
                s
            }
            // MODEL.md §18: only a fault makes a measurement non-finite; without an
            // estimator (which leaves such samples out) the slow controller refuses it
            // and the loop holds its last command, as firmware does; any other error, or
            // one with an estimator, ends the run as before
            Err(crate::Error::NonFinite { .. })
                if self.estimator.is_none()
                    && !measured.iter().all(|v| v.is_finite())
                    && self.last_slow.is_some() =>
            {
                self.held_ticks += 1;
                self.last_slow.unwrap_or_else(|| unreachable!())
            }
            Err(e) => {
                return Err(Stop {
                    t,
                    reason: format!("slow controller: {e}"),
                })
            }
        };
        self.hold.set(slow.delta_cmd);
        let tau = plant.wave_moment();
        let (z1_0, z2_0) = plant.flaps();
        let mut ahead = None;
        let io = (fast_log, &mut self.u_c_stats, &mut ahead);
        let (hold, sensors) = (&self.hold, self.sensors.as_mut());
        let (first, delta_hat) = match &mut self.fast {
            Fast::Dob(law) => substeps_measured(plant, law, hold, (t, last), io, sensors)?,
            Fast::Fb(law) => substeps_measured(plant, law, hold, (t, last), io, sensors)?,
        };
        if let (Some(est), false) = (self.estimator.as_mut(), last) {
            // §17 step 3: δ̂_k is the flap deflection the fast loop measured at substep 0
            est.advance(&cast2(&delta_hat)).map_err(|e| Stop {
                t,
                reason: format!("estimator: {e}"),
            })?;
        }
        let sample = Sample {
            t,
            x,
            z1: z1_0,
            z2: z2_0,
            slow: slow.cast(),
            fast: first,
            reference: reference.cast(),
            tau,
            measured,
            estimated,
            course_step,
        };
        if last {
            return Ok((sample, None));
        }
        let stepped = match ahead.as_mut() {
            Some(a) => plant.vessel_step_ahead(a),
            None => plant.vessel_step(),
        };
        stepped.map_err(|e| Stop {
            t,
            reason: format!("plant: {e}"),
        })?;
        let t1 = plant.tick_time();
        if let Err(e) = self.refm.step(self.course) {
            return Ok((
                sample,
                Some(Stop {
                    t: t1,
                    reason: format!("reference model: {e}"),
                }),
            ));
        }
        let (xn, (z1, z2)) = (plant.state(), plant.flaps());
        let finite = xn
            .iter()
            .chain(z1.iter())
            .chain(z2.iter())
            .all(|v| v.is_finite());
        let stop = if !finite {
            Some(Stop {
                t: t1,
                reason: "the state became non-finite".into(),
            })
        } else if xn[0].abs() > core::f64::consts::FRAC_PI_2 {
            Some(Stop {
                t: t1,
                reason: format!("rolled past 90 deg (roll = {:.1} deg)", xn[0].to_degrees()),
            })
        } else {
            None
        };
        Ok((sample, stop))
    }
}

/// The look-ahead of the vessel step, filled in by the substeps (waves only).
type AheadSlot<'s> = &'s mut Option<Ahead>;

/// [`substeps`] of one fast law, with or without the sensor model: one loop per case,
/// so that the path without sensors stays as lean as before, and one per law, so that no
/// substep dispatches on the law. Out of line: `tick` stays small whatever the number of
/// loops (a 60 s run from Python 6.9 against 7.0-7.2 ms inlined, calm 3.07 against 3.15).
#[inline(never)]
fn substeps_measured<T: Real>(
    plant: &mut Plant<'_>,
    fast: &mut impl StepFast<T>,
    hold: &CommandHold<T>,
    tl: (f64, bool),
    io: (Option<&mut FastLog>, &mut UcStats, AheadSlot<'_>),
    sensors: Option<&mut Sensors>,
) -> core::result::Result<(FastOutput<f64>, Vector2<f64>), Stop> {
    match sensors {
        Some(sensors) => substeps(plant, fast, hold, tl, io, sensors),
        None => substeps(plant, fast, hold, tl, io, &mut Exact),
    }
}

/// What the fast controller reads of the true (δ, δ̇) at a substep: a trait, not a
/// closure, so that the sensors' sample is inlined into the substep (called through a
/// closure it stayed out of line, and the substep's live values spilled around it).
trait MeasureFast {
    fn measure(&mut self, z1: Vector2<f64>, z2: Vector2<f64>) -> Flaps;
}

/// No sensor model: the states exactly.
struct Exact;

impl MeasureFast for Exact {
    #[inline(always)]
    fn measure(&mut self, z1: Vector2<f64>, z2: Vector2<f64>) -> Flaps {
        (z1, z2)
    }
}

impl MeasureFast for Sensors {
    #[inline(always)]
    fn measure(&mut self, z1: Vector2<f64>, z2: Vector2<f64>) -> Flaps {
        measure_fast(self, z1, z2)
    }
}

/// §9 step 2: the m substeps of a tick (only the first on the `last` tick), the fast
/// controller acting on what `measure` makes of the true (δ, δ̇) and on the substep's
/// δ_cmd from `hold` (MODEL.md §15); returns the first substep's output and the δ it
/// measured (the slow estimator's δ̂, MODEL.md §17).
#[inline(always)]
fn substeps<T: Real>(
    plant: &mut Plant<'_>,
    fast: &mut impl StepFast<T>,
    hold: &CommandHold<T>,
    (t, last): (f64, bool),
    (fast_log, u_c_stats, ahead): (Option<&mut FastLog>, &mut UcStats, &mut Option<Ahead>),
    measure: &mut impl MeasureFast,
) -> core::result::Result<(FastOutput<f64>, Vector2<f64>), Stop> {
    let run = (t, last, u_c_stats, ahead);
    // a loop without the fast log of its own: with the log's pushes (calls) in it, LLVM
    // keeps the substep's values on the stack, on the latency-bound path
    match fast_log {
        None => substep_loop(plant, fast, hold, run, measure, |_, _, _, _| {}),
        Some(fl) => substep_loop(plant, fast, hold, run, measure, |time, z, m, u| {
            fl.t.push(time);
            fl.delta.push([z.0[0], z.0[1]]);
            fl.delta_rate.push([z.1[0], z.1[1]]);
            fl.u_c.push([u[0], u[1]]);
            fl.measured_delta.push([m.0[0], m.0[1]]);
            fl.measured_delta_rate.push([m.1[0], m.1[1]]);
        }),
    }
}

/// Both measured and true (δ, δ̇).
type Flaps = (Vector2<f64>, Vector2<f64>);

/// [`substeps`] with `log(t, true (δ, δ̇), measured (δ, δ̇), u_c)` at every sample.
#[inline(always)]
fn substep_loop<T: Real>(
    plant: &mut Plant<'_>,
    fast: &mut impl StepFast<T>,
    hold: &CommandHold<T>,
    (t, last, u_c_stats, ahead): (f64, bool, &mut UcStats, &mut Option<Ahead>),
    measure: &mut impl MeasureFast,
    mut log: impl FnMut(f64, Flaps, Flaps, &Vector2<f64>),
) -> core::result::Result<(FastOutput<f64>, Vector2<f64>), Stop> {
    // a function, not a closure: called from two places, a closure is kept out of line
    let mut io = (measure, &mut log, &mut *u_c_stats);
    let (first, delta_hat) = fast_sample(plant, fast, hold.at(0), t, &mut io)?;
    if last {
        return Ok((first, delta_hat));
    }
    // j < m: the checks of `servo_substep` hold by this loop's bounds
    plant.servo_substep_unchecked(&first.u_c);
    if !plant.has_waves() {
        // calm water: no sums to overlap, the vessel step as it is
        for j in 1..plant.m {
            let (out, _) = fast_sample(plant, fast, hold.at(j), t, &mut io)?;
            plant.servo_substep_unchecked(&out.u_c);
        }
        return Ok((first, delta_hat));
    }
    // the vessel step's stages 2 and 3, a chunk of their wave sums every second
    // substep: the CPU runs the throughput-bound sums beside the latency-bound substeps
    // (every substep was slower: 4 chunks of 50 components crowded into 4 substeps)
    let ahead = ahead.insert(plant.ahead_begin());
    for j in 1..plant.m {
        let (out, _) = fast_sample(plant, fast, hold.at(j), t, &mut io)?;
        plant.servo_substep_unchecked(&out.u_c);
        if j % 2 == 0 {
            plant.ahead_step(ahead);
        }
    }
    Ok((first, delta_hat))
}

/// max |u_c| and Σ u_c² of each surface, Σ δ̇² of both, and the samples counted.
#[derive(Debug, Clone, Copy, Default)]
struct UcStats {
    max: [f64; 2],
    sum_sq: [f64; 2],
    /// Σ δ̇² of both surfaces (rad²/s²) at the same instants as u_c.
    sum_sq_rate: f64,
    n: u64,
}

/// One sample of the fast controller on the plant as it is, towards `delta_cmd`, through
/// `io` = (measure, log, u_c statistics); its output and the δ it measured.
#[inline(always)]
fn fast_sample<T: Real>(
    plant: &Plant<'_>,
    fast: &mut impl StepFast<T>,
    delta_cmd: Vector2<T>,
    t: f64,
    (measure, log, u_c_stats): &mut (
        &mut impl MeasureFast,
        impl FnMut(f64, Flaps, Flaps, &Vector2<f64>),
        &mut UcStats,
    ),
) -> core::result::Result<(FastOutput<f64>, Vector2<f64>), Stop> {
    let (z1, z2) = plant.flaps();
    let (m1, m2) = measure.measure(z1, z2);
    let out = fast
        .step_fast(&delta_cmd, &cast2(&m1), &cast2(&m2))
        .map_err(|e| Stop {
            t,
            reason: format!("fast controller: {e}"),
        })?
        .cast::<f64>();
    for ((mx, sq), u) in u_c_stats
        .max
        .iter_mut()
        .zip(&mut u_c_stats.sum_sq)
        .zip(out.u_c.iter())
    {
        // u is finite (checked) and mx ≥ 0: `f64::max` without its NaN handling
        if u.abs() > *mx {
            *mx = u.abs();
        }
        *sq += u * u;
    }
    // the true flap rate, not the measured one: what the flaps do between the ticks
    u_c_stats.sum_sq_rate += z2[0] * z2[0] + z2[1] * z2[1];
    u_c_stats.n += 1;
    log(plant.time(), (z1, z2), (m1, m2), &out.u_c);
    Ok((out, m1))
}
