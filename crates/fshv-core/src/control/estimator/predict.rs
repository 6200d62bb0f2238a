//! The prediction of MODEL.md §17: one classical RK4 step of T_s of the controller's
//! nominal vessel (§2, τ_w = 0) plus the wave accelerations b, δ̂ held over the step:
//!
//! ```text
//! φ̇ = p,  ψ̇ = r cos φ,  ν̇ = M0⁻¹(B0 δ̂ − C0 ν − D0 ν − G0) + b,  ḃ = −b/τ_b
//! ```
use super::covariance::check_state;
use super::SlowEstimator;
use crate::error::Result;
use crate::real::{c, Real};
use nalgebra::Vector2;

impl<T: Real> SlowEstimator<T> {
    /// One classical RK4 step of T_s from `x` with δ̂ = `delta` held; `Err` (`NonFinite`)
    /// when the next state overflowed. sin φ and cos φ by [`kernel_sin_cos`] for
    /// |φ| ≤ π/4, by `T`'s own beyond (or for NaN).
    #[inline(always)]
    pub(super) fn predict(&self, x: &[T; 6], delta: &Vector2<T>) -> Result<[T; 6]> {
        let next = self.rk4(x, delta, |phi| {
            if phi.abs() <= T::frac_pi_4() {
                kernel_sin_cos(phi)
            } else {
                phi.sin_cos()
            }
        });
        check_state(&next)?;
        Ok(next)
    }

    /// The RK4 step with `trig(φ) = (sin φ, cos φ)`.
    #[inline(always)]
    pub(super) fn rk4(&self, x: &[T; 6], delta: &Vector2<T>, trig: impl Fn(T) -> (T, T)) -> [T; 6] {
        let ts = self.par.ts;
        let half = ts * c::<T>(0.5);
        let at = |k: &[T; 6], h: T| -> [T; 6] { core::array::from_fn(|i| x[i] + k[i] * h) };
        let f = |x: &[T; 6]| self.derivative_sc(x, delta, trig(x[0]));
        let k1 = f(x);
        let k2 = f(&at(&k1, half));
        let k3 = f(&at(&k2, half));
        let k4 = f(&at(&k3, ts));
        let sixth = ts / c::<T>(6.0);
        core::array::from_fn(|i| x[i] + (k1[i] + (k2[i] + k3[i]) * c::<T>(2.0) + k4[i]) * sixth)
    }

    /// ẋ of the estimator's model at `x` with δ̂ = `delta` (the Jacobian test's).
    #[cfg(all(test, feature = "std"))]
    pub(super) fn derivative(&self, x: &[T; 6], delta: &Vector2<T>) -> [T; 6] {
        self.derivative_sc(x, delta, x[0].sin_cos())
    }

    /// ẋ at `x` with (sin φ, cos φ) = `sc` at hand.
    #[inline(always)]
    fn derivative_sc(&self, x: &[T; 6], delta: &Vector2<T>, (sin, cos): (T, T)) -> [T; 6] {
        let nu = Vector2::new(x[2], x[3]);
        let nd = self
            .model
            .nu_dot_sin(x[0], sin, &nu, delta, &Vector2::zeros());
        [
            x[2],
            x[3] * cos,
            nd[0] + x[4],
            nd[1] + x[5],
            -x[4] * self.inv_tau_b,
            -x[5] * self.inv_tau_b,
        ]
    }
}

/// fdlibm's kernel coefficients (k_sin.c, k_cos.c; musl's __sin, __cos), by their bits:
/// sin x ≈ x + S1 x³ + … + S6 x¹³ and cos x ≈ 1 − x²/2 + C1 x⁴ + … + C6 x¹⁴ on
/// [−π/4, π/4].
const S: [u64; 6] = [
    0xBFC5_5555_5555_5549,
    0x3F81_1111_1110_F8A6,
    0xBF2A_01A0_19C1_61D5,
    0x3EC7_1DE3_57B1_FE7D,
    0xBE5A_E5E6_8A2B_9CEB,
    0x3DE5_D93A_5ACF_D57C,
];
const C: [u64; 6] = [
    0x3FA5_5555_5555_554C,
    0xBF56_C16C_16C1_5177,
    0x3EFA_01A0_19CB_1590,
    0xBE92_7E4F_809C_52AD,
    0x3E21_EE9E_BDB4_B1C4,
    0xBDA8_FAE9_BE88_38D4,
];

/// (sin φ, cos φ) for |φ| ≤ π/4 (every roll angle a run sees): musl's branch-free
/// kernels __sin and __cos (in `f32` their first terms), within an ulp of `T`'s own
/// (tested); not meant beyond.
#[inline(always)]
pub(super) fn kernel_sin_cos<T: Real>(x: T) -> (T, T) {
    let k = |a: &[u64; 6], i: usize| c::<T>(f64::from_bits(a[i]));
    let (z, one) = (x * x, T::one());
    let w = z * z;
    // single precision needs the first four and three terms only (the rest is < 2e-9)
    let single = T::default_epsilon() > c::<T>(1e-10);
    let (sin, r) = if single {
        let r = k(&S, 1) + z * (k(&S, 2) + z * k(&S, 3));
        let sin = x + z * x * (k(&S, 0) + z * r);
        (sin, z * (k(&C, 0) + z * (k(&C, 1) + z * k(&C, 2))))
    } else {
        let r = k(&S, 1) + z * (k(&S, 2) + z * k(&S, 3)) + z * w * (k(&S, 4) + z * k(&S, 5));
        let sin = x + z * x * (k(&S, 0) + z * r);
        let r = z * (k(&C, 0) + z * (k(&C, 1) + z * k(&C, 2)))
            + w * w * (k(&C, 3) + z * (k(&C, 4) + z * k(&C, 5)));
        (sin, r)
    };
    let hz = c::<T>(0.5) * z;
    let w = one - hz;
    (sin, w + (((one - w) - hz) + z * r))
}
