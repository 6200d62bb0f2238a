//! Slow estimator between the slow sensors and the slow controller (MODEL.md §17), with
//! per-channel gating of faulty samples (§18): a Kalman filter at T_s on
//! x = [φ, ψ, p, r, b_p, b_r] (rad, rad/s, rad/s²).
//!
//! ```text
//! prediction  one RK4 step of T_s of  φ̇ = p,  ψ̇ = r cos φ,
//!             ν̇ = M0⁻¹(B0 δ̂ − C0 ν − D0 ν − G0) + b,  ḃ = −b/τ_b      (§2 nominal, τ_w = 0)
//! covariance  P⁻ ← A_d P⁺ A_dᵀ + Q_d,  A_d = e^{A_c T_s},  A_c = ∂f/∂x at x = 0, δ = 0
//! gate (§18)  channel i left out if y_i is not finite or ν_i² / (P⁻_ii + R_ii) > gate
//! correction  ν = y − H x⁻ (ψ part wrapped to [−π, π)),  H = [I_4 0]
//!             K = P⁻H_𝒦ᵀ(H_𝒦 P⁻ H_𝒦ᵀ + R_𝒦)⁻¹,  x⁺ = x⁻ + K ν_𝒦
//!             P⁺ = (I − K H_𝒦) P⁻ (I − K H_𝒦)ᵀ + K R_𝒦 Kᵀ                 (Joseph form)
//! ```
//!
//! Started at P⁻ = P∞ (the prior DARE solution), so with every channel kept K = L∞.
//!
//! # One slow tick k, with the slow channels' delay d (0 ≤ d ≤ [`MAX_DELAY`])
//! y_k reads the state of tick j = max(k − d, 0). The filter keeps x⁻, P⁻ of tick j and
//! the δ̂ of ticks j … k − 1:
//!
//! 1. [`SlowEstimator::correct_and_predict`]`(&y_k)`: if k ≥ d, corrects the kept
//!    estimate with y_k; returns it predicted forward over the stored δ̂ (k − j RK4
//!    steps) for the slow controller, with the channels the gate rejected;
//! 2. the slow controller runs on that estimate;
//! 3. [`SlowEstimator::advance`]`(&δ̂_k)`: stores δ̂_k (the fast loop's measured z1 at
//!    substep 0 of tick k); if k ≥ d, advances the kept estimate one tick with δ̂_j.
//!
//! The first call of a run (tick 0) starts at x⁻ = [y_0, 0, 0], P⁻ = P∞.
//!
//! Every error leaves the estimator as it was. What to do then is the caller's: the
//! simulator's engine ends the run (as for any controller error); firmware may hold its
//! last command (examples/firmware_loop.rs does, and resets the estimator).
//! A finite but absurd δ̂ is accepted; if it sends the estimate where every later
//! prediction overflows, only [`SlowEstimator::reset`] restarts it.
//!
//! # Construction
//! [`SlowEstimator::from_matrices`] (`no_std`, for firmware) takes A_d, Q_d, R and P∞ as
//! given constants ([`EstimatorMatrices`]; [`SlowEstimator::from_slices`] from row-major
//! slices). With `std`, [`SlowEstimator::new`] computes them ([`EstimatorMatrices::compute`]:
//! analytic A_c, nalgebra's Padé matrix exponential, the DARE by doubling) in `f64`.
#[cfg(feature = "std")]
mod design;
mod filter;
mod params;
#[cfg(test)]
mod tests;
mod typical;

#[cfg(feature = "std")]
pub use design::{continuous_jacobian, dare};
pub use params::{EstimatorMatrices, EstimatorParams, DEFAULT_GATE, MAX_DELAY, MIN_R};

use super::VesselMeasurement;
use crate::error::{finite, Error, Result};
use crate::model::{Vessel, VesselModel};
use crate::real::{c, Real};
use nalgebra::{Matrix6, Matrix6x4, SVector, Vector2};

/// Names of the slow channels [φ, ψ, p, r], as §13 calls them.
const CHANNEL: [&str; 4] = ["roll", "yaw", "roll_rate", "yaw_rate"];

/// What [`SlowEstimator::correct_and_predict`] gives the slow controller at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimatorOutput<T: Real> {
    /// [φ, ψ, p, r] estimated at t_k (the kept estimate predicted over the delay).
    pub estimate: VesselMeasurement<T>,
    /// The wave accelerations [b_p, b_r] estimated at t_k, rad/s².
    pub bias: Vector2<T>,
    /// Channels [φ, ψ, p, r] left out of this tick's correction by the gate of §18
    /// (not finite, or ratio above the gate); all false when there was no correction.
    pub rejected: [bool; 4],
    /// Whether this tick corrected the kept estimate (k ≥ d).
    pub corrected: bool,
}

/// The slow estimator of MODEL.md §17–18 (see the [module](self) docs). `Copy`, fixed
/// size, no heap; every error leaves it exactly as it was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowEstimator<T: Real> {
    par: EstimatorParams<T>,
    model: VesselModel<T>,
    m: EstimatorMatrices<T>,
    /// Kept estimate x⁻ (after step 1 of a tick: x⁺) of tick j = max(k − d, 0).
    x: SVector<T, 6>,
    /// Its covariance.
    p: Matrix6<T>,
    /// δ̂ of ticks j … k − 1, oldest at `head` (a ring of [`MAX_DELAY`]).
    hist: [Vector2<T>; MAX_DELAY],
    head: usize,
    len: usize,
    /// Tick k of the next call (saturating: only k ≥ d and k = 0 are ever asked).
    k: usize,
    /// Step 1 of tick k done, step 3 due.
    corrected_k: bool,
    /// The kept estimate predicted over the oldest stored δ̂, as step 2 computed it: the
    /// very step 3 takes next (same state, same δ̂_j), so it is not computed twice.
    ahead: SVector<T, 6>,
    /// P⁻ is P∞ itself (from the start, and again once it has converged back to it):
    /// while every channel is kept the correction is then the steady-state one, K = L∞
    /// and P⁺ = P⁺∞, and P⁻ stays P∞, its fixed point, so neither is computed again.
    steady: bool,
    /// L∞ and P⁺∞ = (I − L∞H)P∞(I − L∞H)ᵀ + L∞RL∞ᵀ, computed once.
    steady_gain: Matrix6x4<T>,
    p_post_inf: Matrix6<T>,
    /// [`STEADY_TOL`] times P∞'s largest entry.
    steady_tol: T,
    /// P∞ is the fixed point of the given A_d, Q_d, R (checked at construction): only
    /// then may the steady-state correction stand in for the recursion.
    fixed_point: bool,
}

/// A P Aᵀ + Q of a symmetric P: the upper triangle computed and mirrored, so P⁻ is
/// exactly symmetric (rounding would leave it asymmetric by ~1e-16 a tick, which would
/// accumulate into the gate's P⁻_ii over a long run) at 3/4 of the dense product's cost.
fn propagate<T: Real>(a: &Matrix6<T>, p: &Matrix6<T>, q: &Matrix6<T>) -> Matrix6<T> {
    let ap = a * p;
    let mut out = *q;
    for i in 0..6 {
        for j in i..6 {
            let mut v = out[(i, j)];
            for m in 0..6 {
                v += ap[(i, m)] * a[(j, m)];
            }
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// A P⁻ within this relative distance of P∞ (max entry) is P∞: the Riccati recursion
/// converges to it geometrically after a channel returns, and the last 1e-12 of the way
/// changes no estimate one can measure.
const STEADY_TOL: f64 = 1e-12;

impl<T: Real> SlowEstimator<T> {
    /// From given A_d, Q_d, R and P∞ (`no_std`: firmware's constants). `nominal` is the
    /// controller's vessel, used by the prediction; `par.noise`/`quantum` are not read.
    pub fn from_matrices(
        par: &EstimatorParams<T>,
        nominal: Vessel<T>,
        m: &EstimatorMatrices<T>,
    ) -> Result<Self> {
        par.validate()?;
        m.validate()?;
        let (steady_gain, p_post_inf) = filter::joseph(&m.p_inf, &m.r, [true; 4])?;
        // constants that do not solve the DARE (hand-typed, or of other sensors) are
        // used as a start only: the recursion then runs every tick, as MODEL.md §17 has
        // it, and converges to the true fixed point
        let tol = c::<T>(1e-9).max(T::default_epsilon() * c::<T>(1e3));
        let residual = (propagate(&m.a_d, &p_post_inf, &m.q_d) - m.p_inf).amax();
        let fixed_point = residual <= tol * m.p_inf.amax();
        Ok(Self {
            steady: fixed_point,
            fixed_point,
            steady_gain,
            p_post_inf,
            steady_tol: c::<T>(STEADY_TOL) * m.p_inf.amax(),
            par: *par,
            model: VesselModel::new(nominal)?,
            m: *m,
            x: SVector::zeros(),
            p: m.p_inf,
            hist: [Vector2::zeros(); MAX_DELAY],
            head: 0,
            len: 0,
            k: 0,
            corrected_k: false,
            ahead: SVector::zeros(),
        })
    }

    /// [`from_matrices`](Self::from_matrices) with the matrices as row-major slices.
    pub fn from_slices(
        par: &EstimatorParams<T>,
        nominal: Vessel<T>,
        a_d: &[T],
        q_d: &[T],
        r: &[T],
        p_inf: &[T],
    ) -> Result<Self> {
        Self::from_matrices(
            par,
            nominal,
            &EstimatorMatrices::from_slices(a_d, q_d, r, p_inf)?,
        )
    }

    /// Back to the start of a run: the next call is tick 0 (x⁻ := [y_0, 0, 0], P⁻ := P∞).
    pub fn reset(&mut self) {
        self.x = SVector::zeros();
        self.p = self.m.p_inf;
        self.hist = [Vector2::zeros(); MAX_DELAY];
        self.head = 0;
        self.len = 0;
        self.k = 0;
        self.corrected_k = false;
        self.ahead = SVector::zeros();
        self.steady = self.fixed_point;
    }

    /// The parameters.
    pub fn params(&self) -> &EstimatorParams<T> {
        &self.par
    }

    /// The matrices A_d, Q_d, R, P∞.
    pub fn matrices(&self) -> &EstimatorMatrices<T> {
        &self.m
    }

    /// The kept estimate (of tick max(k − d, 0)) and its covariance.
    pub fn kept(&self) -> (SVector<T, 6>, Matrix6<T>) {
        (self.x, self.p)
    }

    /// L∞ = P∞Hᵀ(HP∞Hᵀ + R)⁻¹, the steady-state gain.
    pub fn steady_gain(&self) -> Result<Matrix6x4<T>> {
        filter::gain(&self.m.p_inf, &self.m.r, [true; 4])
    }

    /// The gain K the kept covariance gives with the channels `kept` (all: K = L∞ at
    /// the start and, to rounding, on every tick while no channel is left out).
    pub fn gain(&self, kept: [bool; 4]) -> Result<Matrix6x4<T>> {
        filter::gain(&self.p, &self.m.r, kept)
    }

    /// Steps 1–2 of tick k (MODEL.md §17): corrects the kept estimate with `y` (if
    /// k ≥ d; each channel gated, §18) and returns it predicted to t_k. Call
    /// [`advance`](Self::advance) before the next tick. Errors (state untouched): called
    /// twice without `advance` (`Invalid`, field `estimator call order`); at tick 0 a
    /// non-finite y (it starts the estimate); a state or covariance that overflowed or
    /// an innovation covariance not positive definite.
    pub fn correct_and_predict(&mut self, y: &VesselMeasurement<T>) -> Result<EstimatorOutput<T>> {
        if self.corrected_k {
            return Err(Error::invalid(
                "estimator call order (correct_and_predict twice at tick)",
                self.k as f64,
                "followed by advance(delta_hat) before the next tick",
            ));
        }
        let y = [y.roll, y.yaw, y.roll_rate, y.yaw_rate];
        let (mut x, mut p) = (self.x, self.p);
        if self.k == 0 {
            for (i, &v) in y.iter().enumerate() {
                finite(CHANNEL[i], v)?;
            }
            x = SVector::from([y[0], y[1], y[2], y[3], T::zero(), T::zero()]);
            p = self.m.p_inf;
        }
        let mut rejected = [false; 4];
        let corrected = self.k >= self.par.delay;
        let mut steady = self.steady;
        if corrected {
            let (nu, kept) = filter::innovations(&x, &p, &self.m.r, &y, self.par.gate);
            let k;
            (k, p, steady) = if steady && kept == [true; 4] {
                (self.steady_gain, self.p_post_inf, true)
            } else {
                let (k, p_post) = filter::joseph(&p, &self.m.r, kept)?;
                (k, p_post, false)
            };
            x += k * nu;
            filter::finite_state("estimator state (overflowed)", x.as_slice())?;
            filter::finite_state("estimator covariance (overflowed)", p.as_slice())?;
            rejected = kept.map(|k| !k);
        }
        let mut xk = x;
        let mut ahead = self.ahead;
        for i in 0..self.len {
            xk = self.predict(&xk, &self.hist[(self.head + i) % MAX_DELAY])?;
            if i == 0 {
                ahead = xk;
            }
        }
        (self.x, self.p, self.corrected_k, self.ahead, self.steady) = (x, p, true, ahead, steady);
        Ok(EstimatorOutput {
            estimate: VesselMeasurement {
                roll: xk[0],
                yaw: xk[1],
                roll_rate: xk[2],
                yaw_rate: xk[3],
            },
            bias: Vector2::new(xk[4], xk[5]),
            rejected,
            corrected,
        })
    }

    /// Step 3 of tick k (MODEL.md §17), after the slow controller ran: stores δ̂_k =
    /// [δ_R, δ_A] (rad; the fast loop's z1 at substep 0 of tick k) and, if k ≥ d,
    /// advances the kept estimate one tick with δ̂_j (P⁻ ← A_d P⁺ A_dᵀ + Q_d). Errors
    /// (state untouched): not preceded by `correct_and_predict`, a non-finite δ̂, an
    /// overflowed state or covariance.
    pub fn advance(&mut self, delta_hat: &Vector2<T>) -> Result<()> {
        if !self.corrected_k {
            return Err(Error::invalid(
                "estimator call order (advance before correct_and_predict at tick)",
                self.k as f64,
                "preceded by correct_and_predict(y) at the same tick",
            ));
        }
        finite("delta_hat[0] (rudder)", delta_hat[0])?;
        finite("delta_hat[1] (aileron)", delta_hat[1])?;
        let (mut x, mut p, mut head, mut len) = (self.x, self.p, self.head, self.len);
        let mut steady = self.steady;
        if self.k >= self.par.delay {
            // over δ̂_j: δ̂_k itself when there is no delay, else the oldest stored, over
            // which step 2 has just predicted the kept estimate (`ahead`)
            x = if len == 0 {
                self.predict(&x, delta_hat)?
            } else {
                (head, len) = ((head + 1) % MAX_DELAY, len - 1);
                self.ahead
            };
            if self.steady {
                p = self.m.p_inf; // P⁺∞ propagates to P∞
            } else {
                p = propagate(&self.m.a_d, &p, &self.m.q_d);
                filter::finite_state("estimator covariance (overflowed)", p.as_slice())?;
                if self.fixed_point && (p - self.m.p_inf).amax() <= self.steady_tol {
                    p = self.m.p_inf;
                    steady = true;
                }
            }
        }
        // nothing fails past here: the history is written in place (no copy of its ring)
        if self.par.delay > 0 {
            self.hist[(head + len) % MAX_DELAY] = *delta_hat;
            len += 1;
        }
        (self.x, self.p, self.head, self.len) = (x, p, head, len);
        self.steady = steady;
        self.k = self.k.saturating_add(1);
        self.corrected_k = false;
        Ok(())
    }

    /// One classical RK4 step of T_s of the nominal vessel plus b, δ̂ held (MODEL.md §17).
    fn predict(&self, x: &SVector<T, 6>, delta: &Vector2<T>) -> Result<SVector<T, 6>> {
        let ts = self.par.ts;
        let half = c::<T>(0.5);
        let f = |x: &SVector<T, 6>| self.derivative(x, delta);
        let k1 = f(x);
        let k2 = f(&(x + k1 * (ts * half)));
        let k3 = f(&(x + k2 * (ts * half)));
        let k4 = f(&(x + k3 * ts));
        let next = x + (k1 + (k2 + k3) * c::<T>(2.0) + k4) * (ts / c::<T>(6.0));
        filter::finite_state("estimator state (overflowed)", next.as_slice())?;
        Ok(next)
    }

    fn derivative(&self, x: &SVector<T, 6>, delta: &Vector2<T>) -> SVector<T, 6> {
        let nu = Vector2::new(x[2], x[3]);
        let nd = self.model.nu_dot(x[0], &nu, delta, &Vector2::zeros());
        let inv_tau = T::one() / self.par.tau_b;
        SVector::from([
            x[2],
            x[3] * x[0].cos(),
            nd[0] + x[4],
            nd[1] + x[5],
            -x[4] * inv_tau,
            -x[5] * inv_tau,
        ])
    }
}
