//! Wave components by equal-energy division (paper §4, "equivalent energy division";
//! MODEL.md §8): the closed-form ITTC medians, JONSWAP's numerical ones, random phases.
use super::spectrum::{cumulative, grid, ittc_ab};
use super::spreading::Spreading;
use super::{Spectrum, MAX_AMPLITUDE, MAX_COMPONENTS, MAX_OMEGA};
use crate::error::{check, Error, Result};
use crate::model::GRAVITY;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Wave components: frequency (rad/s), amplitude (m), phase (rad), direction of travel
/// (rad, earth frame, from north towards east).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Components {
    /// ω_j, rad/s.
    pub omega: Vec<f64>,
    /// a_j, m.
    pub amplitude: Vec<f64>,
    /// ε_j, rad.
    pub phase: Vec<f64>,
    /// μ_j, rad.
    pub direction: Vec<f64>,
}

impl Components {
    /// Checks lengths and values: equal lengths ≤ [`MAX_COMPONENTS`], ω > 0, a ≥ 0, all finite.
    pub fn new(
        omega: Vec<f64>,
        amplitude: Vec<f64>,
        phase: Vec<f64>,
        direction: Vec<f64>,
    ) -> Result<Self> {
        let c = Self {
            omega,
            amplitude,
            phase,
            direction,
        };
        c.validate()?;
        Ok(c)
    }

    /// The checks of [`Components::new`] (the fields are public: a struct built by hand is
    /// checked again when a run uses it).
    pub fn validate(&self) -> Result<()> {
        let (omega, amplitude, phase, direction) =
            (&self.omega, &self.amplitude, &self.phase, &self.direction);
        let n = omega.len();
        for (name, len) in [
            ("amplitude", amplitude.len()),
            ("phase", phase.len()),
            ("direction", direction.len()),
        ] {
            if len != n {
                return Err(Error::invalid(
                    match name {
                        "amplitude" => "components.amplitude (length)",
                        "phase" => "components.phase (length)",
                        _ => "components.direction (length)",
                    },
                    len as f64,
                    "as long as components.omega",
                ));
            }
        }
        check(
            "components (count)",
            n as f64,
            n <= MAX_COMPONENTS,
            "at most 100000",
        )?;
        for j in 0..n {
            check(
                "components.omega",
                omega[j],
                omega[j] > 0.0 && omega[j] <= MAX_OMEGA,
                "finite, > 0 and <= 1e6 (rad/s)",
            )?;
            check(
                "components.amplitude",
                amplitude[j],
                (0.0..=MAX_AMPLITUDE).contains(&amplitude[j]),
                "finite, >= 0 and <= 1000 (m)",
            )?;
            check("components.phase", phase[j], true, "finite (rad)")?;
            check("components.direction", direction[j], true, "finite (rad)")?;
        }
        Ok(())
    }

    /// Equal-energy components of `spectrum` at significant height `hs` (m), all
    /// travelling towards `direction` (rad), phases from `seed`. `hs = 0` is calm water
    /// (no components). `scale_to_hs`: m0 = Hs²/16 exactly (else the ITTC A/(4B)).
    /// Long-crested; [`equal_energy_spread`](Self::equal_energy_spread) spreads them.
    pub fn equal_energy(
        spectrum: Spectrum,
        hs: f64,
        n: usize,
        direction: f64,
        seed: u64,
        scale_to_hs: bool,
    ) -> Result<Self> {
        Self::equal_energy_spread(spectrum, hs, n, direction, seed, scale_to_hs, None)
    }

    /// [`equal_energy`](Self::equal_energy) with the directions of `spreading` around
    /// the mean `direction` (MODEL.md §14): the N direction medians, assigned to the N
    /// frequency components by a permutation drawn from the seed's stream right after
    /// the phases ([`spreading::directions`](super::spreading::directions)), so the
    /// frequencies, amplitudes and phases are those of the long-crested sea of the same
    /// seed. `None` is long-crested. Errors on the spreading read `spreading.s`.
    pub fn equal_energy_spread(
        spectrum: Spectrum,
        hs: f64,
        n: usize,
        direction: f64,
        seed: u64,
        scale_to_hs: bool,
        spreading: Option<Spreading>,
    ) -> Result<Self> {
        if let Some(sp) = &spreading {
            sp.validate().map_err(|e| e.in_scope("spreading"))?;
        }
        super::check_hs(hs)?;
        check(
            "n_components",
            n as f64,
            (1..=MAX_COMPONENTS).contains(&n),
            "between 1 and 100000",
        )?;
        check("direction", direction, true, "finite")?;
        spectrum.validate()?;
        if hs == 0.0 {
            return Ok(Self::default());
        }
        let m0 = match spectrum {
            Spectrum::Ittc if !scale_to_hs => {
                let (a, b) = ittc_ab(hs);
                a / (4.0 * b)
            }
            _ => hs * hs / 16.0,
        };
        let omega: Vec<f64> = match spectrum {
            Spectrum::Ittc => {
                let (_, b) = ittc_ab(hs);
                (1..=n)
                    .map(|j| (b / (n as f64 / (j as f64 - 0.5)).ln()).powf(0.25))
                    .collect()
            }
            Spectrum::Jonswap { .. } => numeric_medians(&spectrum, hs, n),
        };
        if omega.iter().any(|w| !(w.is_finite() && *w <= MAX_OMEGA)) {
            return Err(Error::invalid(
                "hs",
                hs,
                "0 (calm water) or large enough that every component is below 1e6 rad/s",
            ));
        }
        let a = (2.0 * m0 / n as f64).sqrt();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let phase = (0..n)
            .map(|_| rng.random::<f64>() * 2.0 * core::f64::consts::PI)
            .collect();
        // after the phases, from the same stream (§14): a long-crested sea keeps them
        let direction = match &spreading {
            None => vec![direction; n],
            Some(sp) => super::spreading::directions(sp, direction, n, &mut rng)?,
        };
        Ok(Self {
            omega,
            amplitude: vec![a; n],
            phase,
            direction,
        })
    }

    /// The union of `seas` (a wind sea and a swell, or any list), their components
    /// appended in order (MODEL.md §14); its [`hs`](Self::hs) is 4√(Σa²/2) over all.
    /// Refused when the union would exceed [`MAX_COMPONENTS`].
    pub fn combine(seas: &[Components]) -> Result<Self> {
        let n: usize = seas.iter().map(Components::len).sum();
        check(
            "components (count)",
            n as f64,
            n <= MAX_COMPONENTS,
            "at most 100000",
        )?;
        let mut out = Self::default();
        for c in seas {
            c.validate()?;
            out.omega.extend_from_slice(&c.omega);
            out.amplitude.extend_from_slice(&c.amplitude);
            out.phase.extend_from_slice(&c.phase);
            out.direction.extend_from_slice(&c.direction);
        }
        Ok(out)
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// No components (calm water).
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// m0 = Σ a_j²/2, m².
    pub fn m0(&self) -> f64 {
        m0_of(&self.amplitude)
    }

    /// Significant height 4√m0, m.
    pub fn hs(&self) -> f64 {
        hs_from_amplitudes(&self.amplitude)
    }

    /// Elevation ζ = Σ a_j cos θ_j at time `t` (s) and position (north, east) (m).
    ///
    /// Refused, naming the input, when it is not finite or so large that a phase θ_j
    /// overflows (cos ∞ is NaN: an answer would be garbage).
    pub fn elevation(&self, t: f64, north: f64, east: f64) -> Result<f64> {
        check("t", t, t.is_finite(), "finite (s)")?;
        check("north", north, north.is_finite(), "finite (m)")?;
        check("east", east, east.is_finite(), "finite (m)")?;
        let mut zeta = 0.0;
        for j in 0..self.len() {
            let k = self.omega[j] * self.omega[j] / GRAVITY;
            let mu = self.direction[j];
            let along = k * (north * mu.cos() + east * mu.sin());
            check(
                "north",
                north,
                along.is_finite(),
                "small enough that k·x stays finite (m)",
            )?;
            let theta = along - self.omega[j] * t + self.phase[j];
            check(
                "t",
                t,
                theta.is_finite(),
                "small enough that ω·t stays finite (s)",
            )?;
            zeta += self.amplitude[j] * theta.cos();
        }
        Ok(zeta)
    }
}

fn m0_of(amplitude: &[f64]) -> f64 {
    amplitude.iter().map(|a| 0.5 * a * a).sum()
}

/// Significant height 4√m0 (m) of components of amplitudes `amplitude` (m), m0 = Σ a_j²/2.
pub fn hs_from_amplitudes(amplitude: &[f64]) -> f64 {
    4.0 * m0_of(amplitude).sqrt()
}

/// Energy medians of N equal-energy bands of a spectrum, by quadrature of E(ω).
fn numeric_medians(spectrum: &Spectrum, hs: f64, n: usize) -> Vec<f64> {
    let (cum, total) = cumulative(spectrum, hs);
    let (lo, h, _) = grid(spectrum);
    let mut out = Vec::with_capacity(n);
    let mut i = 0;
    for j in 1..=n {
        let target = total * (j as f64 - 0.5) / n as f64;
        while cum[i + 1] < target {
            i += 1;
        }
        let f = (target - cum[i]) / (cum[i + 1] - cum[i]);
        out.push(lo + (i as f64 + f) * h);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_energy_components_hold_hs_and_the_closed_form() {
        for &(hs, n) in &[(1.5, 50usize), (0.3, 1), (4.0, 777)] {
            let c = Components::equal_energy(Spectrum::Ittc, hs, n, 0.5, 7, true).unwrap();
            assert!((c.hs() - hs).abs() < 1e-9 * hs, "hs {} vs {hs}", c.hs());
            let (a, b) = ittc_ab(hs);
            let m0 = a / (4.0 * b);
            for j in 0..n {
                // each ω_j is its band's energy median: E(ω_j)/m0 = (j + ½)/N
                let e = (-b * c.omega[j].powi(-4)).exp();
                assert!((e - (j as f64 + 0.5) / n as f64).abs() < 1e-12);
                assert!(c.phase[j] >= 0.0 && c.phase[j] < 2.0 * core::f64::consts::PI);
            }
            let raw = Components::equal_energy(Spectrum::Ittc, hs, n, 0.5, 7, false).unwrap();
            assert!((raw.m0() - m0).abs() < 1e-12 * m0);
            assert_eq!(raw.omega, c.omega);
            assert!(c.omega.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn the_seed_alone_decides_the_phases() {
        let a = Components::equal_energy(Spectrum::Ittc, 1.5, 50, 0.0, 3, true).unwrap();
        let b = Components::equal_energy(Spectrum::Ittc, 2.5, 50, 1.0, 3, true).unwrap();
        let c = Components::equal_energy(Spectrum::Ittc, 1.5, 50, 0.0, 4, true).unwrap();
        assert_eq!(a.phase, b.phase);
        assert_ne!(a.phase, c.phase);
    }

    #[test]
    fn jonswap_is_divided_numerically_into_equal_energy() {
        let sp = Spectrum::Jonswap {
            tp: 6.0,
            gamma: 3.3,
        };
        let c = Components::equal_energy(sp, 2.0, 40, 0.0, 1, true).unwrap();
        assert!((c.hs() - 2.0).abs() < 1e-9);
        let wp = 2.0 * core::f64::consts::PI / 6.0;
        let median = 0.5 * (c.omega[19] + c.omega[20]);
        assert!(
            (median / wp - 1.0).abs() < 0.15,
            "median {median} near the peak {wp}"
        );
    }

    #[test]
    fn elevation_variance_gives_hs() {
        let c = Components::equal_energy(Spectrum::Ittc, 1.5, 50, 0.0, 11, true).unwrap();
        let (n, dt) = (36_000, 0.1);
        let var = (0..n)
            .map(|i| c.elevation(i as f64 * dt, 0.0, 0.0).unwrap().powi(2))
            .sum::<f64>()
            / n as f64;
        assert!(
            (4.0 * var.sqrt() / 1.5 - 1.0).abs() < 0.05,
            "4σ = {}",
            4.0 * var.sqrt()
        );
    }

    #[test]
    fn bad_components_are_refused() {
        assert!(Components::new(vec![1.0], vec![0.1, 0.2], vec![0.0], vec![0.0]).is_err());
        assert!(Components::new(vec![-1.0], vec![0.1], vec![0.0], vec![0.0]).is_err());
        assert!(Components::equal_energy(Spectrum::Ittc, -1.0, 5, 0.0, 0, true).is_err());
        assert!(Components::equal_energy(Spectrum::Ittc, 1.0, 0, 0.0, 0, true).is_err());
        assert!(
            Components::equal_energy(Spectrum::Ittc, 0.0, 5, 0.0, 0, true)
                .unwrap()
                .is_empty()
        );
        assert!(Components::equal_energy(Spectrum::Ittc, 5e-324, 5, 0.0, 0, true).is_err());
        assert!(Components::new(vec![1e7], vec![0.1], vec![0.0], vec![0.0]).is_err());
    }
}
