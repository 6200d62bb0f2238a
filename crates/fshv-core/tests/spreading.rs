//! MODEL.md §14's directional spreading (`fshv_core::sea::spreading`): the CDFs against closed
//! forms and quadrature, the medians to 1e-12, σ_c of 500 medians, the permutation.
#![cfg(feature = "std")]
use core::f64::consts::PI;
use fshv_core::sea::spreading::{circular_spread, directions, mean_direction, Spreading, MAX_S};
use fshv_core::Error;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
const S: [f64; 5] = [1.0, 2.0, 5.0, 10.0, 20.0];

fn all() -> Vec<Spreading> {
    let mut v = vec![Spreading::Cos2];
    v.extend(S.iter().map(|&s| Spreading::Cos2s(s)));
    v.extend([Spreading::Cos2s(0.3), Spreading::Cos2s(7.5)]);
    v
}

#[test]
fn the_cdf_matches_closed_forms_and_quadrature() {
    for k in -40..=40 {
        let x = k as f64 * PI / 40.0;
        // s = 1: cos²(x/2) = (1 + cos x)/2; s = 2: (3/2 + 2 cos x + cos(2x)/2)/4
        let f1 = 0.5 + (x + x.sin()) / (2.0 * PI);
        let f2 = 0.5 + (1.5 * x + 2.0 * x.sin() + 0.25 * (2.0 * x).sin()) / (3.0 * PI);
        assert!(
            (Spreading::Cos2s(1.0).cdf(x) - f1).abs() < 1e-14,
            "s=1 at {x}"
        );
        assert!(
            (Spreading::Cos2s(2.0).cdf(x) - f2).abs() < 1e-14,
            "s=2 at {x}"
        );
    }
    // non-integer s against composite Simpson of the unnormalised cos^{2s}(t/2):
    // F(x) = ½ + ½ sgn(x) ∫₀^|x| / ∫₀^π (independent of the crate's normalisation)
    let simpson = |s: f64, x: f64| {
        let (n, h) = (200_000, x / 200_000.0);
        let f = |t: f64| (0.5 * t).cos().abs().powf(2.0 * s);
        let mut acc = f(0.0) + f(x);
        for i in 1..n {
            acc += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        acc * h / 3.0
    };
    for s in [0.3, 7.5] {
        let (sp, total) = (Spreading::Cos2s(s), simpson(s, PI));
        for x in [-2.9f64, -1.0, 0.2, 1.7, 3.1] {
            let quad = 0.5 + 0.5 * x.signum() * simpson(s, x.abs()) / total;
            assert!(
                (sp.cdf(x) - quad).abs() < 1e-9,
                "s={s} x={x}: {} vs {quad}",
                sp.cdf(x)
            );
            // and D is F's derivative
            let h = 1e-5;
            let fd = (sp.cdf(x + h) - sp.cdf(x - h)) / (2.0 * h);
            assert!((fd - sp.density(x)).abs() < 1e-8, "D at {x}");
        }
    }
    for sp in all() {
        let l = sp.support();
        assert_eq!((sp.cdf(-l), sp.cdf(l)), (0.0, 1.0));
        assert_eq!((sp.cdf(-10.0), sp.cdf(10.0)), (0.0, 1.0));
    }
}

#[test]
fn medians_invert_the_cdf_to_1e_12() {
    for sp in all() {
        for n in [1usize, 2, 7, 500] {
            let x = sp.medians(n).unwrap();
            for (i, &xi) in x.iter().enumerate() {
                let p = (i as f64 + 0.5) / n as f64;
                let err = (sp.cdf(xi) - p).abs();
                assert!(err <= 1e-12, "{sp:?} N={n} i={i}: F error {err:e}");
                // the error in rad, to first order
                assert!(err / sp.density(xi) <= 1e-12, "{sp:?} N={n} i={i}");
                assert!(xi.abs() < sp.support(), "inside the support");
                assert_eq!(xi, -x[n - 1 - i], "symmetric");
            }
            assert!(x.windows(2).all(|w| w[0] < w[1]));
        }
    }
}

#[test]
fn circular_spread_of_500_medians_is_within_1_percent_and_falls_with_s() {
    let n = 500;
    let a = vec![0.1; n];
    let mut last = f64::INFINITY;
    for sp in all() {
        let mu0 = 0.7;
        let mu = directions(&sp, mu0, n, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        let sc = circular_spread(&a, &mu).unwrap();
        let limit = sp.circular_spread_limit();
        println!(
            "{sp:?}: sigma_c = {sc:.6} rad, limit {limit:.6}, {:+.3e}",
            sc / limit - 1.0
        );
        assert!((sc / limit - 1.0).abs() < 0.01, "{sp:?}");
        assert!((mean_direction(&a, &mu).unwrap() - mu0).abs() < 1e-9);
        if let Spreading::Cos2s(s) = sp {
            if S.contains(&s) {
                assert!(sc < last, "σ_c falls as s grows");
                last = sc;
            }
        }
    }
    assert!((Spreading::Cos2.circular_spread_limit() - 0.550).abs() < 5e-4);
    assert_eq!(circular_spread(&[1.0, 2.0], &[0.3, 0.3]).unwrap(), 0.0);
    assert!(circular_spread(&[1.0], &[0.3, 0.3]).is_err());
}

#[test]
fn the_permutation_depends_on_the_seed_alone() {
    let n = 50;
    let order = |sp: Spreading, mu0: f64, seed: u64| -> Vec<usize> {
        let mu = directions(&sp, mu0, n, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&i, &j| mu[i].total_cmp(&mu[j]));
        idx
    };
    let a = order(Spreading::Cos2, 0.0, 5);
    assert_eq!(a, order(Spreading::Cos2s(10.0), 2.0, 5));
    assert_ne!(a, order(Spreading::Cos2, 0.0, 6));
    // it is a permutation of the medians, and N − 1 uniforms were drawn
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut mu = directions(&Spreading::Cos2, 0.0, n, &mut rng).unwrap();
    let next = rng.random::<f64>();
    let mut fresh = ChaCha8Rng::seed_from_u64(5);
    (0..n - 1).for_each(|_| {
        fresh.random::<f64>();
    });
    assert_eq!(next, fresh.random::<f64>());
    mu.sort_by(f64::total_cmp);
    assert_eq!(mu, Spreading::Cos2.medians(n).unwrap());
    // N = 1: the mean direction, no draw
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert_eq!(
        directions(&Spreading::Cos2, 0.4, 1, &mut rng).unwrap(),
        [0.4]
    );
    assert_eq!(
        rng.random::<f64>(),
        ChaCha8Rng::seed_from_u64(5).random::<f64>()
    );
}

#[test]
fn bad_spreading_is_refused() {
    for s in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e4] {
        assert!(matches!(
            Spreading::Cos2s(s).validate(),
            Err(Error::Invalid { field: "s", .. })
        ));
    }
    assert!(Spreading::Cos2.medians(0).is_err());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert!(directions(&Spreading::Cos2, f64::NAN, 3, &mut rng).is_err());
    // the extremes of s still invert
    for s in [1e-3, MAX_S] {
        let sp = Spreading::Cos2s(s);
        let x = sp.medians(101).unwrap();
        assert!((sp.cdf(x[0]) - 0.5 / 101.0).abs() < 1e-12);
    }
}
