//! The reference model's turn limits (MODEL.md §16) at the defaults ω = 0.35 rad/s,
//! ζ = 1, T_s = 0.01 s, with the typical r_max = 5°/s, a_max = 2°/s², for course changes
//! of 10°, 150°, 350° and −720° from rest at ψ = 0, 400 s each (the −720° turn needs
//! 144 s at r_max plus the linear filter's tail):
//!
//! - |ψ̇_d| ≤ r_max and |ψ̈_d| ≤ a_max at every slow sample, and ψ̈_d never pushes
//!   further at r_max;
//! - ψ_d reaches ψ_c (1e-6 rad) and stays there, never passing it;
//! - the f32 model agrees with the f64 one to 1e-4 × max(1, |ψ_c|) rad;
//! - without limits, bit for bit the filter of commit c66b1cb (before the limits);
//! - the unlimited filter's peak ψ̇_d is §16's 5.7, 14 and 33 °/s for 60°, 150°, 350°.
use fshv_core::control::{Reference, ReferenceModel, TurnLimits};
use fshv_core::real::{c, to_f64};
use fshv_core::Real;

const TS: f64 = 0.01;
const STEPS: usize = 40_000; // 400 s
const COMMANDS_DEG: [f64; 4] = [10.0, 150.0, 350.0, -720.0];

fn model<T: Real>(limits: TurnLimits<f64>) -> ReferenceModel<T> {
    let mut m = ReferenceModel::<T>::new(c(0.35), c(1.0), c(TS))
        .unwrap()
        .with_limits(limits.cast())
        .unwrap();
    m.reset(T::zero()).unwrap();
    m
}

/// The reference at each of `n` samples, then the state after the last step, in f64.
fn trajectory<T: Real>(mut m: ReferenceModel<T>, psi_c_deg: f64, n: usize) -> Vec<[f64; 3]> {
    let psi_c: T = c(psi_c_deg.to_radians());
    let f = |r: Reference<T>| [to_f64(r.yaw), to_f64(r.yaw_rate), to_f64(r.yaw_accel)];
    let mut out: Vec<[f64; 3]> = (0..n).map(|_| f(m.step(psi_c).unwrap())).collect();
    out.push(f(m.output()));
    out
}

/// Checks the limits and the arrival of one turn in precision `T`; returns the first
/// time within `arrive` of the command (s).
fn check_turn<T: Real>(deg: f64, arrive: f64) -> f64 {
    let (r_max, a_max) = (
        TurnLimits::TYPICAL.r_max.unwrap(),
        TurnLimits::TYPICAL.a_max.unwrap(),
    );
    // The limits as the model holds them (rounded to T): the projection sets exactly these.
    let (r_t, a_t) = (to_f64(c::<T>(r_max)), to_f64(c::<T>(a_max)));
    let psi_c = to_f64(c::<T>(deg.to_radians()));
    let dir = psi_c.signum();
    let eps = to_f64(T::default_epsilon());
    // ζ = 1: the exact filter, and its RK4 image (a triple real pole R(−ωT_s) in (0, 1)),
    // approach ψ_c from one side; only the rounding of the last additions to ψ_d, each
    // within half an ulp of ψ_c, can put it past. Four ulps of max(1, |ψ_c|).
    let past_tol = 4.0 * eps * psi_c.abs().max(1.0);
    let x = trajectory(model::<T>(TurnLimits::TYPICAL), deg, STEPS);
    let mut peak_rate: f64 = 0.0;
    for (k, s) in x.iter().enumerate() {
        assert!(
            s[1].abs() <= r_t,
            "{deg}°: |ψ̇_d| = {:e} > r_max at sample {k}",
            s[1]
        );
        assert!(
            s[2].abs() <= a_t,
            "{deg}°: |ψ̈_d| = {:e} > a_max at sample {k}",
            s[2]
        );
        assert!(
            dir * (s[0] - psi_c) <= past_tol,
            "{deg}°: ψ_d passes ψ_c by {:e} rad at sample {k}",
            dir * (s[0] - psi_c)
        );
        // At the rate limit it does not accelerate further (ψ̈_d ← 0 of §16).
        assert!(
            s[1].abs() < r_t || s[1] * s[2] <= 0.0,
            "{deg}°: at r_max with ψ̈_d = {:e} pushing further, sample {k}",
            s[2]
        );
        peak_rate = peak_rate.max(s[1].abs());
    }
    if deg.abs() >= 150.0 {
        // The linear filter would ask 14°/s and more: the limit must have acted.
        assert_eq!(peak_rate, r_t, "{deg}°: the rate limit never acted");
    }
    let first = x
        .iter()
        .position(|s| (s[0] - psi_c).abs() <= arrive)
        .unwrap_or_else(|| panic!("{deg}°: never within {arrive:e} rad of the command"));
    assert!(
        x[first..].iter().all(|s| (s[0] - psi_c).abs() <= arrive),
        "{deg}°: left the command after reaching it"
    );
    let t = first as f64 * TS;
    // No faster than r_max allows: the limit is a real one.
    assert!(t >= psi_c.abs() / r_max, "{deg}°: arrived at {t} s");
    t
}

#[test]
fn limits_hold_and_the_turn_completes_f64() {
    for deg in COMMANDS_DEG {
        let t = check_turn::<f64>(deg, 1e-6);
        println!("f64, {deg}°: within 1e-6 rad of the command after {t:.2} s");
    }
}

#[test]
fn limits_hold_and_the_turn_completes_f32() {
    // f32 cannot resolve 1e-6 rad at 12.6 rad (its ulp there is 9.5e-7, and ψ_d stops
    // moving once T_s·ψ̇_d falls under half of it): arrival to the f32/f64 agreement bound.
    for deg in COMMANDS_DEG {
        let tol = 1e-4 * deg.to_radians().abs().max(1.0);
        let t = check_turn::<f32>(deg, tol);
        println!("f32, {deg}°: within {tol:.1e} rad of the command after {t:.2} s");
    }
}

#[test]
fn f32_agrees_with_f64_with_limits() {
    for deg in COMMANDS_DEG {
        let a = trajectory(model::<f64>(TurnLimits::TYPICAL), deg, STEPS);
        let b = trajectory(model::<f32>(TurnLimits::TYPICAL), deg, STEPS);
        let dev = |i: usize| {
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x[i] - y[i]).abs())
                .fold(0.0, f64::max)
        };
        let (dyaw, drate, daccel) = (dev(0), dev(1), dev(2));
        let tol = 1e-4 * deg.to_radians().abs().max(1.0);
        println!(
            "{deg}°: f32 vs f64 max |d ψ_d| {dyaw:.2e} rad (bound {tol:.2e}), |d ψ̇_d| {drate:.2e} rad/s, |d ψ̈_d| {daccel:.2e} rad/s²"
        );
        assert!(dyaw <= tol, "{deg}°: ψ_d differs by {dyaw:e} rad");
    }
}

/// FNV-1a over the bits of every output (as f64), rotated so that f32's zero low bits
/// do not leave part of the hash constant.
fn output_hash<T: Real>(m: ReferenceModel<T>, deg: f64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for s in trajectory(m, deg, STEPS).iter().take(STEPS) {
        for v in s {
            h ^= v.to_bits();
            h = h.wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
        }
    }
    h
}

#[test]
fn without_limits_bit_for_bit_as_before() {
    // Recorded with ReferenceModel::new + step at commit c66b1cb, before the limits.
    const BEFORE: [(f64, u64, u64); 5] = [
        (10.0, 0xc108396dfda9a74d, 0x1e2074a3cdd2b2ec),
        (60.0, 0xd1e6b28b0a6cb78a, 0x6ba5deafd926db95),
        (150.0, 0xa1dd1017ad85a6ea, 0x2b58c368ff413586),
        (350.0, 0x6f455caee0e3cd82, 0xd9877879cbd9dd38),
        (-720.0, 0xe0d61a7734818e11, 0x830ae85700db322b),
    ];
    fn ways<T: Real>() -> [ReferenceModel<T>; 4] {
        let mut old = ReferenceModel::<T>::new(c(0.35), c(1.0), c(TS)).unwrap();
        old.reset(T::zero()).unwrap();
        [
            old,
            old.with_limits(TurnLimits::default()).unwrap(),
            model(TurnLimits::NONE),
            model::<T>(TurnLimits::TYPICAL)
                .with_limits(TurnLimits::default())
                .unwrap(),
        ]
    }
    for (deg, h64, h32) in BEFORE {
        for (i, m) in ways::<f64>().into_iter().enumerate() {
            assert_eq!(output_hash(m, deg), h64, "f64, {deg}°, construction {i}");
        }
        for (i, m) in ways::<f32>().into_iter().enumerate() {
            assert_eq!(output_hash(m, deg), h32, "f32, {deg}°, construction {i}");
        }
    }
    // The hash sees a change: the limited filter differs.
    assert_ne!(
        output_hash(model::<f64>(TurnLimits::TYPICAL), 60.0),
        BEFORE[1].1
    );
}

#[test]
fn unlimited_peak_rates_are_model_md_16s() {
    // §16: 5.7°/s for 60°, 14°/s for 150°, 33°/s for 350°, to the precision printed.
    for (deg, printed, half_unit) in [(60.0, 5.7, 0.05), (150.0, 14.0, 0.5), (350.0, 33.0, 0.5)] {
        let x = trajectory(model::<f64>(TurnLimits::NONE), deg, 6000);
        let peak = x
            .iter()
            .map(|s| s[1].abs())
            .fold(0.0, f64::max)
            .to_degrees();
        println!("unlimited {deg}°: peak ψ̇_d {peak:.3} °/s (MODEL.md: {printed})");
        assert!((peak - printed).abs() < half_unit, "{deg}°: {peak} °/s");
    }
}
