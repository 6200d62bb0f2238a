//! Directional spreading of short-crested seas (std; MODEL.md §14).
//!
//! Around the mean direction of travel μ0, with x = μ − μ0:
//! - [`Spreading::Cos2`] (ITTC): D(x) = (2/π) cos² x on [−π/2, π/2], whose CDF is closed:
//!   F(x) = ½ + (x + sin(2x)/2)/π;
//! - [`Spreading::Cos2s`] (Longuet-Higgins): D(x) = cos^{2s}(x/2) / (2 B(½, s + ½)) on
//!   [−π, π]. With t = sin²(u), ∫₀^{|x|} cos^{2s}(t/2) dt = B_z(½, s + ½), z = sin²(x/2),
//!   so F(x) = ½ + sgn(x) I_z(½, s + ½) / 2, I the regularised incomplete beta function.
//!
//! I_z is evaluated by its continued fraction (modified Lentz, as in Numerical Recipes
//! §6.4), on B_z(a, b) for z < (a + 1)/(a + b + 2) and on B_{1−z}(b, a) above, where each
//! converges in O(√(s)) terms to machine precision; 1 − z = cos²(x/2) is computed
//! directly, so the tails near ±π keep their accuracy. The complete B(a, b) is the sum of
//! both at their common boundary, so no Γ function is needed. This is chosen over
//! quadrature, whose accuracy at |x| → π degrades for non-integer 2s (the integrand
//! behaves as (π − |x|)^{2s} there).
//!
//! Directions by equivalent energy: the N medians x_i = F⁻¹((i − ½)/N), found to 1e−12
//! rad by Newton's method safeguarded by bisection on the closed-form F, and symmetric
//! by construction (x_{N+1−i} = −x_i exactly). [`directions`] assigns μ0 + x_i to the N
//! frequency components by a Fisher–Yates permutation drawn from the sea's rng after the
//! phases. The check is the circular spread (Kuik 1988) σ_c = √(2(1 − m1)), see
//! [`circular_spread`].
//!
//! Combining seas (wind sea + swell) is the union of the components' four arrays (ω, a,
//! ε, μ), appended in order; it is left to the sea module (`Components`).
use crate::error::{check, Result};
use core::f64::consts::{FRAC_PI_2, PI};
use rand::{Rng, RngExt};

/// Largest spreading exponent s accepted (a spread of 0.8° at s = 1e4).
pub const MAX_S: f64 = 1e4;

/// A directional spreading function around the mean direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spreading {
    /// D ∝ cos²(μ − μ0) for |μ − μ0| ≤ π/2 (ITTC).
    Cos2,
    /// D ∝ cos^{2s}((μ − μ0)/2) on (−π, π] (Longuet-Higgins), s > 0.
    Cos2s(f64),
}

/// D's CDF and density on x ≥ 0 (the half from the mean), with what they need precomputed.
struct Half {
    /// a, b = ½, s + ½ and the complete beta B(a, b) (Cos2s only).
    beta: Option<(f64, f64, f64)>,
    /// Half-width of the support, rad.
    support: f64,
}

/// The continued fraction of B_x(a, b) (Numerical Recipes §6.4, modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - qab * x / qap);
    let mut h = d;
    for m in 1..=100_000 {
        let (m, m2) = (m as f64, 2.0 * m as f64);
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() <= f64::EPSILON {
            break;
        }
    }
    h
}

/// B_x(a, b) = ∫₀^x t^{a−1} (1 − t)^{b−1} dt, with y = 1 − x given exactly.
fn beta_lower(a: f64, b: f64, x: f64, y: f64) -> f64 {
    x.powf(a) * y.powf(b) / a * beta_cf(a, b, x)
}

impl Half {
    fn new(s: &Spreading) -> Self {
        match *s {
            Spreading::Cos2 => Self {
                beta: None,
                support: FRAC_PI_2,
            },
            Spreading::Cos2s(s) => {
                let (a, b) = (0.5, s + 0.5);
                let x0 = (a + 1.0) / (a + b + 2.0);
                let y0 = (b + 1.0) / (a + b + 2.0);
                let total = beta_lower(a, b, x0, y0) + beta_lower(b, a, y0, x0);
                Self {
                    beta: Some((a, b, total)),
                    support: PI,
                }
            }
        }
    }

    /// H(x) = F(x) − ½ for 0 ≤ x ≤ support.
    fn h(&self, x: f64) -> f64 {
        match self.beta {
            None => (x + 0.5 * (2.0 * x).sin()) / PI,
            Some((a, b, total)) => {
                let (sn, cs) = (0.5 * x).sin_cos();
                let (z, w) = (sn * sn, cs * cs);
                if z < (a + 1.0) / (a + b + 2.0) {
                    0.5 * beta_lower(a, b, z, w) / total
                } else {
                    0.5 - 0.5 * beta_lower(b, a, w, z) / total
                }
            }
        }
    }

    /// D(x) for |x| ≤ support.
    fn density(&self, x: f64) -> f64 {
        match self.beta {
            None => 2.0 / PI * x.cos().powi(2),
            Some((_, b, total)) => (0.5 * x).cos().abs().powf(2.0 * (b - 0.5)) / (2.0 * total),
        }
    }

    /// x in [0, support) with H(x) = q, q in [0, ½): safeguarded Newton.
    fn solve(&self, q: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, self.support);
        let mut x = 2.0 * q * self.support;
        for _ in 0..400 {
            let f = self.h(x) - q;
            if f == 0.0 {
                return x;
            }
            if f < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let mut next = x - f / self.density(x);
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi); // Newton left the bracket (or D = 0): bisect
            }
            // quadratic convergence: a step this small leaves an error far below 1e-12
            if (next - x).abs() <= 1e-14 || hi - lo <= 1e-15 {
                return next;
            }
            x = next;
        }
        x
    }
}

impl Spreading {
    /// s finite, > 0 and ≤ [`MAX_S`] (field `s`, bare: the caller scopes it, e.g.
    /// `sea.spreading.s` in a batch).
    pub fn validate(&self) -> Result<()> {
        match *self {
            Spreading::Cos2 => Ok(()),
            Spreading::Cos2s(s) => check("s", s, s > 0.0 && s <= MAX_S, "finite, > 0 and <= 10000"),
        }
    }

    /// Half-width of D's support around μ0: π/2 (cos2) or π (cos2s), rad.
    pub fn support(&self) -> f64 {
        Half::new(self).support
    }

    /// D(x), x = μ − μ0 in rad (0 outside the support), 1/rad: integrates to 1.
    pub fn density(&self, x: f64) -> f64 {
        let half = Half::new(self);
        if x.abs() > half.support {
            return 0.0;
        }
        half.density(x)
    }

    /// F(x) = ∫ D from the support's lower end to x = μ − μ0 (rad): 0 below, 1 above it.
    pub fn cdf(&self, x: f64) -> f64 {
        let half = Half::new(self);
        let h = half.h(x.abs().min(half.support));
        if x < 0.0 {
            0.5 - h
        } else {
            0.5 + h
        }
    }

    /// σ_c = √(2(1 − m1)) of the continuous D (Kuik 1988), rad: √(2(1 − 8/(3π))) for
    /// cos2, √(2/(s + 1)) for cos2s.
    pub fn circular_spread_limit(&self) -> f64 {
        match *self {
            Spreading::Cos2 => (2.0 * (1.0 - 8.0 / (3.0 * PI))).sqrt(),
            Spreading::Cos2s(s) => (2.0 / (s + 1.0)).sqrt(),
        }
    }

    /// The N direction medians x_i = F⁻¹((i − ½)/N), i = 1..N, as offsets from μ0 (rad),
    /// ascending, to 1e−12 rad; x_{N+1−i} = −x_i exactly.
    pub fn medians(&self, n: usize) -> Result<Vec<f64>> {
        self.validate()?;
        check(
            "n_components",
            n as f64,
            (1..=super::MAX_COMPONENTS).contains(&n),
            "between 1 and 100000",
        )?;
        let half = Half::new(self);
        Ok((1..=n)
            .map(|i| {
                // (i − ½)/N − ½ with an exact integer numerator: antisymmetric in i
                let q = (2 * i) as f64 - 1.0 - n as f64;
                let q = q / (2 * n) as f64;
                if q < 0.0 {
                    -half.solve(-q)
                } else {
                    half.solve(q)
                }
            })
            .collect())
    }
}

/// The directions μ_j (rad) of N components around `mu0` (rad): the medians of
/// `spreading` plus μ0, permuted by Fisher–Yates with `rng`, which must be the sea's
/// rng right after it drew the phases:
///
/// ```text
/// for i = N−1 down to 1:  u = rng.random::<f64>();  j = min(⌊u (i + 1)⌋, i);  swap(μ_i, μ_j)
/// ```
///
/// N − 1 uniforms in all (none for N = 1); the permutation depends on the rng alone.
pub fn directions<R: Rng + ?Sized>(
    spreading: &Spreading,
    mu0: f64,
    n: usize,
    rng: &mut R,
) -> Result<Vec<f64>> {
    check("direction", mu0, true, "finite")?;
    let mut mu = spreading.medians(n)?;
    for m in mu.iter_mut() {
        *m += mu0;
    }
    for i in (1..n).rev() {
        let u = rng.random::<f64>();
        let j = ((u * (i + 1) as f64) as usize).min(i);
        mu.swap(i, j);
    }
    Ok(mu)
}

/// Σ a_j² (cos μ_j, sin μ_j) and Σ a_j², refusing unequal lengths.
fn weighted_resultant(amplitudes: &[f64], directions: &[f64]) -> Result<(f64, f64, f64)> {
    if amplitudes.len() != directions.len() {
        check(
            "directions (length)",
            directions.len() as f64,
            false,
            "as long as amplitudes",
        )?;
    }
    let (mut c, mut s, mut w) = (0.0, 0.0, 0.0);
    for (a, mu) in amplitudes.iter().zip(directions) {
        let (sm, cm) = mu.sin_cos();
        c += a * a * cm;
        s += a * a * sm;
        w += a * a;
    }
    Ok((c, s, w))
}

/// Circular spread (Kuik 1988) of components with amplitudes a_j (m) and directions
/// μ_j (rad): σ_c = √(2(1 − m1)), m1 = |Σ a_j² e^{iμ_j}| / Σ a_j² (rad; 0 when all
/// travel one way, NaN without energy). m1 is the same taken about μ0 (|e^{−iμ0}| = 1),
/// so no mean direction is needed.
pub fn circular_spread(amplitudes: &[f64], directions: &[f64]) -> Result<f64> {
    let (c, s, w) = weighted_resultant(amplitudes, directions)?;
    let m1 = c.hypot(s) / w;
    Ok((2.0 * (1.0 - m1).max(0.0)).sqrt())
}

/// Energy-weighted mean direction atan2(Σ a_j² sin μ_j, Σ a_j² cos μ_j), rad in (−π, π].
pub fn mean_direction(amplitudes: &[f64], directions: &[f64]) -> Result<f64> {
    let (c, s, _) = weighted_resultant(amplitudes, directions)?;
    Ok(s.atan2(c))
}
