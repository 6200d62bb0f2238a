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
//! With `std` on x86-64, a CPU with AVX runs the tick's AVX build, chosen at construction:
//! the same operations in the same order on wider registers, so the same bits.
mod covariance;
#[cfg(feature = "std")]
mod design;
mod filter;
mod params;
mod predict;
#[cfg(test)]
mod tests;
mod tick;
mod typical;

#[cfg(feature = "std")]
pub use design::{continuous_jacobian, dare};
pub use params::{EstimatorMatrices, EstimatorParams, DEFAULT_GATE, MAX_DELAY, MIN_R};

use super::VesselMeasurement;
use crate::error::Result;
use crate::model::{Vessel, VesselModel};
use crate::real::{c, Real};
use covariance::{max_abs_diff, propagate, Cols, Slots, Zeros};
use nalgebra::{ArrayStorage, Matrix6, Matrix6x4, SVector, Vector2};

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
    p: Slots<T>,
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
    /// The CPU has AVX: the tick runs its AVX build ([`tick`]).
    avx: bool,
}

/// A P⁻ within this relative distance of P∞ (max entry) is P∞: the Riccati recursion
/// converges to it geometrically after a channel returns, and the last 1e-12 of the way
/// changes no estimate one can measure.
const STEADY_TOL: f64 = 1e-12;

fn cols<T: Real>(m: &Matrix6<T>) -> &Cols<T, 6> {
    &m.data.0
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
        let mut p_post_inf = [[T::zero(); 6]; 6];
        filter::joseph(p_inf, &steady_gain, &m.r, zeros.r, &mut p_post_inf);
        // constants that do not solve the DARE (hand-typed, or of other sensors) are
        // used as a start only: the recursion then runs every tick, as MODEL.md §17 has
        // it, and converges to the true fixed point
        let tol = c::<T>(1e-9).max(T::default_epsilon() * c::<T>(1e3));
        let mut p_next = [[T::zero(); 6]; 6];
        propagate(
            cols(&m.a_d),
            &p_post_inf,
            cols(&m.q_d),
            zeros.a,
            &mut p_next,
        );
        let fixed_point = max_abs_diff(&p_next, p_inf) <= tol * m.p_inf.amax();
        Ok(Self {
            steady: fixed_point,
            fixed_point,
            zeros,
            avx: crate::real::has_avx(),
            steady_gain,
            p_post_inf: Matrix6::from_data(ArrayStorage(p_post_inf)),
            steady_tol: c::<T>(STEADY_TOL) * m.p_inf.amax(),
            par: *par,
            inv_tau_b: T::one() / par.tau_b,
            model: VesselModel::new(nominal)?,
            m: *m,
            x: [T::zero(); 6],
            p: Slots::new(cols(&m.p_inf)),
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
        self.p.set(cols(&self.m.p_inf));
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
        let p = if post_inf {
            self.p_post_inf
        } else {
            self.p.matrix()
        };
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
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        if self.avx {
            // SAFETY: `avx` is true only if the running CPU reports AVX (`real::has_avx`).
            #[allow(unsafe_code)]
            return unsafe { self.correct_and_predict_avx(y) };
        }
        self.correct_and_predict_in(y)
    }

    /// Step 3 of tick k (MODEL.md §17), after the slow controller ran: stores δ̂_k =
    /// [δ_R, δ_A] (rad; the fast loop's z1 at substep 0 of tick k) and, if k ≥ d,
    /// advances the kept estimate one tick with δ̂_j (P⁻ ← A_d P⁺ A_dᵀ + Q_d). Errors
    /// (state untouched): not preceded by `correct_and_predict`, a non-finite δ̂, an
    /// overflowed state or covariance.
    pub fn advance(&mut self, delta_hat: &Vector2<T>) -> Result<()> {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        if self.avx {
            // SAFETY: `avx` is true only if the running CPU reports AVX (`real::has_avx`).
            #[allow(unsafe_code)]
            return unsafe { self.advance_avx(delta_hat) };
        }
        self.advance_in(delta_hat)
    }
}
