//! What defines a closed loop and a run (MODEL.md §9, §10): the configuration, the
//! options of one run, the servo disturbance d2 of eq. (11), and the caps that bound a
//! run's time and memory.
use crate::control::{CourseSteps, EstimatorParams, Gains, HoldKind};
use crate::error::{check, Result};
use crate::model::{Servo, Vessel};
use crate::plant::flap_limits::FlapLimits;
use crate::plant::sensors::SensorSpec;
use crate::sea::WaveGeometry;
use core::str::FromStr;
use nalgebra::Vector2;

/// How many slow ticks pass between two cancellation checks (tens of ms of work).
pub const CANCEL_EVERY: usize = 2048;

/// Most slow ticks one run may take (duration / slow_dt).
pub const MAX_TICKS: usize = 200_000_000;
/// Most fast substeps one run may take: bounds a run's time. The README's figure (a 60 s
/// run in an Hs = 1.5 m sea of 50 components, T_s = 10 ms, m = 20: 120,000 substeps in
/// 8.8 ms) is about 73 ns a substep with its share of the vessel steps, so 1e10 substeps
/// are about 12 minutes of one core: long but deliberate, while a duration mistyped by
/// orders of magnitude is refused at once.
pub const MAX_SUBSTEPS: f64 = 1e10;
/// Most slow-rate samples one log may hold ([`BYTES_PER_SAMPLE`](super::BYTES_PER_SAMPLE)
/// = 200 B each, 1 GB); decimate beyond.
pub const MAX_LOGGED: usize = 5_000_000;
/// Most fast-rate samples one fast log may hold
/// ([`BYTES_PER_FAST_SAMPLE`](super::BYTES_PER_FAST_SAMPLE) = 88 B each, 880 MB).
pub const MAX_FAST_LOGGED: usize = 10_000_000;

/// Which controller pair closes the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// The paper's: RISE slow loop + DOB fast loop.
    RiseDob,
    /// The paper's baseline: feedback linearisation + PD, servo state feedback (MODEL.md §6).
    StateFeedback,
}

impl ControllerKind {
    /// The names the Python API uses, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["rise_dob", "state_feedback"];

    /// The name used by the Python API.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerKind::RiseDob => "rise_dob",
            ControllerKind::StateFeedback => "state_feedback",
        }
    }
}

impl FromStr for ControllerKind {
    type Err = ();
    fn from_str(s: &str) -> core::result::Result<Self, ()> {
        match s {
            "rise_dob" => Ok(ControllerKind::RiseDob),
            "state_feedback" => Ok(ControllerKind::StateFeedback),
            _ => Err(()),
        }
    }
}

/// Everything that defines a closed loop. The controllers use `vessel`/`servo` (the
/// nominal model); the plant uses `plant_vessel`/`plant_servo` (the truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Controllers' vessel model.
    pub vessel: Vessel,
    /// Controllers' servo model.
    pub servo: Servo,
    /// Gains.
    pub gains: Gains,
    /// Controller pair.
    pub controller: ControllerKind,
    /// T_s, s.
    pub slow_dt: f64,
    /// m = T_s / T_f, even ≥ 2.
    pub fast_substeps: usize,
    /// The simulated vessel.
    pub plant_vessel: Vessel,
    /// The simulated servo.
    pub plant_servo: Servo,
    /// Wave geometry of the plant.
    pub wave_geometry: WaveGeometry,
    /// Reference model ω, rad/s.
    pub reference_wn: f64,
    /// Reference model ζ.
    pub reference_zeta: f64,
    /// Optional slow-loop deflection limits, rad (none in MODEL.md).
    pub delta_max: Option<[f64; 2]>,
    /// Optional servo command limits (none in MODEL.md).
    pub u_max: Option<[f64; 2]>,
    /// Optional turn-rate limit of the reference r_max, rad/s (MODEL.md §16).
    pub reference_r_max: Option<f64>,
    /// Optional turn-acceleration limit of the reference a_max, rad/s² (MODEL.md §16).
    pub reference_a_max: Option<f64>,
    /// The plant servo's physical deflection stops and rate limits (MODEL.md §12; none by
    /// default). Separate from the controllers' `delta_max`/`u_max`.
    pub plant_limits: FlapLimits<f64>,
    /// The sensors the controllers measure through (MODEL.md §13; none by default). The
    /// noise of a run is keyed by [`RunOptions::noise_seed`].
    pub sensors: SensorSpec,
    /// How δ_cmd reaches the fast loop within a tick (MODEL.md §15; zero-order hold by
    /// default).
    pub command_hold: HoldKind,
    /// The slow estimator between the sensors and the slow controller (MODEL.md §17–18;
    /// none by default: the slow controller sees the measurements).
    pub estimator: Option<EstimatorConfig>,
}

/// The slow estimator's own settings (MODEL.md §17–18); its R and delay come from the
/// slow sensors, its T_s and nominal vessel from the configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// τ_b of the Gauss–Markov wave accelerations, s.
    pub tau_b: f64,
    /// σ_b = (σ_bp, σ_br), their standard deviations, rad/s².
    pub sigma_b: [f64; 2],
    /// §18's gate on ν_i² / (P⁻_ii + R_ii) (∞: no gating).
    pub gate: f64,
}

impl EstimatorConfig {
    /// MODEL.md §17–18's \[assumed\] defaults: τ_b = 1 s, σ_b = (0.085, 0.011) rad/s²,
    /// gate 10.83 (χ²₁ at 99.9 %).
    pub const TYPICAL: Self = Self {
        tau_b: EstimatorParams::TYPICAL.tau_b,
        sigma_b: EstimatorParams::TYPICAL.sigma_b,
        gate: EstimatorParams::TYPICAL.gate,
    };

    /// The estimator's parameters in `cfg`: these settings, `cfg`'s T_s, and R and the one
    /// delay of `cfg`'s slow sensors (their four delays must be equal, d ≤ 16).
    pub fn params(&self, cfg: &SimConfig) -> Result<EstimatorParams<f64>> {
        let base = EstimatorParams {
            ts: cfg.slow_dt,
            tau_b: self.tau_b,
            sigma_b: self.sigma_b,
            gate: self.gate,
            ..EstimatorParams::TYPICAL
        };
        cfg.sensors.estimator_params(&base)
    }
}

crate::impl_fields!(EstimatorConfig {
    tau_b,
    sigma_b,
    gate
});

impl SimConfig {
    /// The fields' names, in declaration order: the keys of the Python configuration dict
    /// and the scopes of their errors (`plant_vessel.u0`).
    pub const KEYS: [&'static str; 19] = [
        "vessel",
        "servo",
        "gains",
        "controller",
        "slow_dt",
        "fast_substeps",
        "plant_vessel",
        "plant_servo",
        "wave_geometry",
        "reference_wn",
        "reference_zeta",
        "delta_max",
        "u_max",
        "reference_r_max",
        "reference_a_max",
        "plant_limits",
        "sensors",
        "command_hold",
        "estimator",
    ];
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            vessel: Vessel::TABLE1,
            servo: Servo::TABLE1,
            gains: Gains::DEFAULT,
            controller: ControllerKind::RiseDob,
            slow_dt: 0.01,
            fast_substeps: 20,
            plant_vessel: Vessel::TABLE1,
            plant_servo: Servo::TABLE1,
            wave_geometry: WaveGeometry::DEFAULT,
            reference_wn: 0.35,
            reference_zeta: 1.0,
            delta_max: None,
            u_max: None,
            reference_r_max: None,
            reference_a_max: None,
            plant_limits: FlapLimits::NONE,
            sensors: SensorSpec::NONE,
            command_hold: HoldKind::Zoh,
            estimator: None,
        }
    }
}

/// d2(t) = bias + amplitude ⊙ sin(frequency · t), per surface (rad/s², rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoDisturbance {
    /// Constant part, rad/s².
    pub bias: [f64; 2],
    /// Sine amplitude, rad/s².
    pub amplitude: [f64; 2],
    /// Sine angular frequency ω_d, rad/s.
    pub frequency: [f64; 2],
}

impl ServoDisturbance {
    /// d2 at time t.
    #[inline(always)]
    pub fn at(&self, t: f64) -> Vector2<f64> {
        let mut d = Vector2::new(self.bias[0], self.bias[1]);
        for i in 0..2 {
            if self.amplitude[i] != 0.0 {
                d[i] += self.amplitude[i] * (self.frequency[i] * t).sin();
            }
        }
        d
    }

    pub(super) fn validate(&self) -> Result<()> {
        const B: [&str; 2] = ["servo_disturbance.bias[0]", "servo_disturbance.bias[1]"];
        const A: [&str; 2] = [
            "servo_disturbance.amplitude[0]",
            "servo_disturbance.amplitude[1]",
        ];
        const F: [&str; 2] = [
            "servo_disturbance.frequency[0]",
            "servo_disturbance.frequency[1]",
        ];
        for i in 0..2 {
            check(B[i], self.bias[i], true, "finite (rad/s^2)")?;
            check(A[i], self.amplitude[i], true, "finite (rad/s^2)")?;
            check(F[i], self.frequency[i], true, "finite (rad/s)")?;
        }
        Ok(())
    }
}

crate::impl_fields!(ServoDisturbance {
    bias,
    amplitude,
    frequency
});

/// Initial vessel state (rad, rad/s); the servo starts at rest at δ = 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Initial {
    /// φ(0), rad.
    pub roll: f64,
    /// ψ(0), rad.
    pub yaw: f64,
    /// p(0), rad/s.
    pub roll_rate: f64,
    /// r(0), rad/s.
    pub yaw_rate: f64,
}

crate::impl_fields!(Initial {
    roll,
    yaw,
    roll_rate,
    yaw_rate
});

/// What one run does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Course command ψ_c, rad (not wrapped): the command until the first of
    /// `course_steps`, and throughout without them.
    pub course: f64,
    /// Later course commands: after t_s seconds ψ_c becomes the step's course (none by
    /// default). Each must come before the end of the run.
    pub course_steps: CourseSteps,
    /// Simulated time, s.
    pub duration: f64,
    /// Servo disturbance d2.
    pub disturbance: ServoDisturbance,
    /// Initial state.
    pub initial: Initial,
    /// Keep every `decimate`-th slow sample (1: all; 0: none, metrics only).
    pub decimate: usize,
    /// Also keep every fast substep's δ, δ̇ and u_c.
    pub fast_log: bool,
    /// Key of the sensor noise of this run (MODEL.md §13); unused without sensors.
    pub noise_seed: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            course: 0.0,
            course_steps: CourseSteps::NONE,
            duration: 1.0,
            disturbance: ServoDisturbance::default(),
            initial: Initial::default(),
            decimate: 1,
            fast_log: false,
            noise_seed: 0,
        }
    }
}

/// Number of slow ticks for a duration: ⌈duration / T_s⌉ within 1e-9 of a tick.
pub fn ticks(duration: f64, slow_dt: f64) -> usize {
    crate::real::whole_periods(duration, slow_dt)
}
