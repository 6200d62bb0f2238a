//! The logs of a run (MODEL.md §9's logging rule): one sample per slow tick, and the
//! optional fast-rate log of every substep.
use crate::control::{FastOutput, Reference, SlowOutput};
use crate::metrics::Metrics;
use nalgebra::{SVector, Vector2};

/// The slow log's columns in order, each with its width: 1 (an array of shape (n,)) or
/// 2 (shape (n, 2): rudder/aileron, or roll/yaw for `wave_moment`). The one list the
/// binding and the Python `Trajectory` derive theirs from ([`Log::take_columns`]).
/// The `measured_*` columns (appended last) are what the slow controller saw (MODEL.md
/// §13): always present, the true states exactly when no sensor model is set.
pub const LOG_COLUMNS: [(&str, usize); 19] = [
    ("t", 1),
    ("roll", 1),
    ("yaw", 1),
    ("roll_rate", 1),
    ("yaw_rate", 1),
    ("north", 1),
    ("east", 1),
    ("k1", 1),
    ("yaw_ref", 1),
    ("delta", 2),
    ("delta_rate", 2),
    ("delta_cmd", 2),
    ("u_c", 2),
    ("f2_hat", 2),
    ("wave_moment", 2),
    ("measured_roll", 1),
    ("measured_yaw", 1),
    ("measured_roll_rate", 1),
    ("measured_yaw_rate", 1),
];

/// The fast log's columns, as [`LOG_COLUMNS`]; `measured_delta`, `measured_delta_rate`
/// are what the fast controller saw (MODEL.md §13; the true δ, δ̇ without sensors).
pub const FAST_LOG_COLUMNS: [(&str, usize); 6] = [
    ("t", 1),
    ("delta", 2),
    ("delta_rate", 2),
    ("u_c", 2),
    ("measured_delta", 2),
    ("measured_delta_rate", 2),
];

/// Bytes one slow-log sample holds: 8 per width unit of [`LOG_COLUMNS`] (200 B).
pub const BYTES_PER_SAMPLE: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < LOG_COLUMNS.len() {
        n += 8 * LOG_COLUMNS[i].1;
        i += 1;
    }
    n
};

/// Bytes one fast-log sample holds (88 B).
pub const BYTES_PER_FAST_SAMPLE: usize = 8 * (1 + 2 + 2 + 2 + 2 + 2);

/// One column of a log, moved out of it.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Width 1.
    One(Vec<f64>),
    /// Width 2.
    Two(Vec<[f64; 2]>),
}

/// The fast-rate log: every substep (t_k + j T_f), and the last tick's first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FastLog {
    /// Time, s.
    pub t: Vec<f64>,
    /// δ, rad.
    pub delta: Vec<[f64; 2]>,
    /// δ̇, rad/s.
    pub delta_rate: Vec<[f64; 2]>,
    /// u_c.
    pub u_c: Vec<[f64; 2]>,
    /// δ as the fast controller measured it, rad.
    pub measured_delta: Vec<[f64; 2]>,
    /// δ̇ as the fast controller measured it, rad/s.
    pub measured_delta_rate: Vec<[f64; 2]>,
}

/// The slow-rate log of a run (MODEL.md §9's rule), its metrics and its fate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Log {
    /// t_k, s.
    pub t: Vec<f64>,
    /// φ, rad.
    pub roll: Vec<f64>,
    /// ψ, rad.
    pub yaw: Vec<f64>,
    /// p, rad/s.
    pub roll_rate: Vec<f64>,
    /// r, rad/s.
    pub yaw_rate: Vec<f64>,
    /// X, m.
    pub north: Vec<f64>,
    /// Y, m.
    pub east: Vec<f64>,
    /// k1 (0 for the baseline).
    pub k1: Vec<f64>,
    /// ψ_d, rad.
    pub yaw_ref: Vec<f64>,
    /// δ [rudder, aileron], rad.
    pub delta: Vec<[f64; 2]>,
    /// δ̇, rad/s.
    pub delta_rate: Vec<[f64; 2]>,
    /// δ_cmd, rad.
    pub delta_cmd: Vec<[f64; 2]>,
    /// First u_c of the tick.
    pub u_c: Vec<[f64; 2]>,
    /// Its f̂2, rad/s².
    pub f2_hat: Vec<[f64; 2]>,
    /// τ_w [roll, yaw], N·m.
    pub wave_moment: Vec<[f64; 2]>,
    /// φ as the slow controller measured it, rad.
    pub measured_roll: Vec<f64>,
    /// ψ as measured, rad.
    pub measured_yaw: Vec<f64>,
    /// p as measured, rad/s.
    pub measured_roll_rate: Vec<f64>,
    /// r as measured, rad/s.
    pub measured_yaw_rate: Vec<f64>,
    /// Fast-rate log, when asked for.
    pub fast: Option<FastLog>,
    /// The slow estimator's log, with an estimator.
    pub estimated: Option<EstimatedLog>,
    /// Time of the first non-finite / capsized / singular tick, if any.
    pub diverged_at: Option<f64>,
    /// Why it diverged.
    pub diverged_reason: Option<String>,
    /// Metrics over the samples reached.
    pub metrics: Metrics,
}

impl FastLog {
    /// The columns, in [`FAST_LOG_COLUMNS`] order.
    pub fn into_columns(self) -> [(&'static str, Column); 6] {
        let n = FAST_LOG_COLUMNS;
        [
            (n[0].0, Column::One(self.t)),
            (n[1].0, Column::Two(self.delta)),
            (n[2].0, Column::Two(self.delta_rate)),
            (n[3].0, Column::Two(self.u_c)),
            (n[4].0, Column::Two(self.measured_delta)),
            (n[5].0, Column::Two(self.measured_delta_rate)),
        ]
    }
}

impl Log {
    /// The slow-rate columns, in [`LOG_COLUMNS`] order (the rest of the log stays).
    pub fn take_columns(&mut self) -> [(&'static str, Column); 19] {
        use core::mem::take;
        let n = LOG_COLUMNS;
        [
            (n[0].0, Column::One(take(&mut self.t))),
            (n[1].0, Column::One(take(&mut self.roll))),
            (n[2].0, Column::One(take(&mut self.yaw))),
            (n[3].0, Column::One(take(&mut self.roll_rate))),
            (n[4].0, Column::One(take(&mut self.yaw_rate))),
            (n[5].0, Column::One(take(&mut self.north))),
            (n[6].0, Column::One(take(&mut self.east))),
            (n[7].0, Column::One(take(&mut self.k1))),
            (n[8].0, Column::One(take(&mut self.yaw_ref))),
            (n[9].0, Column::Two(take(&mut self.delta))),
            (n[10].0, Column::Two(take(&mut self.delta_rate))),
            (n[11].0, Column::Two(take(&mut self.delta_cmd))),
            (n[12].0, Column::Two(take(&mut self.u_c))),
            (n[13].0, Column::Two(take(&mut self.f2_hat))),
            (n[14].0, Column::Two(take(&mut self.wave_moment))),
            (n[15].0, Column::One(take(&mut self.measured_roll))),
            (n[16].0, Column::One(take(&mut self.measured_yaw))),
            (n[17].0, Column::One(take(&mut self.measured_roll_rate))),
            (n[18].0, Column::One(take(&mut self.measured_yaw_rate))),
        ]
    }

    pub(super) fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            t: v(),
            roll: v(),
            yaw: v(),
            roll_rate: v(),
            yaw_rate: v(),
            north: v(),
            east: v(),
            k1: v(),
            yaw_ref: v(),
            delta: Vec::with_capacity(n),
            delta_rate: Vec::with_capacity(n),
            delta_cmd: Vec::with_capacity(n),
            u_c: Vec::with_capacity(n),
            f2_hat: Vec::with_capacity(n),
            wave_moment: Vec::with_capacity(n),
            measured_roll: v(),
            measured_yaw: v(),
            measured_roll_rate: v(),
            measured_yaw_rate: v(),
            ..Default::default()
        }
    }
}

/// What one tick computed at t_k (before advancing).
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// t_k, s.
    pub t: f64,
    /// Vessel state [φ, ψ, p, r, X, Y] at t_k.
    pub x: SVector<f64, 6>,
    /// δ at t_k.
    pub z1: Vector2<f64>,
    /// δ̇ at t_k.
    pub z2: Vector2<f64>,
    /// Slow controller output.
    pub slow: SlowOutput<f64>,
    /// The tick's first fast output.
    pub fast: FastOutput<f64>,
    /// Reference at t_k.
    pub reference: Reference<f64>,
    /// τ_w at t_k.
    pub tau: Vector2<f64>,
    /// [φ, ψ, p, r] as the slow controller measured them at t_k (MODEL.md §13).
    pub measured: [f64; 4],
    /// What the slow estimator handed the slow controller at t_k (MODEL.md §17), None
    /// without one.
    pub estimated: Option<Estimated>,
    /// The course (rad) a step of [`RunOptions::course_steps`](super::RunOptions::course_steps)
    /// commands from t_k on, at the tick it takes effect; None at the others.
    pub course_step: Option<f64>,
}

/// The slow estimator's output at one tick (MODEL.md §17–18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimated {
    /// [φ, ψ, p, r, b_p, b_r] handed to the slow controller (rad, rad/s, rad/s²).
    pub x: [f64; 6],
    /// Which of [φ, ψ, p, r] the correction left out (non-finite or gated, §18).
    pub rejected: [bool; 4],
}

/// The slow estimator's log: one sample per logged tick (MODEL.md §17–18).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EstimatedLog {
    /// [φ, ψ, p, r, b_p, b_r] per tick, what the slow controller received.
    pub x: Vec<[f64; 6]>,
    /// The channels left out per tick, [φ, ψ, p, r].
    pub rejected: Vec<[bool; 4]>,
}

impl Log {
    pub(super) fn push(&mut self, s: &Sample) {
        let x = &s.x;
        self.t.push(s.t);
        self.roll.push(x[0]);
        self.yaw.push(x[1]);
        self.roll_rate.push(x[2]);
        self.yaw_rate.push(x[3]);
        self.north.push(x[4]);
        self.east.push(x[5]);
        self.k1.push(s.slow.k1);
        self.yaw_ref.push(s.reference.yaw);
        self.delta.push([s.z1[0], s.z1[1]]);
        self.delta_rate.push([s.z2[0], s.z2[1]]);
        self.delta_cmd
            .push([s.slow.delta_cmd[0], s.slow.delta_cmd[1]]);
        self.u_c.push([s.fast.u_c[0], s.fast.u_c[1]]);
        self.f2_hat.push([s.fast.f2_hat[0], s.fast.f2_hat[1]]);
        self.wave_moment.push([s.tau[0], s.tau[1]]);
        let y = &s.measured;
        self.measured_roll.push(y[0]);
        self.measured_yaw.push(y[1]);
        self.measured_roll_rate.push(y[2]);
        self.measured_yaw_rate.push(y[3]);
        if let (Some(log), Some(e)) = (self.estimated.as_mut(), s.estimated.as_ref()) {
            log.x.push(e.x);
            log.rejected.push(e.rejected);
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone)]
pub struct Stop {
    /// When, s.
    pub t: f64,
    /// Why.
    pub reason: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_are_the_declared_ones_with_their_widths() {
        let mut log = Log::default();
        log.t.push(1.0);
        log.delta.push([2.0, 3.0]);
        let cols = log.take_columns();
        for ((name, col), (want, width)) in cols.iter().zip(LOG_COLUMNS) {
            assert_eq!(*name, want);
            assert_eq!(matches!(col, Column::One(_)), width == 1, "{name}");
        }
        assert_eq!(cols[0].1, Column::One(vec![1.0]));
        assert_eq!(cols[9].1, Column::Two(vec![[2.0, 3.0]]));
        assert!(log.t.is_empty(), "the columns were moved out");
        let fast = FastLog::default().into_columns();
        for ((name, col), (want, width)) in fast.iter().zip(FAST_LOG_COLUMNS) {
            assert_eq!(*name, want);
            assert_eq!(matches!(col, Column::One(_)), width == 1, "{name}");
        }
        assert_eq!(BYTES_PER_SAMPLE, 200);
        let fast_bytes: usize = FAST_LOG_COLUMNS.iter().map(|c| 8 * c.1).sum();
        assert_eq!(BYTES_PER_FAST_SAMPLE, fast_bytes);
    }
}
