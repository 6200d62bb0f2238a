//! Property tests: random and adversarial values (NaN, ±inf, 0, negatives, huge) into
//! every constructor and step function. Nothing may panic; whatever is accepted must give
//! finite outputs or a clean error.
use fshv_core::control::{Dob, FastParams, Gains, Reference, ReferenceModel, Rise, RiseParams, ServoFeedback, StateFeedback, VesselMeasurement};
use fshv_core::model::{Servo, Vessel, VesselModel};
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{Initial, RunOptions, ServoDisturbance, SimConfig, Simulator};
use nalgebra::Vector2;
use proptest::prelude::*;

fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(5e-324),
        1 => any::<f64>(),
    ]
}

fn pair() -> impl Strategy<Value = [f64; 2]> {
    [nasty(), nasty()]
}

/// Table 1 with one field replaced.
fn vessel() -> impl Strategy<Value = Vessel> {
    (0usize..20, nasty()).prop_map(|(i, v)| {
        let mut a = Vessel::TABLE1.to_array();
        a[i] = v;
        Vessel::from_array(a)
    })
}

fn measurement() -> impl Strategy<Value = VesselMeasurement<f64>> {
    (nasty(), nasty(), nasty(), nasty()).prop_map(|(roll, yaw, roll_rate, yaw_rate)| VesselMeasurement { roll, yaw, roll_rate, yaw_rate })
}

fn finite2(v: &Vector2<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn vessel_model_never_panics(v in vessel(), phi in nasty(), x2 in pair()) {
        if let Ok(m) = VesselModel::new(v) {
            let _ = m.b_bar(phi);
            let _ = m.f_bar(phi, &Vector2::new(x2[0], x2[1]));
        }
    }

    #[test]
    fn rise_never_panics(alpha1 in nasty(), alpha2 in nasty(), beta in nasty(), k1_0 in nasty(), ts in nasty(),
                         lim in proptest::option::of(pair()), v in vessel(),
                         ys in proptest::collection::vec(measurement(), 1..20), psi_d in nasty(), r in nasty()) {
        let mut p = RiseParams::from_gains(&Gains::DEFAULT, 0.01);
        p.alpha1 = alpha1; p.alpha2 = alpha2; p.beta = beta; p.k1_0 = k1_0; p.ts = ts; p.delta_max = lim;
        if let Ok(mut c) = Rise::new(p, v) {
            for y in &ys {
                if let Ok(out) = c.step(y, &Reference { yaw: psi_d, yaw_rate: r, yaw_accel: 0.0 }) {
                    prop_assert!(finite2(&out.delta_cmd) && out.k1.is_finite());
                }
            }
            c.reset();
        }
    }

    #[test]
    fn fast_loops_never_panic(c1 in pair(), c2 in pair(), eps in nasty(), l in pair(), tf in nasty(),
                              a2 in pair(), b2 in pair(), umax in proptest::option::of(pair()),
                              inputs in proptest::collection::vec((pair(), pair(), pair()), 1..20)) {
        let p = FastParams { c1, c2, eps, l, tf, servo: Servo { a2, b2 }, u_max: umax };
        let v = |a: [f64; 2]| Vector2::new(a[0], a[1]);
        if let Ok(mut dob) = Dob::new(&p) {
            for (cmd, z1, z2) in &inputs {
                if let Ok(out) = dob.step(&v(*cmd), &v(*z1), &v(*z2)) {
                    prop_assert!(finite2(&out.u_c), "Ok with a non-finite command {:?}", out.u_c);
                }
            }
            dob.reset();
        }
        if let Ok(mut fb) = ServoFeedback::new(&p) {
            for (cmd, z1, z2) in &inputs {
                if let Ok(out) = fb.step(&v(*cmd), &v(*z1), &v(*z2)) {
                    prop_assert!(finite2(&out.u_c));
                }
            }
        }
    }

    #[test]
    fn baseline_and_reference_never_panic(kp in nasty(), kd in nasty(), v in vessel(), lim in proptest::option::of(pair()),
                                          ys in proptest::collection::vec(measurement(), 1..10),
                                          wn in nasty(), zeta in nasty(), ts in nasty(), cmd in nasty()) {
        if let Ok(mut sf) = StateFeedback::new(kp, kd, v, lim) {
            for y in &ys {
                if let Ok(out) = sf.step(y, &Reference { yaw: cmd, yaw_rate: 0.0, yaw_accel: 0.0 }) {
                    prop_assert!(finite2(&out.delta_cmd));
                }
            }
        }
        if let Ok(mut m) = ReferenceModel::new(wn, zeta, ts) {
            m.reset(0.0);
            for _ in 0..10 {
                if let Ok(r) = m.step(cmd) {
                    prop_assert!(r.yaw.is_finite() && r.yaw_rate.is_finite() && r.yaw_accel.is_finite());
                }
            }
        }
    }

    #[test]
    fn seas_never_panic(hs in nasty(), n in 0usize..300, dir in nasty(), seed in any::<u64>(),
                        w in proptest::collection::vec(nasty(), 0..5), a in proptest::collection::vec(nasty(), 0..5)) {
        if let Ok(c) = Components::equal_energy(Spectrum::Ittc, hs, n, dir, seed, true) {
            prop_assert!(c.omega.iter().chain(&c.amplitude).chain(&c.phase).all(|x| x.is_finite()));
            prop_assert!(c.elevation(1.0, 0.0, 0.0).is_finite());
        }
        let len = w.len();
        if let Ok(c) = Components::new(w, a, vec![0.0; len], vec![0.0; len]) {
            prop_assert!(c.elevation(3.0, 10.0, -4.0).is_finite());
        }
    }

    #[test]
    fn simulator_never_panics_and_logs_only_finite_samples(
        slow_dt in prop_oneof![Just(0.01), Just(0.05), nasty()], m in prop_oneof![Just(20usize), 0usize..7],
        pv in vessel(), bias in pair(), course in nasty(), duration in prop_oneof![Just(0.5), nasty()],
        roll0 in prop_oneof![Just(0.0), nasty()], hs in prop_oneof![Just(2.0), Just(0.0), nasty()],
        alpha1 in prop_oneof![Just(1.0), nasty()],
    ) {
        let mut gains = Gains::DEFAULT;
        gains.alpha1 = alpha1;
        let cfg = SimConfig { slow_dt, fast_substeps: m, plant_vessel: pv, gains, ..Default::default() };
        if let Ok(sim) = Simulator::new(cfg) {
            let sea = Components::equal_energy(Spectrum::Ittc, hs, 5, 0.3, 1, true).unwrap_or_default();
            let o = RunOptions {
                course,
                duration: if duration.is_finite() && duration.abs() < 2.0 { duration } else { duration.signum() * duration.abs().min(1e12) },
                disturbance: ServoDisturbance { bias, ..Default::default() },
                initial: Initial { roll: roll0, ..Default::default() },
                ..Default::default()
            };
            if o.duration.is_finite() && o.duration > 2.0 {
                // long runs are covered elsewhere: only the validation path here
                let _ = sim.check_options(&o);
            } else if let Ok(log) = sim.run(&o, &sea) {
                let all = log.roll.iter().chain(&log.yaw).chain(&log.north).chain(&log.k1)
                    .chain(log.delta.iter().flatten()).chain(log.u_c.iter().flatten()).chain(log.wave_moment.iter().flatten());
                prop_assert!(all.into_iter().all(|x| x.is_finite()));
                prop_assert!(log.roll.iter().all(|r| r.abs() <= core::f64::consts::FRAC_PI_2));
            }
        }
    }
}
