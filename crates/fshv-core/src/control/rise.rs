//! RISE slow loop, eqs. (37)–(44), sampled at T_s (MODEL.md §4):
//!
//! ```text
//! e1 = x_d − x1   (heading part wrapped to [−π, π))             (37)
//! e2 = (ẋ_d − x2) + α1 e1                                        (38)
//! k1 = clamp(k1(0) + α3(½|e2|² − ½|e2(0)|² + α2 S), 0, k1_max)   (44), integrated exactly
//! v  = (k1 + 1)(e2 − e2(0)) + u_int                               (43)
//! δ_cmd = B̄(x1)⁻¹ v                 (= c1⁻¹ u_s, the quasi-steady deflection h(x))
//! then u_int += T_s[(k1 + 1) α2 e2 + β sgn(e2)],  S += T_s |e2|²
//! ```
//!
//! (44) k̇1 = α3 e2ᵀ r needs ė2; its integral needs none. e2(0), u_int and S start at the
//! first step after `new`/`reset`. With deflection limits, δ_cmd is clamped and the
//! integral is not advanced while that would push a saturated surface further (anti-windup).
use super::{
    check_limits, check_measurement, clamp2, finite_command, Reference, VesselMeasurement,
};
use crate::error::{check, finite, Error, Result};
use crate::model::{inverse2, Vessel, VesselModel};
use crate::real::{c, sgn, to_f64, wrap_pi, Real};
use nalgebra::Vector2;

/// RISE parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiseParams<T> {
    /// α1 > 0, 1/s.
    pub alpha1: T,
    /// α2 > 0, 1/s.
    pub alpha2: T,
    /// α3 ≥ 0.
    pub alpha3: T,
    /// β ≥ 0.
    pub beta: T,
    /// k1(0) ≥ 0.
    pub k1_0: T,
    /// k1_max ≥ k1(0).
    pub k1_max: T,
    /// Sample time T_s > 0, s.
    pub ts: T,
    /// Optional deflection limits |δ_cmd,i| ≤ limit (rad), with anti-windup.
    pub delta_max: Option<[T; 2]>,
}

impl<T: Real> RiseParams<T> {
    /// From the shared gain set and a sample time.
    pub fn from_gains(g: &super::Gains<T>, ts: T) -> Self {
        Self {
            alpha1: g.alpha1,
            alpha2: g.alpha2,
            alpha3: g.alpha3,
            beta: g.beta,
            k1_0: g.k1_0,
            k1_max: g.k1_max,
            ts,
            delta_max: None,
        }
    }
}

/// What a slow controller computed at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlowOutput<T: Real> {
    /// Commanded deflections [rudder, aileron], rad (after limits).
    pub delta_cmd: Vector2<T>,
    /// Adaptive gain k1 used at this tick (the baseline reports 0).
    pub k1: T,
    /// e1 = x_d − x1, rad.
    pub e1: Vector2<T>,
}

impl<T: Real> SlowOutput<T> {
    /// The same output in another scalar type.
    pub fn cast<U: Real>(&self) -> SlowOutput<U> {
        SlowOutput {
            delta_cmd: super::cast2(&self.delta_cmd),
            k1: c(to_f64(self.k1)),
            e1: super::cast2(&self.e1),
        }
    }
}

/// The RISE controller with its sign integral and adaptive gain.
///
/// Firmware use, on the autopilot at T_s = 10 ms in `f32`, with 20° deflection limits
/// (anti-windup) and the last command held when a sample is refused:
///
/// ```
/// use fshv_core::control::{Gains, Reference, ReferenceModel, Rise, RiseParams, VesselMeasurement};
/// use fshv_core::model::Vessel;
/// use nalgebra::Vector2;
///
/// let gains: Gains<f32> = Gains::DEFAULT.cast();
/// let mut params = RiseParams::from_gains(&gains, 0.01);
/// params.delta_max = Some([0.35, 0.35]); // rad
/// let mut rise = Rise::new(params, Vessel::TABLE1.cast())?;
/// let mut reference = ReferenceModel::new(0.35f32, 1.0, 0.01)?;
/// reference.reset(0.0)?; // the heading now
///
/// let mut delta_cmd = Vector2::zeros();
/// for tick in 0..100 {
///     // read_sensors(): roll, heading, body rates (rad, rad/s)
///     let roll = if tick == 50 { f32::NAN } else { 0.0 }; // a sensor glitch
///     let y = VesselMeasurement { roll, yaw: 0.0, roll_rate: 0.0, yaw_rate: 0.0 };
///     let r = reference.step(30f32.to_radians())?;
///     match rise.step(&y, &r) {
///         Ok(out) => delta_cmd = out.delta_cmd,
///         Err(_) => {} // refused, state untouched: hold the last command
///     }
///     // send delta_cmd to the flap drives
///     assert!(delta_cmd.iter().all(|d| d.abs() <= 0.35));
/// }
/// assert!(delta_cmd[0] != 0.0);
/// # Ok::<(), fshv_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rise<T: Real> {
    par: RiseParams<T>,
    model: VesselModel<T>,
    started: bool,
    e2_0: Vector2<T>,
    u_int: Vector2<T>,
    s: T,
}

/// B̄(φ)⁻¹, refusing cos φ → 0 (the vessel on its beam ends).
pub(crate) fn b_bar_inv<T: Real>(model: &VesselModel<T>, phi: T) -> Result<nalgebra::Matrix2<T>> {
    if phi.cos() <= c::<T>(1e-6) {
        return Err(Error::singular(
            "B_bar(x1) (cos roll -> 0)",
            to_f64(phi.cos()),
        ));
    }
    inverse2(&model.b_bar(phi), "B_bar(x1)")
}

impl<T: Real> Rise<T> {
    /// `nominal` is the controller's model of the vessel (it need not be the true one).
    pub fn new(par: RiseParams<T>, nominal: Vessel<T>) -> Result<Self> {
        let z = T::zero();
        super::check_slow_gains(
            par.alpha1, par.alpha2, par.alpha3, par.beta, par.k1_0, par.k1_max,
        )?;
        check("slow_dt", to_f64(par.ts), par.ts > z, "finite and > 0 (s)")?;
        check_limits(
            &par.delta_max,
            ["delta_max[0] (rudder)", "delta_max[1] (aileron)"],
        )?;
        let model = VesselModel::new(nominal)?;
        Ok(Self {
            par,
            model,
            started: false,
            e2_0: Vector2::zeros(),
            u_int: Vector2::zeros(),
            s: z,
        })
    }

    /// Forgets e2(0), u_int and S: the next step starts afresh.
    pub fn reset(&mut self) {
        self.started = false;
        self.e2_0 = Vector2::zeros();
        self.u_int = Vector2::zeros();
        self.s = T::zero();
    }

    /// The parameters.
    pub fn params(&self) -> &RiseParams<T> {
        &self.par
    }

    /// The integral term u_int, eq. (43).
    pub fn u_int(&self) -> Vector2<T> {
        self.u_int
    }

    /// One slow tick: measurement and reference at t_k in, δ_cmd out; then the integrals
    /// advance by T_s. On an error (non-finite input, command or state; B̄ singular)
    /// nothing changes.
    pub fn step(&mut self, y: &VesselMeasurement<T>, r: &Reference<T>) -> Result<SlowOutput<T>> {
        check_measurement(y)?;
        finite("reference yaw", r.yaw)?;
        finite("reference yaw_rate", r.yaw_rate)?;
        let p = &self.par;
        let phi = y.roll;
        let x2 = Vector2::new(y.roll_rate, y.yaw_rate * phi.cos());
        let e1 = Vector2::new(-phi, wrap_pi(r.yaw - y.yaw));
        let e2 = Vector2::new(-x2[0], r.yaw_rate - x2[1]) + e1 * p.alpha1;
        let e2_0 = if self.started { self.e2_0 } else { e2 };
        let (u_int, s) = if self.started {
            (self.u_int, self.s)
        } else {
            (Vector2::zeros(), T::zero())
        };
        let half = c::<T>(0.5);
        let k1_raw = p.k1_0
            + p.alpha3 * (half * e2.norm_squared() - half * e2_0.norm_squared() + p.alpha2 * s);
        let k1 = if k1_raw > p.k1_max {
            p.k1_max
        } else if k1_raw > T::zero() {
            k1_raw
        } else {
            T::zero()
        };
        let kk = k1 + T::one();
        let v = (e2 - e2_0) * kk + u_int;
        let inv = b_bar_inv(&self.model, phi)?;
        let delta = inv * v;
        let du = (e2 * (kk * p.alpha2) + e2.map(sgn) * p.beta) * p.ts;
        let (delta_cmd, hit) = clamp2(delta, &p.delta_max);
        let mut u_int_next = u_int + du;
        if hit[0] || hit[1] {
            // Conditional integration: keep u_int if advancing it drives a saturated
            // surface further into its limit.
            let next = inv * ((e2 - e2_0) * kk + u_int_next);
            let worse = (0..2).any(|i| hit[i] && next[i].abs() > delta[i].abs());
            if worse {
                u_int_next = u_int;
            }
        }
        let s_next = s + p.ts * e2.norm_squared();
        finite_command("delta_cmd (overflowed)", &delta_cmd)?;
        finite_command("rise state u_int (overflowed)", &u_int_next)?;
        finite("rise state S (overflowed)", s_next)?;
        self.started = true;
        self.e2_0 = e2_0;
        self.u_int = u_int_next;
        self.s = s_next;
        Ok(SlowOutput { delta_cmd, k1, e1 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Gains;

    fn rise() -> Rise<f64> {
        Rise::new(
            RiseParams::from_gains(&Gains::DEFAULT, 0.01),
            Vessel::TABLE1,
        )
        .unwrap()
    }

    #[test]
    fn first_tick_at_rest_commands_nothing_and_k1_starts_at_k1_0() {
        let mut c = rise();
        let out = c
            .step(&VesselMeasurement::default(), &Reference::default())
            .unwrap();
        assert_eq!(out.delta_cmd, Vector2::zeros());
        assert_eq!(out.k1, 4.0);
    }

    #[test]
    fn sign_integral_and_gain_follow_eq_43_44() {
        // Constant error: e2 fixed, so u_int grows by T_s[(k1+1)α2 e2 + β sgn e2] a tick
        // and k1 by α3 α2 T_s |e2|² a tick (½|e2|² − ½|e2(0)|² = 0).
        let mut c = rise();
        let y = VesselMeasurement {
            roll: 0.0,
            yaw: 0.0,
            roll_rate: 0.0,
            yaw_rate: 0.0,
        };
        let r = Reference {
            yaw: 0.1,
            yaw_rate: 0.0,
            yaw_accel: 0.0,
        };
        let g = Gains::DEFAULT;
        let e2 = Vector2::new(0.0, g.alpha1 * 0.1);
        let mut u_int = Vector2::zeros();
        for k in 0..50 {
            let out = c.step(&y, &r).unwrap();
            let k1 = g.k1_0 + g.alpha3 * g.alpha2 * 0.01 * k as f64 * e2.norm_squared();
            assert!((out.k1 - k1).abs() < 1e-12);
            let v = u_int; // e2 − e2(0) = 0
            let expect = c.model.b_bar(0.0).try_inverse().unwrap() * v;
            assert!((out.delta_cmd - expect).norm() < 1e-12 * (1.0 + expect.norm()));
            u_int += (e2 * ((k1 + 1.0) * g.alpha2) + Vector2::new(0.0, g.beta)) * 0.01;
        }
        assert!((c.u_int() - u_int).norm() < 1e-12);
    }

    #[test]
    fn heading_error_is_wrapped() {
        let mut c = rise();
        let y = VesselMeasurement {
            roll: 0.0,
            yaw: 3.0,
            roll_rate: 0.0,
            yaw_rate: 0.0,
        };
        let r = Reference {
            yaw: -3.0,
            yaw_rate: 0.0,
            yaw_accel: 0.0,
        };
        let out = c.step(&y, &r).unwrap();
        assert!((out.e1[1] - (2.0 * core::f64::consts::PI - 6.0)).abs() < 1e-12);
        assert_eq!(wrap_pi(core::f64::consts::PI), -core::f64::consts::PI);
    }

    #[test]
    fn non_finite_input_is_refused_and_state_kept() {
        let mut c = rise();
        let r = Reference {
            yaw: 0.1,
            ..Default::default()
        };
        c.step(&VesselMeasurement::default(), &r).unwrap();
        let before = c;
        let bad = VesselMeasurement {
            roll: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            c.step(&bad, &r),
            Err(Error::NonFinite { field: "roll", .. })
        ));
        let beam = VesselMeasurement {
            roll: core::f64::consts::FRAC_PI_2,
            ..Default::default()
        };
        assert!(matches!(c.step(&beam, &r), Err(Error::Singular { .. })));
        assert_eq!(c, before);
    }

    #[test]
    fn anti_windup_stops_integrating_into_the_limit() {
        let mut par = RiseParams::from_gains(&Gains::DEFAULT, 0.01);
        par.delta_max = Some([0.01, 0.01]);
        let mut c = Rise::new(par, Vessel::TABLE1).unwrap();
        let y = VesselMeasurement::default();
        let r = Reference {
            yaw: 1.0,
            ..Default::default()
        };
        let mut last = Vector2::zeros();
        for _ in 0..2000 {
            let out = c.step(&y, &r).unwrap();
            assert!(out.delta_cmd.iter().all(|d| d.abs() <= 0.01));
            last = c.u_int();
        }
        // Saturated all along: the integral froze instead of growing without bound.
        let mut free = rise();
        for _ in 0..2000 {
            free.step(&y, &r).unwrap();
        }
        assert!(
            last.norm() < 0.1 * free.u_int().norm(),
            "{} vs {}",
            last.norm(),
            free.u_int().norm()
        );
    }
}
