//! The realistic plant wired into the simulator: flap limits (MODEL.md §12) projected
//! after every substep, sensors (§13) between plant and controllers, the reference's
//! turn limits (§16), and a batch's noise seed drawn last.
#![cfg(feature = "std")]
use fshv_core::batch::{BatchSpec, SeaDistribution, Uncertainty};
use fshv_core::control::TurnLimits;
use fshv_core::plant::flap_limits::FlapLimits;
use fshv_core::plant::sensors::SensorSpec;
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{Log, RunOptions, ServoDisturbance, SimConfig, Simulator};
use fshv_core::Error;

fn sea3() -> Components {
    Components::equal_energy(Spectrum::Ittc, 3.0, 50, 30f64.to_radians(), 3, true).unwrap()
}

fn run(cfg: SimConfig, course_deg: f64, duration: f64, noise_seed: u64) -> Log {
    let o = RunOptions {
        course: course_deg.to_radians(),
        duration,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            ..Default::default()
        },
        fast_log: true,
        noise_seed,
        ..Default::default()
    };
    Simulator::new(cfg).unwrap().run(&o, &sea3()).unwrap()
}

#[test]
fn flap_limits_hold_at_every_fast_sample_and_the_metrics_count_them() {
    // tighter than the typical limits, so that a 150° turn in Hs = 3 m meets both
    let lim = FlapLimits {
        delta_max: Some([4f64.to_radians(), 3f64.to_radians()]),
        rate_max: Some([8f64.to_radians(), 8f64.to_radians()]),
    };
    let cfg = SimConfig {
        plant_limits: lim,
        ..Default::default()
    };
    let log = run(cfg, 150.0, 30.0, 0);
    assert!(log.diverged_at.is_none(), "{:?}", log.diverged_reason);
    let f = log.fast.as_ref().unwrap();
    let (dm, rm) = (lim.delta_max.unwrap(), lim.rate_max.unwrap());
    // sample 0 is the initial state; samples 1.. the state after each substep's projection
    let after = 1..f.t.len();
    let n = after.len() as f64;
    for i in 0..2 {
        let mut at_stop = 0;
        let mut max_rate: f64 = 0.0;
        for k in after.clone() {
            assert!(
                f.delta[k][i].abs() <= dm[i],
                "δ {i} at {k}: {}",
                f.delta[k][i]
            );
            assert!(f.delta_rate[k][i].abs() <= rm[i], "δ̇ {i} at {k}");
            at_stop += usize::from(f.delta[k][i].abs() == dm[i]);
            max_rate = max_rate.max(f.delta_rate[k][i].abs());
        }
        let m = log.metrics.limits.to_array();
        assert_eq!(m[i], at_stop as f64 / n, "stop fraction {i}");
        assert_eq!(m[4 + i], max_rate.to_degrees(), "max rate {i}");
    }
    let m = log.metrics.limits;
    assert!(
        m.stop_fraction_r > 0.0 && m.rate_limit_fraction_r > 0.0,
        "{m:?}"
    );
}

#[test]
fn rate_only_limits_count_exactly_the_samples_at_the_rate_limit() {
    let rm = [5f64.to_radians(), 5f64.to_radians()];
    let cfg = SimConfig {
        plant_limits: FlapLimits {
            delta_max: None,
            rate_max: Some(rm),
        },
        ..Default::default()
    };
    let log = run(cfg, 60.0, 20.0, 0);
    let f = log.fast.as_ref().unwrap();
    let n = (f.t.len() - 1) as f64;
    for i in 0..2 {
        let at = f.delta_rate[1..]
            .iter()
            .filter(|r| r[i].abs() == rm[i])
            .count();
        assert_eq!(log.metrics.limits.to_array()[2 + i], at as f64 / n, "{i}");
    }
    assert!(log.metrics.limits.rate_limit_fraction_r > 0.0);
}

#[test]
fn without_limits_the_fractions_are_zero_and_the_max_rate_is_reported() {
    let log = run(SimConfig::default(), 60.0, 10.0, 0);
    let m = log.metrics.limits;
    assert_eq!(m.to_array()[..4], [0.0; 4]);
    let f = log.fast.as_ref().unwrap();
    let max = f.delta_rate[1..]
        .iter()
        .fold(0f64, |a, r| a.max(r[0].abs()));
    assert_eq!(m.max_delta_rate_r_deg_s, max.to_degrees());
    assert!(max > 0.0);
}

#[test]
fn the_slow_controller_sees_the_delayed_measurement_and_the_fast_one_the_quantised() {
    let mut spec = SensorSpec::NONE;
    spec.delay[1] = Some(3); // yaw, 3 ticks
    spec.quantum[4] = Some(0.001); // delta_r, rad
    let cfg = SimConfig {
        sensors: spec,
        ..Default::default()
    };
    let log = run(cfg, 60.0, 5.0, 0);
    let n = log.yaw.len();
    assert_eq!(log.measured_yaw[3..], log.yaw[..n - 3]);
    assert_eq!(log.measured_yaw[..3], [log.yaw[0]; 3]);
    assert_eq!(log.measured_roll, log.roll);
    let f = log.fast.unwrap();
    for (m, d) in f.measured_delta.iter().zip(&f.delta) {
        assert_eq!(m[0], 0.001 * (d[0] / 0.001).round());
        assert_eq!(m[1], d[1]);
    }
}

#[test]
fn noise_is_keyed_by_the_seed_and_never_changes_the_sea() {
    let cfg = SimConfig {
        sensors: SensorSpec::TYPICAL,
        ..Default::default()
    };
    let (a, b, c) = (
        run(cfg, 60.0, 3.0, 1),
        run(cfg, 60.0, 3.0, 1),
        run(cfg, 60.0, 3.0, 2),
    );
    let bits = |l: &Log| {
        let m = l.metrics.to_array().map(f64::to_bits);
        (l.yaw.clone(), l.measured_roll.clone(), l.fast.clone(), m)
    };
    assert!(bits(&a) == bits(&b), "the same seed, the same run");
    assert_ne!(a.measured_roll, c.measured_roll);
    assert_ne!(a.yaw, c.yaw);
    // the first sample's wave moment is the sea's alone (same state at t = 0)
    assert_eq!(a.wave_moment[0], c.wave_moment[0]);
    let plain = run(SimConfig::default(), 60.0, 3.0, 1);
    assert_eq!(a.wave_moment[0], plain.wave_moment[0]);
    // without sensors the measurements are the states, bit for bit, whatever the seed
    assert_eq!(plain.measured_yaw, plain.yaw);
    assert_eq!(plain.measured_yaw_rate, plain.yaw_rate);
    let f = plain.fast.as_ref().unwrap();
    assert_eq!(f.measured_delta_rate, f.delta_rate);
    assert!(bits(&plain) == bits(&run(SimConfig::default(), 60.0, 3.0, 99)));
}

#[test]
fn turn_limits_bound_the_reference_of_a_run() {
    let t = TurnLimits::TYPICAL;
    let cfg = SimConfig {
        reference_r_max: t.r_max,
        reference_a_max: t.a_max,
        ..Default::default()
    };
    let log = run(cfg, 150.0, 60.0, 0);
    let ts = 0.01;
    let (r, a) = (t.r_max.unwrap(), t.a_max.unwrap());
    let rate: Vec<f64> = log.yaw_ref.windows(2).map(|w| (w[1] - w[0]) / ts).collect();
    let acc: Vec<f64> = rate.windows(2).map(|w| (w[1] - w[0]) / ts).collect();
    // The projection bounds the state [ψ_d, ψ̇_d, ψ̈_d] at every sample exactly; the log
    // holds ψ_d only, whose differences average the RK4 stages in between, where ψ̇_d may
    // pass r_max by up to a_max T_s (a step reaching the limit) and the filter's jerk (at
    // most ω³|ψ_c|) moves ψ̈_d by up to ω³|ψ_c| T_s before the next projection.
    let jerk_step = 0.35f64.powi(3) * 150f64.to_radians() * ts;
    let max = |v: &[f64]| v.iter().fold(0f64, |m, x| m.max(x.abs()));
    assert!(max(&rate) <= r + a * ts, "{} vs {r}", max(&rate));
    assert!(max(&acc) <= a + jerk_step, "{} vs {a}", max(&acc));
    assert!(max(&rate) > r * (1.0 - 1e-6), "reaches r_max");
}

#[test]
fn errors_name_the_scoped_field() {
    let bad = |cfg: SimConfig| Simulator::new(cfg).unwrap_err().to_string();
    let e = bad(SimConfig {
        plant_limits: FlapLimits {
            delta_max: Some([0.0, 0.3]),
            rate_max: None,
        },
        ..Default::default()
    });
    assert!(e.contains("plant_limits.delta_max[0] (rudder) = 0"), "{e}");
    let mut s = SensorSpec::NONE;
    s.noise[0] = Some(-1.0);
    let e = bad(SimConfig {
        sensors: s,
        ..Default::default()
    });
    assert!(e.contains("sensors.noise.roll = -1"), "{e}");
    let e = bad(SimConfig {
        reference_r_max: Some(f64::NAN),
        ..Default::default()
    });
    assert!(e.contains("reference_r_max = NaN"), "{e}");
    assert!(matches!(
        Simulator::new(SimConfig {
            reference_a_max: Some(-1.0),
            ..Default::default()
        }),
        Err(Error::Invalid {
            field: "reference_a_max",
            ..
        })
    ));
}

fn spec(cfg: SimConfig) -> BatchSpec {
    BatchSpec {
        config: cfg,
        sea: Some(SeaDistribution {
            n_components: 10,
            ..SeaDistribution::new((0.5, 2.5), (0.0, 360.0))
        }),
        uncertainty: Uncertainty {
            vessel: [0.1; 20],
            ..Default::default()
        },
        course: 1.0,
        course_steps: Default::default(),
        duration: 2.0,
        disturbance: ServoDisturbance::default(),
        seed: 5,
        decimate: 0,
    }
}

#[test]
fn the_noise_seed_is_drawn_last_and_a_run_replays_with_it() {
    let plain = spec(SimConfig::default());
    let noisy = spec(SimConfig {
        sensors: SensorSpec::TYPICAL,
        ..Default::default()
    });
    for i in 0..4 {
        let (a, b) = (plain.draw(i), noisy.draw(i));
        assert_eq!(a, b, "the sensors change no other draw");
        let out = noisy.run_one(i);
        let sim = Simulator::new(SimConfig {
            plant_vessel: b.vessel,
            plant_servo: b.servo,
            ..noisy.config
        })
        .unwrap();
        let o = RunOptions {
            course: 1.0,
            duration: 2.0,
            disturbance: b.disturbance,
            decimate: 0,
            noise_seed: b.noise_seed,
            ..Default::default()
        };
        let log = sim.run(&o, &noisy.components(&b).unwrap()).unwrap();
        assert_eq!(
            log.metrics.to_array().map(f64::to_bits),
            out.metrics.to_array().map(f64::to_bits)
        );
    }
    assert_ne!(noisy.draw(0).noise_seed, noisy.draw(1).noise_seed);
}
