//! Fast (servo) loop, eqs. (22)–(25), sampled at T_f (MODEL.md §5), per surface:
//!
//! ```text
//! f̂2  = ξ + l z2                                                  (24)
//! u_c = b2⁻¹ [ (c1/ε²)(δ_cmd − z1) − (c2/ε) z2 + a2 z2 − f̂2 ]      (22)–(23) [fix]
//! ξ  ← e^{−l T_f} ξ − (1 − e^{−l T_f})(l z2 − a2 z2 + b2 u_c),  ξ(0) = −l z2(0)
//! ```
//!
//! In stretched time τ = t/ε the boundary layer is dy/dτ = [[0, 1], [−c1, −c2]] y
//! (Hurwitz), with quasi-steady state z = [c1⁻¹ u_s, 0] = [δ_cmd, 0]. The observer is
//! fed the whole applied command u_c \[fix\] and updated by the exact zero-order-hold
//! solution of ξ̇ = −l ξ − l(l z2 − a2 z2 + b2 u_c), stable for any T_f: the estimate
//! error decays as e^{−l t}. [`ServoFeedback`] is the same law with f̂2 ≡ 0 (MODEL.md §6).
use super::{check_limits, finite_command};
use crate::error::{check, finite, Result};
use crate::model::Servo;
use crate::real::{to_f64, Real};
use nalgebra::Vector2;

/// Fast-loop parameters, per surface `[rudder, aileron]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastParams<T> {
    /// c1 > 0.
    pub c1: [T; 2],
    /// c2 > 0.
    pub c2: [T; 2],
    /// ε > 0, s.
    pub eps: T,
    /// Observer gain l > 0, 1/s (unused by [`ServoFeedback`]).
    pub l: [T; 2],
    /// Sample time T_f > 0, s.
    pub tf: T,
    /// The controller's nominal servo (a2, b2).
    pub servo: Servo<T>,
    /// Optional command limits |u_c,i| ≤ limit; the observer sees the applied command.
    pub u_max: Option<[T; 2]>,
}

impl<T: Real> FastParams<T> {
    /// From the shared gain set, a nominal servo and a sample time.
    pub fn from_gains(g: &super::Gains<T>, servo: Servo<T>, tf: T) -> Self {
        Self {
            c1: g.c1,
            c2: g.c2,
            eps: g.eps,
            l: g.l,
            tf,
            servo,
            u_max: None,
        }
    }
}

/// What a fast controller computed at a substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FastOutput<T: Real> {
    /// Servo command u_c [rudder, aileron] (after limits).
    pub u_c: Vector2<T>,
    /// Disturbance estimate f̂2, rad/s² (0 for the baseline).
    pub f2_hat: Vector2<T>,
}

impl<T: Real> FastOutput<T> {
    /// The same output in another scalar type.
    pub fn cast<U: Real>(&self) -> FastOutput<U> {
        FastOutput {
            u_c: super::cast2(&self.u_c),
            f2_hat: super::cast2(&self.f2_hat),
        }
    }
}

/// The state-feedback law of the fast loop without observer (the baseline's fast part).
///
/// Stateless; a refused sample (non-finite input) leaves the firmware's last u_c:
///
/// ```
/// use fshv_core::control::{FastParams, Gains, ServoFeedback};
/// use fshv_core::model::Servo;
/// use nalgebra::Vector2;
///
/// let gains: Gains<f32> = Gains::DEFAULT.cast();
/// let mut fb = ServoFeedback::new(&FastParams::from_gains(&gains, Servo::TABLE1.cast(), 0.0005))?;
/// let cmd = Vector2::new(0.05f32, 0.0);
/// let u = fb.step(&cmd, &Vector2::zeros(), &Vector2::zeros())?.u_c;
/// assert!(u[0] > 0.0 && u[1] == 0.0); // pushes the rudder towards +0.05 rad
/// assert!(fb.step(&cmd, &Vector2::new(f32::NAN, 0.0), &Vector2::zeros()).is_err());
/// # Ok::<(), fshv_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoFeedback<T: Real> {
    kp: Vector2<T>,     // c1/ε²
    kd: Vector2<T>,     // c2/ε − a2
    inv_b2: Vector2<T>, // b2⁻¹: a multiply on the fast path, not a divide
    b2: Vector2<T>,
    a2: Vector2<T>,
    u_max: Option<[T; 2]>,
}

impl<T: Real> ServoFeedback<T> {
    /// Validates the parameters (l and T_f are not used here).
    pub fn new(p: &FastParams<T>) -> Result<Self> {
        p.servo.validate()?;
        super::check_servo_gains(&p.c1, &p.c2, p.eps)?;
        check_limits(&p.u_max, ["u_max[0] (rudder)", "u_max[1] (aileron)"])?;
        let e2 = p.eps * p.eps;
        Ok(Self {
            kp: Vector2::new(p.c1[0] / e2, p.c1[1] / e2),
            kd: Vector2::new(
                p.c2[0] / p.eps - p.servo.a2[0],
                p.c2[1] / p.eps - p.servo.a2[1],
            ),
            inv_b2: Vector2::new(T::one() / p.servo.b2[0], T::one() / p.servo.b2[1]),
            b2: Vector2::new(p.servo.b2[0], p.servo.b2[1]),
            a2: Vector2::new(p.servo.a2[0], p.servo.a2[1]),
            u_max: p.u_max,
        })
    }

    /// Nothing to forget: the law is static.
    pub fn reset(&mut self) {}

    #[inline(always)]
    fn law(
        &self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
        f2_hat: &Vector2<T>,
    ) -> Vector2<T> {
        let mut u = Vector2::zeros();
        for i in 0..2 {
            u[i] = (self.kp[i] * (delta_cmd[i] - z1[i]) - self.kd[i] * z2[i] - f2_hat[i])
                * self.inv_b2[i];
        }
        super::clamp2(u, &self.u_max).0
    }

    /// u_c for deflections `z1` (rad) and rates `z2` (rad/s) towards `delta_cmd`. Errors
    /// (state untouched; this law has none): a non-finite input or command.
    pub fn step(
        &mut self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>> {
        check_inputs(delta_cmd, z1, z2)?;
        let u_c = self.law(delta_cmd, z1, z2, &Vector2::zeros());
        finite_command("u_c (overflowed)", &u_c)?;
        Ok(FastOutput {
            u_c,
            f2_hat: Vector2::zeros(),
        })
    }

    /// [`step`](Self::step) for the simulator's substep loop: the same result bit for
    /// bit, its eight finiteness checks folded into one branch ([`all_finite`]); a refused
    /// sample is handed to `step` itself, so the error is the one `step` gives.
    #[cfg(feature = "std")] // only the simulator's loop uses it
    #[inline(always)]
    pub(crate) fn step_fast(
        &mut self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>> {
        let u_c = self.law(delta_cmd, z1, z2, &Vector2::zeros());
        if !all_finite(&[*delta_cmd, *z1, *z2, u_c]) {
            return refused(|| self.step(delta_cmd, z1, z2));
        }
        Ok(FastOutput {
            u_c,
            f2_hat: Vector2::zeros(),
        })
    }
}

/// Every entry of `vs` finite, in one branch: x − x is 0 for a finite x and NaN for
/// ±∞ or NaN, and a NaN survives the sums (kept per surface until the last: two lanes).
#[cfg(feature = "std")]
#[inline(always)]
#[allow(clippy::eq_op)] // v − v is the test: NaN unless v is finite
fn all_finite<T: Real>(vs: &[Vector2<T>]) -> bool {
    let mut s = Vector2::zeros();
    for v in vs {
        s += v - v;
    }
    s[0] + s[1] == T::zero()
}

/// The checked step of a refused (or the first) sample, out of the hot loop.
#[cfg(feature = "std")]
#[cold]
#[inline(never)]
fn refused<T: Real>(step: impl FnOnce() -> Result<FastOutput<T>>) -> Result<FastOutput<T>> {
    step()
}

fn check_inputs<T: Real>(delta_cmd: &Vector2<T>, z1: &Vector2<T>, z2: &Vector2<T>) -> Result<()> {
    finite("delta_cmd[0]", delta_cmd[0])?;
    finite("delta_cmd[1]", delta_cmd[1])?;
    finite("delta[0]", z1[0])?;
    finite("delta[1]", z1[1])?;
    finite("delta_rate[0]", z2[0])?;
    finite("delta_rate[1]", z2[1])
}

/// Disturbance-observer state feedback of the servo.
///
/// Firmware use, beside the flap drives at T_f = 0.5 ms in `f32`: each substep reads δ
/// and δ̇, writes u_c, and holds the last u_c if a sample is refused. Here against a
/// servo δ̈ = −a2 δ̇ + b2 u_c + d with a constant disturbance d, which the observer
/// rejects:
///
/// ```
/// use fshv_core::control::{Dob, FastParams, Gains};
/// use fshv_core::model::Servo;
/// use nalgebra::Vector2;
///
/// let gains: Gains<f32> = Gains::DEFAULT.cast();
/// let servo: Servo<f32> = Servo::TABLE1.cast();
/// let tf = 0.0005;
/// let mut dob = Dob::new(&FastParams::from_gains(&gains, servo, tf))?;
///
/// let delta_cmd = Vector2::new(0.05f32, -0.02); // from the autopilot, rad
/// let (mut delta, mut rate) = (Vector2::<f32>::zeros(), Vector2::<f32>::zeros());
/// let disturbance = Vector2::new(10.0f32, -5.0);
/// let mut u_c = Vector2::zeros();
/// for _ in 0..4000 {
///     if let Ok(out) = dob.step(&delta_cmd, &delta, &rate) {
///         u_c = out.u_c; // write to the servo amplifiers
///     }
///     // (the servo responds; semi-implicit Euler stands in for the hardware)
///     rate += (servo.accel(&rate, &u_c, &disturbance)) * tf;
///     delta += rate * tf;
/// }
/// assert!((delta - delta_cmd).norm() < 1e-3); // the bias is rejected
/// # Ok::<(), fshv_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dob<T: Real> {
    fb: ServoFeedback<T>,
    l: Vector2<T>,
    decay: Vector2<T>,       // e^{−l T_f}
    one_m_decay: Vector2<T>, // 1 − e^{−l T_f}
    xi: Vector2<T>,
    started: bool,
}

impl<T: Real> Dob<T> {
    /// Validates the parameters and precomputes the observer's ZOH factors.
    pub fn new(p: &FastParams<T>) -> Result<Self> {
        let fb = ServoFeedback::new(p)?;
        super::check_observer_gain(&p.l)?;
        check(
            "fast_dt",
            to_f64(p.tf),
            p.tf > T::zero(),
            "finite and > 0 (s)",
        )?;
        let l = Vector2::new(p.l[0], p.l[1]);
        let decay = l.map(|li| (-li * p.tf).exp());
        let one_m_decay = l.map(|li| -(-li * p.tf).exp_m1());
        Ok(Self {
            fb,
            l,
            decay,
            one_m_decay,
            xi: Vector2::zeros(),
            started: false,
        })
    }

    /// The next step re-initialises ξ = −l z2 (so f̂2 starts at 0).
    pub fn reset(&mut self) {
        self.started = false;
        self.xi = Vector2::zeros();
    }

    /// The current estimate f̂2 for a rate `z2`, without stepping: 0 before the first
    /// step and after [`reset`](Self::reset), as the next step's f̂2 is (ξ then starts at
    /// −l z2).
    pub fn estimate(&self, z2: &Vector2<T>) -> Vector2<T> {
        if !self.started {
            return Vector2::zeros();
        }
        self.xi + self.l.component_mul(z2)
    }

    /// One fast substep: u_c from (δ_cmd, z1, z2), then the observer advances by T_f.
    /// On an error (non-finite input, command or observer state) ξ is left as it was.
    pub fn step(
        &mut self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>> {
        check_inputs(delta_cmd, z1, z2)?;
        let lz2 = self.l.component_mul(z2);
        let xi = if self.started { self.xi } else { -lz2 };
        let f2_hat = xi + lz2;
        let u_c = self.fb.law(delta_cmd, z1, z2, &f2_hat);
        let drive = lz2 - self.fb.a2.component_mul(z2) + self.fb.b2.component_mul(&u_c);
        let xi_next = self.decay.component_mul(&xi) - self.one_m_decay.component_mul(&drive);
        finite_command("u_c (overflowed)", &u_c)?;
        finite_command("observer state xi (overflowed)", &xi_next)?;
        self.xi = xi_next;
        self.started = true;
        Ok(FastOutput { u_c, f2_hat })
    }

    /// [`step`](Self::step) for the simulator's substep loop: the same arithmetic, so the
    /// same result and state bit for bit, its ten finiteness checks folded into one
    /// branch; a refused sample is handed to `step` itself (ξ untouched until then), so
    /// the error is the one `step` gives.
    #[cfg(feature = "std")] // only the simulator's loop uses it
    #[inline(always)]
    pub(crate) fn step_fast(
        &mut self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>> {
        if !self.started {
            // ξ(0) = −l z2(0): once a run, by `step` itself
            return refused(|| self.step(delta_cmd, z1, z2));
        }
        let lz2 = self.l.component_mul(z2);
        let xi = self.xi;
        let f2_hat = xi + lz2;
        let u_c = self.fb.law(delta_cmd, z1, z2, &f2_hat);
        let drive = lz2 - self.fb.a2.component_mul(z2) + self.fb.b2.component_mul(&u_c);
        let xi_next = self.decay.component_mul(&xi) - self.one_m_decay.component_mul(&drive);
        if !all_finite(&[*delta_cmd, *z1, *z2, u_c, xi_next]) {
            return refused(|| self.step(delta_cmd, z1, z2));
        }
        self.xi = xi_next;
        Ok(FastOutput { u_c, f2_hat })
    }
}

/// The fast laws' `step_fast` behind a static call: the simulator's substep loop is
/// compiled once per law. Matching on the law every substep merged the two laws'
/// outputs through the stack, a store-to-load forwarding that failed every substep in
/// the Python extension's build (docs/performance.md).
#[cfg(feature = "std")]
pub(crate) trait StepFast<T: Real> {
    fn step_fast(
        &mut self,
        delta_cmd: &Vector2<T>,
        z1: &Vector2<T>,
        z2: &Vector2<T>,
    ) -> Result<FastOutput<T>>;
}

/// Each law's `StepFast` is its own `step_fast`.
macro_rules! step_fast_is_own {
    ($($law:ident),*) => {$(
        #[cfg(feature = "std")]
        impl<T: Real> StepFast<T> for $law<T> {
            #[inline(always)]
            fn step_fast(
                &mut self,
                cmd: &Vector2<T>,
                z1: &Vector2<T>,
                z2: &Vector2<T>,
            ) -> Result<FastOutput<T>> {
                $law::step_fast(self, cmd, z1, z2)
            }
        }
    )*};
}
step_fast_is_own!(ServoFeedback, Dob);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Gains;

    fn params() -> FastParams<f64> {
        FastParams::from_gains(&Gains::DEFAULT, Servo::TABLE1, 0.0005)
    }

    /// Exact ZOH step of the servo δ̈ = −a δ̇ + b u + d with u, d held.
    fn servo_exact(a: f64, b: f64, u: f64, d: f64, z1: f64, z2: f64, h: f64) -> (f64, f64) {
        let w = (b * u + d) / a; // steady rate
        let e = (-a * h).exp();
        let z2n = w + (z2 - w) * e;
        let z1n = z1 + w * h + (z2 - w) * (1.0 - e) / a;
        (z1n, z2n)
    }

    /// Runs the closed servo loop with a constant disturbance `d`, the plant stepped
    /// exactly; calls `f(k, f2_hat)` at every substep.
    fn closed_loop(
        p: &FastParams<f64>,
        d: Vector2<f64>,
        cmd: Vector2<f64>,
        n: usize,
        mut f: impl FnMut(usize, Vector2<f64>),
    ) -> Vector2<f64> {
        let mut dob = Dob::new(p).unwrap();
        let (mut z1, mut z2) = (Vector2::zeros(), Vector2::<f64>::zeros());
        for k in 0..n {
            let out = dob.step(&cmd, &z1, &z2).unwrap();
            f(k, out.f2_hat);
            for i in 0..2 {
                let (n1, n2) = servo_exact(
                    p.servo.a2[i],
                    p.servo.b2[i],
                    out.u_c[i],
                    d[i],
                    z1[i],
                    z2[i],
                    p.tf,
                );
                z1[i] = n1;
                z2[i] = n2;
            }
        }
        z1 - cmd
    }

    #[test]
    fn observer_converges_to_a_constant_disturbance_at_rate_l() {
        // (25): for constant f2 the estimate error obeys ė = −l e whatever u_c does, so
        // e(t) = e^{−l t} e(0). The ZOH observer holds z2 over a substep, which adds
        // about (l T_f / 2)·δ̈ per unit time: with T_f = 1 µs and δ_cmd = 0 the discrete
        // error follows e^{−l t} e(0) to 1e-3 of e(0).
        let mut p = params();
        p.tf = 1e-6;
        let d = Vector2::new(10.0, -5.0);
        let mut worst: f64 = 0.0;
        closed_loop(&p, d, Vector2::zeros(), 5000, |k, f2_hat| {
            let t = k as f64 * p.tf;
            for i in 0..2 {
                let expect = d[i] * (-p.l[i] * t).exp();
                worst = worst.max(((d[i] - f2_hat[i]) - expect).abs() / d[i].abs());
            }
        });
        assert!(
            worst < 1e-3,
            "estimate error departs from e^(-l t) by {worst}"
        );
        // At the default T_f = 0.5 ms the estimate still converges to the disturbance
        // (within 1 s, paced by the slower fast pole, −48 rad/s) and cancels it: δ settles
        // on δ_cmd.
        let p = params();
        let mut last = Vector2::zeros();
        let offset = closed_loop(&p, d, Vector2::new(0.02, -0.01), 2000, |_, f| last = f);
        assert!((last - d).norm() < 1e-9 * d.norm(), "{last:?}");
        assert!(offset.norm() < 1e-9, "{offset:?}");
    }

    #[test]
    fn the_estimate_is_the_next_step_f2_hat_before_the_first_step_and_after_reset() {
        let mut dob = Dob::new(&params()).unwrap();
        let (cmd, z1, z2) = (
            Vector2::new(0.01, 0.0),
            Vector2::zeros(),
            Vector2::new(0.1, -0.05),
        );
        for _ in 0..2 {
            assert_eq!(dob.estimate(&z2), Vector2::zeros());
            assert_eq!(dob.step(&cmd, &z1, &z2).unwrap().f2_hat, Vector2::zeros());
            let after = dob.estimate(&z2);
            assert_eq!(after, dob.step(&cmd, &z1, &z2).unwrap().f2_hat);
            assert_ne!(after, Vector2::zeros());
            dob.reset();
        }
    }

    #[test]
    fn baseline_leaves_a_steady_offset_under_a_bias() {
        // Without observer the bias d gives δ − δ_cmd = −d ε² / c1 (from (23) at rest).
        let p = params();
        let mut fb = ServoFeedback::new(&p).unwrap();
        let d = Vector2::new(10.0, -5.0);
        let (mut z1, mut z2) = (Vector2::zeros(), Vector2::<f64>::zeros());
        let cmd = Vector2::new(0.0, 0.0);
        for _ in 0..20_000 {
            let out = fb.step(&cmd, &z1, &z2).unwrap();
            for i in 0..2 {
                let (n1, n2) = servo_exact(
                    p.servo.a2[i],
                    p.servo.b2[i],
                    out.u_c[i],
                    d[i],
                    z1[i],
                    z2[i],
                    p.tf,
                );
                z1[i] = n1;
                z2[i] = n2;
            }
        }
        for i in 0..2 {
            let expect = d[i] * p.eps * p.eps / p.c1[i];
            assert!(
                (z1[i] - expect).abs() < 1e-6 * expect.abs(),
                "{i}: {} vs {expect}",
                z1[i]
            );
        }
    }

    #[cfg(feature = "std")] // step_fast is the simulator's
    #[test]
    fn the_fast_steps_are_the_checked_steps_bit_for_bit() {
        // Outputs, state and errors alike, on ordinary samples and on the refused ones:
        // non-finite inputs (∞ clipped to a finite u_c by u_max too) and overflows.
        let mut p = params();
        p.u_max = Some([2.0, 3.0]);
        let (big, inf, nan) = (1e300, f64::INFINITY, f64::NAN);
        let mut dob = (Dob::new(&p).unwrap(), Dob::new(&params()).unwrap());
        let mut fb = ServoFeedback::new(&params()).unwrap();
        for k in 0..400 {
            let x = k as f64;
            let mut cmd = Vector2::new((0.3 * x).sin() * 0.1, (0.7 * x).cos() * 0.05);
            let mut z1 = Vector2::new((0.2 * x).cos() * 0.1, (0.9 * x).sin() * 0.1);
            let mut z2 = Vector2::new((1.1 * x).sin() * 3.0, (0.4 * x).cos() * 2.0);
            match k % 10 {
                3 => z1[k % 2] = [inf, nan][k / 10 % 2],
                5 => z2[k % 2] = [-inf, big][k / 10 % 2],
                7 => cmd[k % 2] = [nan, -big][k / 10 % 2],
                _ => {}
            }
            // as text: an error's NaN value is not equal to itself
            let same = |a: &Result<FastOutput<f64>>, b: &Result<FastOutput<f64>>| {
                assert_eq!(format!("{a:?}"), format!("{b:?}"), "{k}")
            };
            for d in [&mut dob.0, &mut dob.1] {
                let mut slow = *d;
                let want = slow.step(&cmd, &z1, &z2);
                same(&d.step_fast(&cmd, &z1, &z2), &want);
                assert_eq!(*d, slow, "{k}");
            }
            same(&fb.step_fast(&cmd, &z1, &z2), &fb.step(&cmd, &z1, &z2));
        }
    }

    #[test]
    fn refuses_bad_inputs_without_changing_state() {
        let mut dob = Dob::new(&params()).unwrap();
        let z = Vector2::zeros();
        dob.step(&z, &z, &z).unwrap();
        let before = dob;
        assert!(dob.step(&Vector2::new(f64::NAN, 0.0), &z, &z).is_err());
        assert_eq!(dob, before);
        let mut p = params();
        p.l[1] = -1.0;
        assert!(Dob::new(&p).is_err());
        let mut p = params();
        p.tf = 0.0;
        assert!(Dob::new(&p).is_err());
    }
}
