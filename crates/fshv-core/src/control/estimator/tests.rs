use super::*;
use crate::error::Error;
use nalgebra::Matrix4;

/// A filter whose matrices need no std: identity dynamics, unit covariances.
fn plain(delay: usize) -> SlowEstimator<f64> {
    let par = EstimatorParams {
        delay,
        ..EstimatorParams::TYPICAL
    };
    let m = EstimatorMatrices {
        a_d: Matrix6::identity(),
        q_d: Matrix6::identity() * 1e-4,
        r: Matrix4::identity() * 1e-2,
        p_inf: Matrix6::identity(),
    };
    SlowEstimator::from_matrices(&par, Vessel::TABLE1, &m).unwrap()
}

fn meas(v: [f64; 4]) -> VesselMeasurement<f64> {
    VesselMeasurement {
        roll: v[0],
        yaw: v[1],
        roll_rate: v[2],
        yaw_rate: v[3],
    }
}

#[test]
fn bad_parameters_and_matrices_are_refused_by_name() {
    let msg = |par: EstimatorParams<f64>| par.validate().unwrap_err().to_string();
    let t = EstimatorParams::TYPICAL;
    t.validate().unwrap();
    assert!(msg(EstimatorParams { tau_b: 0.0, ..t }).contains("estimator.tau_b = 0"));
    assert!(msg(EstimatorParams {
        sigma_b: [0.085, -1.0],
        ..t
    })
    .contains("estimator.sigma_b[1]"));
    assert!(msg(EstimatorParams { delay: 17, ..t }).contains("estimator.delay = 17"));
    assert!(msg(EstimatorParams {
        gate: f64::NAN,
        ..t
    })
    .contains("estimator.gate = NaN"));
    assert!(msg(EstimatorParams { gate: 0.0, ..t }).contains("estimator.gate = 0"));
    EstimatorParams {
        gate: f64::INFINITY,
        ..t
    }
    .validate()
    .unwrap();
    let good = *plain(0).matrices();
    let s = |m: &Matrix6<f64>| m.transpose().as_slice().to_vec();
    let r: Vec<f64> = good.r.as_slice().to_vec();
    let e = SlowEstimator::from_slices(
        &t,
        Vessel::TABLE1,
        &s(&good.a_d)[..35],
        &s(&good.q_d),
        &r,
        &s(&good.p_inf),
    );
    assert!(e
        .unwrap_err()
        .to_string()
        .contains("estimator.a_d (entries) = 35"));
    let refused = |edit: fn(&mut EstimatorMatrices<f64>)| {
        let mut bad = good;
        edit(&mut bad);
        bad.validate().unwrap_err().to_string()
    };
    assert!(refused(|m| m.q_d[(4, 4)] = f64::INFINITY).contains("estimator.q_d = inf"));
    assert!(refused(|m| m.r[(2, 2)] = -1e-3).contains("estimator.r (Cholesky pivot) = -0.001"));
    assert!(refused(|m| m.p_inf[(0, 1)] = 0.5).contains("estimator.p_inf (asymmetry)"));
    // Row-major slices give the same filter as the matrices.
    let e = SlowEstimator::from_slices(
        &t,
        Vessel::TABLE1,
        &s(&good.a_d),
        &s(&good.q_d),
        &r,
        &s(&good.p_inf),
    )
    .unwrap();
    assert_eq!(e.matrices(), &good);
}

#[test]
fn errors_leave_the_state_untouched() {
    let mut e = plain(2);
    let fresh = e;
    // Tick 0 starts the estimate from y_0: a non-finite one cannot.
    assert!(matches!(
        e.correct_and_predict(&meas([0.0, f64::NAN, 0.0, 0.0])),
        Err(Error::NonFinite { field: "yaw", .. })
    ));
    assert_eq!(e, fresh);
    assert!(
        e.advance(&Vector2::zeros()).is_err(),
        "advance before correct"
    );
    assert_eq!(e, fresh);
    for k in 0..5 {
        e.correct_and_predict(&meas([0.01 * k as f64, 0.1, 0.0, 0.0]))
            .unwrap();
        let before = e;
        let twice = e.correct_and_predict(&meas([0.0; 4])).unwrap_err();
        assert!(
            twice.to_string().contains("estimator call order"),
            "{twice}"
        );
        assert!(matches!(
            e.advance(&Vector2::new(0.0, f64::INFINITY)),
            Err(Error::NonFinite {
                field: "delta_hat[1] (aileron)",
                ..
            })
        ));
        assert_eq!(e, before);
        e.advance(&Vector2::new(0.01, 0.0)).unwrap();
    }
    // An overflowing measurement (finite, gate off) overflows the state: refused.
    let mut e2 = SlowEstimator {
        par: EstimatorParams {
            gate: f64::INFINITY,
            ..*e.params()
        },
        ..e
    };
    let before = e2;
    assert!(e2
        .correct_and_predict(&meas([f64::MAX, 0.0, 0.0, 0.0]))
        .is_err());
    assert_eq!(e2, before);
    e.reset();
    assert_eq!(e, fresh);
}

#[test]
fn an_overflowing_time_update_leaves_the_state_untouched() {
    // A_d = 1e200 I: P⁻ = A_d P⁺ A_dᵀ + Q_d overflows in `advance`, after the kernel has
    // written the covariance's spare slot; the estimator must still equal what it was
    let m = EstimatorMatrices {
        a_d: Matrix6::identity() * 1e200,
        q_d: Matrix6::identity() * 1e-4,
        r: Matrix4::identity() * 1e-2,
        p_inf: Matrix6::identity(),
    };
    let par = EstimatorParams {
        delay: 0, // the time update from tick 0 on
        ..EstimatorParams::TYPICAL
    };
    let mut e = SlowEstimator::from_matrices(&par, Vessel::TABLE1, &m)
        .expect("finite constants (not a fixed point: the recursion runs)");
    e.correct_and_predict(&meas([0.01, 0.1, 0.0, 0.0])).unwrap();
    let (before, kept) = (e, e.kept());
    let err = e.advance(&Vector2::new(0.01, 0.0)).unwrap_err();
    assert!(err.to_string().contains("estimator covariance"), "{err}");
    assert_eq!(e, before);
    assert_eq!(e.kept(), kept);
    assert_eq!(
        format!("{e:?}"),
        format!("{before:?}"),
        "Debug shows the current P only"
    );
}

#[test]
fn empty_kept_set_changes_nothing_and_masking_zeros_the_left_out_columns() {
    let mut e = plain(0);
    e.correct_and_predict(&meas([0.0; 4])).unwrap();
    e.advance(&Vector2::zeros()).unwrap();
    let (x, p) = e.kept();
    let out = e.correct_and_predict(&meas([f64::NAN; 4])).unwrap();
    assert_eq!(out.rejected, [true; 4]);
    assert_eq!(e.kept(), (x, p));
    let k = e.gain([true, false, true, false]).unwrap();
    assert!(k
        .column(1)
        .iter()
        .chain(k.column(3).iter())
        .all(|&v| v == 0.0));
}

#[cfg(feature = "std")]
mod std_side;

/// Constants that do not solve the DARE (here P∞ = I for A = I, Q = 1e-4 I, R = 1e-2 I)
/// start the recursion, never the steady-state shortcut: K moves off the given P∞'s
/// towards the true fixed point's.
#[test]
fn matrices_off_the_fixed_point_run_the_recursion() {
    let mut e = plain(0);
    assert!(!e.steady && !e.fixed_point);
    let k0 = e.gain([true; 4]).unwrap()[(0, 0)];
    for _ in 0..500 {
        e.correct_and_predict(&meas([0.0; 4])).unwrap();
        e.advance(&Vector2::zeros()).unwrap();
    }
    let k = e.gain([true; 4]).unwrap()[(0, 0)];
    assert!(
        !e.steady,
        "never snapped to a P∞ that is not the fixed point"
    );
    assert!(
        k0 > 0.9 && k < 0.2,
        "K00 {k0} -> {k}: converged away from the given P∞"
    );
    e.reset();
    assert!(!e.steady);
}

/// The estimator's sin and cos of φ: within an ulp of `T`'s own on [−π/4, π/4]; beyond,
/// the step is the one by `T`'s own.
#[test]
fn roll_sin_cos_is_within_an_ulp() {
    let (mut worst64, mut worst32) = (0.0f64, 0.0f64);
    for i in 0..=200_000 {
        let x = (i as f64 / 100_000.0 - 1.0) * core::f64::consts::FRAC_PI_4;
        let (s, c) = predict::kernel_sin_cos(x);
        let ulp = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
        worst64 = worst64.max((s - x.sin()).abs() / ulp(x.sin()));
        worst64 = worst64.max((c - x.cos()).abs() / ulp(x.cos()));
        let xf = x as f32;
        let (s, c) = predict::kernel_sin_cos(xf);
        let ulp = |v: f32| f32::EPSILON * v.abs().max(f32::MIN_POSITIVE);
        worst32 = worst32.max(((s - xf.sin()).abs() / ulp(xf.sin())) as f64);
        worst32 = worst32.max(((c - xf.cos()).abs() / ulp(xf.cos())) as f64);
    }
    eprintln!("sin, cos of |φ| ≤ π/4 against std: {worst64:.2} ε|v| (f64), {worst32:.2} (f32)");
    assert!(worst64 <= 1.0 && worst32 <= 1.0, "{worst64} {worst32} ulp");
    for x in [0.0, -0.0, 1e-300, 5e-324] {
        assert_eq!(predict::kernel_sin_cos(x), (x, 1.0));
    }
    let e = plain(0);
    for phi in [0.5, -0.78, 0.8, -2.5, 1e6] {
        let x = [phi, 0.1, 0.2, -0.1, 0.01, 0.0];
        let by_libm = e.rk4(&x, &Vector2::new(0.01, 0.0), |p| p.sin_cos());
        let step = e.predict(&x, &Vector2::new(0.01, 0.0)).unwrap();
        if phi.abs() > 0.79 {
            assert_eq!(step, by_libm, "φ = {phi}: the step by T's sin and cos");
        } else {
            let rel = (0..6)
                .map(|i| (step[i] - by_libm[i]).abs() / by_libm[i].abs())
                .fold(0.0, f64::max);
            assert!(rel < 1e-15, "φ = {phi}: {rel:e}");
        }
    }
}

/// The kernels that skip A_d's and R's zeros give the dense kernels' values (a skipped
/// term is an exact zero, or a unit, of the dense sum in the same order).
#[test]
fn sparse_kernels_are_the_dense_ones() {
    let m = EstimatorMatrices::TYPICAL;
    let (a, q) = (m.a_d.data.0, m.q_d.data.0);
    let zeros = covariance::Zeros::of(&a, &m.r);
    assert!(zeros.a && zeros.r, "TYPICAL has the zeros");
    // a symmetric P of no structure
    let p: Cols<f64, 6> = core::array::from_fn(|j| {
        core::array::from_fn(|i| {
            1e-6 * (1.0 + (i * j) as f64 + (i + j) as f64 * 0.3) + if i == j { 1e-4 } else { 0.0 }
        })
    });
    let propagate = |sparse| {
        let mut out = [[f64::NAN; 6]; 6];
        covariance::propagate(&a, &p, &q, sparse, &mut out);
        out
    };
    assert_eq!(propagate(true), propagate(false));
    let k = filter::gain(&p, &m.r, [true, false, true, true]).unwrap();
    let joseph = |r_diagonal| {
        let mut out = [[f64::NAN; 6]; 6];
        filter::joseph(&p, &k, &m.r, r_diagonal, &mut out);
        out
    };
    assert_eq!(joseph(true), joseph(false));
    // an A_d without them takes the dense path
    let mut dense = m;
    dense.a_d[(4, 0)] = 1e-9;
    assert!(!covariance::Zeros::of(&dense.a_d.data.0, &dense.r).a);
}
