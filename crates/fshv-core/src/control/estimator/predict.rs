//! The prediction of MODEL.md §17: one classical RK4 step of T_s of the controller's
//! nominal vessel (§2, τ_w = 0) plus the wave accelerations b, δ̂ held over the step:
//!
//! ```text
//! φ̇ = p,  ψ̇ = r cos φ,  ν̇ = M0⁻¹(B0 δ̂ − C0 ν − D0 ν − G0) + b,  ḃ = −b/τ_b
//! ```
use super::SlowEstimator;
use crate::error::{Error, Result};
use crate::real::{c, Real};
use nalgebra::Vector2;

impl<T: Real> SlowEstimator<T> {
    /// One classical RK4 step of T_s from `x` with δ̂ = `delta` held; `Err` (`NonFinite`)
    /// when the next state overflowed.
    #[inline(always)]
    pub(super) fn predict(&self, x: &[T; 6], delta: &Vector2<T>) -> Result<[T; 6]> {
        let ts = self.par.ts;
        let half = ts * c::<T>(0.5);
        let at = |k: &[T; 6], h: T| -> [T; 6] { core::array::from_fn(|i| x[i] + k[i] * h) };
        let k1 = self.derivative(x, delta);
        let k2 = self.derivative(&at(&k1, half), delta);
        let k3 = self.derivative(&at(&k2, half), delta);
        let k4 = self.derivative(&at(&k3, ts), delta);
        let sixth = ts / c::<T>(6.0);
        let next: [T; 6] = core::array::from_fn(|i| {
            x[i] + (k1[i] + (k2[i] + k3[i]) * c::<T>(2.0) + k4[i]) * sixth
        });
        super::check_state(&next)?;
        Ok(next)
    }

    /// ẋ of the estimator's model at `x` with δ̂ = `delta`.
    #[inline(always)]
    pub(super) fn derivative(&self, x: &[T; 6], delta: &Vector2<T>) -> [T; 6] {
        let nu = Vector2::new(x[2], x[3]);
        let nd = self.model.nu_dot(x[0], &nu, delta, &Vector2::zeros());
        [
            x[2],
            x[3] * x[0].cos(),
            nd[0] + x[4],
            nd[1] + x[5],
            -x[4] * self.inv_tau_b,
            -x[5] * self.inv_tau_b,
        ]
    }
}

/// The `NonFinite` error of the first entry of `v` that is not finite (`v` has one).
#[cold]
pub(super) fn first_non_finite<T: Real>(field: &'static str, v: &[T]) -> Error {
    let bad = v
        .iter()
        .copied()
        .find(|x| !x.is_finite())
        .unwrap_or(T::zero());
    Error::NonFinite {
        field,
        value: crate::real::to_f64(bad),
    }
}
