//! The simulated hardware (MODEL.md §9 steps 2–3): the vessel of eqs. (1)–(8) in its
//! sea, advanced by RK4 over T_s, and the flap servos of eq. (11), advanced by RK4 over
//! T_f with d2 at the stage times. The parts it applies, the flap limits (MODEL.md §12),
//! are the [`plant`](crate::plant) layer's; this is their stepping by the scheme, so it
//! is the simulator's.
use super::{RunOptions, ServoDisturbance, Simulator};
use crate::control::VesselMeasurement;
use crate::error::{check, Result};
use crate::model::{Servo, VesselModel};
use crate::plant::flap_limits::{LimitBounds, LimitCounters, LimitMetrics};
use crate::sea::{PartialMoment, WaveField};
use nalgebra::{SVector, Vector2};

/// The simulated hardware of one run: the vessel in its sea and the flap servos with
/// their disturbance d2 — MODEL.md §9 steps 2–3, without controllers. A firmware-style
/// loop drives it as it would drive the vessel: at each slow tick read
/// [`sensors`](Self::sensors); at each of the m fast substeps read [`flaps`](Self::flaps)
/// and write a command with [`servo_substep`](Self::servo_substep) (one RK4 step of T_f,
/// u_c held, d2 at the stage times); then [`vessel_step`](Self::vessel_step) advances the
/// vessel by one RK4 step of T_s, its stages using δ at t_k, t_k + T_s/2 (twice) and
/// t_k + T_s from the servo's run and the waves at every stage. The servo state is
/// projected onto the configuration's `plant_limits` after every substep (MODEL.md §12).
#[derive(Debug, Clone)]
pub struct Plant<'a> {
    vessel: &'a VesselModel<f64>,
    servo: Servo,
    step: ServoStep,
    field: &'a WaveField,
    dist: ServoDisturbance,
    /// d2 has no sinusoid (both amplitudes 0): its bias at every stage time.
    dist_held: bool,
    ts: f64,
    tf: f64,
    pub(super) m: usize,
    k: usize,
    j: usize,
    x: SVector<f64, 6>,
    z1: Vector2<f64>,
    z2: Vector2<f64>,
    delta_start: Vector2<f64>,
    delta_mid: Vector2<f64>,
    /// τ_w at t_k with sin/cos ψ(t_k): RK4's first stage and the log's sample.
    stage1: Stage,
    /// The servo's physical limits (MODEL.md §12), projected after every substep.
    limits: LimitBounds<f64>,
    /// Some limit is set (else the projection is skipped).
    limited: bool,
    /// What the projection did, over the substeps taken.
    counters: LimitCounters,
}

/// What a vessel RK4 stage needs of ψ and the waves, computed once per stage.
#[derive(Debug, Clone, Copy)]
struct Stage {
    sc_psi: (f64, f64),
    tau: Vector2<f64>,
}

impl<'a> Plant<'a> {
    /// The plant of `sim` (its `plant_vessel`, `plant_servo`, T_s and m) in the waves of
    /// `field`, from the initial state and with the servo disturbance of `o`; the servo
    /// starts at rest at δ = 0.
    pub fn new(sim: &'a Simulator, field: &'a WaveField, o: &RunOptions) -> Result<Self> {
        sim.check_options(o)?;
        let cfg = &sim.cfg;
        let i = o.initial;
        Ok(Self {
            vessel: &sim.plant,
            servo: cfg.plant_servo,
            step: ServoStep::new(&cfg.plant_servo, cfg.slow_dt / cfg.fast_substeps as f64),
            field,
            dist: o.disturbance,
            dist_held: o.disturbance.amplitude == [0.0; 2],
            ts: cfg.slow_dt,
            tf: cfg.slow_dt / cfg.fast_substeps as f64,
            m: cfg.fast_substeps,
            k: 0,
            j: 0,
            x: SVector::<f64, 6>::from([i.roll, i.yaw, i.roll_rate, i.yaw_rate, 0.0, 0.0]),
            z1: Vector2::zeros(),
            z2: Vector2::zeros(),
            delta_start: Vector2::zeros(),
            delta_mid: Vector2::zeros(),
            stage1: Stage {
                sc_psi: (0.0, 0.0),
                tau: Vector2::zeros(),
            },
            limits: cfg.plant_limits.bounds(),
            limited: !cfg.plant_limits.is_none(),
            counters: LimitCounters::new(),
        }
        .with_stage1())
    }

    fn with_stage1(mut self) -> Self {
        self.stage1 = self.stage(self.tick_time(), &self.x);
        self
    }

    /// t_k = k T_s, the current slow tick's time, s.
    #[inline]
    pub fn tick_time(&self) -> f64 {
        self.k as f64 * self.ts
    }

    /// t_k + j T_f, the current fast substep's time, s.
    #[inline]
    pub fn time(&self) -> f64 {
        self.tick_time() + self.j as f64 * self.tf
    }

    /// The vessel state [φ, ψ, p, r, X, Y] at t_k.
    #[inline]
    pub fn state(&self) -> &SVector<f64, 6> {
        &self.x
    }

    /// What the vessel's sensors read at t_k.
    #[inline]
    pub fn sensors(&self) -> VesselMeasurement<f64> {
        let x = &self.x;
        VesselMeasurement {
            roll: x[0],
            yaw: x[1],
            roll_rate: x[2],
            yaw_rate: x[3],
        }
    }

    /// What the flap drives read now: deflections δ (rad) and rates δ̇ (rad/s).
    #[inline]
    pub fn flaps(&self) -> (Vector2<f64>, Vector2<f64>) {
        (self.z1, self.z2)
    }

    /// τ_w at t_k on the vessel at t_k, N·m.
    #[inline]
    pub fn wave_moment(&self) -> Vector2<f64> {
        self.stage1.tau
    }

    /// sin/cos ψ and τ_w of a stage: ψ's sine and cosine serve both the waves and the
    /// kinematics (one pair of libm calls, not two).
    #[inline(always)]
    fn stage(&self, t: f64, x: &SVector<f64, 6>) -> Stage {
        let sc_psi = x[1].sin_cos();
        Stage {
            sc_psi,
            tau: self.field.moment_sc(t, x[4], x[5], sc_psi),
        }
    }

    #[inline(always)]
    fn derivative(&self, x: &SVector<f64, 6>, delta: &Vector2<f64>, s: &Stage) -> SVector<f64, 6> {
        self.vessel.derivative_sc(x, delta, &s.tau, s.sc_psi)
    }

    /// Applies `u_c` to the servos for one fast substep. At most m per tick.
    #[inline(always)]
    pub fn servo_substep(&mut self, u_c: &Vector2<f64>) -> Result<()> {
        check(
            "plant servo substep",
            self.j as f64,
            self.j < self.m,
            "fewer than fast_substeps in this tick: call vessel_step",
        )?;
        self.servo_substep_unchecked(u_c);
        Ok(())
    }

    /// [`servo_substep`](Self::servo_substep) for a caller that takes at most m
    /// substeps a tick by construction (the engine's loop).
    #[inline(always)]
    pub(super) fn servo_substep_unchecked(&mut self, u_c: &Vector2<f64>) {
        if self.j == 0 {
            self.delta_start = self.z1;
        }
        let bu = Vector2::new(self.servo.b2[0] * u_c[0], self.servo.b2[1] * u_c[1]);
        let d = &self.dist;
        let (g0, gm, g1) = if self.dist_held {
            // d2 = bias at every stage time: `d.at` would return it as it is
            let g = bu + Vector2::new(d.bias[0], d.bias[1]);
            (g, g, g)
        } else {
            let (t, h) = (self.time(), self.tf);
            (bu + d.at(t), bu + d.at(t + 0.5 * h), bu + d.at(t + h))
        };
        let (mut z1, mut z2) = self.step.apply(&self.z1, &self.z2, &g0, &gm, &g1);
        // MODEL.md §12: the stops and rate limits act on the state every later use sees
        // (the next substep, δ at t_k + T_s/2 and t_k + T_s for the vessel, the logs).
        // Where no limit acts (most substeps), nothing but the max |δ̇| to record.
        // `limited` first: without limits the check itself is skipped (13 instructions a
        // substep of every ideal run), though no +∞ bound could act
        if self.limited && self.limits.may_act(&z1, &z2) {
            let p = self.limits.project_acting(&mut z1, &mut z2);
            self.counters.record_projection(&p);
        }
        self.counters.record_unlimited(&z2);
        self.z1 = z1;
        self.z2 = z2;
        self.j += 1;
        if self.j == self.m / 2 {
            self.delta_mid = self.z1;
        }
    }

    /// MODEL.md §12's per-run limit metrics over the substeps taken so far (0 fractions
    /// without limits; the max |δ̇| is reported either way).
    pub fn limit_metrics(&self) -> LimitMetrics {
        let mut c = self.counters;
        c.substeps = (self.k * self.m + self.j) as u64; // the substeps taken
        c.metrics()
    }

    /// Exactly m servo substeps taken in this tick (else the vessel may not step).
    #[inline(always)]
    fn check_substeps_taken(&self) -> Result<()> {
        check(
            "plant servo substeps",
            self.j as f64,
            self.j == self.m,
            "fast_substeps servo substeps before each vessel step",
        )
    }

    /// Advances the vessel from t_k to t_{k+1}, after exactly m servo substeps.
    #[inline(always)]
    pub fn vessel_step(&mut self) -> Result<()> {
        self.check_substeps_taken()?;
        let (x, t) = (self.x, self.tick_time());
        let (h, h2) = (self.ts, 0.5 * self.ts);
        let k1 = self.derivative(&x, &self.delta_start, &self.stage1);
        let x2 = x + k1 * h2;
        let k2 = self.derivative(&x2, &self.delta_mid, &self.stage(t + h2, &x2));
        let x3 = x + k2 * h2;
        let k3 = self.derivative(&x3, &self.delta_mid, &self.stage(t + h2, &x3));
        let x4 = x + k3 * h;
        let k4 = self.derivative(&x4, &self.z1, &self.stage(t + h, &x4));
        self.x = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        self.k += 1;
        self.j = 0;
        self.stage1 = self.stage(self.tick_time(), &self.x);
        Ok(())
    }
}

/// A vessel state or its derivative.
type State = SVector<f64, 6>;

/// What [`Plant::vessel_step`] can compute while the servo substeps run: stage 2 (at
/// t_k + T_s/2 from δ at t_k) from the first substep on, stage 3 (from δ at t_k + T_s/2)
/// from the m/2-th; their wave sums a chunk per substep ([`Plant::ahead_step`]). The
/// sums are throughput-bound and the substeps latency-bound, so the CPU overlaps them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ahead {
    k1: SVector<f64, 6>,
    x2: SVector<f64, 6>,
    sc2: (f64, f64),
    /// Stage 2's sums, then stage 3's.
    sum: PartialMoment,
    s2: Option<Stage>,
    /// k2, x3 and sin/cos ψ(x3), once stage 3 is begun.
    k2x3: Option<(State, State, (f64, f64))>,
    s3: Option<Stage>,
}

impl Plant<'_> {
    /// Some wave components (else there is no wave sum to compute [`Ahead`]).
    #[inline(always)]
    pub(super) fn has_waves(&self) -> bool {
        !self.field.is_empty()
    }

    /// [`Ahead`] begun after the tick's first substep (δ at t_k is then known).
    #[inline(always)]
    pub(super) fn ahead_begin(&self) -> Ahead {
        let (x, t, h2) = (self.x, self.tick_time(), 0.5 * self.ts);
        let k1 = self.derivative(&x, &self.delta_start, &self.stage1);
        let x2 = x + k1 * h2;
        let sc2 = x2[1].sin_cos();
        Ahead {
            k1,
            x2,
            sc2,
            sum: self.field.moment_begin(t + h2, x2[4], x2[5], sc2),
            s2: None,
            k2x3: None,
            s3: None,
        }
    }

    /// One chunk of `a`'s wave sums, or stage 3 begun once stage 2 is done and δ at
    /// t_k + T_s/2 is known (j ≥ m/2: the substep that sets it is taken; m is even).
    #[inline(always)]
    pub(super) fn ahead_step(&self, a: &mut Ahead) {
        if a.s3.is_some() {
            return;
        }
        if let Some(s2) = a.s2 {
            if a.k2x3.is_none() {
                if self.j < self.m / 2 {
                    return;
                }
                let k2 = self.derivative(&a.x2, &self.delta_mid, &s2);
                let x3 = self.x + k2 * (0.5 * self.ts);
                let sc3 = x3[1].sin_cos();
                let t = self.tick_time() + 0.5 * self.ts;
                a.sum = self.field.moment_begin(t, x3[4], x3[5], sc3);
                a.k2x3 = Some((k2, x3, sc3));
            }
        }
        if self.field.moment_advance(&mut a.sum) {
            let tau = self.field.moment_finish(a.sum);
            match a.k2x3 {
                None => {
                    a.s2 = Some(Stage { sc_psi: a.sc2, tau });
                }
                Some((_, _, sc3)) => a.s3 = Some(Stage { sc_psi: sc3, tau }),
            }
        }
    }

    /// [`vessel_step`](Self::vessel_step) with stages 2 and 3 from `a` (finished here if
    /// the substeps did not): the same arithmetic, so the same state.
    #[inline(always)]
    pub(super) fn vessel_step_ahead(&mut self, a: &mut Ahead) -> Result<()> {
        self.check_substeps_taken()?;
        // what the substeps left of the sums
        let (s3, k2, x3) = loop {
            if let (Some(s3), Some((k2, x3, _))) = (a.s3, a.k2x3) {
                break (s3, k2, x3);
            }
            self.ahead_step(a);
        };
        let (x, t) = (self.x, self.tick_time());
        let h = self.ts;
        let k3 = self.derivative(&x3, &self.delta_mid, &s3);
        let x4 = x + k3 * h;
        let k4 = self.derivative(&x4, &self.z1, &self.stage(t + h, &x4));
        self.x = x + (a.k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        self.k += 1;
        self.j = 0;
        self.stage1 = self.stage(self.tick_time(), &self.x);
        Ok(())
    }
}

/// One RK4 step of T_f of the servo, δ̈ = −a2 δ̇ + g(t) with g = b2 u_c + d2 and u_c held,
/// written as the linear map it is: with g0, gm, g1 the forcing at the stage times t,
/// t + T_f/2 and t + T_f,
///
/// ```text
/// δ'  = δ + p·δ̇ + c0 g0 + cm gm + c1 g1,    δ̇' = q·δ̇ + f0 g0 + fm gm + f1 g1
/// ```
///
/// per surface, the coefficients being RK4's own (obtained by running its stages on unit
/// inputs). The same scheme as RK4 written out (the tests' `servo_rk4`) in another order of operations: a third of
/// the arithmetic on the simulator's latency-bound fast path.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ServoStep {
    p: Vector2<f64>,
    c: [Vector2<f64>; 3],
    q: Vector2<f64>,
    f: [Vector2<f64>; 3],
}

impl ServoStep {
    fn new(servo: &Servo, h: f64) -> Self {
        // RK4 of ż1 = z2, ż2 = −a z2 + g(t) from z1 = 0: returns (z1', z2').
        let rk4 = |a: f64, z2: f64, g: [f64; 3]| -> (f64, f64) {
            let h2 = 0.5 * h;
            let a1 = -a * z2 + g[0];
            let v2 = z2 + h2 * a1;
            let a2 = -a * v2 + g[1];
            let v3 = z2 + h2 * a2;
            let a3 = -a * v3 + g[1];
            let v4 = z2 + h * a3;
            let a4 = -a * v4 + g[2];
            (
                h / 6.0 * (z2 + 2.0 * (v2 + v3) + v4),
                z2 + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4),
            )
        };
        let mut st = ServoStep {
            p: Vector2::zeros(),
            c: [Vector2::zeros(); 3],
            q: Vector2::zeros(),
            f: [Vector2::zeros(); 3],
        };
        for i in 0..2 {
            let a = servo.a2[i];
            (st.p[i], st.q[i]) = rk4(a, 1.0, [0.0; 3]);
            for (s, g) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                .into_iter()
                .enumerate()
            {
                (st.c[s][i], st.f[s][i]) = rk4(a, 0.0, g);
            }
        }
        st
    }

    #[inline(always)]
    fn apply(
        &self,
        z1: &Vector2<f64>,
        z2: &Vector2<f64>,
        g0: &Vector2<f64>,
        gm: &Vector2<f64>,
        g1: &Vector2<f64>,
    ) -> (Vector2<f64>, Vector2<f64>) {
        let [c0, cm, c1] = &self.c;
        let [f0, fm, f1] = &self.f;
        (
            z1 + self.p.component_mul(z2)
                + c0.component_mul(g0)
                + cm.component_mul(gm)
                + c1.component_mul(g1),
            self.q.component_mul(z2)
                + f0.component_mul(g0)
                + fm.component_mul(gm)
                + f1.component_mul(g1),
        )
    }
}

/// One RK4 step of T_f of the servo with u_c held and d2 at the stage times, as MODEL.md
/// §9 writes it: the oracle of [`ServoStep`].
#[cfg(test)]
fn servo_rk4(
    servo: &Servo,
    dist: &ServoDisturbance,
    z1: Vector2<f64>,
    z2: Vector2<f64>,
    u: &Vector2<f64>,
    t: f64,
    h: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    let h2 = 0.5 * h;
    let dm = dist.at(t + h2);
    let a1 = servo.accel(&z2, u, &dist.at(t));
    let v2 = z2 + a1 * h2;
    let a2 = servo.accel(&v2, u, &dm);
    let v3 = z2 + a2 * h2;
    let a3 = servo.accel(&v3, u, &dm);
    let v4 = z2 + a3 * h;
    let a4 = servo.accel(&v4, u, &dist.at(t + h));
    let s = h / 6.0;
    (
        z1 + (z2 + (v2 + v3) * 2.0 + v4) * s,
        z2 + (a1 + (a2 + a3) * 2.0 + a4) * s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn servo_open_loop_step_matches_the_closed_form() {
        // δ̈ = −a δ̇ + b u from rest: δ̇ = (bu/a)(1 − e^{−at}), δ = (bu/a)(t − (1 − e^{−at})/a).
        let servo = Servo::TABLE1;
        let u = Vector2::new(0.3, -0.2);
        let (mut z1, mut z2) = (Vector2::zeros(), Vector2::zeros());
        let h = 0.0005;
        let dist = ServoDisturbance::default();
        for k in 0..2000 {
            let (a, b) = servo_rk4(&servo, &dist, z1, z2, &u, k as f64 * h, h);
            z1 = a;
            z2 = b;
        }
        let t = 1.0;
        for i in 0..2 {
            let (a, b) = (servo.a2[i], servo.b2[i]);
            let w = b * u[i] / a;
            let rate = w * (1.0 - (-a * t).exp());
            let pos = w * (t - (1.0 - (-a * t).exp()) / a);
            assert!(
                (z2[i] - rate).abs() < 1e-10 * w.abs(),
                "rate {i}: {} vs {rate}",
                z2[i]
            );
            assert!(
                (z1[i] - pos).abs() < 1e-10 * w.abs(),
                "position {i}: {} vs {pos}",
                z1[i]
            );
        }
    }

    #[test]
    fn the_stages_computed_ahead_give_bitwise_the_vessel_step() {
        use crate::sea::{Components, Spectrum};
        use crate::sim::SimConfig;
        let sea = Components::equal_energy(Spectrum::Ittc, 2.5, 50, 0.5, 3, true).unwrap();
        // m is even and ≥ 2 (checked): the fewest, a few, the default
        for m in [2, 4, 6, 20] {
            let cfg = SimConfig {
                fast_substeps: m,
                ..SimConfig::default()
            };
            let sim = Simulator::new(cfg).unwrap();
            let field = sim.wave_field(&sea).unwrap();
            let o = RunOptions::default();
            let mut plain = Plant::new(&sim, &field, &o).unwrap();
            let mut ahead = plain.clone();
            // stepped after every substep, or only finished in the vessel step
            let mut lazy = plain.clone();
            for k in 0..40 {
                let u = |j: usize| {
                    let s = (k * m + j) as f64;
                    Vector2::new((0.3 * s).sin() * 2.0, (0.7 * s).cos())
                };
                plain.servo_substep(&u(0)).unwrap();
                ahead.servo_substep(&u(0)).unwrap();
                lazy.servo_substep(&u(0)).unwrap();
                let mut a = ahead.ahead_begin();
                let mut b = lazy.ahead_begin();
                for j in 1..m {
                    plain.servo_substep(&u(j)).unwrap();
                    ahead.servo_substep(&u(j)).unwrap();
                    ahead.ahead_step(&mut a);
                    lazy.servo_substep(&u(j)).unwrap();
                }
                plain.vessel_step().unwrap();
                ahead.vessel_step_ahead(&mut a).unwrap();
                lazy.vessel_step_ahead(&mut b).unwrap();
                for p in [&ahead, &lazy] {
                    let bits = |p: &Plant| p.state().map(f64::to_bits);
                    assert_eq!(bits(p), bits(&plain), "m = {m}, tick {k}");
                    assert_eq!(
                        p.wave_moment().map(f64::to_bits),
                        plain.wave_moment().map(f64::to_bits)
                    );
                }
            }
            // and the step is refused as `vessel_step` is, before m substeps
            let mut a = ahead.ahead_begin();
            assert!(ahead.vessel_step_ahead(&mut a).is_err());
        }
    }

    #[test]
    fn the_servo_map_is_rk4() {
        let servo = Servo {
            a2: [15.27, 38.27],
            b2: [22.18, 32.45],
        };
        let h = 0.0005;
        let step = ServoStep::new(&servo, h);
        let dist = ServoDisturbance {
            bias: [3.0, -1.0],
            amplitude: [5.0, 2.0],
            frequency: [7.0, 30.0],
        };
        let mut worst: f64 = 0.0;
        for k in 0..1000 {
            let t = k as f64 * 0.37;
            let z1 = Vector2::new((k as f64).sin() * 0.3, (k as f64 * 0.7).cos() * 0.2);
            let z2 = Vector2::new((k as f64 * 1.3).cos() * 2.0, (k as f64 * 0.2).sin() * 5.0);
            let u = Vector2::new((k as f64 * 0.9).sin(), (k as f64 * 2.1).cos() * 3.0);
            let (a1, a2) = servo_rk4(&servo, &dist, z1, z2, &u, t, h);
            let bu = Vector2::new(servo.b2[0] * u[0], servo.b2[1] * u[1]);
            let (b1, b2) = step.apply(
                &z1,
                &z2,
                &(bu + dist.at(t)),
                &(bu + dist.at(t + h / 2.0)),
                &(bu + dist.at(t + h)),
            );
            worst = worst
                .max((a1 - b1).amax() / a1.amax().max(1e-3))
                .max((a2 - b2).amax() / a2.amax().max(1e-3));
        }
        assert!(worst < 1e-14, "{worst}");
    }
}
