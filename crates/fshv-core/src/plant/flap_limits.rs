//! Physical flap limits of the plant servo (MODEL.md §12): a deflection stop δ_max and a
//! rate limit δ̇_max per surface (rudder, aileron). `no_std`, heap-free, generic over
//! `f32`/`f64`. These are the *plant's* limits; the controllers' own `delta_max`/`u_max`
//! (anti-windup) are a separate setting.
//!
//! After every servo substep (MODEL.md §9 step 2) the servo state is projected:
//!
//! ```text
//! δ̇ ← clamp(δ̇, −δ̇_max, δ̇_max)
//! if |δ| ≥ δ_max: δ ← sign(δ) δ_max, and δ̇ ← 0 when sign(δ̇) = sign(δ)   (inelastic stop)
//! ```
//!
//! With no limit set the projection touches nothing (bit for bit the scheme of §9); a
//! non-finite δ or δ̇ passes through unchanged, so a diverging run still shows as
//! non-finite. [`LimitCounters`] accumulates §12's per-run metrics from the projected
//! state of every substep.
use crate::error::{check, Result};
use crate::real::{c, to_f64, Real};
use nalgebra::Vector2;

/// Names of the limit metrics, in [`LimitMetrics::to_array`] order.
pub const LIMIT_METRIC_NAMES: [&str; 6] = [
    "stop_fraction_r",
    "stop_fraction_a",
    "rate_limit_fraction_r",
    "rate_limit_fraction_a",
    "max_delta_rate_r_deg_s",
    "max_delta_rate_a_deg_s",
];

/// The plant servo's optional limits per surface `[rudder, aileron]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlapLimits<T = f64> {
    /// Deflection stop δ_max > 0 per surface, rad (None: no stop).
    pub delta_max: Option<[T; 2]>,
    /// Rate limit δ̇_max > 0 per surface, rad/s (None: no rate limit).
    pub rate_max: Option<[T; 2]>,
}

impl FlapLimits<f64> {
    /// No limits: the ideal servo of MODEL.md §3 (the default).
    pub const NONE: FlapLimits<f64> = FlapLimits {
        delta_max: None,
        rate_max: None,
    };

    /// MODEL.md §12's \[assumed\] "typical" limits: δ_max = (25°, 15°),
    /// δ̇_max = (30°/s, 30°/s) (rudder, aileron).
    pub const TYPICAL: FlapLimits<f64> = FlapLimits {
        delta_max: Some([25.0 * DEG, 15.0 * DEG]),
        rate_max: Some([30.0 * DEG, 30.0 * DEG]),
    };
}

const DEG: f64 = core::f64::consts::PI / 180.0;

impl Default for FlapLimits<f64> {
    fn default() -> Self {
        Self::NONE
    }
}

/// What the projection did to one substep's state, per surface `[rudder, aileron]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Projection {
    /// |δ| = δ_max after the projection (the flap is at its stop).
    pub at_stop: [bool; 2],
    /// |δ̇| > δ̇_max before the projection (the rate clamp acted).
    pub rate_clamped: [bool; 2],
}

impl<T: Real> FlapLimits<T> {
    /// Every given value finite and > 0; the error names the field bare, e.g.
    /// `delta_max[0] (rudder)`; the simulator scopes it as `plant_limits.delta_max[0]
    /// (rudder)` ([`Error::in_scope`](crate::Error::in_scope)).
    pub fn validate(&self) -> Result<()> {
        const DELTA: [&str; 2] = ["delta_max[0] (rudder)", "delta_max[1] (aileron)"];
        const RATE: [&str; 2] = ["rate_max[0] (rudder)", "rate_max[1] (aileron)"];
        for (names, values, unit) in [
            (DELTA, self.delta_max, "finite and > 0 (rad)"),
            (RATE, self.rate_max, "finite and > 0 (rad/s)"),
        ] {
            if let Some(v) = values {
                for i in 0..2 {
                    check(names[i], to_f64(v[i]), v[i] > T::zero(), unit)?;
                }
            }
        }
        Ok(())
    }

    /// No limit set: [`project`](Self::project) is the identity.
    #[inline]
    pub fn is_none(&self) -> bool {
        self.delta_max.is_none() && self.rate_max.is_none()
    }

    /// Projects the servo state (δ in rad, δ̇ in rad/s, per surface) onto the limits,
    /// in place, exactly as MODEL.md §12 writes it; returns what acted. Call it after
    /// every servo substep, before the state is used (logged, sampled, or held for the
    /// vessel's RK4 stages). A loop that projects every substep takes the
    /// [`bounds`](Self::bounds) once and projects with those (the same projection).
    #[inline]
    pub fn project(&self, delta: &mut Vector2<T>, delta_rate: &mut Vector2<T>) -> Projection {
        self.bounds().project(delta, delta_rate)
    }

    /// The limits as the bounds the projection compares with, +∞ where none is set.
    #[inline]
    pub fn bounds(&self) -> LimitBounds<T> {
        let inf = T::one() / T::zero();
        let or_inf = |v: Option<[T; 2]>| Vector2::from(v.unwrap_or([inf; 2]));
        LimitBounds {
            stop: or_inf(self.delta_max),
            rate: or_inf(self.rate_max),
        }
    }

    /// The same limits in another scalar type.
    pub fn cast<U: Real>(&self) -> FlapLimits<U> {
        let f = |a: [T; 2]| [c::<U>(to_f64(a[0])), c::<U>(to_f64(a[1]))];
        FlapLimits {
            delta_max: self.delta_max.map(f),
            rate_max: self.rate_max.map(f),
        }
    }
}

/// [`FlapLimits`] as the bounds of the projection, per surface: δ_max and δ̇_max, +∞ where
/// the limit is not set. Without an `Option` to look into, the projection is a few
/// compares and selects per surface, inlined into the servo substep's latency-bound path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitBounds<T = f64> {
    stop: Vector2<T>,
    rate: Vector2<T>,
}

impl<T: Real> LimitBounds<T> {
    /// [`FlapLimits::project`]: MODEL.md §12's projection, bit for bit as written there.
    /// In most substeps of most runs no limit acts: then four compares (and one branch,
    /// well predicted) leave the state as it is, adding next to nothing to the servo
    /// substep's latency-bound path; the projection proper runs only where a limit may
    /// act ([`may_act`](Self::may_act)).
    #[inline(always)]
    pub fn project(&self, delta: &mut Vector2<T>, delta_rate: &mut Vector2<T>) -> Projection {
        if self.may_act(delta, delta_rate) {
            self.project_acting(delta, delta_rate)
        } else {
            Projection::default()
        }
    }

    /// Whether a limit may act on the state: some |δ̇| > δ̇_max or |δ| ≥ δ_max. A NaN
    /// compares false (left as it is, as the projection leaves it); ±∞ compares true (the
    /// projection then leaves it as it is). False means the projection is the identity.
    #[inline(always)]
    pub fn may_act(&self, delta: &Vector2<T>, delta_rate: &Vector2<T>) -> bool {
        // `|`, not `||`: the compares side by side (one vector compare a pair), one
        // branch on their union
        let (d, r) = (delta.abs(), delta_rate.abs());
        let rate = [self.rate[0] < r[0], self.rate[1] < r[1]];
        let stop = [self.stop[0] <= d[0], self.stop[1] <= d[1]];
        (rate[0] | rate[1]) | (stop[0] | stop[1])
    }

    /// The projection where a limit may act. With m the bound, +∞ for none: the rate
    /// clamp acts iff m < |δ̇| < ∞ (a NaN fails both compares, ±∞ the second: a
    /// non-finite δ̇ is left as it is) and gives ±m = sign(δ̇) m; the stop acts iff
    /// m ≤ |δ| < ∞ and gives sign(δ) m; there a rate of δ's sign (not ±0, not NaN) is
    /// zeroed. The clamp keeps δ̇'s sign (and leaves ±0 and NaN as they are), so whether
    /// the rate points into the stop is read off the unclamped δ̇.
    /// Called alone, where [`may_act`](Self::may_act) is true (the simulator's substep
    /// checks that itself, with its own shortcut for a plant without limits).
    #[inline(always)]
    pub(crate) fn project_acting(
        &self,
        delta: &mut Vector2<T>,
        delta_rate: &mut Vector2<T>,
    ) -> Projection {
        let (zero, inf) = (T::zero(), T::one() / T::zero());
        let mut out = Projection::default();
        for i in 0..2 {
            let (d, r, md, mr) = (delta[i], delta_rate[i], self.stop[i], self.rate[i]);
            let (ad, ar) = (d.abs(), r.abs());
            let clamped = (mr < ar) & (ar < inf);
            let at_stop = (md <= ad) & (ad < inf);
            let into = ((r > zero) & (d > zero)) | ((r < zero) & (d < zero));
            let r = if clamped { mr.copysign(r) } else { r };
            delta_rate[i] = if at_stop & into { zero } else { r };
            delta[i] = if at_stop { md.copysign(d) } else { d };
            out.rate_clamped[i] = clamped;
            out.at_stop[i] = at_stop;
        }
        out
    }
}

/// The limit metrics of one run (MODEL.md §12), per surface `_r` (rudder), `_a` (aileron).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitMetrics {
    /// Share of substeps ending at the rudder's deflection stop.
    pub stop_fraction_r: f64,
    /// Share of substeps ending at the aileron's deflection stop.
    pub stop_fraction_a: f64,
    /// Share of substeps in which the rudder's rate clamp acted.
    pub rate_limit_fraction_r: f64,
    /// Share of substeps in which the aileron's rate clamp acted.
    pub rate_limit_fraction_a: f64,
    /// max |δ̇_R| after the projection, deg/s.
    pub max_delta_rate_r_deg_s: f64,
    /// max |δ̇_A| after the projection, deg/s.
    pub max_delta_rate_a_deg_s: f64,
}

impl LimitMetrics {
    /// Values in [`LIMIT_METRIC_NAMES`] order.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.stop_fraction_r,
            self.stop_fraction_a,
            self.rate_limit_fraction_r,
            self.rate_limit_fraction_a,
            self.max_delta_rate_r_deg_s,
            self.max_delta_rate_a_deg_s,
        ]
    }
}

/// Per-run counts of the projection's effect, from the state at the end of each substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitCounters {
    /// Substeps recorded.
    pub substeps: u64,
    /// Substeps ending at the deflection stop, per surface.
    pub at_stop: [u64; 2],
    /// Substeps in which the rate clamp acted, per surface.
    pub rate_clamped: [u64; 2],
    /// max |δ̇| after the projection, per surface, rad/s (NaN values are skipped, as
    /// `f64::max` does; a non-finite state stops the run anyway).
    pub max_rate: [f64; 2],
}

impl LimitCounters {
    /// Nothing recorded yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records one substep: what [`FlapLimits::project`] returned and the projected δ̇
    /// (rad/s). Call it once per substep, with or without limits.
    #[inline(always)]
    pub fn record<T: Real>(&mut self, p: &Projection, delta_rate: &Vector2<T>) {
        self.substeps += 1;
        self.record_projection(p);
        self.record_unlimited(delta_rate);
    }

    /// Records what the projection did, alone: neither the substep (the caller counts
    /// them, as for [`record_unlimited`](Self::record_unlimited)) nor the max |δ̇| (that
    /// one records); nothing to record where [`LimitBounds::may_act`] is false.
    #[inline(always)]
    pub fn record_projection(&mut self, p: &Projection) {
        for i in 0..2 {
            self.at_stop[i] += u64::from(p.at_stop[i]);
            self.rate_clamped[i] += u64::from(p.rate_clamped[i]);
        }
    }

    /// Records the max |δ̇| of one substep alone: without limits, or where no limit acted
    /// (else with [`record_projection`](Self::record_projection)), nothing else can change;
    /// the caller, who knows how many substeps it took, sets [`substeps`](Self::substeps)
    /// (the simulator's path, at least cost).
    #[inline(always)]
    pub fn record_unlimited<T: Real>(&mut self, delta_rate: &Vector2<T>) {
        for i in 0..2 {
            // `f64::max` without its NaN handling: `>` skips a NaN as it does (max_rate is
            // never NaN), and both are +0 when equal at 0 (an |x|)
            let r = to_f64(delta_rate[i]).abs();
            self.max_rate[i] = if r > self.max_rate[i] {
                r
            } else {
                self.max_rate[i]
            };
        }
    }

    /// The metrics so far (fractions 0 when nothing was recorded).
    pub fn metrics(&self) -> LimitMetrics {
        let n = self.substeps.max(1) as f64;
        LimitMetrics {
            stop_fraction_r: self.at_stop[0] as f64 / n,
            stop_fraction_a: self.at_stop[1] as f64 / n,
            rate_limit_fraction_r: self.rate_clamped[0] as f64 / n,
            rate_limit_fraction_a: self.rate_clamped[1] as f64 / n,
            max_delta_rate_r_deg_s: self.max_rate[0] / DEG,
            max_delta_rate_a_deg_s: self.max_rate[1] / DEG,
        }
    }
}
