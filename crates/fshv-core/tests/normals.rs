//! Issue 23: the sensors' standard normals (Box–Muller on xoshiro256++ lanes, see
//! `fshv_core::plant::sensors`)
//! keep their statistics on 10⁷ draws taken through the sensor model itself (σ = 1 on
//! every channel, nothing else set: each sample is the normal z): mean, variance, a
//! Kolmogorov–Smirnov test against N(0, 1) with the exact normal CDF, the frequency
//! beyond 4σ, and no correlation between the slow and fast streams, between successive
//! draws, or between two noise seeds.
//!
//! 10⁷ draws, a sort and 10⁷ erfc take too long unoptimised: the test is ignored in the
//! debug profile, and scripts/test.sh runs it in release
//! (`cargo test -p fshv-core --release --test normals`).
#![cfg(feature = "std")]
mod common;
use common::correlation;
use fshv_core::plant::sensors::{SensorSpec, Sensors};

const N: usize = 10_000_000;

/// Every channel σ = 1, no bias, quantum or delay: the measurement of a zero state is z.
fn unit_noise() -> SensorSpec {
    SensorSpec {
        noise: [Some(1.0); 8],
        ..SensorSpec::NONE
    }
}

/// `n` ticks of `seed`: the slow draws (4 a tick) and the fast ones (4 a substep, one
/// substep a tick here so that both streams give as many), each in drawing order.
fn draws(seed: u64, ticks: usize) -> (Vec<f64>, Vec<f64>) {
    let mut s = Sensors::new(&unit_noise(), seed, 0.01).unwrap();
    let (mut slow, mut fast) = (Vec::with_capacity(4 * ticks), Vec::with_capacity(4 * ticks));
    for _ in 0..ticks {
        slow.extend(s.slow([0.0; 4]));
        fast.extend(s.fast([0.0; 4]));
    }
    (slow, fast)
}

/// Φ(x), the N(0, 1) CDF, exact to a few ulps (libm's erfc has no cancellation in the
/// lower tail).
fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x / core::f64::consts::SQRT_2)
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "10^7 draws: run in release (scripts/test.sh does)"
)]
fn ten_million_normals_are_standard_normal() {
    let (slow, fast) = draws(2017, N / 8);
    let mut z: Vec<f64> = slow.iter().chain(&fast).copied().collect();
    assert_eq!(z.len(), N);
    let n = N as f64;

    // mean and variance within 5 standard errors (1/√n and √(2/n))
    let mean = z.iter().sum::<f64>() / n;
    let var = z.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    println!("mean {mean:.3e} (bound {:.1e})", 5.0 / n.sqrt());
    println!(
        "variance {var:.6} (|var - 1| bound {:.1e})",
        5.0 * (2.0 / n).sqrt()
    );
    assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "variance {var}");

    // beyond 4σ: p = 2Φ(−4) = 6.334e-5, within 4 binomial standard deviations
    let p = 2.0 * phi(-4.0);
    let tail = z.iter().filter(|x| x.abs() > 4.0).count() as f64;
    let sd = (n * p * (1.0 - p)).sqrt();
    println!(
        "beyond 4 sigma: {:.3e} (expected {:.3e}; {:+.2} binomial sd)",
        tail / n,
        p,
        (tail - n * p) / sd
    );
    assert!((tail - n * p).abs() < 4.0 * sd, "{tail} beyond 4 sigma");

    // Kolmogorov–Smirnov: D = sup |F_n − Φ|, critical value 1.95/√n at α = 0.001
    z.sort_unstable_by(f64::total_cmp);
    let mut d: f64 = 0.0;
    for (i, &x) in z.iter().enumerate() {
        let f = phi(x);
        d = d.max(f - i as f64 / n).max((i + 1) as f64 / n - f);
    }
    println!("KS statistic {d:.3e} (critical {:.3e})", 1.95 / n.sqrt());
    assert!(d < 1.95 / n.sqrt(), "KS statistic {d}");

    // independence: slow against fast draw for draw, successive draws of one stream, and
    // the same stream under another seed; each correlation within 5/√m of 0
    let (other, _) = draws(2018, N / 8);
    let m = slow.len() as f64;
    let bound = 5.0 / (m - 1.0).sqrt();
    for (what, r) in [
        ("slow vs fast", correlation(&slow, &fast)),
        ("slow lag 1", correlation(&slow, &slow[1..])),
        ("fast lag 1", correlation(&fast, &fast[1..])),
        ("slow lag 4", correlation(&slow, &slow[4..])),
        ("seed 2017 vs 2018", correlation(&slow, &other)),
    ] {
        println!("correlation {what}: {r:+.2e} (bound {bound:.1e})");
        assert!(r.abs() < bound, "correlation {what}: {r}");
    }
}
