//! Course steps through the closed loop: the command switches at its tick, a run
//! without steps (or with steps that command nothing new) is the run of one command bit
//! for bit, the metrics compare with the command in force, and bad steps are refused.
use super::*;
use crate::control::CourseSteps;
use crate::metrics::{METRIC_NAMES, SETTLING_BAND_DEG, STEADY_WINDOW, TURN_BAND_DEG};

/// Every column of `log` as bits, the rows in `rows` (so that equal means bit for bit,
/// −0 against 0 and NaN included).
fn bits(log: &Log, rows: core::ops::Range<usize>) -> Vec<(&'static str, Vec<u64>)> {
    let mut l = log.clone();
    l.take_columns()
        .into_iter()
        .map(|(name, col)| {
            let b = match col {
                Column::One(v) => v[rows.clone()].iter().map(|x| x.to_bits()).collect(),
                Column::Two(v) => v[rows.clone()]
                    .iter()
                    .flat_map(|x| x.map(f64::to_bits))
                    .collect(),
            };
            (name, b)
        })
        .collect()
}

fn run(course_deg: f64, steps: &[(f64, f64)], duration: f64) -> Log {
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let sea =
        Components::equal_energy(Spectrum::Ittc, 1.0, 10, 40f64.to_radians(), 2, true).unwrap();
    let steps: Vec<(f64, f64)> = steps.iter().map(|&(t, c)| (t, c.to_radians())).collect();
    let o = RunOptions {
        course: course_deg.to_radians(),
        course_steps: CourseSteps::new(&steps).unwrap(),
        duration,
        ..Default::default()
    };
    sim.run(&o, &sea).unwrap()
}

#[test]
fn a_step_moves_the_reference_from_the_tick_after_its_own() {
    let one = run(30.0, &[], 8.0);
    // t_s = 5 s is tick 500: the reference steps towards 60° from t_500 to t_501, so
    // samples 0..=500 are the one-command run's, bit for bit, and 501 is not
    let stepped = run(30.0, &[(5.0, 60.0)], 8.0);
    assert_eq!(bits(&stepped, 0..501), bits(&one, 0..501));
    assert_ne!(stepped.yaw_ref[501], one.yaw_ref[501]);
    assert!(stepped.yaw_ref[501] > one.yaw_ref[501]);
    // between two ticks: the next tick (501), so 0..=501 are the one-command run's
    let between = run(30.0, &[(5.005, 60.0)], 8.0);
    assert_eq!(bits(&between, 0..502), bits(&one, 0..502));
    assert_ne!(between.yaw_ref[502], one.yaw_ref[502]);
}

#[test]
fn steps_that_command_nothing_new_leave_the_run_bit_for_bit() {
    // the engine's switch is the only thing steps add: to the same course, every column
    // and every metric but the settling time (judged after the last step) is unchanged
    let one = run(30.0, &[], 40.0);
    let same = run(30.0, &[(10.0, 30.0), (32.5, 30.0)], 40.0);
    let n = one.t.len();
    assert_eq!(bits(&same, 0..n), bits(&one, 0..n));
    let (a, b) = (same.metrics.to_array(), one.metrics.to_array());
    for (i, name) in METRIC_NAMES.iter().enumerate() {
        if *name != "settling_time_s" {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "{name}");
        }
    }
    // settled long before 32.5 s: after the last step, settled at once
    assert!(one.metrics.settling_time_s < 32.5);
    assert_eq!(same.metrics.settling_time_s, 32.5);
}

#[test]
fn the_metrics_compare_with_the_command_in_force() {
    let log = run(30.0, &[(30.0, -20.0), (60.0, 10.0)], 110.0);
    let m = log.metrics;
    let deg = f64::to_degrees;
    let command = |t: f64| match t {
        t if t >= 60.0 - 1e-9 => 10.0,
        t if t >= 30.0 - 1e-9 => -20.0,
        _ => 30.0,
    };
    let err: Vec<f64> = (0..log.t.len())
        .map(|k| command(log.t[k]) - deg(log.yaw[k]))
        .collect();
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{what}: {a} vs {b}"
        )
    };
    close(m.final_heading_error_deg, *err.last().unwrap(), "final");
    let steady: Vec<f64> = (0..log.t.len())
        .filter(|&k| log.t[k] >= STEADY_WINDOW * 110.0 - 1e-9)
        .map(|k| err[k])
        .collect();
    let rms = (steady.iter().map(|e| e * e).sum::<f64>() / steady.len() as f64).sqrt();
    close(m.steady_rms_heading_error_deg, rms, "steady");
    // settled after the last step, on its course (the first sample from which it stays
    // within the band)
    let last_out = (0..log.t.len())
        .rev()
        .find(|&k| err[k].abs() > SETTLING_BAND_DEG)
        .unwrap();
    assert!(log.t[last_out] > 60.0);
    assert_eq!(m.settling_time_s, log.t[last_out + 1]);
    assert!(m.final_heading_error_deg.abs() < 0.1);
    // the turns: the reference is still turning towards the command in force
    let turning = |k: usize| (deg(log.yaw_ref[k]) - command(log.t[k])).abs() > TURN_BAND_DEG;
    let turn = (0..log.t.len())
        .filter(|&k| turning(k))
        .fold(0.0f64, |a, k| a.max(deg(log.roll[k]).abs()));
    close(m.max_roll_turn_deg, turn, "max roll in the turns");
    // each step turned the vessel: its heading passed near every command
    let near = |c: f64| log.yaw.iter().any(|&y| (deg(y) - c).abs() < 1.0);
    assert!(near(30.0) && near(-20.0) && near(10.0));
    // both surfaces' flap activity, from the log's slow samples
    let both = log.delta_rate.iter().flatten().map(|&d| deg(d).powi(2));
    let rms_both = (both.sum::<f64>() / (2 * log.t.len()) as f64).sqrt();
    let column = METRIC_NAMES
        .iter()
        .position(|n| *n == "rms_delta_rate_deg_s")
        .unwrap();
    close(m.to_array()[column], rms_both, "rms_delta_rate_deg_s");
}

#[test]
fn steps_at_or_after_the_end_are_refused_naming_the_step() {
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let refused = |steps: &[(f64, f64)], duration: f64| {
        let o = RunOptions {
            course_steps: CourseSteps::new(steps).unwrap(),
            duration,
            ..Default::default()
        };
        sim.run(&o, &Components::default()).unwrap_err().to_string()
    };
    assert_eq!(
        refused(&[(1.0, 0.1), (2.0, 0.2)], 2.0),
        "invalid course_steps[1].t_s = 2: must be before the end of the run: < duration (s)"
    );
    assert!(refused(&[(3.0, 0.1)], 2.0).starts_with("invalid course_steps[0].t_s = 3"));
}
