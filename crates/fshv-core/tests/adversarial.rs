//! Property tests: random and adversarial values (NaN, ±inf, 0, negatives, huge) into
//! every model and controller constructor and step function (no `std` needed: this runs
//! under `--no-default-features` too). Nothing may panic; whatever is accepted must give
//! finite outputs or a clean error.
#[path = "common/strategies.rs"]
mod strategies;
use fshv_core::control::{
    Dob, FastParams, Gains, Reference, ReferenceModel, Rise, RiseParams, ServoFeedback,
    StateFeedback, TurnLimits,
};
use fshv_core::model::{Servo, VesselModel};
use nalgebra::Vector2;
use proptest::prelude::*;
use strategies::{finite2, measurement, nasty, pair, vessel};

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn vessel_model_never_panics(v in vessel(), phi in nasty(), x2 in pair()) {
        if let Ok(m) = VesselModel::new(v) {
            let b = m.b_bar(phi);
            let f = m.f_bar(phi, &Vector2::new(x2[0], x2[1]));
            // finite in, finite out (B̄ needs φ only; F̄ divides by cos φ, so away from 90°,
            // and multiplies rates by coefficients: moderate ones)
            if phi.is_finite() {
                prop_assert!(b.iter().all(|x| x.is_finite()), "B_bar({phi}) = {b}");
            }
            let moderate = v.to_array().iter().all(|x| x.abs() <= 1e8);
            if moderate && phi.abs() < 1.5 && x2.iter().all(|x| x.abs() <= 1e3) {
                prop_assert!(f.iter().all(|x| x.is_finite()), "F_bar({phi}, {x2:?}) = {f}");
            }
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
            m.reset(0.0).unwrap();
            for _ in 0..10 {
                if let Ok(r) = m.step(cmd) {
                    prop_assert!(r.yaw.is_finite() && r.yaw_rate.is_finite() && r.yaw_accel.is_finite());
                }
            }
        }
    }

    #[test]
    fn turn_limits_refuse_bad_values_and_bound_the_rest(r_max in proptest::option::of(nasty()),
                                                        a_max in proptest::option::of(nasty()),
                                                        cmds in proptest::collection::vec(nasty(), 1..40)) {
        let good = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x > 0.0);
        let base = ReferenceModel::new(0.35, 1.0, 0.01).unwrap();
        match base.with_limits(TurnLimits { r_max, a_max }) {
            Err(_) => prop_assert!(!(good(r_max) && good(a_max)), "refused {r_max:?}, {a_max:?}"),
            Ok(mut m) => {
                prop_assert!(good(r_max) && good(a_max), "accepted {r_max:?}, {a_max:?}");
                m.reset(0.0).unwrap();
                for &cmd in &cmds {
                    let before = m;
                    match m.step(cmd) {
                        Ok(r) => {
                            prop_assert!(r.yaw.is_finite() && r.yaw_rate.is_finite() && r.yaw_accel.is_finite());
                            prop_assert!(r_max.is_none_or(|l| r.yaw_rate.abs() <= l));
                            prop_assert!(a_max.is_none_or(|l| r.yaw_accel.abs() <= l));
                        }
                        Err(_) => prop_assert_eq!(m, before),
                    }
                }
            }
        }
    }
}
