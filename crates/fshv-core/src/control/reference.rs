//! Course reference model (MODEL.md §7; the paper needs a smooth x_d for (51)):
//! ψ_d follows ψ_c through ω³ / ((s + ω)(s² + 2ζωs + ω²)), i.e.
//!
//! ```text
//! ψ_d''' = ω³ (ψ_c − ψ_d) − (2ζ + 1) ω ψ̈_d − (2ζ + 1) ω² ψ̇_d
//! ```
//!
//! advanced by one classical RK4 step of T_s per tick with ψ_c held. ψ_c is not wrapped.
//!
//! Optional turn-rate and turn-acceleration limits (MODEL.md §16, [`TurnLimits`]) project
//! the state after each RK4 step, so that a course change of any size asks for a bounded
//! turn; without them the filter is linear and its peak ψ̇_d grows with the command.
use crate::error::{check, finite, Result};
use crate::real::{c, sgn, to_f64, Real};

/// ψ_d, ψ̇_d, ψ̈_d at a tick (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference<T> {
    /// ψ_d, rad.
    pub yaw: T,
    /// ψ̇_d, rad/s.
    pub yaw_rate: T,
    /// ψ̈_d, rad/s².
    pub yaw_accel: T,
}

impl<T: Real> Reference<T> {
    /// The same reference in another scalar type.
    pub fn cast<U: Real>(&self) -> Reference<U> {
        let s = |x: T| c::<U>(to_f64(x));
        Reference {
            yaw: s(self.yaw),
            yaw_rate: s(self.yaw_rate),
            yaw_accel: s(self.yaw_accel),
        }
    }
}

/// Optional limits of the reference's turn (MODEL.md §16), applied after each RK4 step:
///
/// ```text
/// ψ̈_d ← clamp(ψ̈_d, −a_max, a_max)
/// if |ψ̇_d| ≥ r_max: ψ̇_d ← sign(ψ̇_d) r_max, and ψ̈_d ← 0 when sign(ψ̈_d) = sign(ψ̇_d)
/// ```
///
/// `None` leaves that quantity free. Both off ([`TurnLimits::NONE`], the default) is the
/// linear filter of §7, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnLimits<T = f64> {
    /// r_max > 0, largest |ψ̇_d|, rad/s.
    pub r_max: Option<T>,
    /// a_max > 0, largest |ψ̈_d|, rad/s².
    pub a_max: Option<T>,
}

impl TurnLimits<f64> {
    /// No limit: the linear filter of MODEL.md §7 (the default).
    pub const NONE: TurnLimits<f64> = TurnLimits {
        r_max: None,
        a_max: None,
    };
    /// \[assumed\] typical values of MODEL.md §16: r_max = 5°/s, a_max = 2°/s², in rad/s
    /// and rad/s² (converted as `f64::to_radians` does, `x · (π/180)`).
    pub const TYPICAL: TurnLimits<f64> = TurnLimits {
        r_max: Some(5.0 * (core::f64::consts::PI / 180.0)),
        a_max: Some(2.0 * (core::f64::consts::PI / 180.0)),
    };
}

impl<T> Default for TurnLimits<T> {
    fn default() -> Self {
        Self {
            r_max: None,
            a_max: None,
        }
    }
}

impl<T: Real> TurnLimits<T> {
    /// Checks that each limit given is finite and > 0; the error names the field and the
    /// value (`reference_r_max`, `reference_a_max`).
    pub fn validate(&self) -> Result<()> {
        let z = T::zero();
        if let Some(r) = self.r_max {
            check(
                "reference_r_max",
                to_f64(r),
                r > z,
                "finite and > 0 (rad/s)",
            )?;
        }
        if let Some(a) = self.a_max {
            check(
                "reference_a_max",
                to_f64(a),
                a > z,
                "finite and > 0 (rad/s^2)",
            )?;
        }
        Ok(())
    }

    /// The same limits in another scalar type.
    pub fn cast<U: Real>(&self) -> TurnLimits<U> {
        let s = |x: Option<T>| x.map(|v| c::<U>(to_f64(v)));
        TurnLimits {
            r_max: s(self.r_max),
            a_max: s(self.a_max),
        }
    }

    /// Projects a state [ψ_d, ψ̇_d, ψ̈_d] onto the limits (MODEL.md §16).
    #[inline(always)]
    fn project(&self, x: &mut [T; 3]) {
        if let Some(a) = self.a_max {
            if x[2] > a {
                x[2] = a;
            } else if x[2] < -a {
                x[2] = -a;
            }
        }
        if let Some(r) = self.r_max {
            if x[1].abs() >= r {
                let s = sgn(x[1]); // ±1: |ψ̇_d| ≥ r_max > 0
                x[1] = s * r;
                if sgn(x[2]) == s {
                    x[2] = T::zero();
                }
            }
        }
    }
}

/// The third-order reference filter.
///
/// Stepped once per slow tick before the slow loop, which takes its output:
///
/// ```
/// use fshv_core::control::ReferenceModel;
///
/// let mut m = ReferenceModel::new(0.35f32, 1.0, 0.01)?;
/// m.reset(0.0)?; // start at the current heading
/// let course = 60f32.to_radians();
/// for _ in 0..6000 {
///     let r = m.step(course)?; // ψ_d, ψ̇_d, ψ̈_d for this tick
///     assert!(r.yaw <= course + 1e-4);
/// }
/// assert!((m.output().yaw - course).abs() < 1e-3);
/// assert!(m.step(f32::INFINITY).is_err()); // refused, state untouched
/// # Ok::<(), fshv_core::Error>(())
/// ```
///
/// With the turn limits of MODEL.md §16 a course change of any size is made at no more
/// than r_max and a_max:
///
/// ```
/// use fshv_core::control::{ReferenceModel, TurnLimits};
///
/// let limits: TurnLimits<f32> = TurnLimits::TYPICAL.cast(); // 5°/s, 2°/s²
/// let mut m = ReferenceModel::new(0.35f32, 1.0, 0.01)?.with_limits(limits)?;
/// m.reset(0.0)?;
/// let course = 350f32.to_radians();
/// for _ in 0..12_000 {
///     let r = m.step(course)?;
///     assert!(r.yaw_rate.abs() <= 5f32.to_radians() && r.yaw_accel.abs() <= 2f32.to_radians());
/// }
/// assert!((m.output().yaw - course).abs() < 1e-4);
/// assert!(ReferenceModel::new(0.35f32, 1.0, 0.01)?
///     .with_limits(TurnLimits { r_max: Some(-1.0), a_max: None })
///     .is_err());
/// # Ok::<(), fshv_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceModel<T> {
    a0: T, // ω³
    a1: T, // (2ζ + 1) ω²
    a2: T, // (2ζ + 1) ω
    ts: T,
    limits: TurnLimits<T>,
    x: [T; 3],
}

impl<T: Real> ReferenceModel<T> {
    /// `wn` = ω > 0 (rad/s), `zeta` = ζ > 0, `ts` = T_s > 0 (s). Starts at rest at ψ = 0,
    /// without turn limits (see [`with_limits`](Self::with_limits)).
    pub fn new(wn: T, zeta: T, ts: T) -> Result<Self> {
        check(
            "reference_wn",
            to_f64(wn),
            wn > T::zero(),
            "finite and > 0 (rad/s)",
        )?;
        check(
            "reference_zeta",
            to_f64(zeta),
            zeta > T::zero(),
            "finite and > 0",
        )?;
        check("slow_dt", to_f64(ts), ts > T::zero(), "finite and > 0 (s)")?;
        // RK4 of T_s must be stable for the filter's fastest pole, ω·max(1, ζ + √(ζ² − 1))
        // (for ζ < 1 the complex pair's modulus, ω). Classical RK4 is stable on the negative
        // real axis up to |z| = 2.785, but in other directions of the left half-plane its
        // region is smaller: its boundary comes closest at |z| = 2.616, at 122.7° (a pair
        // with ζ ≈ 0.54). 2.5 lies under both (4% under 2.616, 10% under 2.785), so one
        // bound holds for every ζ; there a real pole's discrete image is 0.65, still decaying.
        let fastest = if zeta > T::one() {
            wn * (zeta + (zeta * zeta - T::one()).sqrt())
        } else {
            wn
        };
        let wt = fastest * ts;
        check(
            "reference_wn",
            to_f64(wn),
            wt.is_finite() && wt <= c::<T>(2.5),
            "small enough that its fastest pole times slow_dt is <= 2.5 (RK4's stability)",
        )?;
        let k = c::<T>(2.0) * zeta + T::one();
        Ok(Self {
            a0: wn * wn * wn,
            a1: k * wn * wn,
            a2: k * wn,
            ts,
            limits: TurnLimits::default(),
            x: [T::zero(); 3],
        })
    }

    /// The same filter with the turn limits of MODEL.md §16 (replacing any set before);
    /// each limit given must be finite and > 0. [`TurnLimits::default`] removes them. The
    /// current state is projected at once, so every output respects the limits.
    pub fn with_limits(mut self, limits: TurnLimits<T>) -> Result<Self> {
        limits.validate()?;
        limits.project(&mut self.x);
        self.limits = limits;
        Ok(self)
    }

    /// The turn limits in force.
    pub fn limits(&self) -> TurnLimits<T> {
        self.limits
    }

    /// Restarts at rest at heading `yaw0` (MODEL.md §7: [ψ(0), 0, 0]). Errors (state
    /// untouched): a non-finite `yaw0` (a sensor glitch at start-up), which would
    /// otherwise poison every later step.
    pub fn reset(&mut self, yaw0: T) -> Result<()> {
        finite("reference yaw0", yaw0)?;
        self.x = [yaw0, T::zero(), T::zero()];
        Ok(())
    }

    /// The reference now, without advancing.
    pub fn output(&self) -> Reference<T> {
        Reference {
            yaw: self.x[0],
            yaw_rate: self.x[1],
            yaw_accel: self.x[2],
        }
    }

    #[inline(always)]
    fn f(&self, x: [T; 3], psi_c: T) -> [T; 3] {
        [
            x[1],
            x[2],
            self.a0 * (psi_c - x[0]) - self.a1 * x[1] - self.a2 * x[2],
        ]
    }

    /// Returns the reference at this tick, then advances one RK4 step of T_s towards the
    /// course command `psi_c` (rad), then projects the new state onto the turn limits, if
    /// any. A non-finite `psi_c`, or one so large that the state overflows, is refused with
    /// the state untouched.
    pub fn step(&mut self, psi_c: T) -> Result<Reference<T>> {
        finite("course command", psi_c)?;
        let out = self.output();
        let (h, half) = (self.ts, self.ts * c::<T>(0.5));
        let x = self.x;
        let add = |a: [T; 3], k: [T; 3], s: T| [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]];
        let k1 = self.f(x, psi_c);
        let k2 = self.f(add(x, k1, half), psi_c);
        let k3 = self.f(add(x, k2, half), psi_c);
        let k4 = self.f(add(x, k3, h), psi_c);
        let sixth = h / c::<T>(6.0);
        let two = c::<T>(2.0);
        let mut next = x;
        for i in 0..3 {
            next[i] = x[i] + sixth * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
            finite("reference state (overflowed)", next[i])?;
        }
        self.limits.project(&mut next);
        self.x = next;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_matches_the_closed_form() {
        // ζ = 1: ω³/(s+ω)³, unit step → 1 − e^{−ωt}(1 + ωt + (ωt)²/2).
        let (wn, ts) = (0.35, 0.01);
        let mut m = ReferenceModel::new(wn, 1.0, ts).unwrap();
        m.reset(0.0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            let r = m.step(1.0).unwrap();
            let t = k as f64 * ts;
            let wt = wn * t;
            let exact = 1.0 - (-wt).exp() * (1.0 + wt + 0.5 * wt * wt);
            let exact_rate = wn * (-wt).exp() * 0.5 * wt * wt;
            worst = worst
                .max((r.yaw - exact).abs())
                .max((r.yaw_rate - exact_rate).abs());
        }
        assert!(worst < 1e-9, "RK4 reference deviates {worst}");
        assert!((m.output().yaw - 1.0).abs() < 1e-4);
    }

    #[test]
    fn reset_refuses_a_non_finite_heading_and_keeps_the_state() {
        let mut m = ReferenceModel::new(0.35, 1.0, 0.01).unwrap();
        m.reset(0.5).unwrap();
        m.step(1.0).unwrap();
        let before = m.output();
        for bad in [f64::NAN, f64::INFINITY] {
            let e = m.reset(bad).unwrap_err();
            assert!(format!("{e}").contains("reference yaw0"), "{e}");
            assert_eq!(m.output(), before);
        }
        assert!(m.step(1.0).is_ok());
    }

    #[test]
    fn command_is_not_wrapped() {
        let mut m = ReferenceModel::new(0.35, 1.0, 0.01).unwrap();
        m.reset(0.0).unwrap();
        let c = 350f64.to_radians();
        for _ in 0..10_000 {
            m.step(c).unwrap();
        }
        assert!((m.output().yaw - c).abs() < 1e-6);
    }

    #[test]
    fn refuses_bad_parameters_and_inputs() {
        assert!(ReferenceModel::new(0.0, 1.0, 0.01).is_err());
        assert!(ReferenceModel::new(0.35, f64::NAN, 0.01).is_err());
        assert!(ReferenceModel::new(1e300, 1.0, 0.01).is_err());
        assert!(ReferenceModel::new(251.0, 1.0, 0.01).is_err());
        assert!(ReferenceModel::new(249.0, 1.0, 0.01).is_ok());
        assert!(ReferenceModel::new(10.0, 100.0, 0.01).is_err()); // fastest pole ≈ 2000 rad/s
        let mut m = ReferenceModel::new(0.35, 1.0, 0.01).unwrap();
        let before = m;
        assert!(m.step(f64::INFINITY).is_err());
        assert_eq!(m, before);
    }

    #[test]
    fn refuses_bad_limits_naming_field_and_value() {
        let m = ReferenceModel::new(0.35, 1.0, 0.01).unwrap();
        for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let r = m.with_limits(TurnLimits {
                r_max: Some(bad),
                a_max: None,
            });
            assert!(
                matches!(r, Err(crate::Error::Invalid { field: "reference_r_max", value, .. })
                    if value.to_bits() == bad.to_bits())
            );
            let r = m.with_limits(TurnLimits {
                r_max: None,
                a_max: Some(bad),
            });
            assert!(
                matches!(r, Err(crate::Error::Invalid { field: "reference_a_max", value, .. })
                    if value.to_bits() == bad.to_bits())
            );
        }
        let e = m
            .with_limits(TurnLimits {
                r_max: Some(-2.0),
                a_max: None,
            })
            .unwrap_err();
        assert_eq!(
            format!("{e}"),
            "invalid reference_r_max = -2: must be finite and > 0 (rad/s)"
        );
        let limited = m.with_limits(TurnLimits::TYPICAL).unwrap();
        assert_eq!(limited.limits(), TurnLimits::TYPICAL);
        assert_eq!(limited.with_limits(TurnLimits::NONE).unwrap(), m);
    }

    #[test]
    fn typical_limits_are_five_and_two_degrees() {
        assert_eq!(TurnLimits::TYPICAL.r_max, Some(5f64.to_radians()));
        assert_eq!(TurnLimits::TYPICAL.a_max, Some(2f64.to_radians()));
        assert_eq!(TurnLimits::<f64>::default(), TurnLimits::NONE);
    }

    #[test]
    fn projection_follows_model_md_16() {
        let l = TurnLimits {
            r_max: Some(1.0),
            a_max: Some(0.5),
        };
        let p = |x: [f64; 3]| {
            let mut y = x;
            l.project(&mut y);
            y
        };
        assert_eq!(p([7.0, 0.3, 0.9]), [7.0, 0.3, 0.5]); // ψ̈ clamped, ψ̇ free
        assert_eq!(p([7.0, 0.3, -0.9]), [7.0, 0.3, -0.5]);
        assert_eq!(p([7.0, 1.2, 0.2]), [7.0, 1.0, 0.0]); // at r_max, accelerating further: stop
        assert_eq!(p([7.0, 1.2, -0.2]), [7.0, 1.0, -0.2]); // decelerating: kept
        assert_eq!(p([7.0, -1.0, -0.7]), [7.0, -1.0, 0.0]); // |ψ̇| = r_max counts (≥)
        assert_eq!(p([7.0, -3.0, 0.7]), [7.0, -1.0, 0.5]);
        assert_eq!(p([7.0, 1.5, 0.0]), [7.0, 1.0, 0.0]);
    }
}
