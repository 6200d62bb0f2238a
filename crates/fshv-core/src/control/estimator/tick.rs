//! One slow tick of MODEL.md §17 (steps 1–3 of the [module](super) docs): the gated
//! correction, the prediction over the stored δ̂ for the controller, the advance of the
//! kept estimate and its covariance; and the tick's AVX build, chosen at construction
//! when the CPU has it (the wider registers halve the covariance kernels' instructions).
use super::covariance::{check_covariance, check_state, max_abs_diff, propagate};
use super::{cols, filter, EstimatorOutput, SlowEstimator, CHANNEL, MAX_DELAY};
use crate::control::VesselMeasurement;
use crate::error::{finite, Error, Result};
use crate::real::Real;
use nalgebra::Vector2;

impl<T: Real> SlowEstimator<T> {
    /// [`correct_and_predict`](Self::correct_and_predict).
    #[inline(always)]
    pub(super) fn correct_and_predict_in(
        &mut self,
        y: &VesselMeasurement<T>,
    ) -> Result<EstimatorOutput<T>> {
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
        let p = self.p.get();
        let (nu, kept) = filter::innovations(&x, p, &self.m.r, &y, self.par.gate);
        let rejected = [!kept[0], !kept[1], !kept[2], !kept[3]];
        if self.steady && kept == [true; 4] {
            x = filter::add_gain(&x, &self.steady_gain, &nu);
            check_state(&x)?;
            return self.predict_and_keep(x, rejected, true);
        }
        // the recursion: P⁺ is committed once nothing else can fail
        let k = filter::gain(p, &self.m.r, kept)?;
        x = filter::add_gain(&x, &k, &nu);
        check_state(&x)?;
        let (p, post) = self.p.split();
        filter::joseph(p, &k, &self.m.r, self.zeros.r, post);
        check_covariance(post)?;
        let out = self.predict_and_keep(x, rejected, true)?;
        self.p.commit();
        self.steady = false;
        Ok(out)
    }

    /// The end of step 2: the corrected kept estimate `x` predicted over the stored δ̂
    /// for the controller; on success `x` is kept and step 3 is due.
    #[inline(always)]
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

    /// [`advance`](Self::advance).
    #[inline(always)]
    pub(super) fn advance_in(&mut self, delta_hat: &Vector2<T>) -> Result<()> {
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
            let (p, prior) = self.p.split();
            propagate(cols(&m.a_d), p, cols(&m.q_d), self.zeros.a, prior);
            check_covariance(prior)?;
            if self.fixed_point && max_abs_diff(prior, cols(&m.p_inf)) <= self.steady_tol {
                self.p.set(cols(&m.p_inf));
                self.steady = true;
            } else {
                self.p.commit();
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

    /// [`correct_and_predict_in`](Self::correct_and_predict_in) compiled for AVX.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    pub(super) unsafe fn correct_and_predict_avx(
        &mut self,
        y: &VesselMeasurement<T>,
    ) -> Result<EstimatorOutput<T>> {
        self.correct_and_predict_in(y)
    }

    /// [`advance_in`](Self::advance_in) compiled for AVX.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    pub(super) unsafe fn advance_avx(&mut self, delta_hat: &Vector2<T>) -> Result<()> {
        self.advance_in(delta_hat)
    }
}
