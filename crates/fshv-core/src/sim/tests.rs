//! The closed loop end to end: calm-water turns, frames, divergence, the multi-rate
//! scheme against a monolithic RK4, cancellation, the fast wave path, refusals.
use super::*;
use crate::control::{Gains, StepFast, VesselMeasurement};
use crate::model::Vessel;
use crate::sea::Spectrum;
use nalgebra::{SVector, Vector2};

fn turn(
    cfg: SimConfig,
    course_deg: f64,
    duration: f64,
    sea: &Components,
    dist: ServoDisturbance,
) -> Log {
    let sim = Simulator::new(cfg).unwrap();
    let o = RunOptions {
        course: course_deg.to_radians(),
        duration,
        disturbance: dist,
        ..Default::default()
    };
    sim.run(&o, sea).unwrap()
}

#[test]
fn calm_water_turn_settles_on_the_command_with_little_roll() {
    let log = turn(
        SimConfig::default(),
        60.0,
        40.0,
        &Components::default(),
        ServoDisturbance::default(),
    );
    assert!(log.diverged_at.is_none());
    let end = log.yaw.last().unwrap().to_degrees();
    assert!((end - 60.0).abs() < 0.02, "ends at {end}°");
    let max_roll = log
        .roll
        .iter()
        .fold(0.0f64, |m, r| m.max(r.abs()))
        .to_degrees();
    assert!(max_roll < 0.1, "max roll {max_roll}°");
    assert!(log.metrics.settling_time_s.is_finite() && log.metrics.settling_time_s < 40.0);
    // the metrics are those of the logged arrays
    assert!((log.metrics.max_roll_deg - max_roll).abs() < 1e-12);
}

#[test]
fn frames_north_east_follow_the_heading() {
    // Straight running at ψ = 30° in calm water: nothing excites roll or yaw.
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let psi = 30f64.to_radians();
    let o = RunOptions {
        course: psi,
        duration: 10.0,
        initial: Initial {
            yaw: psi,
            ..Default::default()
        },
        ..Default::default()
    };
    let log = sim.run(&o, &Components::default()).unwrap();
    let (t, x, y) = (
        *log.t.last().unwrap(),
        *log.north.last().unwrap(),
        *log.east.last().unwrap(),
    );
    assert!((x - 23.15 * t * psi.cos()).abs() < 1e-9 && (y - 23.15 * t * psi.sin()).abs() < 1e-9);
    assert!(
        log.roll.iter().all(|r| r.abs() < 1e-15) && log.yaw.iter().all(|v| (v - psi).abs() < 1e-15)
    );
}

#[test]
fn the_short_way_and_the_long_way() {
    // −10° turns to port; 350° turns 350° to starboard (MODEL.md §7).
    let log = turn(
        SimConfig::default(),
        -10.0,
        40.0,
        &Components::default(),
        ServoDisturbance::default(),
    );
    assert!(log.yaw.iter().all(|&v| v <= 1e-12));
    let log = turn(
        SimConfig::default(),
        350.0,
        120.0,
        &Components::default(),
        ServoDisturbance::default(),
    );
    let end = log.yaw.last().unwrap().to_degrees();
    assert!((end - 350.0).abs() < 0.05, "ends at {end}");
}

#[test]
fn paper_gains_diverge_and_the_log_stays_finite() {
    let cfg = SimConfig {
        gains: Gains::PAPER,
        ..Default::default()
    };
    let log = turn(
        cfg,
        60.0,
        30.0,
        &Components::default(),
        ServoDisturbance::default(),
    );
    let at = log
        .diverged_at
        .expect("MODEL.md §10: eq. (79) diverges with this servo");
    assert!(at < 30.0);
    assert!(log.roll.iter().chain(log.yaw.iter()).all(|v| v.is_finite()));
    assert!(log
        .roll
        .iter()
        .all(|r| r.abs() <= core::f64::consts::FRAC_PI_2));
    assert!(*log.t.last().unwrap() < at);
}

/// The same closed loop, all plant states (vessel and servo) integrated together by
/// RK4 at T_f/2, the controllers sampled and held exactly as in the scheme.
fn monolithic(cfg: &SimConfig, o: &RunOptions, sea: &Components) -> Vec<f64> {
    let sim = Simulator::new(*cfg).unwrap();
    let field = WaveField::new(sea, &cfg.wave_geometry, &sim.plant).unwrap();
    let (mut slow, mut fast, mut refm) = sim.controllers().unwrap();
    refm.reset(o.initial.yaw).unwrap();
    let n = ticks(o.duration, cfg.slow_dt);
    let m = cfg.fast_substeps;
    let tf = cfg.slow_dt / m as f64;
    let h = tf / 2.0;
    let mut w = SVector::<f64, 10>::zeros();
    w[1] = o.initial.yaw;
    let f = |w: &SVector<f64, 10>, t: f64, u: &Vector2<f64>| -> SVector<f64, 10> {
        let x = SVector::<f64, 6>::from_iterator(w.iter().take(6).copied());
        let z1 = Vector2::new(w[6], w[7]);
        let z2 = Vector2::new(w[8], w[9]);
        let dx = sim
            .plant
            .derivative(&x, &z1, &field.moment(t, x[4], x[5], x[1]));
        let dz2 = cfg.plant_servo.accel(&z2, u, &o.disturbance.at(t));
        let mut d = SVector::<f64, 10>::zeros();
        d.fixed_rows_mut::<6>(0).copy_from(&dx);
        d[6] = z2[0];
        d[7] = z2[1];
        d[8] = dz2[0];
        d[9] = dz2[1];
        d
    };
    let mut yaw = Vec::new();
    for k in 0..n {
        let t = k as f64 * cfg.slow_dt;
        yaw.push(w[1]);
        let y = VesselMeasurement {
            roll: w[0],
            yaw: w[1],
            roll_rate: w[2],
            yaw_rate: w[3],
        };
        let s = slow.step(&y, &refm.output()).unwrap();
        for j in 0..m {
            let out = fast
                .step_fast(
                    &s.delta_cmd,
                    &Vector2::new(w[6], w[7]),
                    &Vector2::new(w[8], w[9]),
                )
                .unwrap();
            for q in 0..2 {
                let tq = t + (2 * j + q) as f64 * h;
                let k1 = f(&w, tq, &out.u_c);
                let k2 = f(&(w + k1 * (h / 2.0)), tq + h / 2.0, &out.u_c);
                let k3 = f(&(w + k2 * (h / 2.0)), tq + h / 2.0, &out.u_c);
                let k4 = f(&(w + k3 * h), tq + h, &out.u_c);
                w += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
            }
        }
        refm.step(o.course).unwrap();
    }
    yaw.push(w[1]);
    yaw
}

#[test]
fn multi_rate_scheme_agrees_with_a_monolithic_rk4() {
    // MODEL.md §9: about 1e−7 rad in heading over a 60° turn in waves.
    let sea =
        Components::equal_energy(Spectrum::Ittc, 1.5, 20, 30f64.to_radians(), 5, true).unwrap();
    let cfg = SimConfig::default();
    let o = RunOptions {
        course: 60f64.to_radians(),
        duration: 20.0,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            amplitude: [3.0, 2.0],
            frequency: [2.0, 3.0],
        },
        ..Default::default()
    };
    let log = Simulator::new(cfg).unwrap().run(&o, &sea).unwrap();
    let mono = monolithic(&cfg, &o, &sea);
    let worst = log
        .yaw
        .iter()
        .zip(&mono)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("multi-rate vs monolithic RK4: max heading difference {worst:.3e} rad");
    assert!(worst < 1e-6, "{worst}");
    assert!(worst > 0.0, "the two schemes are different schemes");
}

#[test]
fn a_run_can_be_cancelled() {
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let o = RunOptions {
        course: 1.0,
        duration: 1000.0,
        ..Default::default()
    };
    let mut asked = 0;
    let r = sim.run_with::<f64>(&o, &Components::default(), &mut || {
        asked += 1;
        asked == 3
    });
    assert_eq!(r.unwrap_err(), Error::Cancelled);
    assert_eq!(asked, 3);
}

#[test]
fn the_fast_wave_path_leaves_a_run_within_1e_12() {
    // A 60 s turn in Hs = 2.5 m: the vectorised wave sums against MODEL.md §8's
    // formula with std sin/cos, through the whole closed loop.
    let sea =
        Components::equal_energy(Spectrum::Ittc, 2.5, 50, 30f64.to_radians(), 3, true).unwrap();
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let field = WaveField::new(&sea, &sim.cfg.wave_geometry, &sim.plant).unwrap();
    let o = RunOptions {
        course: 60f64.to_radians(),
        duration: 60.0,
        ..Default::default()
    };
    let fast = sim.run_field::<f64>(&o, &field, &mut || false).unwrap();
    let slow = sim
        .run_field::<f64>(&o, &field.with_reference_formula(), &mut || false)
        .unwrap();
    let rel = |a: &[f64], b: &[f64]| {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    };
    let tau = |l: &Log, i: usize| l.wave_moment.iter().map(|w| w[i]).collect::<Vec<_>>();
    let (yaw, roll, tau_y) = (
        rel(&fast.yaw, &slow.yaw),
        rel(&fast.roll, &slow.roll),
        rel(&tau(&fast, 1), &tau(&slow, 1)),
    );
    println!("fast vs reference waves over 60 s: yaw {yaw:.1e}, roll {roll:.1e}, yaw moment {tau_y:.1e} (of column scale)");
    assert!(yaw < 1e-12 && roll < 1e-12 && tau_y < 1e-12);
    let (mf, ms) = (fast.metrics.to_array(), slow.metrics.to_array());
    for (a, b) in mf.iter().zip(&ms) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1e-3),
            "metric {a} vs {b}"
        );
    }
}

#[test]
fn refuses_bad_configurations() {
    let bad = |cfg: SimConfig| Simulator::new(cfg).unwrap_err().to_string();
    assert!(bad(SimConfig {
        fast_substeps: 3,
        ..Default::default()
    })
    .contains("fast_substeps = 3"));
    assert!(bad(SimConfig {
        fast_substeps: 0,
        ..Default::default()
    })
    .contains("fast_substeps"));
    assert!(bad(SimConfig {
        slow_dt: -0.01,
        ..Default::default()
    })
    .contains("slow_dt = -0.01"));
    let mut pv = Vessel::TABLE1;
    pv.iz = f64::INFINITY;
    assert!(bad(SimConfig {
        plant_vessel: pv,
        ..Default::default()
    })
    .contains("plant_vessel.iz = inf"));
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let o = RunOptions {
        duration: 0.0,
        ..Default::default()
    };
    assert!(sim
        .run(&o, &Components::default())
        .unwrap_err()
        .to_string()
        .contains("duration = 0"));
    let o = RunOptions {
        duration: 1e9,
        ..Default::default()
    };
    assert!(sim.run(&o, &Components::default()).is_err());
}

#[test]
fn every_gain_is_checked_whichever_controller_pair_runs() {
    let bad = |controller, f: fn(&mut Gains)| {
        let mut gains = Gains::DEFAULT;
        f(&mut gains);
        let cfg = SimConfig {
            controller,
            gains,
            ..Default::default()
        };
        Simulator::new(cfg).unwrap_err().to_string()
    };
    // used by the pair (checked by the controllers' `new`) and unused (checked beside it)
    for kind in [ControllerKind::RiseDob, ControllerKind::StateFeedback] {
        assert!(bad(kind, |g| g.kp_sf = -1.0).contains("gains.kp_sf = -1"));
        assert!(bad(kind, |g| g.alpha1 = 0.0).contains("gains.alpha1 = 0"));
        assert!(bad(kind, |g| g.l[1] = -2.0).contains("gains.l[1] (aileron) = -2"));
        assert!(bad(kind, |g| g.c2[0] = 0.0).contains("gains.c2[0] (rudder) = 0"));
    }
    // the nominal vessel is checked by the controllers under its own name
    let mut v = Vessel::TABLE1;
    v.m = -1.0;
    let cfg = SimConfig {
        vessel: v,
        ..Default::default()
    };
    assert!(Simulator::new(cfg)
        .unwrap_err()
        .to_string()
        .starts_with("invalid vessel.m = -1"));
}

#[test]
fn seakeeping_metrics_are_those_of_the_logged_arrays() {
    // a 30° turn in a sea with the fast log: every new metric recomputed from the log
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let sea =
        Components::equal_energy(Spectrum::Ittc, 1.5, 20, 30f64.to_radians(), 5, true).unwrap();
    let o = RunOptions {
        course: 30f64.to_radians(),
        duration: 6.0,
        fast_log: true,
        ..Default::default()
    };
    let log = sim.run(&o, &sea).unwrap();
    let m = log.metrics;
    let deg = f64::to_degrees;
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        (s / n as f64).sqrt()
    };
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
    let close = |a: f64, b: f64, name: &str| {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{name}: {a} vs {b}"
        )
    };
    close(
        m.rms_roll_rate_deg_s,
        rms(&mut log.roll_rate.iter().map(|&p| deg(p))),
        "rms p",
    );
    close(
        m.max_roll_rate_deg_s,
        max(&mut log.roll_rate.iter().map(|&p| deg(p))),
        "max p",
    );
    for i in 0..2 {
        let dr = rms(&mut log.delta_rate.iter().map(|d| deg(d[i])));
        close(m.rms_delta_rate_deg_s[i], dr, "rms δ̇");
        close(
            m.rms_delta_deg[i],
            rms(&mut log.delta.iter().map(|d| deg(d[i]))),
            "rms δ",
        );
        let fast = log.fast.as_ref().unwrap();
        let uc = max(&mut fast.u_c.iter().map(|u| u[i]));
        close(m.max_u_c[i], uc, "max u_c");
        // over the substeps, not only the logged first of each tick
        assert!(uc >= max(&mut log.u_c.iter().map(|u| u[i])));
        let energy = rms(&mut fast.u_c.iter().map(|u| u[i]));
        close(m.rms_u_c_fast[i], energy, "rms u_c over the substeps");
        assert!(fast.u_c.len() > log.u_c.len() && energy > 0.0);
    }
    // the flap activity over every substep: both surfaces' δ̇ in the fast log
    let fast = log.fast.as_ref().unwrap();
    let both = rms(&mut fast.delta_rate.iter().flat_map(|d| [deg(d[0]), deg(d[1])]));
    close(m.rms_delta_rate_fast_deg_s, both, "rms δ̇ over the substeps");
    let at_ticks = m.rms_delta_rate_both_deg_s();
    assert!(
        both > 0.0 && (both - at_ticks).abs() > 1e-9 * at_ticks,
        "{both} {at_ticks}"
    );
    let turning = |k: usize| {
        deg(crate::real::wrap_pi(log.yaw_ref[k] - o.course)).abs() > crate::metrics::TURN_BAND_DEG
    };
    let turn = max(&mut (0..log.t.len())
        .filter(|&k| turning(k))
        .map(|k| deg(log.roll[k])));
    assert!(turn > 0.0);
    close(m.max_roll_turn_deg, turn, "max roll in the turn");
    let n = log.t.len() as f64;
    let j = (0..log.t.len())
        .map(|k| {
            let e = deg(crate::real::wrap_pi(log.yaw_ref[k] - log.yaw[k]));
            e * e + crate::metrics::KOYAMA_LAMBDA * deg(log.delta[k][0]).powi(2)
        })
        .sum::<f64>()
        / n;
    close(m.koyama_cost, j, "koyama");
    assert!(m.koyama_cost > 0.0 && m.rms_delta_rate_deg_s[0] > 0.0);
}

mod course_steps;
