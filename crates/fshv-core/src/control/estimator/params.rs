//! The estimator's parameters and the constant matrices of its covariance recursion
//! (MODEL.md §17), with their checks.
use super::filter;
use crate::error::{check, Error, Result};
use crate::real::{c, to_f64, Real};
use nalgebra::{Matrix4, Matrix6};

/// Longest slow-channel delay the estimator accepts, ticks (MODEL.md §17): the size of
/// its δ̂ history.
pub const MAX_DELAY: usize = 16;

/// Floor of each R_ii (MODEL.md §17), so that R is positive definite with a noiseless,
/// unquantised channel.
pub const MIN_R: f64 = 1e-12;

/// \[assumed\] χ²₁ at 99.9 %, the default gate of MODEL.md §18.
pub const DEFAULT_GATE: f64 = 10.83;

/// The estimator's parameters. `noise` and `quantum` only enter through R, i.e. through
/// [`EstimatorMatrices::compute`]: [`SlowEstimator::from_matrices`](super::SlowEstimator::from_matrices) reads R from its
/// matrices instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorParams<T = f64> {
    /// Sample time T_s > 0, s.
    pub ts: T,
    /// Time constant τ_b > 0 of the Gauss–Markov wave accelerations b, s.
    pub tau_b: T,
    /// Stationary σ_b > 0 of b = [b_p, b_r], rad/s².
    pub sigma_b: [T; 2],
    /// Noise σ ≥ 0 of the slow channels [φ, ψ, p, r] (MODEL.md §13), rad, rad/s.
    pub noise: [T; 4],
    /// Quantisation step q ≥ 0 of the slow channels (0: none), rad, rad/s.
    pub quantum: [T; 4],
    /// The slow channels' delay d, ticks, 0 ≤ d ≤ [`MAX_DELAY`].
    pub delay: usize,
    /// Gate on ν_i² / (P⁻_ii + R_ii), > 0; `+∞` turns gating off (MODEL.md §18).
    pub gate: T,
}

const DEG: f64 = core::f64::consts::PI / 180.0;

impl EstimatorParams<f64> {
    /// MODEL.md §17's \[assumed\] τ_b = 1 s, σ_b = (0.085, 0.011) rad/s², the gate of
    /// §18, with §13's "typical" slow sensors (σ_φ = σ_ψ = 0.05°, σ_p = σ_r = 0.1°/s,
    /// 1 tick delay) at T_s = 0.01 s.
    pub const TYPICAL: EstimatorParams<f64> = EstimatorParams {
        ts: 0.01,
        tau_b: 1.0,
        sigma_b: [0.085, 0.011],
        noise: [0.05 * DEG, 0.05 * DEG, 0.1 * DEG, 0.1 * DEG],
        quantum: [0.0; 4],
        delay: 1,
        gate: DEFAULT_GATE,
    };
}

impl<T: Real> EstimatorParams<T> {
    /// Checks every field's domain; the error names the field and the value. The
    /// constructors run the same checks.
    pub fn validate(&self) -> Result<()> {
        let z = T::zero();
        let pos = "finite and > 0";
        check("estimator.ts", to_f64(self.ts), self.ts > z, pos)?;
        check("estimator.tau_b", to_f64(self.tau_b), self.tau_b > z, pos)?;
        for (name, s) in ["estimator.sigma_b[0] (roll)", "estimator.sigma_b[1] (yaw)"]
            .into_iter()
            .zip(self.sigma_b)
        {
            check(name, to_f64(s), s > z, pos)?;
        }
        const NOISE: [&str; 4] = [
            "estimator.noise[0] (roll)",
            "estimator.noise[1] (yaw)",
            "estimator.noise[2] (roll_rate)",
            "estimator.noise[3] (yaw_rate)",
        ];
        const QUANTUM: [&str; 4] = [
            "estimator.quantum[0] (roll)",
            "estimator.quantum[1] (yaw)",
            "estimator.quantum[2] (roll_rate)",
            "estimator.quantum[3] (yaw_rate)",
        ];
        for (names, values) in [(NOISE, self.noise), (QUANTUM, self.quantum)] {
            for (name, v) in names.into_iter().zip(values) {
                check(name, to_f64(v), v >= z, "finite and >= 0")?;
            }
        }
        check(
            "estimator.delay",
            self.delay as f64,
            self.delay <= MAX_DELAY,
            "an integer in 0..=16 (ticks)",
        )?;
        check_gate(self.gate)
    }

    /// R's diagonal, MODEL.md §17: σ² but at least q²/12 (the quantisation's own
    /// variance) and at least [`MIN_R`].
    pub fn r_diag(&self) -> [T; 4] {
        let twelfth = c::<T>(1.0 / 12.0);
        core::array::from_fn(|i| {
            let (s, q) = (self.noise[i], self.quantum[i]);
            (s * s).max(q * q * twelfth).max(c(MIN_R))
        })
    }

    /// The same parameters in another scalar type.
    pub fn cast<U: Real>(&self) -> EstimatorParams<U> {
        let s = |x: T| c::<U>(to_f64(x));
        EstimatorParams {
            ts: s(self.ts),
            tau_b: s(self.tau_b),
            sigma_b: self.sigma_b.map(s),
            noise: self.noise.map(s),
            quantum: self.quantum.map(s),
            delay: self.delay,
            gate: s(self.gate),
        }
    }
}

/// The gate is compared, never added: +∞ is a valid "off", NaN and ≤ 0 are not.
fn check_gate<T: Real>(gate: T) -> Result<()> {
    if gate > T::zero() {
        Ok(())
    } else {
        Err(Error::invalid(
            "estimator.gate",
            to_f64(gate),
            "> 0 (inf turns gating off)",
        ))
    }
}

/// The constant matrices of the covariance recursion (MODEL.md §17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorMatrices<T: Real = f64> {
    /// A_d = e^{A_c T_s}.
    pub a_d: Matrix6<T>,
    /// Q_d, symmetric positive semidefinite.
    pub q_d: Matrix6<T>,
    /// R, symmetric positive definite.
    pub r: Matrix4<T>,
    /// P∞, the prior covariance solving the DARE, symmetric positive definite.
    pub p_inf: Matrix6<T>,
}

impl<T: Real> EstimatorMatrices<T> {
    /// From row-major slices (36, 36, 16 and 36 entries), refusing a wrong length.
    pub fn from_slices(a_d: &[T], q_d: &[T], r: &[T], p_inf: &[T]) -> Result<Self> {
        fn shape(field: &'static str, s: &[impl Real], n: usize) -> Result<()> {
            check(
                field,
                s.len() as f64,
                s.len() == n,
                "row-major, 6x6 = 36 or 4x4 = 16 entries",
            )
        }
        shape("estimator.a_d (entries)", a_d, 36)?;
        shape("estimator.q_d (entries)", q_d, 36)?;
        shape("estimator.r (entries)", r, 16)?;
        shape("estimator.p_inf (entries)", p_inf, 36)?;
        Ok(Self {
            a_d: Matrix6::from_row_iterator(a_d.iter().copied()),
            q_d: Matrix6::from_row_iterator(q_d.iter().copied()),
            r: Matrix4::from_row_iterator(r.iter().copied()),
            p_inf: Matrix6::from_row_iterator(p_inf.iter().copied()),
        })
    }

    /// Checks that every entry is finite, Q_d and P∞ symmetric and R symmetric positive
    /// definite (a failed Cholesky pivot is the value reported).
    pub fn validate(&self) -> Result<()> {
        check_finite("estimator.a_d", self.a_d.as_slice())?;
        check_finite("estimator.q_d", self.q_d.as_slice())?;
        check_finite("estimator.r", self.r.as_slice())?;
        check_finite("estimator.p_inf", self.p_inf.as_slice())?;
        check_symmetric("estimator.q_d (asymmetry)", &self.q_d)?;
        check_symmetric("estimator.p_inf (asymmetry)", &self.p_inf)?;
        check_symmetric("estimator.r (asymmetry)", &self.r)?;
        if let Err(pivot) = filter::spd_inverse4(&self.r.data.0) {
            return Err(Error::invalid(
                "estimator.r (Cholesky pivot)",
                to_f64(pivot),
                "positive definite",
            ));
        }
        Ok(())
    }

    /// The same matrices in another scalar type.
    pub fn cast<U: Real>(&self) -> EstimatorMatrices<U> {
        let s = |x: T| c::<U>(to_f64(x));
        EstimatorMatrices {
            a_d: self.a_d.map(s),
            q_d: self.q_d.map(s),
            r: self.r.map(s),
            p_inf: self.p_inf.map(s),
        }
    }
}

fn check_finite<T: Real>(field: &'static str, v: &[T]) -> Result<()> {
    for &x in v {
        check(field, to_f64(x), true, "finite in every entry")?;
    }
    Ok(())
}

/// Symmetric to rounding: |a_ij − a_ji| ≤ 1e-6 · max|a| (f32 casts stay well inside).
fn check_symmetric<const N: usize>(
    field: &'static str,
    a: &nalgebra::SMatrix<impl Real, N, N>,
) -> Result<()> {
    let asym = (a - a.transpose()).amax();
    let tol = a.amax() * c(1e-6);
    check(
        field,
        to_f64(asym),
        asym <= tol,
        "symmetric (to 1e-6 of the largest entry)",
    )
}
