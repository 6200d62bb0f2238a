//! Nanoseconds per `step` of each controller, f32 and f64 (docs/embedding.md):
//!
//! ```text
//! cargo bench -p fshv-core --bench controllers
//! ```
//!
//! Each step sees a fresh, plausible measurement (a sweep, drawn beforehand into a table
//! of 1024 so that only the step is timed) and the controller state carries over, as in
//! a real loop. The limited reference model (MODEL.md §16, typical limits) follows
//! course commands of ±5 rad, so that its limits act most of the time.
//!
//! `SlowEstimator::tick (d = 1, ...)` is one slow tick of the estimator of MODEL.md §17–18
//! (`correct_and_predict` then `advance`) with `EstimatorParams::TYPICAL`'s delay of one
//! tick, so that the returned estimate is one RK4 prediction ahead of the kept one, built
//! as firmware builds it (`from_matrices` with `EstimatorMatrices::TYPICAL`): on the
//! sweep, whose innovations the gate mostly refuses (the full recursion: gain, Joseph
//! form, A P Aᵀ + Q), on quiet measurements the model explains (the steady-state
//! correction), and on the same quiet measurements with the yaw-rate gyro dropped out once
//! every 64 ticks (`recovering`: every channel kept but P⁻ off P∞, the full recursion a
//! run with the typical sensors spends most of its ticks in after its false rejections).
use criterion::{criterion_group, criterion_main, Criterion};
use fshv_core::control::{
    Dob, EstimatorMatrices, EstimatorParams, FastParams, Gains, Reference, ReferenceModel, Rise,
    RiseParams, ServoFeedback, SlowEstimator, StateFeedback, TurnLimits, VesselMeasurement,
};
use fshv_core::model::{Servo, Vessel};
use fshv_core::real::c;
use fshv_core::Real;
use nalgebra::Vector2;
use std::hint::black_box;

/// A small, slowly varying input at sample k.
fn wiggle<T: Real>(k: u32, phase: f64) -> T {
    c(0.05 * (0.001 * k as f64 + phase).sin())
}

/// The inputs of sample k, all of them, tabulated.
struct Inputs<T: Real> {
    meas: Vec<VesselMeasurement<T>>,
    reference: Vec<Reference<T>>,
    delta_cmd: Vec<Vector2<T>>,
    z1: Vec<Vector2<T>>,
    z2: Vec<Vector2<T>>,
    psi_c: Vec<T>,
}

const N: usize = 1024;

fn inputs<T: Real>() -> Inputs<T> {
    let ks = || (0..N as u32).map(|k| k * 37);
    Inputs {
        meas: ks()
            .map(|k| VesselMeasurement {
                roll: wiggle(k, 0.0),
                yaw: wiggle(k, 1.0),
                roll_rate: wiggle(k, 2.0),
                yaw_rate: wiggle(k, 3.0),
            })
            .collect(),
        reference: ks()
            .map(|k| Reference {
                yaw: wiggle(k, 4.0),
                yaw_rate: wiggle(k, 5.0),
                yaw_accel: wiggle(k, 6.0),
            })
            .collect(),
        delta_cmd: ks()
            .map(|k| Vector2::new(wiggle(k, 4.0), wiggle(k, 5.0)))
            .collect(),
        z1: ks()
            .map(|k| Vector2::new(wiggle(k, 7.0), wiggle(k, 8.0)))
            .collect(),
        z2: ks()
            .map(|k| Vector2::new(wiggle(k, 9.0), wiggle(k, 10.0)))
            .collect(),
        psi_c: ks().map(|k| wiggle(k, 11.0)).collect(),
    }
}

fn bench<T: Real>(cr: &mut Criterion, name: &str) {
    let ts = 0.01;
    let g: Gains<T> = Gains::DEFAULT.cast();
    let fp = FastParams::from_gains(&g, Servo::TABLE1.cast(), c(ts / 20.0));
    let inp = inputs::<T>();
    let mut group = cr.benchmark_group(name);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % N;
        k
    };

    let mut rise = Rise::new(RiseParams::from_gains(&g, c(ts)), Vessel::TABLE1.cast()).unwrap();
    group.bench_function("Rise::step", |b| {
        b.iter(|| {
            let i = next();
            black_box(rise.step(black_box(&inp.meas[i]), black_box(&inp.reference[i])))
        })
    });
    let mut sf = StateFeedback::new(g.kp_sf, g.kd_sf, Vessel::TABLE1.cast(), None).unwrap();
    group.bench_function("StateFeedback::step", |b| {
        b.iter(|| {
            let i = next();
            black_box(sf.step(black_box(&inp.meas[i]), black_box(&inp.reference[i])))
        })
    });
    let mut dob = Dob::new(&fp).unwrap();
    group.bench_function("Dob::step", |b| {
        b.iter(|| {
            let i = next();
            black_box(dob.step(
                black_box(&inp.delta_cmd[i]),
                black_box(&inp.z1[i]),
                black_box(&inp.z2[i]),
            ))
        })
    });
    let mut fb = ServoFeedback::new(&fp).unwrap();
    group.bench_function("ServoFeedback::step", |b| {
        b.iter(|| {
            let i = next();
            black_box(fb.step(
                black_box(&inp.delta_cmd[i]),
                black_box(&inp.z1[i]),
                black_box(&inp.z2[i]),
            ))
        })
    });
    let mut refm = ReferenceModel::<T>::new(c(0.35), c(1.0), c(ts)).unwrap();
    group.bench_function("ReferenceModel::step", |b| {
        b.iter(|| {
            let i = next();
            black_box(refm.step(black_box(inp.psi_c[i])))
        })
    });
    let mut limited = ReferenceModel::<T>::new(c(0.35), c(1.0), c(ts))
        .unwrap()
        .with_limits(TurnLimits::TYPICAL.cast())
        .unwrap();
    let big: T = c(100.0);
    group.bench_function("ReferenceModel::step (turn limits)", |b| {
        b.iter(|| {
            let i = next();
            black_box(limited.step(black_box(inp.psi_c[i] * big)))
        })
    });
    let new_estimator = || {
        SlowEstimator::from_matrices(
            &EstimatorParams::TYPICAL.cast::<T>(),
            Vessel::TABLE1.cast(),
            &EstimatorMatrices::TYPICAL.cast(),
        )
        .unwrap()
    };
    // An estimator that refused a tick would return early and time less than a tick:
    // these inputs must run error-free far longer than any measurement does. The gate
    // does not change the work (the correction has no branch on the channels kept).
    let mut est = new_estimator();
    for k in 0..100_000 {
        let i = k % N;
        est.correct_and_predict(&inp.meas[i]).unwrap();
        est.advance(&inp.delta_cmd[i]).unwrap();
    }
    let mut est = new_estimator();
    group.bench_function("SlowEstimator::tick (d = 1, full recursion)", |b| {
        b.iter(|| {
            let i = next();
            let out = est.correct_and_predict(black_box(&inp.meas[i]));
            black_box(est.advance(black_box(&inp.delta_cmd[i])).is_ok());
            black_box(out)
        })
    });
    // What a run spends most of its ticks on: measurements the model explains (straight
    // running, innovations of a few µrad), every channel kept, so P⁻ stays P∞ and the
    // correction is the steady-state one (MODEL.md §17).
    let quiet: Vec<VesselMeasurement<T>> = inp
        .meas
        .iter()
        .map(|m| VesselMeasurement {
            roll: m.roll * c(1e-4),
            yaw: m.yaw * c(1e-4),
            roll_rate: m.roll_rate * c(1e-4),
            yaw_rate: m.yaw_rate * c(1e-4),
        })
        .collect();
    let mut est = new_estimator();
    let zero = Vector2::zeros();
    for q in &quiet {
        let out = est.correct_and_predict(q).unwrap();
        assert_eq!(out.rejected, [false; 4], "the quiet inputs must be kept");
        est.advance(&zero).unwrap();
    }
    group.bench_function("SlowEstimator::tick (d = 1, steady)", |b| {
        b.iter(|| {
            let i = next();
            let out = est.correct_and_predict(black_box(&quiet[i]));
            black_box(est.advance(black_box(&zero)).is_ok());
            black_box(out)
        })
    });
    // What a run with the typical sensors spends most of its ticks on (issue 23: 75 %):
    // every channel kept, but P⁻ off P∞ after a sample left out, so the gain, the Joseph
    // form and A P Aᵀ + Q run until P⁻ is back (≈ 340 ticks); here the yaw-rate gyro
    // drops out once every 64 ticks (never on the first, which the filter starts from), so
    // the filter never gets back to the steady one.
    let recovering: Vec<VesselMeasurement<T>> = quiet
        .iter()
        .enumerate()
        .map(|(i, q)| VesselMeasurement {
            yaw_rate: if i % 64 == 63 {
                c(f64::NAN)
            } else {
                q.yaw_rate
            },
            ..*q
        })
        .collect();
    let mut est = new_estimator();
    for q in &recovering {
        est.correct_and_predict(q).unwrap();
        est.advance(&zero).unwrap();
    }
    group.bench_function("SlowEstimator::tick (d = 1, recovering)", |b| {
        b.iter(|| {
            let i = next();
            let out = est.correct_and_predict(black_box(&recovering[i]));
            black_box(est.advance(black_box(&zero)).is_ok());
            black_box(out)
        })
    });
    group.finish();
}

fn controllers(c: &mut Criterion) {
    bench::<f32>(c, "f32");
    bench::<f64>(c, "f64");
}

criterion_group!(benches, controllers);
criterion_main!(benches);
