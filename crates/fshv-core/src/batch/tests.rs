//! Batches: independence of threads and chunks, the draws' ranges, a run of the batch
//! against the plain run of its draws, divergence, refusals.
use super::*;
use crate::model::Vessel;
use crate::sea::spreading::Spreading;
use crate::sea::Spectrum;
use crate::sim::RunOptions;

fn spec() -> BatchSpec {
    let mut u = Uncertainty {
        servo: [0.1; 4],
        bias: [2.0, 1.0],
        ..Default::default()
    };
    u.vessel = [0.2; 20];
    BatchSpec {
        config: SimConfig::default(),
        sea: Some(SeaDistribution {
            hs: (0.5, 2.5),
            direction_deg: (0.0, 360.0),
            spectrum: SeaSpectrum::Ittc,
            n_components: 20,
            scale_to_hs: true,
            spreading: None,
            swell: None,
        }),
        uncertainty: u,
        course: 60f64.to_radians(),
        course_steps: Default::default(),
        duration: 5.0,
        disturbance: ServoDisturbance::default(),
        seed: 7,
        decimate: 0,
    }
}

fn bits(o: &[RunOutcome]) -> Vec<u64> {
    o.iter()
        .flat_map(|r| r.metrics.to_array())
        .map(f64::to_bits)
        .collect()
}

#[test]
fn results_do_not_depend_on_threads_chunks_or_prefix() {
    let s = spec();
    let one = run_range(&s, 0..12, 1).unwrap();
    let two = run_range(&s, 0..12, 2).unwrap();
    let three = run_range(&s, 0..12, 3).unwrap();
    let mut chunked = run_range(&s, 0..5, 2).unwrap();
    chunked.extend(run_range(&s, 5..12, 2).unwrap());
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(bits(&one), bits(&chunked));
    assert_eq!(bits(&one[..4]), bits(&run_range(&s, 0..4, 2).unwrap()));
    assert!(one
        .iter()
        .enumerate()
        .all(|(i, r)| r.index == i as u64 && r.draw == s.draw(i as u64)));
    // different runs differ, another seed differs
    assert_ne!(one[0].metrics, one[1].metrics);
    assert_ne!(s.draw(0), BatchSpec { seed: 8, ..s }.draw(0));
}

#[test]
fn draws_stay_in_their_ranges_and_controllers_stay_nominal() {
    let s = spec();
    let nominal = s.config.plant_vessel.to_array();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..2000 {
        let d = s.draw(i);
        assert!((0.5..=2.5).contains(&d.hs) && (0.0..=360.0).contains(&d.direction_deg));
        for (x, n) in d.vessel.to_array().iter().zip(nominal) {
            let f = if n == 0.0 { 1.0 } else { x / n };
            assert!((0.8..=1.2).contains(&f), "{x} vs {n}");
            if n != 0.0 {
                lo = lo.min(f);
                hi = hi.max(f);
            }
        }
        assert!(d.disturbance.bias[0].abs() <= 2.0 && d.disturbance.bias[1].abs() <= 1.0);
        let a2 = d.servo.a2[0] / Servo::TABLE1.a2[0];
        assert!((0.9..=1.1).contains(&a2));
    }
    assert!(
        lo < 0.801 && hi > 1.199,
        "the draws fill the range: {lo}..{hi}"
    );
    // the normal draws are clamped to 3 sigma
    let n = BatchSpec {
        uncertainty: Uncertainty {
            vessel: [0.1; 20],
            distribution: Distribution::Normal,
            ..Default::default()
        },
        ..s
    };
    let f: Vec<f64> = (0..5000)
        .map(|i| n.draw(i).vessel.iz / Vessel::TABLE1.iz - 1.0)
        .collect();
    let sd = (f.iter().map(|x| x * x).sum::<f64>() / f.len() as f64).sqrt();
    assert!(
        f.iter().all(|x| x.abs() <= 0.3 + 1e-12) && (sd - 0.1).abs() < 0.01,
        "sd {sd}"
    );
    // the controllers keep the nominal model: the batch only changes the plant
    let d = s.draw(3);
    assert_eq!(s.config.vessel, Vessel::TABLE1);
    assert_ne!(d.vessel, Vessel::TABLE1);
}

/// The plain run (no batch) of draw `d` of `s` in `sea`.
fn plain_run(s: &BatchSpec, d: &Draw, sea: &Components) -> Log {
    let cfg = SimConfig {
        plant_vessel: d.vessel,
        plant_servo: d.servo,
        ..s.config
    };
    let opts = RunOptions {
        course: s.course,
        course_steps: s.course_steps,
        duration: s.duration,
        disturbance: d.disturbance,
        ..Default::default()
    };
    Simulator::new(cfg).unwrap().run(&opts, sea).unwrap()
}

#[test]
fn a_batch_with_course_steps_runs_them_in_every_run() {
    let steps = crate::control::CourseSteps::new(&[(2.0, -0.3), (3.5, 0.2)]).unwrap();
    let s = BatchSpec {
        course_steps: steps,
        decimate: 1,
        ..spec()
    };
    let out = run_range(&s, 0..3, 2).unwrap();
    assert_eq!(bits(&out), bits(&run_range(&s, 0..3, 1).unwrap()));
    let plain = run_range(
        &BatchSpec {
            decimate: 1,
            ..spec()
        },
        0..3,
        1,
    )
    .unwrap();
    for (o, p) in out.iter().zip(&plain) {
        let d = s.draw(o.index);
        // the same draws; the runs part at the first step's tick (t = 2 s, sample 200)
        assert_eq!(d, spec().draw(o.index));
        let (yaw, base) = (
            &o.log.as_ref().unwrap().yaw_ref,
            &p.log.as_ref().unwrap().yaw_ref,
        );
        assert_eq!(yaw[..=200], base[..=200]);
        assert_ne!(yaw[201], base[201]);
        let sea = s.components(&d).unwrap();
        let log = plain_run(&s, &d, &sea);
        assert_eq!(
            log.metrics.to_array().map(f64::to_bits),
            o.metrics.to_array().map(f64::to_bits)
        );
    }
    // a step at the end of the batch's runs is refused before any run
    let late = crate::control::CourseSteps::new(&[(5.0, 0.1)]).unwrap();
    let e = run_range(
        &BatchSpec {
            course_steps: late,
            ..spec()
        },
        0..1,
        1,
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("invalid course_steps[0].t_s = 5"));
}

#[test]
fn a_run_of_the_batch_is_the_plain_run_of_its_draws() {
    let s = BatchSpec {
        decimate: 1,
        ..spec()
    };
    let o = &run_range(&s, 3..4, 1).unwrap()[0];
    let d = s.draw(3);
    let sea = Components::equal_energy(
        Spectrum::Ittc,
        d.hs,
        20,
        d.direction_deg.to_radians(),
        d.phase_seed,
        true,
    )
    .unwrap();
    let log = plain_run(&s, &d, &sea);
    assert_eq!(
        log.metrics.to_array().map(f64::to_bits),
        o.metrics.to_array().map(f64::to_bits)
    );
    assert_eq!(&log.yaw, &o.log.as_ref().unwrap().yaw);
}

#[test]
fn a_diverging_run_does_not_stop_the_batch() {
    // the paper's gains diverge (MODEL.md §10): every run is counted as diverged
    let mut s = spec();
    s.config.gains = crate::control::Gains::PAPER;
    s.duration = 30.0;
    let out = run_range(&s, 0..3, 2).unwrap();
    assert!(out
        .iter()
        .all(|r| r.diverged_at.is_some() && r.reason.is_some()));
    assert!(out.iter().all(|r| r.metrics.duration_s < 30.0));
    // a batch whose own plant the model refuses fails before any run
    let mut s = spec();
    s.uncertainty = Uncertainty::default();
    let mut v = s.config.plant_vessel;
    v.k_delta_a = v.k_delta_r * v.n_delta_a / v.n_delta_r;
    s.config.plant_vessel = v;
    assert!(
        s.validate().is_err(),
        "the batch's own plant is checked up front"
    );
}

#[test]
fn bad_specs_name_the_field() {
    let err = |s: BatchSpec| run_range(&s, 0..1, 1).unwrap_err().to_string();
    let mut s = spec();
    s.uncertainty.vessel[5] = 1.5;
    assert!(err(s).contains("uncertainty.k_p = 1.5"));
    let mut s = spec();
    s.sea.as_mut().unwrap().hs = (2.0, 1.0);
    assert!(err(s).contains("sea.hs (high) = 1"));
    let mut s = spec();
    s.duration = -1.0;
    assert!(err(s).contains("duration = -1"));
    assert!(run_range(&spec(), 0..1, 0)
        .unwrap_err()
        .to_string()
        .contains("workers = 0"));
    #[allow(clippy::reversed_empty_ranges)] // a reversed range is the bad input here
    let reversed = 2..1;
    assert!(run_range(&spec(), reversed, 1).is_err());
}

/// [`spec`] with a wind-sea `cos2s` spreading of s drawn on [2, 12] and a swell of Hs
/// 0.3–0.8 m, Tp 9–13 s, 20°–70° off the wind sea, 10 components.
fn short_crested_spec() -> BatchSpec {
    let mut s = spec();
    let sea = s.sea.as_mut().unwrap();
    sea.spreading = Some(SeaSpreading::Cos2sRange { s: (2.0, 12.0) });
    sea.swell = Some(SwellDistribution {
        direction_deg: (20.0, 70.0),
        n_components: 10,
        ..SwellDistribution::new((0.3, 0.8), (9.0, 13.0))
    });
    s
}

#[test]
fn the_new_sea_draws_come_after_every_existing_one() {
    let (plain, short) = (spec(), short_crested_spec());
    for i in 0..50 {
        let (a, b) = (plain.draw(i), short.draw(i));
        // what the batch drew before is drawn the same, the new draws follow
        let old = |d: &Draw| {
            (
                d.hs,
                d.direction_deg,
                d.phase_seed,
                d.vessel,
                d.servo,
                d.disturbance,
            )
        };
        assert_eq!(old(&a), old(&b));
        assert_eq!((a.spreading, a.swell), (None, None));
        let Some(Spreading::Cos2s(sv)) = b.spreading else {
            panic!("cos2s drawn")
        };
        let sw = b.swell.unwrap();
        assert!((2.0..=12.0).contains(&sv));
        assert!((0.3..=0.8).contains(&sw.hs) && (9.0..=13.0).contains(&sw.tp));
        let off = sw.direction_deg - b.direction_deg;
        assert!(
            (20.0..=70.0).contains(&off),
            "relative to the wind sea: {off}"
        );
        // a fixed spreading draws nothing: the swell's draws shift by one uniform
        let mut fixed = short;
        fixed.sea.as_mut().unwrap().spreading = Some(SeaSpreading::Fixed(Spreading::Cos2));
        let f = fixed.draw(i);
        assert_eq!(old(&f), old(&b));
        assert_eq!(f.spreading, Some(Spreading::Cos2));
        assert_ne!(f.swell, b.swell);
    }
    // absolute swell directions ignore the wind sea's
    let mut abs = short_crested_spec();
    let sw = abs.sea.as_mut().unwrap().swell.as_mut().unwrap();
    sw.relative = false;
    sw.direction_deg = (200.0, 210.0);
    assert!((0..50).all(|i| (200.0..=210.0).contains(&abs.draw(i).swell.unwrap().direction_deg)));
}

#[test]
fn a_short_crested_combined_batch_is_deterministic_and_its_runs_plain_runs() {
    let s = BatchSpec {
        duration: 3.0,
        ..short_crested_spec()
    };
    let one = run_range(&s, 0..6, 1).unwrap();
    let mut chunked = run_range(&s, 0..2, 2).unwrap();
    chunked.extend(run_range(&s, 2..6, 3).unwrap());
    assert_eq!(bits(&one), bits(&chunked));
    assert!(one.iter().all(|r| r.diverged_at.is_none()));
    // run 4 is the plain run of the combined sea of its draws
    let d = s.draw(4);
    let sw = d.swell.unwrap();
    // the spec's wind sea of draw d
    let wind_sea = |sp: Option<Spreading>| {
        let dir = d.direction_deg.to_radians();
        Components::equal_energy_spread(Spectrum::Ittc, d.hs, 20, dir, d.phase_seed, true, sp)
            .unwrap()
    };
    let wind = wind_sea(d.spreading);
    let swell = Components::equal_energy(
        Spectrum::Jonswap {
            tp: sw.tp,
            gamma: crate::sea::JONSWAP_GAMMA,
        },
        sw.hs,
        10,
        sw.direction_deg.to_radians(),
        sw.phase_seed,
        true,
    )
    .unwrap();
    let sea = Components::combine(&[wind.clone(), swell]).unwrap();
    assert_eq!(sea.len(), 30);
    assert_eq!(s.components(&d).unwrap(), sea);
    assert!((sea.hs() - (d.hs.powi(2) + sw.hs.powi(2)).sqrt()).abs() < 1e-12);
    let log = plain_run(&s, &d, &sea);
    assert_eq!(
        log.metrics.to_array().map(f64::to_bits),
        one[4].metrics.to_array().map(f64::to_bits)
    );
    // the spread sea differs from the long-crested one of the same draws
    let long = wind_sea(None);
    assert_eq!(long.phase, wind.phase);
    assert_ne!(long.direction, wind.direction);
}

#[test]
fn bad_spreading_and_swell_name_the_field() {
    let err = |f: &dyn Fn(&mut SeaDistribution)| {
        let mut s = short_crested_spec();
        f(s.sea.as_mut().unwrap());
        s.validate().unwrap_err().to_string()
    };
    let swell =
        |f: fn(&mut SwellDistribution)| move |s: &mut SeaDistribution| f(s.swell.as_mut().unwrap());
    type Case<'a> = (&'a dyn Fn(&mut SeaDistribution), &'a str);
    let cases: [Case; 9] = [
        (
            &|s| s.spreading = Some(SeaSpreading::Cos2sRange { s: (0.0, 3.0) }),
            "sea.spreading.s (low) = 0",
        ),
        (
            &|s| s.spreading = Some(SeaSpreading::Cos2sRange { s: (3.0, 2.0) }),
            "sea.spreading.s (high) = 2",
        ),
        (
            &|s| s.spreading = Some(SeaSpreading::Fixed(Spreading::Cos2s(f64::NAN))),
            "sea.spreading.s = NaN",
        ),
        (
            &|s| s.spreading = Some(SeaSpreading::Cos2sRange { s: (1.0, 2e4) }),
            "sea.spreading.s (high) = 20000",
        ),
        (&swell(|w| w.hs = (-1.0, 1.0)), "sea.swell.hs (low) = -1"),
        (&swell(|w| w.tp = (12.0, 9.0)), "sea.swell.tp (high) = 9"),
        (&swell(|w| w.gamma = 0.5), "sea.swell.gamma = 0.5"),
        (&swell(|w| w.n_components = 0), "sea.swell.n_components = 0"),
        (
            &swell(|w| w.spreading = Some(Spreading::Cos2s(-2.0))),
            "sea.swell.spreading.s = -2",
        ),
    ];
    for (f, expect) in cases {
        let e = err(f);
        assert!(e.contains(expect), "{e} lacks {expect}");
    }
}

#[test]
fn reported_fields_name_what_moves_and_draw_values_match_them() {
    let s = spec();
    let names = s.reported_fields();
    // x_g and k_rdot, n_pdot (0 in Table 1) do not move under a relative uncertainty
    assert!(!names.contains(&"x_g") && !names.contains(&"k_rdot"));
    assert_eq!(&names[..3], &["hs", "direction_deg", "u0"]);
    assert!(names.ends_with(&["a2_r", "a2_a", "b2_r", "b2_a", "d2_bias_r", "d2_bias_a"]));
    let d = s.draw(3);
    assert_eq!(d.value("hs"), Some(d.hs));
    assert_eq!(d.value("iz"), Some(d.vessel.iz));
    assert_eq!(d.value("b2_a"), Some(d.servo.b2[1]));
    assert_eq!(d.value("d2_bias_r"), Some(d.disturbance.bias[0]));
    assert_eq!(d.value("nope"), None);
    let calm = BatchSpec::new(SimConfig::default(), 0.0, 1.0);
    assert_eq!(calm.reported_fields(), ["hs", "direction_deg"]);
}

#[test]
fn only_jonswap_takes_tp_and_gamma() {
    let ittc: SeaSpectrum = "pm".parse().unwrap();
    assert_eq!(ittc, SeaSpectrum::DEFAULT);
    assert_eq!(ittc.with_parameters(None, None).unwrap(), ittc);
    // any explicit gamma is refused with ITTC, the default value too
    let e = ittc.with_parameters(None, Some(3.3)).unwrap_err();
    assert!(e.to_string().contains("gamma = 3.3"), "{e}");
    assert!(ittc.with_parameters(Some(8.0), None).is_err());
    let j: SeaSpectrum = "jonswap".parse().unwrap();
    assert_eq!(
        j.with_parameters(Some(8.0), None).unwrap(),
        SeaSpectrum::jonswap(Some(8.0), None)
    );
    assert_eq!(j.name(), "jonswap");
    assert!("swell".parse::<SeaSpectrum>().is_err());
}
