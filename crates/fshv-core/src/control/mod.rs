//! Discrete-time controllers, `no_std` and heap-free, generic over `f32`/`f64`:
//!
//! - [`Rise`]: the slow (vessel) loop, RISE feedback with adaptive gain, eqs. (37)–(44);
//! - [`Dob`]: the fast (servo) loop, disturbance-observer state feedback, eqs. (22)–(25);
//! - [`StateFeedback`] and [`ServoFeedback`]: the paper's standard singular-perturbation
//!   baseline (MODEL.md §6), slow and fast;
//! - [`ReferenceModel`]: the third-order course reference (MODEL.md §7), with optional
//!   turn-rate and turn-acceleration limits ([`TurnLimits`], §16), and the schedule of
//!   its course command ([`CourseSteps`], [`CourseSchedule`]);
//! - [`SlowEstimator`] ([`estimator`]): the Kalman filter between the slow sensors and the
//!   slow controller (MODEL.md §17) on x = [φ, ψ, p, r, b_p, b_r], RK4 prediction of the
//!   nominal vessel plus the Gauss–Markov wave accelerations b, Joseph-form correction
//!   with the kept channels and §18's per-channel gate ν_i²/(P⁻_ii + R_ii) ≤ gate; it
//!   predicts the delayed measurements' estimate forward to t_k.
//!
//! Each is a plain struct, `Copy`, of fixed size (no heap, no allocation anywhere):
//! `new(params) -> Result<Self, Error>`, `step(&mut self, measurement, ...) -> Result<command, Error>`,
//! `reset()` (the estimator's step is split in two around the slow controller:
//! `correct_and_predict(&y)` before it, `advance(&δ̂)` after it). [`Gains`] gathers every gain with the project's two presets.
//!
//! # Errors instead of panics
//! No `step` panics, whatever it is given. It returns `Ok` only with a finite command.
//! When it cannot give one it returns an error and leaves the controller's state exactly
//! as it was, so the next good sample continues as if the bad one never came:
//! - [`Error::NonFinite`](crate::Error::NonFinite): a measurement or reference is NaN or
//!   infinite, or finite but so extreme that the command (or the next state) overflowed;
//! - [`Error::Singular`](crate::Error::Singular) (slow loops): B̄(φ) is not invertible,
//!   the vessel rolled to its beam ends (cos φ ≤ 1e-6).
//!
//! On an error the caller holds its last command for the tick (or its own safe command,
//! e.g. zero deflection): that choice belongs to the firmware, not to the controller.
//!
//! # Firmware use
//! The slow loop (reference model + [`Rise`], or [`StateFeedback`]) runs on the
//! autopilot at T_s (e.g. 100 Hz); the fast loop ([`Dob`], or [`ServoFeedback`]) beside
//! the flap drives at T_f = T_s/m (e.g. 2 kHz), holding the last δ_cmd it received.
//! Everything is generic over `f32` and `f64` (`Gains::DEFAULT.cast::<f32>()` and
//! `Vessel::TABLE1.cast()`, `Servo::TABLE1.cast()` give the presets in `f32`).
mod course;
mod dob;
pub mod estimator;
mod hold;
mod reference;
mod rise;
mod state_feedback;

pub use course::{CourseSchedule, CourseSteps, MAX_COURSE_STEPS};
#[cfg(feature = "std")]
pub(crate) use dob::StepFast;
pub use dob::{Dob, FastOutput, FastParams, ServoFeedback};
pub use estimator::{EstimatorMatrices, EstimatorOutput, EstimatorParams, SlowEstimator};
pub use hold::{CommandHold, HoldKind};
pub use reference::{Reference, ReferenceModel, TurnLimits};
pub use rise::{Rise, RiseParams, SlowOutput};
pub use state_feedback::StateFeedback;

use crate::error::{check, Result};
use crate::model::check_pair;
use crate::real::{c, to_f64, Real};

/// Roll, heading and body rates, as a vessel's sensors give them (rad, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VesselMeasurement<T> {
    /// Roll angle φ, rad, positive starboard down.
    pub roll: T,
    /// Heading ψ, rad, from north towards east (not wrapped).
    pub yaw: T,
    /// Body roll rate p, rad/s.
    pub roll_rate: T,
    /// Body yaw rate r, rad/s.
    pub yaw_rate: T,
}

impl<T: Real> VesselMeasurement<T> {
    /// The same measurement in another scalar type (e.g. f64 sensors, f32 controller).
    pub fn cast<U: Real>(&self) -> VesselMeasurement<U> {
        let s = |x: T| c::<U>(to_f64(x));
        VesselMeasurement {
            roll: s(self.roll),
            yaw: s(self.yaw),
            roll_rate: s(self.roll_rate),
            yaw_rate: s(self.yaw_rate),
        }
    }
}

/// A per-surface vector in another scalar type.
#[inline]
pub fn cast2<T: Real, U: Real>(v: &nalgebra::Vector2<T>) -> nalgebra::Vector2<U> {
    v.map(|x| c::<U>(to_f64(x)))
}

/// Every gain of both controllers (MODEL.md §10). Per-surface arrays are `[rudder, aileron]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<T = f64> {
    /// α1 > 0, eq. (38), 1/s.
    pub alpha1: T,
    /// α2 > 0, eq. (39), 1/s.
    pub alpha2: T,
    /// α3 ≥ 0, adaptation rate of k1, eq. (44).
    pub alpha3: T,
    /// β ≥ 0, sign-term gain, eq. (43).
    pub beta: T,
    /// k1(0) ≥ 0, initial adaptive gain.
    pub k1_0: T,
    /// Upper clamp of k1 (≥ k1(0)).
    pub k1_max: T,
    /// c1 > 0, fast-loop position gain, eq. (23).
    pub c1: [T; 2],
    /// c2 > 0, fast-loop rate gain, eq. (23).
    pub c2: [T; 2],
    /// Singular-perturbation parameter ε > 0, s.
    pub eps: T,
    /// Observer gain l > 0, eq. (24), 1/s.
    pub l: [T; 2],
    /// Baseline proportional gain k_p ≥ 0 (MODEL.md §6), 1/s².
    pub kp_sf: T,
    /// Baseline derivative gain k_d ≥ 0, 1/s.
    pub kd_sf: T,
}

impl Gains<f64> {
    /// The project's defaults (MODEL.md §10): the paper's fast gains, slow gains that hold
    /// with this servo and T_s.
    pub const DEFAULT: Gains<f64> = Gains {
        alpha1: 1.0,
        alpha2: 1.5,
        alpha3: 15.45,
        beta: 0.05,
        k1_0: 4.0,
        k1_max: 100.0,
        c1: [6.75, 5.41],
        c2: [7.56, 4.89],
        eps: 0.0214,
        l: [1352.0, 835.0],
        kp_sf: 2.25,
        kd_sf: 3.0,
    };
    /// Eq. (79) as printed, k1(0) = 0, k1_max = 100, default baseline gains (MODEL.md §10).
    /// Diverges with this servo: kept for study.
    pub const PAPER: Gains<f64> = Gains {
        alpha1: 40.0,
        alpha2: 28.0,
        beta: 12.81,
        k1_0: 0.0,
        ..Self::DEFAULT
    };
}

crate::impl_fields!(Gains<f64> {
    alpha1, alpha2, alpha3, beta, k1_0, k1_max, c1, c2, eps, l, kp_sf, kd_sf,
});

impl Default for Gains<f64> {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl<T: Real> Gains<T> {
    /// Checks every gain's domain; the error names the field and the value. The
    /// controllers' `new` run the same checks on the gains they use.
    pub fn validate(&self) -> Result<()> {
        check_slow_gains(
            self.alpha1,
            self.alpha2,
            self.alpha3,
            self.beta,
            self.k1_0,
            self.k1_max,
        )?;
        check_servo_gains(&self.c1, &self.c2, self.eps)?;
        check_observer_gain(&self.l)?;
        check_baseline_gains(self.kp_sf, self.kd_sf)
    }

    /// The same gains in another scalar type.
    pub fn cast<U: Real>(&self) -> Gains<U> {
        let s = |x: T| c::<U>(to_f64(x));
        let v = |x: [T; 2]| [s(x[0]), s(x[1])];
        Gains {
            alpha1: s(self.alpha1),
            alpha2: s(self.alpha2),
            alpha3: s(self.alpha3),
            beta: s(self.beta),
            k1_0: s(self.k1_0),
            k1_max: s(self.k1_max),
            c1: v(self.c1),
            c2: v(self.c2),
            eps: s(self.eps),
            l: v(self.l),
            kp_sf: s(self.kp_sf),
            kd_sf: s(self.kd_sf),
        }
    }
}

/// The RISE gains, eqs. (38)–(44): α1, α2 > 0; α3, β, k1(0) ≥ 0; k1_max ≥ k1(0).
pub(crate) fn check_slow_gains<T: Real>(
    alpha1: T,
    alpha2: T,
    alpha3: T,
    beta: T,
    k1_0: T,
    k1_max: T,
) -> Result<()> {
    let z = T::zero();
    let (pos, nonneg) = ("finite and > 0", "finite and >= 0");
    check("gains.alpha1", to_f64(alpha1), alpha1 > z, pos)?;
    check("gains.alpha2", to_f64(alpha2), alpha2 > z, pos)?;
    check("gains.alpha3", to_f64(alpha3), alpha3 >= z, nonneg)?;
    check("gains.beta", to_f64(beta), beta >= z, nonneg)?;
    check("gains.k1_0", to_f64(k1_0), k1_0 >= z, nonneg)?;
    check(
        "gains.k1_max",
        to_f64(k1_max),
        k1_max >= k1_0,
        "finite and >= k1_0",
    )
}

/// The fast-loop gains of eq. (23): c1, c2, ε > 0.
pub(crate) fn check_servo_gains<T: Real>(c1: &[T; 2], c2: &[T; 2], eps: T) -> Result<()> {
    let pos = |x: T| x > T::zero();
    check_pair(
        ["gains.c1[0] (rudder)", "gains.c1[1] (aileron)"],
        c1,
        pos,
        "finite and > 0",
    )?;
    check_pair(
        ["gains.c2[0] (rudder)", "gains.c2[1] (aileron)"],
        c2,
        pos,
        "finite and > 0",
    )?;
    check("gains.eps", to_f64(eps), eps > T::zero(), "finite and > 0")
}

/// The observer gain of eq. (24): l > 0.
pub(crate) fn check_observer_gain<T: Real>(l: &[T; 2]) -> Result<()> {
    let pos = |x: T| x > T::zero();
    check_pair(
        ["gains.l[0] (rudder)", "gains.l[1] (aileron)"],
        l,
        pos,
        "finite and > 0",
    )
}

/// The baseline PD gains (MODEL.md §6): k_p, k_d ≥ 0.
pub(crate) fn check_baseline_gains<T: Real>(kp: T, kd: T) -> Result<()> {
    let nonneg = "finite and >= 0";
    check("gains.kp_sf", to_f64(kp), kp >= T::zero(), nonneg)?;
    check("gains.kd_sf", to_f64(kd), kd >= T::zero(), nonneg)
}

/// Checks an optional per-surface limit: finite and > 0.
pub(crate) fn check_limits<T: Real>(
    limits: &Option<[T; 2]>,
    names: [&'static str; 2],
) -> Result<()> {
    match limits {
        Some(l) => check_pair(names, l, |x| x > T::zero(), "finite and > 0"),
        None => Ok(()),
    }
}

/// Clamps each entry of `x` to ±limit; returns the clamped vector and which entries hit
/// (|x| > limit: a NaN never, and is left as it is). Without a branch: min(limit, x), then
/// max(−limit, ·), a `minpd` and a `maxpd` whose operand order keeps x where it is NaN.
/// With the sensors' noise the DOB's u_c sits at u_max = 1 in a quarter of the realistic
/// run's substeps, at random: a branch there was mispredicted in ≈ 30 % of them, each
/// flushing the wave sums that run beside the substeps (the realistic run 22.2 → 21.0 ms).
#[inline]
pub(crate) fn clamp2<T: Real>(
    x: nalgebra::Vector2<T>,
    limits: &Option<[T; 2]>,
) -> (nalgebra::Vector2<T>, [bool; 2]) {
    match limits {
        None => (x, [false, false]),
        Some(l) => {
            let hit = [l[0] < x[0].abs(), l[1] < x[1].abs()];
            let l = nalgebra::Vector2::from(*l);
            let y = x.zip_map(&l, |x, l| {
                let m = if l < x { l } else { x };
                if m < -l {
                    -l
                } else {
                    m
                }
            });
            (y, hit)
        }
    }
}

/// Checks that a computed command (or next state) is finite: finite but extreme
/// measurements can overflow, and `step` only returns `Ok` with a finite command.
#[inline]
pub(crate) fn finite_command<T: Real>(field: &'static str, v: &nalgebra::Vector2<T>) -> Result<()> {
    crate::error::finite(field, v[0])?;
    crate::error::finite(field, v[1])
}

/// Checks the four vessel measurements.
pub(crate) fn check_measurement<T: Real>(m: &VesselMeasurement<T>) -> Result<()> {
    use crate::error::finite;
    finite("roll", m.roll)?;
    finite("yaw", m.yaw)?;
    finite("roll_rate", m.roll_rate)?;
    finite("yaw_rate", m.yaw_rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        Gains::DEFAULT.validate().unwrap();
        Gains::PAPER.validate().unwrap();
        let mut g = Gains::DEFAULT;
        g.eps = 0.0;
        assert!(g.validate().is_err());
        let mut g = Gains::DEFAULT;
        g.k1_max = 1.0;
        assert!(format!("{}", g.validate().unwrap_err()).contains("gains.k1_max = 1"));
    }

    #[test]
    fn clamp2_is_bitwise_the_clamp_as_written() {
        use nalgebra::Vector2;
        // the clamp before its one-branch form: the oracle
        let written = |x: Vector2<f64>, l: [f64; 2]| {
            let (mut y, mut hit) = (x, [false; 2]);
            for i in 0..2 {
                if y[i] > l[i] {
                    (y[i], hit[i]) = (l[i], true);
                } else if y[i] < -l[i] {
                    (y[i], hit[i]) = (-l[i], true);
                }
            }
            (y, hit)
        };
        let l = [1.0f64, 0.25];
        let mut vals = vec![0.0, 5e-324, 0.1, 1e300, f64::INFINITY, f64::NAN];
        for b in l {
            vals.extend([
                b,
                f64::from_bits(b.to_bits() - 1),
                f64::from_bits(b.to_bits() + 1),
            ]);
        }
        let vals: Vec<f64> = vals.iter().flat_map(|&v| [v, -v]).collect();
        for &a in &vals {
            for &b in &vals {
                let x = Vector2::new(a, b);
                let ((y, hit), (ye, he)) = (clamp2(x, &Some(l)), written(x, l));
                assert_eq!(
                    (y.map(f64::to_bits), hit),
                    (ye.map(f64::to_bits), he),
                    "{:?}",
                    x.map(f64::to_bits)
                );
                let (y, hit) = clamp2(x, &None);
                assert_eq!(
                    (y.map(f64::to_bits), hit),
                    (x.map(f64::to_bits), [false; 2])
                );
            }
        }
    }
}
