//! MODEL.md §12's plant flap limits: the inelastic stop, the rate clamp, the counts, the
//! identity without limits and non-finite states kept non-finite (`fshv_core::plant::flap_limits`).
use fshv_core::plant::flap_limits::{FlapLimits, LimitCounters, LimitMetrics, Projection};
use fshv_core::real::sgn;
use fshv_core::Error;
use nalgebra::Vector2;

const DEG: f64 = core::f64::consts::PI / 180.0;
fn lim(d: f64, r: f64) -> FlapLimits<f64> {
    FlapLimits {
        delta_max: Some([d, d]),
        rate_max: Some([r, r]),
    }
}

fn proj(l: &FlapLimits<f64>, d: [f64; 2], r: [f64; 2]) -> ([f64; 2], [f64; 2], Projection) {
    let (mut dv, mut rv) = (Vector2::from(d), Vector2::from(r));
    let p = l.project(&mut dv, &mut rv);
    ([dv[0], dv[1]], [rv[0], rv[1]], p)
}

#[test]
fn the_stop_is_inelastic() {
    let l = lim(0.4, 1.0);
    // beyond the stop, moving further into it: held at the stop, at rest
    let (d, r, p) = proj(&l, [0.45, -0.5], [0.2, -0.3]);
    assert_eq!((d, r), ([0.4, -0.4], [0.0, 0.0]));
    assert_eq!(p.at_stop, [true, true]);
    assert_eq!(p.rate_clamped, [false, false]);
    // beyond the stop, moving away from it: held at the stop, the rate kept
    let (d, r, p) = proj(&l, [0.45, -0.5], [-0.2, 0.3]);
    assert_eq!((d, r), ([0.4, -0.4], [-0.2, 0.3]));
    assert_eq!(p.at_stop, [true, true]);
    // exactly at the stop counts as at the stop; at rest stays at rest
    let (d, r, p) = proj(&l, [0.4, -0.4], [0.0, 0.0]);
    assert_eq!((d, r), ([0.4, -0.4], [0.0, 0.0]));
    assert_eq!(p.at_stop, [true, true]);
    // inside: untouched
    let (d, r, p) = proj(&l, [0.39, -0.1], [0.9, -0.9]);
    assert_eq!((d, r), ([0.39, -0.1], [0.9, -0.9]));
    assert_eq!(p, Projection::default());
}

#[test]
fn the_rate_is_clamped_first() {
    let l = lim(0.4, 0.5);
    let (d, r, p) = proj(&l, [0.1, -0.2], [0.7, -2.0]);
    assert_eq!((d, r), ([0.1, -0.2], [0.5, -0.5]));
    assert_eq!(p.rate_clamped, [true, true]);
    // |δ̇| = δ̇_max is not a clamp
    let (_, r, p) = proj(&l, [0.1, 0.1], [0.5, -0.5]);
    assert_eq!((r, p.rate_clamped), ([0.5, -0.5], [false, false]));
    // both: clamp, then the stop zeroes the clamped rate into the stop
    let (d, r, p) = proj(&l, [0.5, 0.5], [0.7, -0.7]);
    assert_eq!((d, r), ([0.4, 0.4], [0.0, -0.5]));
    assert_eq!(p.at_stop, [true, true]);
    assert_eq!(p.rate_clamped, [true, true]);
    // only one kind of limit
    let only_rate = FlapLimits {
        delta_max: None,
        rate_max: Some([0.5, 1.0]),
    };
    let (d, r, _) = proj(&only_rate, [3.0, -3.0], [0.7, -0.7]);
    assert_eq!((d, r), ([3.0, -3.0], [0.5, -0.7]));
    let only_stop = FlapLimits {
        delta_max: Some([0.4, 0.2]),
        rate_max: None,
    };
    let (d, r, _) = proj(&only_stop, [0.3, -0.3], [7.0, -7.0]);
    assert_eq!((d, r), ([0.3, -0.2], [7.0, 0.0]));
}

#[test]
fn without_limits_the_projection_is_the_identity_bit_for_bit() {
    let vals = [
        0.0,
        -0.0,
        1e300,
        -3.7,
        f64::MIN_POSITIVE / 3.0,
        f64::NAN,
        f64::INFINITY,
    ];
    for &a in &vals {
        for &b in &vals {
            let (mut d, mut r) = (Vector2::new(a, b), Vector2::new(b, a));
            let p = FlapLimits::NONE.project(&mut d, &mut r);
            assert_eq!(p, Projection::default());
            assert_eq!(
                [d[0], d[1], r[0], r[1]].map(f64::to_bits),
                [a, b, b, a].map(f64::to_bits)
            );
        }
    }
}

#[test]
fn non_finite_states_stay_non_finite() {
    let l = lim(0.4, 0.5);
    let (d, r, p) = proj(&l, [f64::NAN, 0.45], [0.7, f64::NAN]);
    assert!(d[0].is_nan() && r[1].is_nan());
    assert_eq!((r[0], d[1]), (0.5, 0.4)); // the finite values are still projected
    assert_eq!(p.at_stop, [false, true]);
    let (d, r, p) = proj(&l, [f64::INFINITY, 0.0], [0.0, f64::NEG_INFINITY]);
    assert_eq!((d[0], r[1]), (f64::INFINITY, f64::NEG_INFINITY));
    assert_eq!(p, Projection::default());
}

#[test]
fn counters_give_the_fractions_and_the_max_rate() {
    let l = lim(0.4, 0.5);
    let mut k = LimitCounters::new();
    assert_eq!(k.metrics(), LimitMetrics::default());
    // 4 substeps: rudder at the stop twice, aileron's rate clamped three times
    let states = [
        ([0.5, 0.0], [0.1, 0.9]),
        ([0.4, 0.0], [-0.2, -0.6]),
        ([0.3, 0.0], [-0.3, 0.2]),
        ([0.0, 0.0], [0.0, 0.51]),
    ];
    for (d, r) in states {
        let (mut dv, mut rv) = (Vector2::from(d), Vector2::from(r));
        let p = l.project(&mut dv, &mut rv);
        k.record(&p, &rv);
    }
    let m = k.metrics();
    assert_eq!(m.stop_fraction_r, 0.5);
    assert_eq!(m.stop_fraction_a, 0.0);
    assert_eq!(m.rate_limit_fraction_r, 0.0);
    assert_eq!(m.rate_limit_fraction_a, 0.75);
    assert!((m.max_delta_rate_r_deg_s - 0.3 / DEG).abs() < 1e-12);
    assert!((m.max_delta_rate_a_deg_s - 0.5 / DEG).abs() < 1e-12);
    assert_eq!(m.to_array()[5], m.max_delta_rate_a_deg_s);
    // without limits: fractions 0, the max rate still reported
    let mut k = LimitCounters::new();
    let (mut d, mut r) = (Vector2::new(9.0, 0.0), Vector2::new(-4.0, 2.0));
    let p = FlapLimits::NONE.project(&mut d, &mut r);
    k.record(&p, &r);
    let m = k.metrics();
    assert_eq!(m.to_array()[..4], [0.0; 4]);
    assert!((m.max_delta_rate_r_deg_s - 4.0 / DEG).abs() < 1e-12);
}

#[test]
fn validation_names_the_field_and_typical_is_valid() {
    FlapLimits::TYPICAL.validate().unwrap();
    FlapLimits::NONE.validate().unwrap();
    assert!((FlapLimits::TYPICAL.delta_max.unwrap()[1] - 15f64.to_radians()).abs() < 1e-15);
    let bad = FlapLimits {
        delta_max: Some([0.4, 0.0]),
        rate_max: None,
    };
    assert!(matches!(
        bad.validate(),
        Err(Error::Invalid {
            field: "delta_max[1] (aileron)",
            ..
        })
    ));
    let bad = FlapLimits {
        delta_max: None,
        rate_max: Some([f64::NAN, 1.0]),
    };
    assert!(matches!(
        bad.validate(),
        Err(Error::Invalid {
            field: "rate_max[0] (rudder)",
            ..
        })
    ));
}

#[test]
fn works_in_f32() {
    let l: FlapLimits<f32> = FlapLimits::TYPICAL.cast();
    l.validate().unwrap();
    let (mut d, mut r) = (Vector2::new(1.0f32, -1.0), Vector2::new(1.0f32, 0.1));
    let p = l.project(&mut d, &mut r);
    assert_eq!(p.at_stop, [true, true]);
    assert_eq!(d, Vector2::new((25.0 * DEG) as f32, (-15.0 * DEG) as f32));
    assert_eq!(r, Vector2::new(0.0, 0.1));
    let mut k = LimitCounters::new();
    k.record(&p, &r);
    assert_eq!(k.metrics().stop_fraction_a, 1.0);
}

/// MODEL.md §12's projection as written (the code before its branch-light form): the
/// oracle of `FlapLimits::project`.
fn project_as_written(
    l: &FlapLimits<f64>,
    delta: &mut [f64; 2],
    rate: &mut [f64; 2],
) -> Projection {
    let mut out = Projection::default();
    let clamp_sym = |x: f64, m: f64| {
        if x > m {
            m
        } else if x < -m {
            -m
        } else {
            x
        }
    };
    for i in 0..2 {
        let (d, r) = (delta[i], rate[i]);
        let r = match l.rate_max {
            Some(m) if r.is_finite() => {
                out.rate_clamped[i] = r.abs() > m[i];
                clamp_sym(r, m[i])
            }
            _ => r,
        };
        let (d, r) = match l.delta_max {
            Some(m) if d.is_finite() && d.abs() >= m[i] => {
                let side = sgn(d);
                out.at_stop[i] = true;
                (side * m[i], if sgn(r) == side { 0.0 } else { r })
            }
            _ => (d, r),
        };
        delta[i] = d;
        rate[i] = r;
    }
    out
}

#[test]
fn the_projection_is_bitwise_the_one_as_written_and_acts_only_where_it_may() {
    let (m, q) = (0.4, 0.5);
    let limits = [
        lim(m, q),
        FlapLimits::NONE,
        FlapLimits::TYPICAL,
        FlapLimits {
            delta_max: None,
            rate_max: Some([q, 2.0 * q]),
        },
        FlapLimits {
            delta_max: Some([m, 0.5 * m]),
            rate_max: None,
        },
        lim(f64::MIN_POSITIVE / 4.0, 5e-324),
    ];
    // the bounds, their neighbours, signed zeros, subnormals, infinities, NaN
    let mut vals = vec![
        0.0,
        5e-324,
        f64::MIN_POSITIVE / 4.0,
        0.1,
        1e300,
        f64::INFINITY,
        f64::NAN,
    ];
    for b in [
        m,
        0.5 * m,
        q,
        2.0 * q,
        25f64.to_radians(),
        30f64.to_radians(),
    ] {
        vals.extend([
            b,
            f64::from_bits(b.to_bits() - 1),
            f64::from_bits(b.to_bits() + 1),
        ]);
    }
    let vals: Vec<f64> = vals.iter().flat_map(|&v| [v, -v]).collect();
    let mut acting = [0usize; 2]; // pairs where may_act is false, true
    for l in &limits {
        let bounds = l.bounds();
        for &d0 in &vals {
            for &r0 in &vals {
                // the two surfaces see the same pair the other way round too
                let (d, r) = ([d0, r0], [r0, d0]);
                let (mut de, mut re) = (d, r);
                let expected = project_as_written(l, &mut de, &mut re);
                let (mut dv, mut rv) = (Vector2::from(d), Vector2::from(r));
                let may = bounds.may_act(&dv, &rv);
                let got = l.project(&mut dv, &mut rv);
                let bits = |a: [f64; 2], b: [f64; 2]| [a[0], a[1], b[0], b[1]].map(f64::to_bits);
                let at = format!("{l:?} at δ = {d:?}, δ̇ = {r:?}");
                assert_eq!(got, expected, "{at}");
                assert_eq!(bits([dv[0], dv[1]], [rv[0], rv[1]]), bits(de, re), "{at}");
                acting[usize::from(may)] += 1;
                if !may {
                    // nothing may act: the projection leaves every bit and counts nothing
                    assert_eq!(
                        (got, bits(de, re)),
                        (Projection::default(), bits(d, r)),
                        "{at}"
                    );
                }
            }
        }
    }
    // the shortcut was taken and not taken: both branches were compared with the oracle
    assert!(
        acting[0] > 0 && acting[1] > 0,
        "may_act false / true: {acting:?}"
    );
}
