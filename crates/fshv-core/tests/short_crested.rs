//! Short-crested and combined seas through the sea module (MODEL.md §14): Hs kept, the
//! phases of the long-crested sea of the same seed kept, σ_c and μ0 of the components,
//! the permutation from the seed alone, the union, and the wave moments of §8 evaluated
//! component by component against a scalar reference written here.
#![cfg(feature = "std")]
use core::f64::consts::PI;
use fshv_core::model::{Vessel, VesselModel, GRAVITY};
use fshv_core::sea::spreading::{circular_spread, mean_direction, Spreading};
use fshv_core::sea::{Components, Spectrum, WaveField, WaveGeometry};

const JONSWAP: Spectrum = Spectrum::Jonswap {
    tp: 8.0,
    gamma: 3.3,
};

fn spread(sp: Spectrum, hs: f64, n: usize, mu0: f64, seed: u64, s: Spreading) -> Components {
    Components::equal_energy_spread(sp, hs, n, mu0, seed, true, Some(s)).unwrap()
}

#[test]
fn spreading_keeps_hs_frequencies_and_phases_of_the_long_crested_sea() {
    for sp in [Spectrum::Ittc, JONSWAP] {
        for s in [
            Spreading::Cos2,
            Spreading::Cos2s(1.0),
            Spreading::Cos2s(15.0),
        ] {
            let long = Components::equal_energy(sp, 2.0, 60, 0.4, 9, true).unwrap();
            let short = spread(sp, 2.0, 60, 0.4, 9, s);
            assert!((short.hs() - 2.0).abs() < 1e-12, "Hs {}", short.hs());
            assert_eq!(short.hs(), long.hs());
            assert_eq!(
                (&short.omega, &short.amplitude, &short.phase),
                (&long.omega, &long.amplitude, &long.phase)
            );
            // the directions are the medians of D about μ0, permuted
            let mut mu: Vec<f64> = short.direction.iter().map(|m| m - 0.4).collect();
            mu.sort_by(f64::total_cmp);
            let medians = s.medians(60).unwrap();
            assert!(mu.iter().zip(&medians).all(|(a, b)| (a - b).abs() < 1e-15));
        }
    }
    // None is the long-crested sea, bit for bit
    assert_eq!(
        Components::equal_energy_spread(Spectrum::Ittc, 1.5, 50, 0.3, 2, true, None).unwrap(),
        Components::equal_energy(Spectrum::Ittc, 1.5, 50, 0.3, 2, true).unwrap()
    );
}

#[test]
fn sigma_c_and_mean_direction_of_500_components() {
    let mut last = f64::INFINITY;
    for s in [1.0, 2.0, 5.0, 10.0, 20.0, 75.0] {
        let sp = Spreading::Cos2s(s);
        let c = spread(Spectrum::Ittc, 1.5, 500, 1.1, 4, sp);
        let sc = circular_spread(&c.amplitude, &c.direction).unwrap();
        assert!(
            (sc / sp.circular_spread_limit() - 1.0).abs() < 0.01,
            "s = {s}"
        );
        assert!((mean_direction(&c.amplitude, &c.direction).unwrap() - 1.1).abs() < 1e-9);
        assert!(sc < last, "σ_c falls as s grows");
        last = sc;
    }
    let c = spread(JONSWAP, 1.5, 500, -2.0, 4, Spreading::Cos2);
    let sc = circular_spread(&c.amplitude, &c.direction).unwrap();
    assert!((sc / Spreading::Cos2.circular_spread_limit() - 1.0).abs() < 0.01);
    assert!((mean_direction(&c.amplitude, &c.direction).unwrap() + 2.0).abs() < 1e-9);
}

#[test]
fn the_direction_permutation_depends_on_the_seed_alone() {
    let order = |c: &Components| {
        let mut idx: Vec<usize> = (0..c.len()).collect();
        idx.sort_by(|&i, &j| c.direction[i].total_cmp(&c.direction[j]));
        idx
    };
    let a = spread(Spectrum::Ittc, 1.5, 40, 0.0, 21, Spreading::Cos2);
    let b = spread(JONSWAP, 3.0, 40, 2.5, 21, Spreading::Cos2s(8.0));
    let c = spread(Spectrum::Ittc, 1.5, 40, 0.0, 22, Spreading::Cos2);
    assert_eq!(order(&a), order(&b));
    assert_ne!(order(&a), order(&c));
}

#[test]
fn combine_is_the_union_in_order_with_its_hs() {
    let wind = spread(Spectrum::Ittc, 2.0, 30, 0.5, 1, Spreading::Cos2);
    let swell = Components::equal_energy(JONSWAP, 1.0, 12, 1.4, 2, true).unwrap();
    let both = Components::combine(&[wind.clone(), swell.clone()]).unwrap();
    assert_eq!(both.len(), 42);
    for (all, (w, s)) in [
        (&both.omega, (&wind.omega, &swell.omega)),
        (&both.amplitude, (&wind.amplitude, &swell.amplitude)),
        (&both.phase, (&wind.phase, &swell.phase)),
        (&both.direction, (&wind.direction, &swell.direction)),
    ] {
        assert_eq!(&all[..30], &w[..]);
        assert_eq!(&all[30..], &s[..]);
    }
    assert!(
        (both.hs() - 5f64.sqrt()).abs() < 1e-12,
        "4√(Σa²/2) = √(2² + 1²)"
    );
    assert_eq!(Components::combine(&[]).unwrap(), Components::default());
    let bad = Components {
        omega: vec![1.0],
        ..Default::default()
    };
    assert!(Components::combine(&[wind, bad]).is_err());
}

/// MODEL.md §8 as printed, one component after the other with its own μ_j: τ_w and the
/// scale Σ|B| |terms| its rounding is relative to.
fn reference_moment(
    c: &Components,
    g: &WaveGeometry,
    plant: &VesselModel<f64>,
    (t, x, y, psi): (f64, f64, f64, f64),
) -> ([f64; 2], f64) {
    let u0 = plant.p.u0;
    let (mut ar, mut aa, mut scale) = (0.0, 0.0, 0.0);
    for j in 0..c.len() {
        let (w, a, mu) = (c.omega[j], c.amplitude[j], c.direction[j]);
        let k = w * w / GRAVITY;
        let theta = k * (x * mu.cos() + y * mu.sin()) - w * t + c.phase[j];
        let s = (mu - psi).sin();
        let r = a * w * (-k * g.d_s).exp() * theta.cos() * s / u0;
        let f = a * w * (-k * g.d_f).exp() * theta.cos() * (k * g.y_f * s).sin() / u0;
        ar += r;
        aa += f;
        scale += r.abs() + f.abs();
    }
    let b = plant.b();
    let tau = b * nalgebra::Vector2::new(g.kappa_r * ar, g.kappa_a * aa);
    (
        [tau[0], tau[1]],
        scale * b.abs().max() * g.kappa_r.max(g.kappa_a),
    )
}

#[test]
fn short_crested_moments_are_section_8_per_component() {
    let plant = VesselModel::new(Vessel::TABLE1).unwrap();
    let g = WaveGeometry::DEFAULT;
    let wind = spread(Spectrum::Ittc, 2.5, 50, 0.6, 3, Spreading::Cos2s(4.0));
    let swell = Components::equal_energy(JONSWAP, 1.2, 13, -1.0, 8, true).unwrap();
    let combined = Components::combine(&[wind.clone(), swell]).unwrap();
    let long = Components::equal_energy(Spectrum::Ittc, 2.5, 50, 0.6, 3, true).unwrap();
    for c in [&wind, &combined] {
        let f = WaveField::new(c, &g, &plant).unwrap();
        let fl = WaveField::new(&long, &g, &plant).unwrap();
        let mut differs = false;
        for i in 0..400 {
            // a state along a turn at 23 m/s
            let t = i as f64 * 0.37;
            let state = (t, 23.0 * t, 4.0 * t, (0.01 * t).rem_euclid(2.0 * PI));
            let (expect, scale) = reference_moment(c, &g, &plant, state);
            let got = f.moment(state.0, state.1, state.2, state.3);
            for r in 0..2 {
                assert!(
                    (got[r] - expect[r]).abs() <= 1e-12 * scale,
                    "t = {t}, row {r}: {} vs {}",
                    got[r],
                    expect[r]
                );
            }
            differs |= fl.moment(state.0, state.1, state.2, state.3) != got;
        }
        assert!(differs, "the spread directions change the moments");
    }
}

#[test]
fn bad_spreading_of_a_sea_names_spreading_s() {
    for s in [0.0, -1.0, f64::NAN, 1e5] {
        let e = Components::equal_energy_spread(
            Spectrum::Ittc,
            1.0,
            10,
            0.0,
            0,
            true,
            Some(Spreading::Cos2s(s)),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("invalid spreading.s = "), "{e}");
    }
    // calm water still checks the spreading
    assert!(Components::equal_energy_spread(
        Spectrum::Ittc,
        0.0,
        10,
        0.0,
        0,
        true,
        Some(Spreading::Cos2s(0.0))
    )
    .is_err());
}
