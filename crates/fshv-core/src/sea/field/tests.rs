//! Tests of the wave field (the parent module): the fast sums against MODEL.md §8.
use super::*;
use crate::model::Vessel;
use crate::sea::Spectrum;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn the_avx2_build_gives_bitwise_the_portable_results() {
    let c = Components::equal_energy(Spectrum::Ittc, 2.0, 53, 0.4, 8, true).unwrap();
    let plant = VesselModel::new(Vessel::TABLE1).unwrap();
    let fast = WaveField::new(&c, &WaveGeometry::DEFAULT, &plant).unwrap();
    assert_eq!(
        fast.avx2,
        crate::real::has_avx2(),
        "the AVX2 build is used exactly when the CPU has AVX2"
    );
    if !fast.avx2 {
        println!("this CPU has no AVX2: only the portable path is exercised");
    }
    let portable = fast.clone().without_avx2();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..2000 {
        let (t, x, y, psi) = (
            rng.random::<f64>() * 3600.0,
            rng.random::<f64>() * 8e4 - 4e4,
            rng.random::<f64>() * 8e4 - 4e4,
            rng.random::<f64>() * 20.0 - 10.0,
        );
        let (a, b) = (
            fast.incidence(t, x, y, psi),
            portable.incidence(t, x, y, psi),
        );
        assert_eq!(a[0].to_bits(), b[0].to_bits());
        assert_eq!(a[1].to_bits(), b[1].to_bits());
    }
}

#[test]
fn a_moment_in_chunks_is_bitwise_moment_sc() {
    let plant = VesselModel::new(Vessel::TABLE1).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // every remainder (4, 8, 12, none), one chunk or several, calm water
    for n in [0, 1, 5, 9, 13, 16, 17, 32, 50, 53] {
        let c = if n == 0 {
            Components::default()
        } else {
            Components::equal_energy(Spectrum::Ittc, 2.0, n, 0.4, 8, true).unwrap()
        };
        let f = WaveField::new(&c, &WaveGeometry::DEFAULT, &plant).unwrap();
        for field in [
            f.clone(),
            f.clone().without_avx2(),
            f.with_reference_formula(),
        ] {
            for _ in 0..50 {
                let (t, x, y, psi) = (
                    rng.random::<f64>() * 3600.0,
                    rng.random::<f64>() * 8e4 - 4e4,
                    rng.random::<f64>() * 8e4 - 4e4,
                    rng.random::<f64>() * 20.0 - 10.0,
                );
                let sc = psi.sin_cos();
                let whole = field.moment_sc(t, x, y, sc);
                // by hand, a chunk at a time, and by `moment_finish` alone
                let mut p = field.moment_begin(t, x, y, sc);
                let mut steps = 1;
                while !field.moment_advance(&mut p) {
                    steps += 1;
                }
                assert!(steps <= n.div_ceil(CHUNK).max(1), "{n} components");
                let chunked = field.moment_finish(p);
                let finished = field.moment_finish(field.moment_begin(t, x, y, sc));
                for v in [chunked, finished] {
                    assert_eq!(v[0].to_bits(), whole[0].to_bits(), "{n} components");
                    assert_eq!(v[1].to_bits(), whole[1].to_bits(), "{n} components");
                }
            }
        }
    }
}

#[test]
fn moments_follow_the_strip_formula() {
    let c = Components::new(
        vec![0.8, 1.1],
        vec![0.2, 0.1],
        vec![0.3, 2.0],
        vec![0.5, 1.0],
    )
    .unwrap();
    let plant = VesselModel::new(Vessel::TABLE1).unwrap();
    let geo = WaveGeometry::DEFAULT;
    let f = WaveField::new(&c, &geo, &plant).unwrap();
    let (t, x, y, psi) = (3.0, 40.0, -7.0, 0.2);
    let (mut ar, mut aa) = (0.0, 0.0);
    for j in 0..2 {
        let k = c.omega[j].powi(2) / GRAVITY;
        let th =
            k * (x * c.direction[j].cos() + y * c.direction[j].sin()) - c.omega[j] * t + c.phase[j];
        let s = (c.direction[j] - psi).sin();
        ar += c.amplitude[j] * c.omega[j] * (-k * geo.d_s).exp() * th.cos() * s / 23.15;
        aa +=
            c.amplitude[j] * c.omega[j] * (-k * geo.d_f).exp() * th.cos() * (k * geo.y_f * s).sin()
                / 23.15;
    }
    let expect = plant.b() * Vector2::new(1.5 * ar, 2.0 * aa);
    assert!((f.moment(t, x, y, psi) - expect).norm() < 1e-12 * expect.norm());
}

/// Relative deviation of the fast incidences from the reference formula: against
/// Σ|terms| (what the sums' own rounding is relative to) and against the values.
fn deviation(f: &WaveField, t: f64, x: f64, y: f64, psi: f64) -> (f64, f64) {
    let (fast, slow, scale) = (
        f.incidence(t, x, y, psi),
        f.incidence_reference(t, x, y, psi),
        f.incidence_scale(psi),
    );
    let mut out = (0.0f64, 0.0f64);
    for i in 0..2 {
        let d = (fast[i] - slow[i]).abs();
        if scale[i] > 0.0 {
            out.0 = out.0.max(d / scale[i]);
        }
        if slow[i].abs() > 1e-3 * scale[i] {
            out.1 = out.1.max(d / slow[i].abs());
        }
    }
    out
}

#[test]
fn fast_incidence_matches_the_formula_to_1e_12() {
    let plant = VesselModel::new(Vessel::TABLE1).unwrap();
    let geo = WaveGeometry::DEFAULT;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut of_scale, mut of_value) = (0.0f64, 0.0f64);
    for (n, spread) in [(1usize, 0.0), (3, 0.0), (50, 0.0), (50, 1.0), (777, 3.0)] {
        let mut c = Components::equal_energy(Spectrum::Ittc, 2.5, n, 0.4, n as u64, true).unwrap();
        for d in c.direction.iter_mut() {
            *d += spread * (rng.random::<f64>() - 0.5); // short-crested: one μ per component
        }
        let f = WaveField::new(&c, &geo, &plant).unwrap();
        for _ in 0..2000 {
            let t = rng.random::<f64>() * 3600.0;
            let (x, y) = (
                23.15 * t * (rng.random::<f64>() * 2.0 - 1.0),
                23.15 * t * (rng.random::<f64>() * 2.0 - 1.0),
            );
            let psi = (rng.random::<f64>() - 0.5) * 20.0;
            let (a, b) = deviation(&f, t, x, y, psi);
            of_scale = of_scale.max(a);
            of_value = of_value.max(b);
        }
    }
    println!("fast vs reference incidence: max {of_scale:.2e} of sum|terms|, {of_value:.2e} of the value");
    assert!(of_scale <= 1e-13, "{of_scale:e}");
    assert!(of_value <= 1e-12, "{of_value:e}");
}

#[test]
fn phases_beyond_the_polynomial_range_use_std() {
    let c = Components::equal_energy(Spectrum::Ittc, 1.5, 6, 0.0, 2, true).unwrap();
    let f = WaveField::new(
        &c,
        &WaveGeometry::DEFAULT,
        &VesselModel::new(Vessel::TABLE1).unwrap(),
    )
    .unwrap();
    // X = 3e6 m: θ ≈ k X > 1e6 for most components
    let (t, x, psi) = (1.3e5, 3.0e6, 0.3);
    let (a, _) = deviation(&f, t, x, 0.0, psi);
    assert!(a <= 1e-15, "{a:e}");
    let nan = f.incidence(f64::NAN, 0.0, 0.0, 0.0);
    assert!(nan[0].is_nan() && nan[1].is_nan());
    assert_eq!(f.len(), 6);
    let r = f.clone().with_reference_formula();
    assert_eq!(
        r.incidence(t, x, 0.0, psi),
        f.incidence_reference(t, x, 0.0, psi)
    );
}
