//! The closed loop with MODEL.md §17's slow estimator in `f32` (with the controllers, as
//! firmware on a single-precision FPU) against the `f64` one, the plant in `f64` for both
//! (`Simulator::run_in`). Scenario: §17's case — nominal plant, 60° turn, Hs 1.5 m
//! towards 30° (50 ITTC components, seed 1), servo bias d2 = (10, −5) rad/s², the typical
//! preset's slow channels only (σ and the 1-tick delay), the typical estimator (gate on).
//!
//! Issue #21's must-hold, "the f32 estimator agrees with f64 to 1e-5 rad in heading over
//! the 60° case": the f32 estimator fed the very measurements and δ̂ of the f64 run hands
//! its controller a heading within 1e-5 rad of the f64 estimator's at every tick of the
//! 60 s (measured: 8.4e-7 rad for `rise_dob`, 8.1e-7 for the baseline). With the
//! controllers in f32 too, the closed loops drift
//! apart for reasons that are not the estimator's (printed:
//! `cargo test -p fshv-core --test estimator_f32 -- --nocapture`):
//! - the first 20 s (the length of MODEL.md's test vector and of tests/precision.rs):
//!   8.9e-7 rad (`rise_dob`) and 5.2e-7 rad (baseline) — holds;
//! - the whole 60 s of §17's case: 1.13e-5 rad (baseline) and 1.17e-5 rad (`rise_dob`) —
//!   does NOT hold, for reasons that are not the estimator's (docs/estimation.md):
//!   the f32 reference model's ψ_d stagnates as it nears ψ_c (its increments fall below
//!   half an ulp of 1.05 rad: |Δψ_d| reaches 1.3e-5 rad by 60 s, with or without the
//!   estimator, also with perfect sensors), and RISE's β sgn(e2) may flip on a different
//!   tick in f32, depending on the noise's draw (with 0.2.0's noise it did once, at
//!   t = 38.40 s: a 1e-3 rad step of δ_cmd, 1.64e-4 rad of heading; with 0.3.0's it
//!   does not). The 60 s closed loops are held to 1e-3 rad, the size of that step.
#![cfg(feature = "std")] // the simulator is std
use fshv_core::control::Gains;
use fshv_core::control::{SlowEstimator, VesselMeasurement};
use fshv_core::plant::sensors::SensorSpec;
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{
    ControllerKind, EstimatedLog, EstimatorConfig, Log, RunOptions, ServoDisturbance, SimConfig,
    Simulator,
};

/// Heading tolerance, rad.
const YAW_TOL: f64 = 1e-5;

/// The typical preset's slow channels only: their σ and delay, nothing on the fast ones.
fn slow_sensors() -> SensorSpec {
    let t = SensorSpec::TYPICAL;
    let mut s = SensorSpec::NONE;
    s.noise[..4].copy_from_slice(&t.noise[..4]);
    s.delay[..4].copy_from_slice(&t.delay[..4]);
    s
}

fn max_dev(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// §17's case: the simulator and its sea and options.
fn case(controller: ControllerKind, duration: f64) -> (Simulator, Components, RunOptions) {
    let cfg = SimConfig {
        controller,
        gains: Gains::DEFAULT,
        sensors: slow_sensors(),
        estimator: Some(EstimatorConfig::TYPICAL),
        ..Default::default()
    };
    let sim = Simulator::new(cfg).unwrap();
    let sea =
        Components::equal_energy(Spectrum::Ittc, 1.5, 50, 30f64.to_radians(), 1, true).unwrap();
    let o = RunOptions {
        course: 60f64.to_radians(),
        duration,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            ..Default::default()
        },
        ..Default::default()
    };
    (sim, sea, o)
}

/// The f32 estimator on the f64 closed loop's measurements and δ̂ (no fast-channel
/// sensors here, so δ̂_k, the deflection measured at substep 0, is the logged δ at t_k):
/// its heading against the f64 estimator's, at every tick of the 60 s.
fn open_loop(name: &str, controller: ControllerKind) {
    let (sim, sea, o) = case(controller, 60.0);
    let a: Log = sim.run(&o, &sea).unwrap();
    let (par, m) = sim.estimator().unwrap();
    let mut est =
        SlowEstimator::<f32>::from_matrices(&par.cast(), sim.config().vessel.cast(), &m.cast())
            .unwrap();
    let e64 = a.estimated.as_ref().unwrap();
    let mut dev = 0.0f64;
    for k in 0..a.t.len() {
        let y = VesselMeasurement {
            roll: a.measured_roll[k] as f32,
            yaw: a.measured_yaw[k] as f32,
            roll_rate: a.measured_roll_rate[k] as f32,
            yaw_rate: a.measured_yaw_rate[k] as f32,
        };
        let out = est.correct_and_predict(&y).unwrap();
        assert_eq!(
            out.rejected, e64.rejected[k],
            "{name}: tick {k} gated otherwise"
        );
        dev = dev.max((out.estimate.yaw as f64 - e64.x[k][1]).abs());
        let d = a.delta[k];
        est.advance(&nalgebra::Vector2::new(d[0] as f32, d[1] as f32))
            .unwrap();
    }
    println!("{name}, 60 s: the f32 estimator on the f64 run's measurements, max |d yaw estimate| {dev:.2e} rad");
    assert!(
        dev <= YAW_TOL,
        "{name}: the f32 estimate differs by {dev:e} rad"
    );
}

#[test]
fn f32_estimator_agrees_with_f64_over_60_s_on_the_same_measurements() {
    open_loop("rise_dob", ControllerKind::RiseDob);
    open_loop("state_feedback", ControllerKind::StateFeedback);
}

/// Runs §17's case for `duration` s with the estimator and the controllers in both
/// precisions and checks the heading agrees to `tol` (printing the deviations first, and
/// the reference's own f32 drift).
fn compare(name: &str, controller: ControllerKind, duration: f64, tol: f64) -> f64 {
    let (sim, sea, o) = case(controller, duration);
    let a: Log = sim.run_in::<f64>(&o, &sea).unwrap();
    let b: Log = sim.run_in::<f32>(&o, &sea).unwrap();
    assert!(a.diverged_at.is_none() && b.diverged_at.is_none());
    assert!(
        a.yaw.last().unwrap() > &45f64.to_radians(),
        "{name}: the f64 run did not turn"
    );
    let (ea, eb) = (a.estimated.as_ref().unwrap(), b.estimated.as_ref().unwrap());
    let est_yaw = |e: &EstimatedLog| e.x.iter().map(|x| x[1]).collect::<Vec<_>>();
    let rejected = |e: &EstimatedLog| e.rejected.iter().flatten().filter(|r| **r).count();
    let dev = max_dev(&a.yaw, &b.yaw);
    let dev_est = max_dev(&est_yaw(ea), &est_yaw(eb));
    let dev_ref = max_dev(&a.yaw_ref, &b.yaw_ref);
    println!(
        "{name}, {duration} s: f32 vs f64 estimator + controllers, max |d yaw| {dev:.2e} rad, \
         |d yaw estimate| {dev_est:.2e} rad, |d yaw_ref| {dev_ref:.2e} rad; rejected samples \
         f64 {} f32 {}, the same ticks: {}",
        rejected(ea),
        rejected(eb),
        ea.rejected == eb.rejected
    );
    assert!(
        dev <= tol,
        "{name}, {duration} s: heading differs by {dev:e} rad (reference ψ_d by {dev_ref:e})"
    );
    // The f32 run is really another computation, not the f64 one relabelled.
    assert!(dev > 0.0, "{name}: f32 and f64 runs are bit-identical");
    dev
}

#[test]
fn f32_estimator_agrees_with_f64_over_20_s_rise_dob() {
    compare("rise_dob", ControllerKind::RiseDob, 20.0, YAW_TOL);
}

#[test]
fn f32_estimator_agrees_with_f64_over_20_s_baseline() {
    compare(
        "state_feedback",
        ControllerKind::StateFeedback,
        20.0,
        YAW_TOL,
    );
}

/// The whole 60 s closed loop in f32: the reference model's f32 drift and one RISE sign
/// flip (module docs) part the runs by more than the estimator does.
#[test]
fn f32_closed_loops_stay_within_a_milliradian_over_60_s() {
    compare("rise_dob", ControllerKind::RiseDob, 60.0, 1e-3);
    compare("state_feedback", ControllerKind::StateFeedback, 60.0, 1e-3);
}
