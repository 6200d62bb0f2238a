//! The scalar type of models and controllers: `f32` or `f64` (any nalgebra `RealField`
//! that is `Copy`), so that single-precision FPUs run the same code as the simulator.
use nalgebra::RealField;

/// A real scalar: implemented for `f32` and `f64`.
pub trait Real: RealField + Copy {}
impl<T: RealField + Copy> Real for T {}

/// A constant in `T` (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// `x` as `f64`, for error messages and logs.
#[inline(always)]
pub fn to_f64<T: Real>(x: T) -> f64 {
    nalgebra::try_convert(x).unwrap_or(f64::NAN)
}

/// sgn with sgn(0) = 0 (MODEL.md §4; `signum` would give ±1 at ±0).
#[inline(always)]
pub fn sgn<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// 1.5 · 2⁵²: x + TOINT − TOINT rounds |x| < 2⁵¹ to the nearest integer (ties to even)
/// exactly, in any IEEE double arithmetic, without a rounding instruction (x86-64's
/// baseline has none); its low bits then hold the integer.
#[cfg(feature = "std")] // the sea's sine and the sensors' arithmetic, the simulator's
pub(crate) const TOINT: f64 = 6_755_399_441_055_744.0;

/// Wraps an angle to [−π, π) (the heading error of MODEL.md §4).
#[inline(always)]
pub fn wrap_pi<T: Real>(x: T) -> T {
    let two_pi = T::two_pi();
    x - two_pi * ((x + T::pi()) / two_pi).floor()
}

/// How many periods `dt` fit in `x` (both > 0): ⌈x / dt⌉, but within 1e-9 of a whole
/// number that number, so that a time given in round seconds (10 s at T_s = 0.01 s)
/// lands on its tick whatever the division's rounding.
#[cfg(feature = "std")] // f64::round and ceil are std's; only the simulator counts ticks
pub fn whole_periods(x: f64, dt: f64) -> usize {
    let q = x / dt;
    let r = q.round();
    if (q - r).abs() <= 1e-9 * r.max(1.0) {
        r as usize
    } else {
        q.ceil() as usize
    }
}

/// Whether the running CPU reports x86 feature `$f` (std's run-time detection; false
/// without std or off x86-64).
macro_rules! detected {
    ($f:tt) => {{
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            std::arch::is_x86_feature_detected!($f)
        }
        #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
        {
            false
        }
    }};
}

/// Whether the running CPU has AVX (the estimator's tick then runs its AVX build).
pub(crate) fn has_avx() -> bool {
    detected!("avx")
}

/// Whether the running CPU has AVX2 (the wave sums and the sensors' normals then use
/// their AVX2 builds). Every such build gives the portable build's bits: the same IEEE
/// operations in the same order, no fused multiply-add.
#[cfg(feature = "std")] // the wave sums and the sensors are std's
pub(crate) fn has_avx2() -> bool {
    detected!("avx2")
}
