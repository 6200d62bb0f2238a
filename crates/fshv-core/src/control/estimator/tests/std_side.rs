//! Tests that need the std side: computed matrices, random draws.
use super::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * (1.0 - u1).ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
}

/// The linear system the filter assumes: x ← A_d x + w, y = H x + v, w ~ N(0, Q_d),
/// v ~ N(0, R) (Q_d and R diagonal).
struct Truth {
    m: EstimatorMatrices<f64>,
    x: SVector<f64, 6>,
    rng: ChaCha8Rng,
}

impl Truth {
    fn new(m: &EstimatorMatrices<f64>, seed: u64) -> Self {
        Self {
            m: *m,
            x: SVector::zeros(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
    fn measure(&mut self) -> [f64; 4] {
        core::array::from_fn(|i| self.x[i] + self.m.r[(i, i)].sqrt() * normal(&mut self.rng))
    }
    fn step(&mut self) {
        let w =
            SVector::<f64, 6>::from_fn(|i, _| self.m.q_d[(i, i)].sqrt() * normal(&mut self.rng));
        self.x = self.m.a_d * self.x + w;
    }
}

/// Every noise of TYPICAL times `scale`: the same linear filter (P∞ ∝ scale², K the
/// same), with the model's nonlinear terms ∝ scale² relative.
fn scaled(scale: f64, delay: usize, gate: f64) -> EstimatorParams<f64> {
    let t = EstimatorParams::TYPICAL;
    EstimatorParams {
        sigma_b: t.sigma_b.map(|s| s * scale),
        noise: t.noise.map(|s| s * scale),
        delay,
        gate,
        ..t
    }
}

fn est(par: &EstimatorParams<f64>) -> SlowEstimator<f64> {
    SlowEstimator::new(par, Vessel::TABLE1).unwrap()
}

fn rel(a: &Matrix6x4<f64>, b: &Matrix6x4<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn p_inf_solves_the_dare_and_is_symmetric_positive_definite() {
    let m = EstimatorMatrices::compute(&EstimatorParams::TYPICAL, &Vessel::TABLE1).unwrap();
    let (a, p, r) = (m.a_d, m.p_inf, m.r);
    let ph = p.fixed_columns::<4>(0).into_owned();
    let s = p.fixed_view::<4, 4>(0, 0) + r;
    let rhs = a * p * a.transpose()
        - a * ph * s.try_inverse().unwrap() * ph.transpose() * a.transpose()
        + m.q_d;
    let residual = (p - rhs).norm() / p.norm();
    let asym = (p - p.transpose()).norm() / p.norm();
    let eig = p.symmetric_eigenvalues();
    eprintln!("DARE residual {residual:e} (relative, Frobenius), asymmetry {asym:e}, eigenvalues of P∞ {:e} .. {:e}", eig.min(), eig.max());
    assert!(residual < 1e-12, "{residual:e}");
    assert!(asym == 0.0 && eig.min() > 0.0);
    // A_c is the Jacobian of the model at rest: compare with central differences.
    let model = VesselModel::new(Vessel::TABLE1).unwrap();
    let e = est(&EstimatorParams::TYPICAL);
    let a_c = continuous_jacobian(&model, 1.0);
    let h = 1e-6;
    for j in 0..6 {
        let mut dx = SVector::<f64, 6>::zeros();
        dx[j] = h;
        let f = |x: SVector<f64, 6>| SVector::from(e.derivative(&x.into(), &Vector2::zeros()));
        let fd = (f(dx) - f(-dx)) / (2.0 * h);
        assert!(
            (fd - a_c.column(j)).norm() <= 1e-8 * (1.0 + fd.norm()),
            "column {j}"
        );
    }
}

/// MODEL.md §17: started at P∞, the time-varying filter is the steady-state one while
/// every channel is kept. With the steady-state shortcut off (and no snap back to P∞),
/// the Joseph update and A P Aᵀ + Q run every tick: K must stay L∞ to rounding.
#[test]
fn all_kept_gate_off_gives_the_steady_gain_on_every_tick() {
    for d in [0, 1] {
        let par = scaled(1.0, d, f64::INFINITY);
        let mut e = est(&par);
        assert!(
            e.steady && e.fixed_point,
            "the computed matrices solve the DARE"
        );
        (e.steady, e.steady_tol) = (false, -1.0); // the recursion, every tick
        let l_inf = e.steady_gain().unwrap();
        let mut truth = Truth::new(e.matrices(), 3);
        let (mut worst, mut asym) = (0.0f64, 0.0f64);
        for k in 0..3000 {
            worst = worst.max(rel(&e.gain([true; 4]).unwrap(), &l_inf));
            let out = e.correct_and_predict(&meas(truth.measure())).unwrap();
            assert_eq!(out.rejected, [false; 4]);
            assert_eq!(out.corrected, k >= d);
            let p = e.kept().1;
            asym = asym.max((p - p.transpose()).amax() / p.amax());
            e.advance(&Vector2::new(0.0, 0.0)).unwrap();
            truth.step();
        }
        eprintln!(
            "d = {d}: max |K − L∞| / |L∞| over 3000 ticks {worst:e}; max asymmetry of P⁺ {asym:e}"
        );
        assert!(!e.steady, "the shortcut stayed off");
        assert!(
            worst > 0.0,
            "the recursion ran: K is L∞ to rounding, not exactly"
        );
        assert!(worst < 1e-9, "{worst:e}");
        assert!(asym < 1e-12, "{asym:e}");
    }
}

#[test]
fn masked_gain_is_the_kept_subset_formula() {
    let e = est(&EstimatorParams::TYPICAL);
    let (p, r) = (e.m.p_inf, e.m.r);
    for mask in 0..16u8 {
        let kept: [bool; 4] = core::array::from_fn(|i| mask & (1 << i) != 0);
        let idx: Vec<usize> = (0..4).filter(|&i| kept[i]).collect();
        let n = idx.len();
        let k = e.gain(kept).unwrap();
        let ph = nalgebra::DMatrix::from_fn(6, n, |i, j| p[(i, idx[j])]);
        let s = nalgebra::DMatrix::from_fn(n, n, |i, j| p[(idx[i], idx[j])] + r[(idx[i], idx[j])]);
        let k_sub = &ph * s.try_inverse().unwrap();
        for (j, &c) in idx.iter().enumerate() {
            let diff = (k.column(c) - k_sub.column(j)).norm();
            assert!(diff <= 1e-12 * k_sub.norm(), "mask {mask:04b}: {diff:e}");
        }
        for c in (0..4).filter(|&i| !kept[i]) {
            assert_eq!(k.column(c).norm(), 0.0);
        }
    }
}

#[test]
fn a_dropped_channel_grows_p_and_the_filter_recovers() {
    // Gate off: only the dropout leaves the channel out.
    let par = scaled(1.0, 1, f64::INFINITY);
    let mut e = est(&par);
    let p_inf = e.m.p_inf;
    let mut truth = Truth::new(e.matrices(), 5);
    let (mut peak, mut err_after) = (0.0f64, 0.0f64);
    for k in 0..3000 {
        let mut y = truth.measure();
        let dropped = (500..1500).contains(&k);
        if dropped {
            y[3] = f64::NAN;
        }
        let out = e.correct_and_predict(&meas(y)).unwrap();
        assert_eq!(out.rejected[3], dropped, "tick {k}");
        if dropped {
            peak = peak.max(e.p.matrix()[(3, 3)] / p_inf[(3, 3)]);
        }
        e.advance(&Vector2::zeros()).unwrap();
        truth.step();
        if k == 2999 {
            err_after = (e.p.matrix() - p_inf).norm() / p_inf.norm();
        }
    }
    eprintln!("yaw-rate gyro out for 10 s: P_rr grows to {peak:.2} × P∞_rr; |P − P∞|/|P∞| 15 s after it returns {err_after:e}");
    assert!(peak > 1.5, "{peak}");
    assert!(err_after < 1e-6, "{err_after:e}");
}

#[test]
fn a_spike_is_rejected_by_the_gate_and_ungated_it_is_not() {
    for gate in [DEFAULT_GATE, f64::INFINITY] {
        let mut e = est(&EstimatorParams {
            gate,
            ..EstimatorParams::TYPICAL
        });
        let mut truth = Truth::new(e.matrices(), 9);
        let (mut false_rejections, mut worst) = (0, 0.0f64);
        for k in 0..2000 {
            let mut y = truth.measure();
            let spike = k % 100 == 50;
            if spike {
                y[3] += 5f64.to_radians();
            }
            let out = e.correct_and_predict(&meas(y)).unwrap();
            if spike {
                assert_eq!(out.rejected[3], gate.is_finite(), "tick {k}");
                worst = worst.max((e.kept().0[3] - truth.x[3]).abs());
            } else {
                false_rejections += out.rejected.iter().filter(|&&r| r).count();
            }
            e.advance(&Vector2::zeros()).unwrap();
            truth.step();
        }
        let sigma_r = e.p.matrix()[(3, 3)].sqrt();
        eprintln!("gate {gate}: 5°/s spikes on r, max |r̂⁺ − r| at a spike {:.1} posterior σ_r; {false_rejections} false rejections of 7,920", worst / sigma_r);
        // A kept spike moves r̂ by K_rr · 5°/s, tens of σ; a rejected one not at all.
        assert_eq!(worst < 4.0 * sigma_r, gate.is_finite());
        // 0.1 % per channel at the gate's level: about 8 of 7,920.
        assert!(false_rejections < 30, "{false_rejections}");
    }
}

#[test]
fn delayed_filter_corrects_tick_k_minus_d_and_predicts_over_the_stored_inputs() {
    // y_k reads tick max(k − d, 0). The delayed filter's kept estimate after step 1 at
    // tick k must be the undelayed filter's at tick k − d, bit for bit (the same
    // operations on the same data), and what it hands out that estimate predicted over
    // δ̂_{k−d} … δ̂_{k−1}.
    let mut truth = Truth::new(
        &EstimatorMatrices::compute(&EstimatorParams::TYPICAL, &Vessel::TABLE1).unwrap(),
        11,
    );
    let n = 200;
    let z: Vec<[f64; 4]> = (0..n)
        .map(|_| {
            let y = truth.measure();
            truth.step();
            y
        })
        .collect();
    let delta: Vec<Vector2<f64>> = (0..n)
        .map(|k| Vector2::new(0.01 * (k as f64 * 0.1).sin(), -0.005))
        .collect();
    let mut plain = est(&scaled(1.0, 0, DEFAULT_GATE));
    let mut undelayed = Vec::new();
    for k in 0..n {
        plain.correct_and_predict(&meas(z[k])).unwrap();
        undelayed.push(plain.kept());
        plain.advance(&delta[k]).unwrap();
    }
    for d in [1, 3] {
        let mut e = est(&scaled(1.0, d, DEFAULT_GATE));
        for k in 0..n {
            let out = e
                .correct_and_predict(&meas(z[k.saturating_sub(d)]))
                .unwrap();
            let j = k.saturating_sub(d);
            assert_eq!(out.corrected, k >= d);
            let kept = if k >= d {
                assert_eq!(e.kept(), undelayed[j], "d = {d}, tick {k}");
                undelayed[j].0
            } else {
                // 0 < k < d: still tick 0's x⁻ = [y_0, 0, 0], P∞.
                let y0 = z[0];
                let x0 = SVector::from([y0[0], y0[1], y0[2], y0[3], 0.0, 0.0]);
                assert_eq!(e.kept(), (x0, e.m.p_inf));
                x0
            };
            let mut x = kept;
            for dh in &delta[j..k] {
                x = e.predict(&x.into(), dh).unwrap().into();
            }
            assert_eq!(
                [
                    out.estimate.roll,
                    out.estimate.yaw,
                    out.estimate.roll_rate,
                    out.estimate.yaw_rate,
                    out.bias[0],
                    out.bias[1]
                ],
                [x[0], x[1], x[2], x[3], x[4], x[5]]
            );
            e.advance(&delta[k]).unwrap();
        }
    }
}

#[test]
fn nees_lies_in_the_99_percent_band() {
    // 50 seeds, NEES of the corrected estimate (6 dof) at fixed ticks. Σ of 50 χ²₆ is
    // χ²₃₀₀: its 0.5 % and 99.5 % points (Wilson–Hilferty) are 240.6 and 366.8, so the
    // average lies in [4.81, 7.34]. Noise scaled by 1e-2 keeps the nominal model's
    // nonlinear terms (∝ x²) 1e-4 of the linear ones the truth has.
    let par = scaled(1e-2, 0, f64::INFINITY);
    let base = est(&par);
    let checks = [1usize, 10, 50, 200];
    let mut sums = [0.0; 4];
    let seeds = 50;
    for seed in 0..seeds {
        let mut e = base;
        let mut truth = Truth::new(e.matrices(), 1000 + seed);
        // The prior at tick 0 is P∞ around x⁻ = 0: draw the truth from it and start the
        // filter there instead of at [y_0, 0, 0].
        let l = e.m.p_inf.cholesky().unwrap().l();
        truth.x = l * SVector::<f64, 6>::from_fn(|_, _| normal(&mut truth.rng));
        e.k = 1;
        for k in 0..=*checks.last().unwrap() {
            e.correct_and_predict(&meas(truth.measure())).unwrap();
            if let Some(i) = checks.iter().position(|&c| c == k) {
                let (x, p) = e.kept();
                let err = x - truth.x;
                sums[i] += (err.transpose() * p.try_inverse().unwrap() * err)[0];
            }
            e.advance(&Vector2::zeros()).unwrap();
            truth.step();
        }
    }
    let avg = sums.map(|s| s / seeds as f64);
    eprintln!(
        "NEES averages over {seeds} seeds at ticks {checks:?}: {avg:.3?} (99 % band [4.81, 7.34])"
    );
    for a in avg {
        assert!((4.81..=7.34).contains(&a), "{avg:?}");
    }
}

#[test]
fn f32_and_f64_estimates_agree() {
    let mut e64 = est(&EstimatorParams::TYPICAL);
    let mut e32 =
        SlowEstimator::<f32>::new(&EstimatorParams::TYPICAL.cast(), Vessel::TABLE1.cast()).unwrap();
    let mut truth = Truth::new(e64.matrices(), 21);
    let sigma = EstimatorParams::TYPICAL.noise;
    let mut worst = [0.0f64; 4];
    for k in 0..3000 {
        let y = meas(truth.measure());
        let delta = Vector2::new(0.05 * (k as f64 * 0.01).sin(), 0.02);
        let a = e64.correct_and_predict(&y).unwrap().estimate;
        let b = e32
            .correct_and_predict(&y.cast())
            .unwrap()
            .estimate
            .cast::<f64>();
        let diff = [
            a.roll - b.roll,
            a.yaw - b.yaw,
            a.roll_rate - b.roll_rate,
            a.yaw_rate - b.yaw_rate,
        ];
        for i in 0..4 {
            worst[i] = worst[i].max(diff[i].abs() / sigma[i]);
        }
        e64.advance(&delta).unwrap();
        e32.advance(&delta.cast()).unwrap();
        truth.step();
    }
    eprintln!("f32 vs f64 over 30 s: max |difference| / sensor σ per channel [φ, ψ, p, r] {:.2e} {:.2e} {:.2e} {:.2e}", worst[0], worst[1], worst[2], worst[3]);
    assert!(worst.iter().all(|&w| w < 0.05), "{worst:?}");
}

#[test]
fn estimator_params_take_the_slow_channels_and_one_delay() {
    use crate::plant::sensors::SensorSpec;
    let base = EstimatorParams::TYPICAL;
    let p = SensorSpec::TYPICAL.estimator_params(&base).unwrap();
    assert_eq!(p, EstimatorParams::TYPICAL);
    let mut s = SensorSpec::TYPICAL;
    s.delay[3] = Some(2);
    let e = s.estimator_params(&base).unwrap_err();
    assert!(e.to_string().contains("sensors.delay.yaw_rate = 2"), "{e}");
    s.delay = [Some(17); 8];
    assert!(s.estimator_params(&base).is_err());
    s = SensorSpec::TYPICAL;
    s.quantum[0] = Some(0.01);
    let p = s.estimator_params(&base).unwrap();
    assert_eq!(p.r_diag()[0], 1e-4 / 12.0);
}

#[test]
fn typical_constants_are_the_computed_matrices() {
    let m = EstimatorMatrices::compute(&EstimatorParams::TYPICAL, &Vessel::TABLE1).unwrap();
    let t = EstimatorMatrices::TYPICAL;
    for (a, b) in [(t.a_d, m.a_d), (t.q_d, m.q_d), (t.p_inf, m.p_inf)] {
        assert!((a - b).norm() <= 1e-14 * b.norm());
    }
    assert_eq!(t.r, m.r);
}

/// The tick's AVX build is the portable one to the bit: the same operations in the same
/// order, on wider registers (a gated, delayed run with the recursion and the shortcut).
#[test]
fn avx_and_portable_ticks_agree_to_the_bit() {
    for d in [0, 1, 3] {
        let mut fast = est(&scaled(1.0, d, DEFAULT_GATE));
        let mut portable = SlowEstimator { avx: false, ..fast };
        eprintln!("d = {d}: the CPU has AVX: {}", fast.avx);
        let mut truth = Truth::new(fast.matrices(), 31);
        let bits = |e: &SlowEstimator<f64>| -> Vec<u64> {
            let (x, p) = e.kept();
            x.iter().chain(p.iter()).map(|v| v.to_bits()).collect()
        };
        for k in 0..2000 {
            let mut y = truth.measure();
            if k % 300 == 7 {
                y[k % 4] += 0.2; // a gate rejection, then the recursion back to P∞
            }
            let (a, b) = (
                fast.correct_and_predict(&meas(y)),
                portable.correct_and_predict(&meas(y)),
            );
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "d = {d}, tick {k}");
            assert_eq!(bits(&fast), bits(&portable), "d = {d}, tick {k}");
            let delta = Vector2::new(0.02 * (k as f64 * 0.01).sin(), -0.01);
            fast.advance(&delta).unwrap();
            portable.advance(&delta).unwrap();
            assert_eq!(bits(&fast), bits(&portable), "d = {d}, tick {k}");
            truth.step();
        }
        assert_eq!(fast.steady, portable.steady);
    }
}
