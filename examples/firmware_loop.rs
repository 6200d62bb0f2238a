//! A firmware-style two-rate loop on the host, against the simulated plant.
//!
//! The autopilot (100 Hz) reads the vessel's sensors, runs the slow estimator of MODEL.md
//! §17–18 on them, steps the course reference (with the typical turn limits of MODEL.md
//! §16, 5°/s and 2°/s²) and the RISE slow loop on the estimate, and sends δ_cmd to the
//! flap drives; each flap drive (2 kHz) reads its deflection and rate, steps the DOB fast
//! loop and writes u_c to its servo. Controllers and estimator in `f32`, as on a
//! single-precision FPU; the plant (`fshv_core::sim::Plant`: the vessel in 3 m seas, the
//! servos with a bias disturbance and the typical physical stops and rate limits of
//! MODEL.md §12, projected by the plant after every substep as in the simulator) in
//! `f64`, measured through the typical sensors of MODEL.md §13 (noise, flap encoders, a
//! delay of one tick on the slow channels). A sample the estimator or a controller
//! refuses (here: none) makes the firmware hold its last command, as docs/embedding.md
//! describes.
//!
//! The loop is the simulator's own (`sim::Engine`), in the same order and with the same
//! sensor noise, so it ends where `Simulator::run_in::<f32>` of the same configuration
//! does, bit for bit; the example runs both and says whether they agree.
//!
//! ```text
//! cargo run --release -p fshv-core --example firmware_loop
//! ```
//!
//! With `--hil HOST:PORT` the same structs run across a socket against a plant server
//! (docs/hil.md), as firmware would: start one with
//! `fshv hil --listen 127.0.0.1:PORT --hs 3 --servo-bias 10,-5 --sensors typical` (add
//! `--realtime` for wall-clock pacing; without `--sensors typical` the frames are exact
//! and undelayed, which the estimator, built for the typical sensors, does not assume),
//! then
//!
//! ```text
//! cargo run --release -p fshv-core --example firmware_loop -- --hil 127.0.0.1:PORT
//! ```
//!
//! `--hil loopback` serves this example's own plant on 127.0.0.1 (a port the OS picks,
//! lock-stepped, on a thread) instead, and checks that the session ends where the
//! in-process loop does, bit for bit.
use fshv_core::control::{
    cast2, Dob, EstimatorMatrices, EstimatorParams, FastParams, Gains, ReferenceModel, Rise,
    RiseParams, SlowEstimator, TurnLimits, VesselMeasurement,
};
use fshv_core::model::{Servo, Vessel};
use fshv_core::plant::flap_limits::FlapLimits;
use fshv_core::plant::sensors::{SensorSpec, Sensors};
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{EstimatorConfig, Plant, RunOptions, ServoDisturbance, SimConfig, Simulator};
use fshv_core::Error;
use nalgebra::Vector2;

const SLOW_HZ: u32 = 100;
const FAST_PER_SLOW: u32 = 20; // 2 kHz
const SECONDS: u32 = 60;

/// The autopilot's firmware: slow estimator + course reference + RISE, in f32.
struct Autopilot {
    estimator: SlowEstimator<f32>,
    reference: ReferenceModel<f32>,
    rise: Rise<f32>,
    course: f32,
    /// The reference starts at the first heading measured.
    started: bool,
    /// This tick's `correct_and_predict` succeeded: `advance` is due.
    predicted: bool,
    last_cmd: Vector2<f32>,
    /// Ticks whose command was held; calls the estimator refused.
    refused: u32,
    estimator_refused: u32,
    /// Samples of each slow channel [φ, ψ, p, r] the estimator's gate left out (§18).
    rejected: [u32; 4],
}

/// The estimator as a firmware build has it: MODEL.md §17's matrices as constants (no
/// std to compute A_d, Q_d and P∞ on the target), for the typical sensors' σ and their
/// delay of one tick (`EstimatorParams::TYPICAL` describes exactly `SensorSpec::TYPICAL`'s
/// slow channels; `in_process` checks that against the host's own computation).
fn slow_estimator() -> Result<SlowEstimator<f32>, Error> {
    SlowEstimator::from_matrices(
        &EstimatorParams::TYPICAL.cast(),
        Vessel::TABLE1.cast(),
        &EstimatorMatrices::TYPICAL.cast(),
    )
}

impl Autopilot {
    fn new(course_rad: f32) -> Result<Self, Error> {
        let ts = 1.0 / SLOW_HZ as f32;
        let gains: Gains<f32> = Gains::DEFAULT.cast();
        let mut rp = RiseParams::from_gains(&gains, ts);
        // 20° travel, with anti-windup
        rp.delta_max = Some([0.35, 0.35]);
        // A real autopilot limits the turn it asks for: any course change is then made
        // at no more than 5°/s (TurnLimits::NONE gives the linear filter of §7).
        let reference =
            ReferenceModel::new(0.35, 1.0, ts)?.with_limits(TurnLimits::TYPICAL.cast())?;
        let rise = Rise::new(rp, Vessel::TABLE1.cast())?;
        Ok(Self {
            estimator: slow_estimator()?,
            reference,
            rise,
            course: course_rad,
            started: false,
            predicted: false,
            last_cmd: Vector2::zeros(),
            refused: 0,
            estimator_refused: 0,
            rejected: [0; 4],
        })
    }

    /// One 100 Hz tick, before the flap drives' substeps: sensors in, deflection command
    /// out (MODEL.md §17 steps 1–2).
    fn tick(&mut self, sensors: &VesselMeasurement<f32>) -> Vector2<f32> {
        let estimate = match self.estimator.correct_and_predict(sensors) {
            Ok(e) => {
                self.predicted = true;
                for (n, r) in self.rejected.iter_mut().zip(e.rejected) {
                    *n += r as u32;
                }
                Some(e.estimate)
            }
            Err(_) => {
                // Its state is as it was, but predicting on from an estimate that failed
                // (overflowed, or never started: a non-finite first sample) helps no one:
                // it starts again from the next sample that can start it.
                self.estimator_refused += 1;
                self.estimator.reset();
                None
            }
        };
        // ψ_d at t_k: stepped once a tick after the first, which starts it at the
        // measured heading (the simulator's order, so that both ask for the same turn).
        let reference = if self.started {
            self.reference.step(self.course).map(|_| ())
        } else {
            self.reference.reset(sensors.yaw)
        };
        self.started |= reference.is_ok();
        let cmd = match (estimate, reference) {
            (Some(e), Ok(())) => self.rise.step(&e, &self.reference.output()).ok(),
            _ => None,
        };
        match cmd {
            Some(out) => self.last_cmd = out.delta_cmd,
            None => self.refused += 1, // hold the last command
        }
        self.last_cmd
    }

    /// The end of a tick, after the flap drives' substeps (MODEL.md §17 step 3): δ̂ is the
    /// deflection the drives measured at the tick's first substep.
    fn end_tick(&mut self, delta_hat: &Vector2<f32>) {
        // A refused advance (a non-finite δ̂, an overflowed prediction) would make every
        // later tick refused too: the estimator starts again instead.
        if core::mem::take(&mut self.predicted) && self.estimator.advance(delta_hat).is_err() {
            self.estimator_refused += 1;
            self.estimator.reset();
        }
    }
}

/// One flap drive pair's firmware: the DOB servo loop, in f32.
struct FlapDrives {
    dob: Dob<f32>,
    last_u: Vector2<f32>,
    refused: u32,
}

impl FlapDrives {
    fn new() -> Result<Self, Error> {
        let tf = 1.0 / (SLOW_HZ * FAST_PER_SLOW) as f32;
        let gains: Gains<f32> = Gains::DEFAULT.cast();
        let dob = Dob::new(&FastParams::from_gains(&gains, Servo::TABLE1.cast(), tf))?;
        Ok(Self {
            dob,
            last_u: Vector2::zeros(),
            refused: 0,
        })
    }

    /// One 2 kHz tick: flap sensors in, servo command out.
    fn tick(
        &mut self,
        delta_cmd: &Vector2<f32>,
        delta: &Vector2<f32>,
        rate: &Vector2<f32>,
    ) -> Vector2<f32> {
        match self.dob.step(delta_cmd, delta, rate) {
            Ok(out) => self.last_u = out.u_c,
            Err(_) => self.refused += 1,
        }
        self.last_u
    }
}

/// The slow sensors' [φ, ψ, p, r] as the autopilot reads them.
fn measurement(y: [f64; 4]) -> VesselMeasurement<f32> {
    VesselMeasurement {
        roll: y[0],
        yaw: y[1],
        roll_rate: y[2],
        yaw_rate: y[3],
    }
    .cast()
}

/// The simulated hardware (default vessel and servo with the typical flap stops (25°,
/// 15°) and rate limits (30°/s), the typical sensors) and the firmware's own settings, as
/// one simulator configuration: `Simulator::run_in::<f32>` of it closes the same loop.
fn config() -> SimConfig {
    SimConfig {
        slow_dt: 1.0 / SLOW_HZ as f64,
        fast_substeps: FAST_PER_SLOW as usize,
        plant_limits: FlapLimits::TYPICAL,
        sensors: SensorSpec::TYPICAL,
        delta_max: Some([0.35; 2]),
        reference_r_max: TurnLimits::TYPICAL.r_max,
        reference_a_max: TurnLimits::TYPICAL.a_max,
        estimator: Some(EstimatorConfig::TYPICAL),
        ..Default::default()
    }
}

/// 3 m ITTC seas from the bow quarter.
fn sea() -> Result<Components, Error> {
    Components::equal_energy(Spectrum::Ittc, 3.0, 50, 30f64.to_radians(), 7, true)
}

/// The 60° course change with a servo bias the DOB must reject; the sensor noise of
/// seed 0.
fn options(course: f32) -> RunOptions {
    RunOptions {
        // the f32 course widened exactly, so that the simulator's f32 controllers get it back
        course: course as f64,
        duration: SECONDS as f64,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            ..Default::default()
        },
        decimate: (SECONDS * SLOW_HZ) as usize, // t = 0 and the end
        noise_seed: 0,
        ..Default::default()
    }
}

/// What a loop did, as the firmware can tell (its sensors, its counters).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Outcome {
    /// ψ as measured at the end (the last tick's sample, which the HIL end frame carries).
    end_yaw_measured: f64,
    rejected: [u32; 4],
    refused: u32,
    estimator_refused: u32,
    drives_refused: u32,
}

impl Outcome {
    fn of(autopilot: &Autopilot, drives: &FlapDrives, end_yaw_measured: f64) -> Self {
        Self {
            end_yaw_measured,
            rejected: autopilot.rejected,
            refused: autopilot.refused,
            estimator_refused: autopilot.estimator_refused,
            drives_refused: drives.refused,
        }
    }

    fn print(&self) {
        let r = self.rejected;
        println!(
            "  estimator: samples left out by the gate roll {} yaw {} roll_rate {} yaw_rate {}, ticks refused {}",
            r[0], r[1], r[2], r[3], self.estimator_refused
        );
        println!(
            "  samples refused (command held): autopilot {}, flap drives {}",
            self.refused, self.drives_refused
        );
    }
}

/// The same firmware against a plant server: every 2 kHz frame answered with u_c, the
/// autopilot stepped on the frames that open a 100 Hz tick and its estimator advanced
/// after the frame that closes it. The wire format is `fshv_core::hil::frame` (no_std,
/// heap-free: what a microcontroller links).
fn hil(addr: &str) -> Result<Outcome, Box<dyn std::error::Error>> {
    use fshv_core::hil::client::Client;
    use fshv_core::hil::frame::{Body, Frame};
    let mut link = Client::connect(addr, std::time::Duration::from_secs(5))?;
    let course = 60f32.to_radians();
    let (mut autopilot, mut drives) = (Autopilot::new(course)?, FlapDrives::new()?);
    let (mut delta_cmd, mut delta_hat) = (Vector2::zeros(), Vector2::zeros());
    let (mut frames, mut max_roll) = (0u64, 0f64);
    let y =
        |s: &fshv_core::hil::frame::Sensors| measurement([s.roll, s.yaw, s.roll_rate, s.yaw_rate]);
    let end = loop {
        let f = link.recv()?;
        let s = match f.body {
            Body::Sensors(s) => s,
            Body::End(s) => break s,
            _ => continue,
        };
        let substep = f.seq % FAST_PER_SLOW as u64;
        let delta = cast2(&Vector2::new(s.delta[0], s.delta[1]));
        let rate = cast2(&Vector2::new(s.delta_rate[0], s.delta_rate[1]));
        if substep == 0 {
            delta_cmd = autopilot.tick(&y(&s));
            delta_hat = delta;
            max_roll = max_roll.max(s.roll.abs());
        }
        let u = drives.tick(&delta_cmd, &delta, &rate);
        link.send(&Frame {
            seq: f.seq,
            body: Body::UC([u[0] as f64, u[1] as f64]),
        })?;
        if substep == FAST_PER_SLOW as u64 - 1 {
            autopilot.end_tick(&delta_hat);
        }
        frames += 1;
    };
    // The end frame is the last tick's sample: the slow loop runs on it as the
    // simulator's last tick does (nothing is sent back; the session is over).
    autopilot.tick(&y(&end));
    println!("firmware_loop --hil {addr}: estimator + RISE at {SLOW_HZ} Hz and DOB at {} Hz, f32, across UDP", SLOW_HZ * FAST_PER_SLOW);
    println!(
        "  {frames} frames answered; at t = {:.2} s heading {:.3} deg as measured (course 60), max |roll| {:.3} deg as measured",
        end.t,
        end.yaw.to_degrees(),
        max_roll.to_degrees()
    );
    let out = Outcome::of(&autopilot, &drives, end.yaw);
    out.print();
    Ok(out)
}

/// `--hil loopback`: this example's plant served on 127.0.0.1 (lock-stepped, so that the
/// session is deterministic) to [`hil`], which must end where [`in_process`] does.
fn loopback() -> Result<(), Box<dyn std::error::Error>> {
    use fshv_core::hil::server::{Pace, PlantServer, Rate, ServerOptions};
    use std::sync::atomic::{AtomicBool, Ordering};
    let ours = in_process()?;
    println!();
    let course = 60f32.to_radians();
    let server = PlantServer::bind(
        "127.0.0.1:0",
        Simulator::new(config())?,
        &sea()?,
        options(course),
        ServerOptions {
            rate: Rate::Fast,
            pace: Pace::LockStep,
            hello_timeout_s: 10.0,
            record: false,
            ..Default::default()
        },
    )?;
    let addr = server.local_addr()?.to_string();
    let stop = AtomicBool::new(false);
    let (served, theirs) = std::thread::scope(|s| {
        let served = s.spawn(|| server.serve(&stop));
        let theirs = hil(&addr);
        // a client that failed would leave the server waiting for its commands
        stop.store(theirs.is_err(), Ordering::Relaxed);
        (served.join(), theirs)
    });
    let report = served.map_err(|_| "the plant server panicked")??;
    let theirs = theirs?;
    println!(
        "  server: {} steps, commands applied {} held {}, stopped: {}",
        report.steps,
        report.counters.applied,
        report.counters.held,
        report.stopped.as_deref().unwrap_or("no")
    );
    let same =
        theirs == ours && theirs.end_yaw_measured.to_bits() == ours.end_yaw_measured.to_bits();
    println!(
        "  the UDP session against the in-process loop: {}",
        if same {
            "the same, bit for bit".to_string()
        } else {
            format!("DIFFERENT ({theirs:?} against {ours:?})")
        }
    );
    if same {
        Ok(())
    } else {
        Err("the UDP session differs from the in-process loop".into())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--hil") {
        let addr = args.get(i + 1).ok_or("--hil needs HOST:PORT or loopback")?;
        return match addr.as_str() {
            "loopback" => loopback(),
            _ => hil(addr).map(|_| ()),
        };
    }
    in_process()?;
    Ok(())
}

fn in_process() -> Result<Outcome, Box<dyn std::error::Error>> {
    let cfg = config();
    let sim = Simulator::new(cfg)?;
    // The constants the firmware embeds against what the host computes for these sensors
    // (EstimatorMatrices::compute: the exponential and the DARE), in the firmware's f32.
    let host = sim
        .estimator()
        .ok_or("the configuration has an estimator")?;
    let embedded = slow_estimator()?;
    let constants_match =
        host.0.cast::<f32>() == *embedded.params() && host.1.cast::<f32>() == *embedded.matrices();
    let sea = sea()?;
    let field = sim.wave_field(&sea)?;
    let course = 60f32.to_radians();
    let opts = options(course);
    let mut plant = Plant::new(&sim, &field, &opts)?;
    // The instruments: the simulator's sensor model, with the noise streams of a run of
    // `opts` (drawn in the same order as the engine: the slow channels at each tick, the
    // flaps at each substep).
    let mut sensors = Sensors::new(&cfg.sensors, opts.noise_seed, cfg.slow_dt)?;

    let mut autopilot = Autopilot::new(course)?;
    let mut drives = FlapDrives::new()?;
    let (mut max_roll, mut max_delta, mut sq_err, mut n_err) = (0f64, 0f64, 0f64, 0u32);
    let (mut max_ref_rate, mut end_yaw_measured) = (0f32, f64::NAN);
    let n = SECONDS * SLOW_HZ;
    for tick in 0..=n {
        // Autopilot: read the sensors, estimate, step, hand δ_cmd to the drives.
        let x = *plant.state();
        let y = sensors.slow([x[0], x[1], x[2], x[3]]);
        let delta_cmd = autopilot.tick(&measurement(y));
        max_ref_rate = max_ref_rate.max(autopilot.reference.output().yaw_rate.abs());
        if tick == n {
            // t = 60 s: the simulator's last sample, where its log ends
            end_yaw_measured = y[1];
            break;
        }
        // Flap drives: 20 substeps, each reading the flaps and writing u_c.
        let mut delta_hat = Vector2::zeros();
        for j in 0..FAST_PER_SLOW {
            let (delta, rate) = plant.flaps();
            let z = sensors.fast([delta[0], delta[1], rate[0], rate[1]]);
            let (dm, rm) = (
                cast2(&Vector2::new(z[0], z[1])),
                cast2(&Vector2::new(z[2], z[3])),
            );
            if j == 0 {
                delta_hat = dm;
            }
            let u_c = drives.tick(&delta_cmd, &dm, &rm);
            plant.servo_substep(&cast2(&u_c))?;
            max_delta = max_delta.max(delta[0].abs()).max(delta[1].abs());
        }
        autopilot.end_tick(&delta_hat);
        plant.vessel_step()?;
        let x = plant.state();
        max_roll = max_roll.max(x[0].abs());
        if plant.tick_time() >= 40.0 {
            sq_err += (x[1] - course as f64).powi(2);
            n_err += 1;
        }
    }
    let x = plant.state();
    println!("firmware_loop: estimator + RISE at {SLOW_HZ} Hz and DOB at {} Hz, f32, f64 plant with typical sensors, 3 m seas, servo bias", SLOW_HZ * FAST_PER_SLOW);
    println!(
        "  60 deg course change: heading {:.3} deg after {SECONDS} s, RMS heading error over 40-60 s {:.4} deg, reference at most {:.3} deg/s (limit 5)",
        x[1].to_degrees(),
        (sq_err / n_err as f64).sqrt().to_degrees(),
        max_ref_rate.to_degrees()
    );
    println!(
        "  max |roll| {:.3} deg, max |delta| {:.2} deg (limit 20 deg)",
        max_roll.to_degrees(),
        max_delta.to_degrees()
    );
    let lim = plant.limit_metrics();
    println!(
        "  flap limits (typical): at the stop {:.2} % / {:.2} % of substeps, rate-limited {:.2} % / {:.2} %, max |rate| {:.1} / {:.1} deg/s",
        100.0 * lim.stop_fraction_r,
        100.0 * lim.stop_fraction_a,
        100.0 * lim.rate_limit_fraction_r,
        100.0 * lim.rate_limit_fraction_a,
        lim.max_delta_rate_r_deg_s,
        lim.max_delta_rate_a_deg_s
    );
    let out = Outcome::of(&autopilot, &drives, end_yaw_measured);
    out.print();
    println!("  controller state, bytes: autopilot {} (SlowEstimator {} (f64: {}) + Rise {} + ReferenceModel {}), flap drives {} (Dob)",
        core::mem::size_of::<Autopilot>(),
        core::mem::size_of::<SlowEstimator<f32>>(),
        core::mem::size_of::<SlowEstimator<f64>>(),
        core::mem::size_of::<Rise<f32>>(),
        core::mem::size_of::<ReferenceModel<f32>>(),
        core::mem::size_of::<FlapDrives>());
    println!(
        "  embedded estimator constants (EstimatorMatrices::TYPICAL in f32) equal the host's computation for these sensors: {}",
        if constants_match { "yes" } else { "NO" }
    );

    // The simulator closing the same loop (sim::Engine, controllers and estimator in f32).
    let log = sim.run_in::<f32>(&opts, &sea)?;
    let (sim_yaw, sim_measured) = (
        log.yaw.last().copied().unwrap_or(f64::NAN),
        log.measured_yaw.last().copied().unwrap_or(f64::NAN),
    );
    let sim_rejected = log.metrics.rejected;
    let same = sim_yaw.to_bits() == x[1].to_bits()
        && sim_measured.to_bits() == end_yaw_measured.to_bits()
        && sim_rejected == out.rejected.map(f64::from)
        && log.metrics.held_ticks_slow == 0.0
        && log.diverged_at.is_none();
    println!(
        "  Simulator::run_in::<f32>, same configuration: heading {:.6} deg (this loop {:.6}), gate left out {:?}: {}",
        sim_yaw.to_degrees(),
        x[1].to_degrees(),
        sim_rejected,
        if same { "the same, bit for bit" } else { "DIFFERENT" }
    );
    Ok(out)
}
