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
mod covariance;
#[cfg(feature = "std")]
mod design;
mod filter;
mod params;
mod predict;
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
use covariance::{all_finite, max_abs_diff, propagate, Cols, Zeros};
use nalgebra::{ArrayStorage, Matrix6, Matrix6x4, SVector, Vector2};
use predict::first_non_finite;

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
    /// 1 / τ_b.
    inv_tau_b: T,
    /// Kept estimate x⁻ (after step 1 of a tick: x⁺) of tick j = max(k − d, 0).
    x: [T; 6],
    /// Its covariance; while `steady`, P∞ (P⁺ is then P⁺∞, see [`Self::kept`]).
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
    ahead: [T; 6],
    /// P⁻ is P∞ itself (from the start, and again once it has converged back to it):
    /// while every channel is kept the correction is then the steady-state one, K = L∞
    /// and P⁺ = P⁺∞, and P⁻ stays P∞, its fixed point, so neither is computed again
    /// (nor stored: `p` stays P∞).
    steady: bool,
    /// L∞ and P⁺∞ = (I − L∞H)P∞(I − L∞H)ᵀ + L∞RL∞ᵀ, computed once.
    steady_gain: Cols<T, 4>,
    p_post_inf: Matrix6<T>,
    /// [`STEADY_TOL`] times P∞'s largest entry.
    steady_tol: T,
    /// P∞ is the fixed point of the given A_d, Q_d, R (checked at construction): only
    /// then may the steady-state correction stand in for the recursion.
    fixed_point: bool,
    /// The exact zeros of A_d and R the kernels skip ([`covariance`]).
    zeros: Zeros,
}

/// A P⁻ within this relative distance of P∞ (max entry) is P∞: the Riccati recursion
/// converges to it geometrically after a channel returns, and the last 1e-12 of the way
/// changes no estimate one can measure.
const STEADY_TOL: f64 = 1e-12;

fn cols<T: Real>(m: &Matrix6<T>) -> &Cols<T, 6> {
    &m.data.0
}

#[inline(always)]
fn check_state<T: Real>(x: &[T; 6]) -> Result<()> {
    if all_finite(&[*x]) {
        Ok(())
    } else {
        Err(first_non_finite("estimator state (overflowed)", x))
    }
}

#[inline(always)]
fn check_covariance<T: Real>(p: &Cols<T, 6>) -> Result<()> {
    if all_finite(p) {
        Ok(())
    } else {
        Err(first_non_finite(
            "estimator covariance (overflowed)",
            p.as_flattened(),
        ))
    }
}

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
        let p_inf = cols(&m.p_inf);
        let zeros = Zeros::of(cols(&m.a_d), &m.r);
        let steady_gain = filter::gain(p_inf, &m.r, [true; 4])?;
        let p_post_inf = filter::joseph(p_inf, &steady_gain, &m.r, zeros.r);
        // constants that do not solve the DARE (hand-typed, or of other sensors) are
        // used as a start only: the recursion then runs every tick, as MODEL.md §17 has
        // it, and converges to the true fixed point
        let tol = c::<T>(1e-9).max(T::default_epsilon() * c::<T>(1e3));
        let p_next = propagate(cols(&m.a_d), &p_post_inf, cols(&m.q_d), zeros.a);
        let fixed_point = max_abs_diff(&p_next, p_inf) <= tol * m.p_inf.amax();
        Ok(Self {
            steady: fixed_point,
            fixed_point,
            zeros,
            steady_gain,
            p_post_inf: Matrix6::from_data(ArrayStorage(p_post_inf)),
            steady_tol: c::<T>(STEADY_TOL) * m.p_inf.amax(),
            par: *par,
            inv_tau_b: T::one() / par.tau_b,
            model: VesselModel::new(nominal)?,
            m: *m,
            x: [T::zero(); 6],
            p: m.p_inf,
            hist: [Vector2::zeros(); MAX_DELAY],
            head: 0,
            len: 0,
            k: 0,
            corrected_k: false,
            ahead: [T::zero(); 6],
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
        self.x = [T::zero(); 6];
        self.p = self.m.p_inf;
        self.hist = [Vector2::zeros(); MAX_DELAY];
        self.head = 0;
        self.len = 0;
        self.k = 0;
        self.corrected_k = false;
        self.ahead = [T::zero(); 6];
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
        let post_inf = self.steady && self.corrected_k && self.k >= self.par.delay;
        let p = if post_inf { self.p_post_inf } else { self.p };
        (self.x.into(), p)
    }

    /// L∞ = P∞Hᵀ(HP∞Hᵀ + R)⁻¹, the steady-state gain.
    pub fn steady_gain(&self) -> Result<Matrix6x4<T>> {
        Ok(Matrix6x4::from_data(ArrayStorage(filter::gain(
            cols(&self.m.p_inf),
            &self.m.r,
            [true; 4],
        )?)))
    }

    /// The gain K the kept covariance gives with the channels `kept` (all: K = L∞ at
    /// the start and, to rounding, on every tick while no channel is left out).
    pub fn gain(&self, kept: [bool; 4]) -> Result<Matrix6x4<T>> {
        let k = filter::gain(cols(&self.kept().1), &self.m.r, kept)?;
        Ok(Matrix6x4::from_data(ArrayStorage(k)))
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
        let mut x = self.x;
        if self.k == 0 {
            // P⁻ is P∞ already (construction or reset)
            for (i, &v) in y.iter().enumerate() {
                finite(CHANNEL[i], v)?;
            }
            x = [y[0], y[1], y[2], y[3], T::zero(), T::zero()];
        }
        let corrected = self.k >= self.par.delay;
        if !corrected {
            return self.predict_and_keep(x, [false; 4], false);
        }
        let p = cols(&self.p);
        let (nu, kept) = filter::innovations(&x, p, &self.m.r, &y, self.par.gate);
        let rejected = kept.map(|k| !k);
        if self.steady && kept == [true; 4] {
            x = filter::add_gain(&x, &self.steady_gain, &nu);
            check_state(&x)?;
            return self.predict_and_keep(x, rejected, true);
        }
        // the recursion: P⁺ is committed once nothing else can fail
        let k = filter::gain(p, &self.m.r, kept)?;
        x = filter::add_gain(&x, &k, &nu);
        check_state(&x)?;
        let post = filter::joseph(p, &k, &self.m.r, self.zeros.r);
        check_covariance(&post)?;
        let out = self.predict_and_keep(x, rejected, true)?;
        (self.p.data.0, self.steady) = (post, false);
        Ok(out)
    }

    /// The end of step 2: the corrected kept estimate `x` predicted over the stored δ̂
    /// for the controller; on success `x` is kept and step 3 is due.
    fn predict_and_keep(
        &mut self,
        x: [T; 6],
        rejected: [bool; 4],
        corrected: bool,
    ) -> Result<EstimatorOutput<T>> {
        let (mut xk, mut ahead) = (x, self.ahead);
        for i in 0..self.len {
            xk = self.predict(&xk, &self.hist[(self.head + i) % MAX_DELAY])?;
            if i == 0 {
                ahead = xk;
            }
        }
        (self.x, self.corrected_k, self.ahead) = (x, true, ahead);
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
        let (mut x, mut head, mut len) = (self.x, self.head, self.len);
        let advanced = self.k >= self.par.delay;
        if advanced {
            // over δ̂_j: δ̂_k itself when there is no delay, else the oldest stored, over
            // which step 2 has just predicted the kept estimate (`ahead`)
            x = if len == 0 {
                self.predict(&x, delta_hat)?
            } else {
                (head, len) = ((head + 1) % MAX_DELAY, len - 1);
                self.ahead
            };
        }
        // P⁻ ← A_d P⁺ A_dᵀ + Q_d (steady: P⁺∞ propagates to P∞, `p` stays), the last
        // thing that can fail
        if advanced && !self.steady {
            let m = &self.m;
            let prior = propagate(cols(&m.a_d), cols(&self.p), cols(&m.q_d), self.zeros.a);
            check_covariance(&prior)?;
            if self.fixed_point && max_abs_diff(&prior, cols(&m.p_inf)) <= self.steady_tol {
                (self.p, self.steady) = (m.p_inf, true);
            } else {
                self.p.data.0 = prior;
            }
        }
        // nothing fails past here: the history is written in place (no copy of its ring)
        if self.par.delay > 0 {
            self.hist[(head + len) % MAX_DELAY] = *delta_hat;
            len += 1;
        }
        (self.x, self.head, self.len) = (x, head, len);
        self.k = self.k.saturating_add(1);
        self.corrected_k = false;
        Ok(())
    }
}
