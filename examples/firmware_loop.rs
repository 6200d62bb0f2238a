//! A firmware-style two-rate loop on the host, against the simulated plant.
//!
//! The autopilot (100 Hz) reads the vessel's sensors, steps the course reference (with
//! the typical turn limits of MODEL.md §16, 5°/s and 2°/s²) and the RISE slow loop, and
//! sends δ_cmd to the flap drives; each flap drive (2 kHz) reads its
//! deflection and rate, steps the DOB fast loop and writes u_c to its servo. Controllers
//! in `f32`, as on a single-precision FPU; the plant (`fshv_core::sim::Plant`: the vessel
//! in 3 m seas, the servos with a bias disturbance and the typical physical stops and rate
//! limits of MODEL.md §12, projected by the plant after every substep as in the
//! simulator) in `f64`. A sample the controllers
//! refuse (here: none) makes the firmware hold its last command, as docs/embedding.md
//! describes.
//!
//! ```text
//! cargo run --release -p fshv-core --example firmware_loop
//! ```
//!
//! With `--hil HOST:PORT` the same two controller structs run across a socket against
//! a plant server (docs/hil.md), as firmware would: start one with
//! `fshv hil --listen 127.0.0.1:PORT --hs 3 --servo-bias 10,-5` (add `--realtime` for
//! wall-clock pacing), then
//!
//! ```text
//! cargo run --release -p fshv-core --example firmware_loop -- --hil 127.0.0.1:PORT
//! ```
use fshv_core::control::{
    cast2, Dob, FastParams, Gains, ReferenceModel, Rise, RiseParams, TurnLimits, VesselMeasurement,
};
use fshv_core::model::{Servo, Vessel};
use fshv_core::plant::flap_limits::FlapLimits;
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{Plant, RunOptions, ServoDisturbance, SimConfig, Simulator};
use fshv_core::Error;
use nalgebra::Vector2;

const SLOW_HZ: u32 = 100;
const FAST_PER_SLOW: u32 = 20; // 2 kHz

/// The autopilot's firmware: course reference + RISE, in f32.
struct Autopilot {
    reference: ReferenceModel<f32>,
    rise: Rise<f32>,
    course: f32,
    last_cmd: Vector2<f32>,
    refused: u32,
}

impl Autopilot {
    fn new(course_rad: f32, heading_now: f32) -> Result<Self, Error> {
        let ts = 1.0 / SLOW_HZ as f32;
        let gains: Gains<f32> = Gains::DEFAULT.cast();
        let mut rp = RiseParams::from_gains(&gains, ts);
        rp.delta_max = Some([0.35, 0.35]); // 20° travel, with anti-windup
                                           // A real autopilot limits the turn it asks for: any course change is then made
                                           // at no more than 5°/s (TurnLimits::NONE gives the linear filter of §7).
        let mut reference =
            ReferenceModel::new(0.35, 1.0, ts)?.with_limits(TurnLimits::TYPICAL.cast())?;
        reference.reset(heading_now)?;
        let rise = Rise::new(rp, Vessel::TABLE1.cast())?;
        Ok(Self {
            reference,
            rise,
            course: course_rad,
            last_cmd: Vector2::zeros(),
            refused: 0,
        })
    }

    /// One 100 Hz tick: sensors in, deflection command out.
    fn tick(&mut self, sensors: &VesselMeasurement<f32>) -> Vector2<f32> {
        let cmd = self
            .reference
            .step(self.course)
            .and_then(|r| self.rise.step(sensors, &r));
        match cmd {
            Ok(out) => self.last_cmd = out.delta_cmd,
            Err(_) => self.refused += 1, // hold the last command
        }
        self.last_cmd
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

/// The same firmware against a plant server: every 2 kHz frame answered with u_c, the
/// autopilot stepped on the frames that open a 100 Hz tick. The wire format is
/// `fshv_core::hil::frame` (no_std, heap-free: what a microcontroller links).
fn hil(addr: &str) -> Result<(), Box<dyn std::error::Error>> {
    use fshv_core::hil::client::Client;
    use fshv_core::hil::frame::{Body, Frame};
    let mut link = Client::connect(addr, std::time::Duration::from_secs(5))?;
    let course = 60f32.to_radians();
    let (mut autopilot, mut drives) = (None::<Autopilot>, FlapDrives::new()?);
    let (mut delta_cmd, mut frames, mut max_roll) = (Vector2::zeros(), 0u64, 0f64);
    let end = loop {
        let f = link.recv()?;
        let s = match f.body {
            Body::Sensors(s) => s,
            Body::End(s) => break s,
            _ => continue,
        };
        if f.seq % FAST_PER_SLOW as u64 == 0 {
            let sensors = VesselMeasurement {
                roll: s.roll as f32,
                yaw: s.yaw as f32,
                roll_rate: s.roll_rate as f32,
                yaw_rate: s.yaw_rate as f32,
            };
            let ap = match autopilot.as_mut() {
                Some(ap) => ap,
                None => autopilot.insert(Autopilot::new(course, sensors.yaw)?),
            };
            delta_cmd = ap.tick(&sensors);
            max_roll = max_roll.max(s.roll.abs());
        }
        let delta = Vector2::new(s.delta[0] as f32, s.delta[1] as f32);
        let rate = Vector2::new(s.delta_rate[0] as f32, s.delta_rate[1] as f32);
        let u = drives.tick(&delta_cmd, &delta, &rate);
        link.send(&Frame {
            seq: f.seq,
            body: Body::UC([u[0] as f64, u[1] as f64]),
        })?;
        frames += 1;
    };
    println!("firmware_loop --hil {addr}: RISE at {SLOW_HZ} Hz and DOB at {} Hz, f32 controllers, across UDP", SLOW_HZ * FAST_PER_SLOW);
    println!(
        "  {frames} frames answered; at t = {:.2} s heading {:.3} deg (course 60), max |roll| {:.3} deg",
        end.t,
        end.yaw.to_degrees(),
        max_roll.to_degrees()
    );
    let refused = autopilot.map_or(0, |a| a.refused);
    println!(
        "  samples refused (command held): autopilot {refused}, flap drives {}",
        drives.refused
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--hil") {
        let addr = args.get(i + 1).ok_or("--hil needs HOST:PORT")?;
        return hil(addr);
    }
    in_process()?;
    Ok(())
}

fn in_process() -> Result<(), Error> {
    // The simulated hardware: default vessel and servo with the typical flap stops (25°,
    // 15°) and rate limits (30°/s), 3 m ITTC seas from the bow quarter, a servo bias the
    // DOB must reject.
    let cfg = SimConfig {
        slow_dt: 1.0 / SLOW_HZ as f64,
        fast_substeps: FAST_PER_SLOW as usize,
        plant_limits: FlapLimits::TYPICAL,
        ..Default::default()
    };
    let sim = Simulator::new(cfg)?;
    let sea = Components::equal_energy(Spectrum::Ittc, 3.0, 50, 30f64.to_radians(), 7, true)?;
    let field = sim.wave_field(&sea)?;
    let seconds = 60.0;
    let opts = RunOptions {
        duration: seconds,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            ..Default::default()
        },
        ..Default::default()
    };
    let mut plant = Plant::new(&sim, &field, &opts)?;

    let course = 60f32.to_radians();
    let mut autopilot = Autopilot::new(course, plant.sensors().yaw as f32)?;
    let mut drives = FlapDrives::new()?;
    let (mut max_roll, mut max_delta, mut sq_err, mut n_err) = (0f64, 0f64, 0f64, 0u32);
    let mut max_ref_rate = 0f32;
    for _tick in 0..(seconds as u32 * SLOW_HZ) {
        // Autopilot: read sensors, step, hand δ_cmd to the drives.
        let sensors = plant.sensors().cast::<f32>();
        let delta_cmd = autopilot.tick(&sensors);
        max_ref_rate = max_ref_rate.max(autopilot.reference.output().yaw_rate.abs());
        // Flap drives: 20 substeps, each reading the flaps and writing u_c.
        for _ in 0..FAST_PER_SLOW {
            let (delta, rate) = plant.flaps();
            let u_c = drives.tick(&delta_cmd, &cast2(&delta), &cast2(&rate));
            plant.servo_substep(&cast2(&u_c))?;
            max_delta = max_delta.max(delta[0].abs()).max(delta[1].abs());
        }
        plant.vessel_step()?;
        let x = plant.state();
        max_roll = max_roll.max(x[0].abs());
        if plant.tick_time() >= 40.0 {
            sq_err += (x[1] - course as f64).powi(2);
            n_err += 1;
        }
    }
    let x = plant.state();
    println!("firmware_loop: RISE at {SLOW_HZ} Hz and DOB at {} Hz, f32 controllers, f64 plant, 3 m seas, servo bias", SLOW_HZ * FAST_PER_SLOW);
    println!(
        "  60 deg course change: heading {:.3} deg after {seconds} s, RMS heading error over 40-60 s {:.4} deg, reference at most {:.3} deg/s (limit 5)",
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
    println!(
        "  samples refused (command held): autopilot {}, flap drives {}",
        autopilot.refused, drives.refused
    );
    println!("  controller state, bytes: autopilot {} (Rise {} + ReferenceModel {}), flap drives {} (Dob)",
        core::mem::size_of::<Autopilot>(),
        core::mem::size_of::<Rise<f32>>(),
        core::mem::size_of::<ReferenceModel<f32>>(),
        core::mem::size_of::<FlapDrives>());
    Ok(())
}
