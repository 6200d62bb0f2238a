//! No controller panics on any input, in `f32` or `f64`: a step returns `Ok` only with a
//! finite command, and an `Err` leaves the controller's state exactly as it was
//! (control/mod.rs, "Errors instead of panics"). Hostile inputs: NaN, ±∞, ±0, the
//! extremes of the type, subnormals, ±π/2 of roll, magnitudes 1e-300..1e300 and plain
//! values, drawn reproducibly, 20,000 steps per controller and precision, with and
//! without limits.
mod common;

use common::{controllers, Rng};
use core::cell::RefCell;
use fshv_core::control::{Reference, VesselMeasurement};
use fshv_core::real::c;
use fshv_core::{Error, Real};
use nalgebra::Vector2;

fn finite2<T: Real>(v: &Vector2<T>) -> bool {
    v[0].is_finite() && v[1].is_finite()
}

/// Steps `ctl` on `input()`, checking the contract; returns how many steps erred.
fn hammer<C: Copy + PartialEq + core::fmt::Debug, O>(
    mut ctl: C,
    n: usize,
    mut step: impl FnMut(&mut C) -> Result<O, Error>,
    ok_finite: impl Fn(&O) -> bool,
) -> usize {
    let mut errors = 0;
    for k in 0..n {
        let before = ctl;
        match step(&mut ctl) {
            Ok(out) => assert!(ok_finite(&out), "step {k}: Ok with a non-finite command"),
            Err(_) => {
                assert_eq!(ctl, before, "step {k}: an error changed the state");
                errors += 1;
            }
        }
    }
    errors
}

fn run<T: Real>(limits: bool, seed: u64) {
    const N: usize = 20_000;
    let ctl = controllers::<T>(limits);
    let rng = RefCell::new(Rng(seed));
    let h = || c::<T>(rng.borrow_mut().hostile());
    let meas = || VesselMeasurement {
        roll: h(),
        yaw: h(),
        roll_rate: h(),
        yaw_rate: h(),
    };
    let reference = || Reference {
        yaw: h(),
        yaw_rate: h(),
        yaw_accel: h(),
    };
    let vec2 = || Vector2::new(h(), h());

    let e = hammer(
        ctl.rise,
        N,
        |r| r.step(&meas(), &reference()),
        |o| finite2(&o.delta_cmd) && o.k1.is_finite(),
    );
    assert!(
        e > 0 && e < N,
        "rise: {e} errors of {N}: the generator must exercise both paths"
    );
    let e = hammer(
        ctl.sf,
        N,
        |r| r.step(&meas(), &reference()),
        |o| finite2(&o.delta_cmd),
    );
    assert!(e > 0 && e < N, "state feedback: {e} errors of {N}");
    let e = hammer(
        ctl.dob,
        N,
        |d| d.step(&vec2(), &vec2(), &vec2()),
        |o| finite2(&o.u_c) && finite2(&o.f2_hat),
    );
    assert!(e > 0 && e < N, "dob: {e} errors of {N}");
    let e = hammer(
        ctl.fb,
        N,
        |d| d.step(&vec2(), &vec2(), &vec2()),
        |o| finite2(&o.u_c),
    );
    assert!(e > 0 && e < N, "servo feedback: {e} errors of {N}");
    let e = hammer(
        ctl.refm,
        N,
        |m| m.step(h()),
        |o| o.yaw.is_finite() && o.yaw_rate.is_finite() && o.yaw_accel.is_finite(),
    );
    assert!(e > 0 && e < N, "reference model: {e} errors of {N}");
}

#[test]
fn hostile_inputs_f64() {
    run::<f64>(false, 1);
    run::<f64>(true, 2);
}

#[test]
fn hostile_inputs_f32() {
    run::<f32>(false, 3);
    run::<f32>(true, 4);
}

#[test]
fn overflowing_finite_measurement_is_an_error_not_an_infinite_command() {
    // Finite in, infinite out would be worse than NaN in: each law must refuse it.
    let mut ctl = controllers::<f32>(false);
    let y = VesselMeasurement {
        roll: 0.0,
        yaw: 0.0,
        roll_rate: 3e38,
        yaw_rate: 0.0,
    };
    assert!(matches!(
        ctl.sf.step(&y, &Reference::default()),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        ctl.rise.step(&y, &Reference::default()),
        Err(Error::NonFinite { .. })
    ));
    let big = Vector2::new(3e38f32, 0.0);
    assert!(matches!(
        ctl.fb.step(&big, &Vector2::zeros(), &Vector2::zeros()),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        ctl.dob.step(&big, &Vector2::zeros(), &Vector2::zeros()),
        Err(Error::NonFinite { .. })
    ));
    // ψ_c − ψ_d overflows f32 when they are far apart.
    ctl.refm.reset(-3e38).unwrap();
    let before = ctl.refm;
    assert!(matches!(ctl.refm.step(3e38), Err(Error::NonFinite { .. })));
    assert_eq!(ctl.refm, before);
}
