//! MODEL.md §13's sensor model (`fshv_core::plant::sensors`): statistics of the noise, the
//! quantisation grid, delays as exact shifts, the noise streams and their independence.
#![cfg(feature = "std")]
mod common;
use common::correlation;
use fshv_core::plant::sensors::{
    SensorSpec, Sensors, CHANNELS, FAST_STREAM, MAX_DELAY, N_SLOW, SLOW_STREAM,
};
use fshv_core::Error;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = core::f64::consts::PI / 180.0;

/// The documented stream `stream` of `seed`, `blocks` × 8 normals, with std's ln, cos
/// and sin: four xoshiro256++ lanes (lane 0 `seed_from_u64(seed)` long-jumped `stream`
/// times, each next lane one `jump()` on), two steps a block, Box–Muller on each lane's
/// pair, the 4 cosine branches then the 4 sine branches.
fn documented(seed: u64, stream: u32, blocks: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..stream {
        rng.long_jump();
    }
    let mut lanes: Vec<Xoshiro256PlusPlus> = (0..4)
        .map(|_| {
            let lane = rng.clone();
            rng.jump();
            lane
        })
        .collect();
    let one_m = |x: u64| f64::from_bits((x >> 12) | 0x3ff0_0000_0000_0000);
    let mut z = Vec::new();
    for _ in 0..blocks {
        let a: Vec<u64> = lanes.iter_mut().map(|l| l.next_u64()).collect();
        let b: Vec<u64> = lanes.iter_mut().map(|l| l.next_u64()).collect();
        let pair = |i: usize| {
            let r = (-2.0 * (2.0 - one_m(a[i])).ln()).sqrt();
            (r, 2.0 * core::f64::consts::PI * (one_m(b[i]) - 1.0))
        };
        z.extend((0..4).map(|i| pair(i).0 * pair(i).1.cos()));
        z.extend((0..4).map(|i| pair(i).0 * pair(i).1.sin()));
    }
    z
}

fn assert_close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        // fdlibm's ln and kernels and an exact angle reduction against std's: ≤ 1e-15
        // for normals below 9 in magnitude
        assert!((g - w).abs() <= 2e-15, "normal {i}: {g} against {w}");
    }
}
/// A slowly varying true signal of each channel.
fn truth(n: usize) -> [f64; 4] {
    let t = n as f64 * 0.01;
    [
        0.1 * t.sin(),
        0.3 + 0.01 * t,
        0.1 * t.cos(),
        -0.02 * (0.5 * t).sin(),
    ]
}

fn spec_with(noise: f64, bias: f64) -> SensorSpec {
    SensorSpec {
        noise: [Some(noise); 8],
        bias: [Some(bias); 8],
        ..SensorSpec::NONE
    }
}

#[test]
fn noise_has_the_set_mean_and_sigma() {
    // 10,000 samples: the mean's standard error is σ/100, the sample σ's ≈ σ/141;
    // both must hold within 5 standard errors
    let n = 10_000;
    let (sigma, bias) = (0.02, -0.005);
    let mut s = Sensors::new(&spec_with(sigma, bias), 7, 0.01).unwrap();
    for fast in [false, true] {
        let (mut sum, mut sum2) = ([0.0; 4], [0.0; 4]);
        for k in 0..n {
            let x = truth(k);
            let y = if fast { s.fast(x) } else { s.slow(x) };
            for c in 0..4 {
                let e = y[c] - x[c];
                sum[c] += e;
                sum2[c] += e * e;
            }
        }
        for c in 0..4 {
            let mean = sum[c] / n as f64;
            let sd = ((sum2[c] - n as f64 * mean * mean) / (n as f64 - 1.0)).sqrt();
            let (se_mean, se_sd) = (sigma / (n as f64).sqrt(), sigma / (2.0 * n as f64).sqrt());
            assert!(
                (mean - bias).abs() < 5.0 * se_mean,
                "channel {c}: mean {mean}"
            );
            assert!((sd - sigma).abs() < 5.0 * se_sd, "channel {c}: sd {sd}");
        }
    }
}

#[test]
fn quantised_values_lie_on_the_grid() {
    let q = 0.05 * DEG;
    let mut spec = spec_with(0.3 * DEG, 0.01);
    spec.quantum = [Some(q); 8];
    let mut s = Sensors::new(&spec, 3, 0.01).unwrap();
    for k in 0..2000 {
        for y in s.slow(truth(k)).into_iter().chain(s.fast(truth(k))) {
            let steps = (y / q).round();
            assert_eq!(q * steps, y, "{y} is on the grid of {q}");
            assert!((y / q - steps).abs() < 1e-6);
        }
    }
    // half away from zero, after bias and noise
    let mut spec = SensorSpec::NONE;
    spec.quantum = [Some(0.5); 8];
    spec.bias = [Some(0.25); 8];
    let mut s = Sensors::new(&spec, 0, 0.01).unwrap();
    assert_eq!(s.slow([0.0, -0.5, 0.5, 1.0]), [0.5, -0.5, 1.0, 1.5]);
}

#[test]
fn a_delay_is_an_exact_shift() {
    for d in [0usize, 1, 3, 17] {
        // without noise: sample n reads the true value of sample max(n − d, 0)
        let mut spec = SensorSpec::NONE;
        spec.delay = [Some(d); 8];
        let mut s = Sensors::new(&spec, 1, 0.01).unwrap();
        for k in 0..200 {
            assert_eq!(s.slow(truth(k)), truth(k.saturating_sub(d)));
            assert_eq!(s.fast(truth(k + 5)), truth(k.saturating_sub(d) + 5));
        }
        // with noise: delaying the input is the same as delaying the channel
        let mut spec = spec_with(0.01, 0.002);
        let mut shifted = Sensors::new(&spec, 9, 0.01).unwrap();
        spec.delay = [Some(d); 8];
        let mut delayed = Sensors::new(&spec, 9, 0.01).unwrap();
        for k in 0..200 {
            assert_eq!(
                delayed.slow(truth(k)),
                shifted.slow(truth(k.saturating_sub(d)))
            );
        }
    }
}

#[test]
fn one_channel_sigma_leaves_the_others_bit_identical() {
    let a = spec_with(0.01, 0.0);
    let mut b = a;
    b.noise[1] = Some(0.0); // yaw
    b.noise[6] = Some(0.5); // delta_rate_r
    let (mut sa, mut sb) = (
        Sensors::new(&a, 5, 0.01).unwrap(),
        Sensors::new(&b, 5, 0.01).unwrap(),
    );
    for k in 0..500 {
        let (ya, yb) = (sa.slow(truth(k)), sb.slow(truth(k)));
        let (za, zb) = (sa.fast(truth(k)), sb.fast(truth(k)));
        assert_eq!(yb[1], truth(k)[1]);
        for c in [0, 2, 3] {
            assert_eq!(ya[c].to_bits(), yb[c].to_bits());
        }
        for c in [0, 1, 3] {
            assert_eq!(za[c].to_bits(), zb[c].to_bits());
        }
        assert_ne!(za[2], zb[2]);
    }
}

#[test]
fn the_seed_alone_decides_and_the_streams_are_independent() {
    let spec = SensorSpec::TYPICAL;
    let run = |seed: u64, fast_per_slow: usize| -> Vec<[f64; 4]> {
        let mut s = Sensors::new(&spec, seed, 0.01).unwrap();
        let mut out = Vec::new();
        for k in 0..300 {
            out.push(s.slow(truth(k)));
            for j in 0..fast_per_slow {
                s.fast(truth(j));
            }
        }
        out
    };
    let a = run(11, 20);
    assert_eq!(a, run(11, 20));
    assert_ne!(a, run(12, 20));
    // more (or no) fast samples do not shift the slow noise
    assert_eq!(a, run(11, 0));
    assert_eq!(a, run(11, 37));
    // and reset replays the run
    let mut s = Sensors::new(&spec, 4, 0.01).unwrap();
    let first: Vec<_> = (0..50)
        .map(|k| (s.slow(truth(k)), s.fast(truth(k))))
        .collect();
    s.reset(4);
    let again: Vec<_> = (0..50)
        .map(|k| (s.slow(truth(k)), s.fast(truth(k))))
        .collect();
    assert_eq!(first, again);
}

#[test]
fn the_streams_are_the_documented_ones() {
    // σ = 1 everywhere, nothing else: each sample is its normals
    let mut s = Sensors::new(&spec_with(1.0, 0.0), 21, 0.01).unwrap();
    let (mut slow, mut fast) = (Vec::new(), Vec::new());
    for _ in 0..100 {
        slow.extend(s.slow([0.0; 4]));
        fast.extend(s.fast([0.0; 4]));
        fast.extend(s.fast([0.0; 4]));
    }
    assert_close(&slow, &documented(21, SLOW_STREAM, 50));
    assert_close(&fast, &documented(21, FAST_STREAM, 100));
    // a channel of σ zero takes its normal unused: the others keep theirs
    let mut spec = spec_with(1.0, 0.0);
    spec.noise[0] = Some(0.0);
    let mut s = Sensors::new(&spec, 21, 0.01).unwrap();
    let want = documented(21, SLOW_STREAM, 50);
    for k in 0..100 {
        let y = s.slow([0.0; 4]);
        assert_eq!(y[0], 0.0);
        assert_close(&y[1..], &want[4 * k + 1..4 * k + 4]);
    }
}

#[test]
fn the_streams_and_the_seeds_are_uncorrelated() {
    // 4 × 25,000 draws per stream: under independence each correlation has standard
    // error 1/√m; all must lie within 5 of them (tests/normals.rs does it on 10⁷)
    let ticks = 25_000;
    let noise = |seed: u64| -> (Vec<f64>, Vec<f64>) {
        let mut s = Sensors::new(&spec_with(1.0, 0.0), seed, 0.01).unwrap();
        let (mut slow, mut fast) = (Vec::new(), Vec::new());
        for _ in 0..ticks {
            slow.extend(s.slow([0.0; 4]));
            fast.extend(s.fast([0.0; 4]));
        }
        (slow, fast)
    };
    let (slow, fast) = noise(11);
    let (slow12, fast12) = noise(12);
    let bound = 5.0 / ((4 * ticks) as f64).sqrt();
    for (what, r) in [
        ("slow vs fast", correlation(&slow, &fast)),
        ("seed 11 vs 12, slow", correlation(&slow, &slow12)),
        ("seed 11 vs 12, fast", correlation(&fast, &fast12)),
        ("slow 11 vs fast 12", correlation(&slow, &fast12)),
        (
            "slow lag 1",
            correlation(&slow[1..], &slow[..slow.len() - 1]),
        ),
        // the cosine and the sine branch of one pair (normals i and i + 4 of a block)
        (
            "slow lag 4",
            correlation(&slow[4..], &slow[..slow.len() - 4]),
        ),
    ] {
        assert!(r.abs() < bound, "correlation {what}: {r} (bound {bound})");
    }
}

#[test]
fn neutral_specs_are_the_identity() {
    assert!(SensorSpec::NONE.is_identity());
    assert!(spec_with(0.0, 0.0).is_identity());
    assert!(!SensorSpec::TYPICAL.is_identity());
    let mut s = Sensors::new(&spec_with(0.0, 0.0), 0, 0.01).unwrap();
    let x = [-0.0, 1e-300, f64::NAN, -2.5];
    let y = s.slow(x);
    assert_eq!(y.map(f64::to_bits), x.map(f64::to_bits));
    // a neutral group passes its states through while the other is measured
    let x4 = [0.1, -0.0, 0.3, 1e-7];
    for (spec, slow_exact) in [(SensorSpec::TYPICAL, false), (spec_with(0.0, 0.0), true)] {
        let mut only_slow = spec;
        only_slow.noise[N_SLOW..].fill(None);
        only_slow.quantum[N_SLOW..].fill(None);
        let mut s = Sensors::new(&only_slow, 2, 0.01).unwrap();
        assert_eq!(s.slow(x4) == x4, slow_exact);
        assert_eq!(s.fast(x4).map(f64::to_bits), x4.map(f64::to_bits));
    }
    // a NaN state stays NaN through every stage
    let y = Sensors::new(&SensorSpec::TYPICAL, 0, 0.01).unwrap().fast(x);
    assert!(y[2].is_nan());
}

#[test]
fn typical_preset_and_validation() {
    SensorSpec::TYPICAL.validate().unwrap();
    let t = SensorSpec::TYPICAL;
    assert_eq!(t.noise[0], Some(0.05f64.to_radians()));
    assert_eq!(t.quantum[5], Some(0.05f64.to_radians()));
    assert_eq!(t.noise[7], Some(0.5f64.to_radians()));
    assert_eq!(SensorSpec::channel_index("yaw_rate"), Some(3));
    assert_eq!((CHANNELS[N_SLOW], CHANNELS[7]), ("delta_r", "delta_rate_a"));
    assert_eq!(SensorSpec::channel_index("pitch"), None);
    let mut bad = SensorSpec::NONE;
    bad.noise[2] = Some(-1.0);
    assert!(matches!(
        bad.validate(),
        Err(Error::Invalid {
            field: "noise.roll_rate",
            ..
        })
    ));
    let mut bad = SensorSpec::NONE;
    bad.quantum[4] = Some(0.0);
    assert!(matches!(
        Sensors::new(&bad, 0, 0.01),
        Err(Error::Invalid {
            field: "quantum.delta_r",
            ..
        })
    ));
    let mut bad = SensorSpec::NONE;
    bad.bias[7] = Some(f64::INFINITY);
    assert!(matches!(
        bad.validate(),
        Err(Error::Invalid {
            field: "bias.delta_rate_a",
            ..
        })
    ));
    let mut bad = SensorSpec::NONE;
    bad.delay[0] = Some(MAX_DELAY + 1);
    assert!(matches!(
        bad.validate(),
        Err(Error::Invalid {
            field: "delay.roll",
            ..
        })
    ));
}
