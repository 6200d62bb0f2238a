//! Proof that `fshv-core` embeds in firmware.
//!
//! A `#![no_std]`, `#![no_main]` binary with its own panic handler: it links only `core`
//! and `fshv-core` built with `default-features = false` — if anything pulled `std` in,
//! `std`'s own `panic_impl` would clash with [`panic`] and the build would fail. No
//! allocator exists here (no `alloc` crate), so nothing can use a heap.
//!
//! It builds every controller in `f32`, as a single-precision FPU would run them, and
//! closes the loop of a 60° course change for 60 s against the crate's own plant model
//! (`model`, also no_std), integrated at the fast rate by semi-implicit Euler: the
//! autopilot runs the reference model, with the typical turn limits of MODEL.md §16
//! (5°/s, 2°/s²), the slow estimator of §17–18 (from its embedded constants) and RISE
//! on its estimate at 100 Hz, the flap drives the DOB at 2 kHz; then it steps
//! the baseline pair once, and round-trips frames of the HIL codec (`hil::frame`). It
//! prints a summary and exits 0 if the heading settled within
//! 0.5° of the command and the reference kept to its turn limits, 1 otherwise, 2 if a
//! controller refused.
//!
//! This machine cannot install embedded targets, so it builds for the host, where the C
//! runtime calls `main`; `panic = "abort"` comes from the workspace's `firmware` profile:
//!
//! ```text
//! cargo build -p fshv-firmware-check --profile firmware && target/firmware/fshv-firmware-check
//! ```
//!
//! The panic handler calls a function that exists nowhere: the binary links only if the
//! optimiser proved every panic path of the controllers' `new`/`step`/`reset` (and of
//! this program) unreachable.
#![no_std]
#![no_main]

use fshv_core::control::{
    Dob, EstimatorMatrices, EstimatorParams, FastParams, Gains, Reference, ReferenceModel, Rise,
    RiseParams, ServoFeedback, SlowEstimator, StateFeedback, TurnLimits, VesselMeasurement,
};
use fshv_core::hil::frame::{Body, Frame, Sensors, MAX_FRAME_LEN};
use fshv_core::model::{Servo, Vessel, VesselModel};
use fshv_core::Error;
use nalgebra::{SVector, Vector2};

#[link(name = "c")]
unsafe extern "C" {
    fn write(fd: i32, buf: *const u8, count: usize) -> isize;
    /// Never defined: referencing it from the panic handler makes any reachable panic a
    /// link error.
    fn fshv_firmware_check_found_a_reachable_panic() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe { fshv_firmware_check_found_a_reachable_panic() }
}

/// A fixed-size text buffer with just enough formatting for the summary. `core::fmt`
/// is avoided on purpose: its float and padding code keeps panic paths, which would hide
/// whether the controllers have any.
struct Out {
    buf: [u8; 1024],
    len: usize,
}

impl Out {
    fn str(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        self
    }

    fn uint(&mut self, mut v: u64) -> &mut Self {
        let mut digits = [0u8; 20];
        let mut n = 0;
        loop {
            if let Some(d) = digits.get_mut(n) {
                *d = b'0' + (v % 10) as u8;
            }
            n += 1;
            v /= 10;
            if v == 0 || n == digits.len() {
                break;
            }
        }
        while n > 0 {
            n -= 1;
            if let (Some(&d), Some(slot)) = (digits.get(n), self.buf.get_mut(self.len)) {
                *slot = d;
                self.len += 1;
            }
        }
        self
    }

    /// `v` rounded to 3 decimals.
    fn fixed3(&mut self, v: f64) -> &mut Self {
        if !v.is_finite() {
            return self.str("non-finite");
        }
        if v < 0.0 {
            self.str("-");
        }
        let milli = (v.abs() * 1000.0 + 0.5) as u64;
        self.uint(milli / 1000).str(".");
        let frac = milli % 1000;
        if frac < 100 {
            self.str("0");
        }
        if frac < 10 {
            self.str("0");
        }
        self.uint(frac)
    }

    fn flush(&mut self) {
        let len = if self.len <= self.buf.len() {
            self.len
        } else {
            self.buf.len()
        };
        // SAFETY: `buf[..len]` is initialised memory owned by `self`.
        unsafe { write(1, self.buf.as_ptr(), len) };
        self.len = 0;
    }
}

const TS: f32 = 0.01;
const M: usize = 20;

struct Outcome {
    yaw_deg: f64,
    /// Largest |ψ̇_d| and |ψ̈_d| the reference asked for, and whether within its limits.
    max_ref_rate_deg: f64,
    ref_within_limits: bool,
    max_roll_deg: f64,
    max_delta_deg: f64,
    /// Samples the estimator's gate left out (perfect sensors: none expected).
    rejected: u64,
}

fn turn() -> Result<Outcome, Error> {
    let g: Gains<f32> = Gains::DEFAULT.cast();
    let vessel: Vessel<f32> = Vessel::TABLE1.cast();
    let servo: Servo<f32> = Servo::TABLE1.cast();
    let mut rise = Rise::new(RiseParams::from_gains(&g, TS), vessel)?;
    let mut dob = Dob::new(&FastParams::from_gains(&g, servo, TS / M as f32))?;
    let limits: TurnLimits<f32> = TurnLimits::TYPICAL.cast();
    let mut refm = ReferenceModel::new(0.35f32, 1.0, TS)?.with_limits(limits)?;
    refm.reset(0.0)?;
    let (r_max, a_max) = (
        limits.r_max.unwrap_or(f32::INFINITY),
        limits.a_max.unwrap_or(f32::INFINITY),
    );
    let (mut max_ref_rate, mut ref_within_limits) = (0.0f32, true);
    // The estimator of MODEL.md §17 between the sensors and RISE, from the embedded
    // constants (no std to compute them here). These sensors have no delay.
    let est_par = EstimatorParams {
        delay: 0,
        ..EstimatorParams::TYPICAL.cast::<f32>()
    };
    let mut est =
        SlowEstimator::from_matrices(&est_par, vessel, &EstimatorMatrices::TYPICAL.cast())?;
    let mut rejected = 0u64;
    rise.reset();
    dob.reset();
    est.reset();

    // The plant, in f64.
    let plant = VesselModel::new(Vessel::TABLE1)?;
    let plant_servo = Servo::TABLE1;
    let tf = TS as f64 / M as f64;
    let (mut x, mut z1, mut z2) = (
        SVector::<f64, 6>::zeros(),
        Vector2::<f64>::zeros(),
        Vector2::<f64>::zeros(),
    );
    let course = 60f32.to_radians();
    let (mut max_roll, mut max_delta) = (0.0f64, 0.0f64);
    for _ in 0..6000 {
        // Autopilot, 100 Hz: read sensors, step, hand δ_cmd to the flap drives.
        let y = VesselMeasurement {
            roll: x[0] as f32,
            yaw: x[1] as f32,
            roll_rate: x[2] as f32,
            yaw_rate: x[3] as f32,
        };
        let r = refm.step(course)?;
        max_ref_rate = max_ref_rate.max(r.yaw_rate.abs());
        ref_within_limits &= r.yaw_rate.abs() <= r_max && r.yaw_accel.abs() <= a_max;
        let e = est.correct_and_predict(&y)?;
        rejected += e.rejected.iter().filter(|&&r| r).count() as u64;
        let delta_cmd = rise.step(&e.estimate, &r)?.delta_cmd;
        // δ̂_k: the flap deflection the fast loop measures at substep 0 of this tick.
        est.advance(&z1.map(|v| v as f32))?;
        for _ in 0..M {
            // Flap drives, 2 kHz.
            let u = dob
                .step(&delta_cmd, &z1.map(|v| v as f32), &z2.map(|v| v as f32))?
                .u_c;
            let acc = plant_servo.accel(&z2, &u.map(|v| v as f64), &Vector2::new(10.0, -5.0));
            z2 += acc * tf;
            z1 += z2 * tf;
            let d = plant.derivative(&x, &z1, &Vector2::zeros());
            x += d * tf;
        }
        max_roll = max_roll.max(x[0].abs());
        max_delta = max_delta.max(z1[0].abs()).max(z1[1].abs());
    }
    Ok(Outcome {
        yaw_deg: x[1].to_degrees(),
        max_ref_rate_deg: (max_ref_rate as f64).to_degrees(),
        ref_within_limits,
        max_roll_deg: max_roll.to_degrees(),
        max_delta_deg: max_delta.to_degrees(),
        rejected,
    })
}

/// The baseline pair and the error path: one step each, a NaN refused.
fn baseline() -> Result<bool, Error> {
    let g: Gains<f32> = Gains::DEFAULT.cast();
    let mut sf = StateFeedback::new(g.kp_sf, g.kd_sf, Vessel::TABLE1.cast(), Some([0.35, 0.35]))?;
    let mut fb = ServoFeedback::new(&FastParams::from_gains(
        &g,
        Servo::TABLE1.cast(),
        TS / M as f32,
    ))?;
    let y = VesselMeasurement {
        yaw: 0.0,
        ..Default::default()
    };
    let r = Reference {
        yaw: 0.2,
        ..Default::default()
    };
    let cmd = sf.step(&y, &r)?.delta_cmd;
    let u = fb.step(&cmd, &Vector2::zeros(), &Vector2::zeros())?.u_c;
    let refused = sf
        .step(
            &VesselMeasurement {
                roll: f32::NAN,
                ..y
            },
            &r,
        )
        .is_err();
    sf.reset();
    fb.reset();
    Ok(refused && u[0].is_finite() && u[0] != 0.0)
}

/// The HIL frame codec (`hil::frame`): a sensor frame and a command round trip through
/// a stack buffer, and a corrupted one is refused — heap-free and panic-free like the rest.
fn hil_codec(yaw: f64) -> bool {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let s = Sensors {
        t: 0.01,
        yaw,
        delta: [0.1, -0.1],
        ..Default::default()
    };
    let sent = Frame {
        seq: 1,
        body: Body::Sensors(s),
    };
    let Ok(n) = sent.encode(&mut buf) else {
        return false;
    };
    let round = buf.get(..n).map(Frame::decode) == Some(Ok(sent));
    let cmd = Frame {
        seq: 1,
        body: Body::UC([0.5, -0.5]),
    };
    let Ok(m) = cmd.encode(&mut buf) else {
        return false;
    };
    if let Some(b) = buf.get_mut(20) {
        *b ^= 1;
    }
    let refused = buf.get(..m).map(Frame::decode).is_some_and(|r| r.is_err());
    round && refused
}

fn sizes<T: fshv_core::Real>(out: &mut Out) {
    out.str("Rise ").uint(size_of::<Rise<T>>() as u64);
    out.str(", Dob ").uint(size_of::<Dob<T>>() as u64);
    out.str(", StateFeedback ")
        .uint(size_of::<StateFeedback<T>>() as u64);
    out.str(", ServoFeedback ")
        .uint(size_of::<ServoFeedback<T>>() as u64);
    out.str(", ReferenceModel ")
        .uint(size_of::<ReferenceModel<T>>() as u64);
    out.str(", SlowEstimator ")
        .uint(size_of::<SlowEstimator<T>>() as u64);
}

fn error_field(e: &Error) -> &'static str {
    match *e {
        Error::Invalid { field, .. } | Error::NonFinite { field, .. } => field,
        Error::Singular { what, .. } => what,
        Error::Cancelled => "cancelled",
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    let mut out = Out {
        buf: [0; 1024],
        len: 0,
    };
    let code = match (turn(), baseline()) {
        (Ok(o), Ok(refused)) => {
            let codec = hil_codec(o.yaw_deg.to_radians());
            out.str("fshv-firmware-check (no_std, f32 controllers): 60 deg turn -> heading ")
                .fixed3(o.yaw_deg)
                .str(" deg after 60 s, reference within 5 deg/s, 2 deg/s^2: ")
                .str(if o.ref_within_limits { "yes" } else { "NO" })
                .str(" (max |rate| ")
                .fixed3(o.max_ref_rate_deg)
                .str(" deg/s), max |roll| ")
                .fixed3(o.max_roll_deg)
                .str(" deg, max |delta| ")
                .fixed3(o.max_delta_deg)
                .str(" deg; estimator gate rejections ")
                .uint(o.rejected)
                .str("; baseline refuses NaN: ")
                .str(if refused { "yes" } else { "NO" })
                .str("; HIL frame codec round trip: ")
                .str(if codec { "yes" } else { "NO" })
                .str("\nstate size in bytes, f32: ");
            sizes::<f32>(&mut out);
            out.str("\nstate size in bytes, f64: ");
            sizes::<f64>(&mut out);
            out.str("\n");
            if (o.yaw_deg - 60.0).abs() < 0.5 && o.ref_within_limits && refused && codec {
                0
            } else {
                1
            }
        }
        (Err(e), _) | (_, Err(e)) => {
            out.str("fshv-firmware-check: a controller refused: ")
                .str(error_field(&e))
                .str("\n");
            2
        }
    };
    out.flush();
    code
}
