//! Sensor faults of the slow channels (MODEL.md §18), applied after §13's chain.
//!
//! Per slow channel φ, ψ, p, r, a list of windows [t0, t1) s with 0 < t0 < t1, the
//! windows of one channel not overlapping. The sample of tick k is in a window when
//! t0 ≤ k T_s < t1; there it is
//!
//! ```text
//! dropout: NaN                      (the channel delivers nothing)
//! stuck:   the channel's last sample before the window that no fault touched
//! spike:   the sample + offset      (SI units)
//! ```
//!
//! The list has a fixed capacity ([`MAX_FAULTS`]), so that the sensor configuration stays
//! a plain `Copy` value like the rest of a simulator's configuration; a window becomes a
//! range of ticks once T_s is known ([`FaultLine`]), so the windows are compared in ticks,
//! never in accumulated time.
use crate::error::{check, Result};

/// Most fault windows of one sensor configuration (all channels together): a sample spike
/// every second of a 60 s run is 60.
pub const MAX_FAULTS: usize = 128;

/// What a fault does to the samples of its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The sample is NaN.
    Dropout,
    /// The sample repeats the channel's last one that no fault touched.
    Stuck,
    /// The sample gets `offset` added (rad or rad/s).
    Spike(f64),
}

impl FaultKind {
    /// The names the Python API uses.
    pub const NAMES: [&'static str; 3] = ["dropout", "stuck", "spike"];

    /// The name the Python API uses.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Dropout => "dropout",
            FaultKind::Stuck => "stuck",
            FaultKind::Spike(_) => "spike",
        }
    }
}

/// One fault window of slow channel `channel` (0..4: φ, ψ, p, r).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// The slow channel, in `sensors::CHANNELS` order.
    pub channel: usize,
    /// What it does.
    pub kind: FaultKind,
    /// Start of the window, s (> 0).
    pub t0: f64,
    /// End of the window, s (> t0; excluded).
    pub t1: f64,
}

const NONE: Fault = Fault {
    channel: 0,
    kind: FaultKind::Dropout,
    t0: 0.0,
    t1: 0.0,
};

macro_rules! names {
    ($what:literal) => {
        [
            concat!("faults.roll", $what),
            concat!("faults.yaw", $what),
            concat!("faults.roll_rate", $what),
            concat!("faults.yaw_rate", $what),
        ]
    };
}

/// The fault windows of a sensor configuration (none by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultList {
    n: usize,
    items: [Fault; MAX_FAULTS],
}

impl Default for FaultList {
    fn default() -> Self {
        Self::NONE
    }
}

impl FaultList {
    /// No faults.
    pub const NONE: FaultList = FaultList {
        n: 0,
        items: [NONE; MAX_FAULTS],
    };

    /// The windows given, in any order; checked by [`validate`](Self::validate).
    pub fn new(faults: &[Fault]) -> Result<Self> {
        check(
            "faults",
            faults.len() as f64,
            faults.len() <= MAX_FAULTS,
            "at most 128 fault windows in all",
        )?;
        let mut out = Self::NONE;
        out.items[..faults.len()].copy_from_slice(faults);
        out.n = faults.len();
        out.validate()?;
        Ok(out)
    }

    /// The windows.
    pub fn as_slice(&self) -> &[Fault] {
        &self.items[..self.n]
    }

    /// No window at all.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Every window on a slow channel, finite, 0 < t0 < t1, a spike's offset finite, and
    /// no two windows of one channel overlapping; the error names the channel.
    pub fn validate(&self) -> Result<()> {
        const T0: [&str; 4] = names!(".t0");
        const T1: [&str; 4] = names!(".t1");
        const OFFSET: [&str; 4] = names!(".offset");
        let faults = self.as_slice();
        for (i, f) in faults.iter().enumerate() {
            check(
                "faults.channel",
                f.channel as f64,
                f.channel < 4,
                "a slow channel",
            )?;
            let c = f.channel;
            check(T0[c], f.t0, f.t0 > 0.0, "finite and > 0 (s)")?;
            check(T1[c], f.t1, f.t1 > f.t0, "finite and > the window's t0 (s)")?;
            if let FaultKind::Spike(o) = f.kind {
                check(OFFSET[c], o, true, "finite (SI units)")?;
            }
            for g in &faults[..i] {
                let overlap = g.channel == c && f.t0 < g.t1 && g.t0 < f.t1;
                check(
                    T0[c],
                    f.t0,
                    !overlap,
                    "outside the channel's other fault windows",
                )?;
            }
        }
        Ok(())
    }
}

/// The windows of a [`FaultList`] as tick ranges for a slow period T_s, and the state a
/// stuck sensor repeats: what one run applies (allocated once, at its start).
#[derive(Debug, Clone)]
pub struct FaultLine {
    /// (first tick, end tick excluded, kind) per channel, in order of time.
    windows: [Vec<(u64, u64, FaultKind)>; 4],
    /// The next window of each channel not yet over.
    next: [usize; 4],
    /// Each channel's last sample that no fault touched.
    last_good: [f64; 4],
}

impl FaultLine {
    /// The ticks k with t0 ≤ k T_s < t1 of each window: within 1e-9 of a tick a bound
    /// counts as that tick, so that t0 = 10 s with T_s = 0.01 s starts at tick 1000.
    pub fn new(faults: &FaultList, slow_dt: f64) -> Self {
        let tick = |t: f64| crate::real::whole_periods(t, slow_dt) as u64;
        // t0 > 0, so tick 0 is never in a window, however close to 0 a t0 rounds
        let first = |t0: f64| tick(t0).max(1);
        let mut windows: [Vec<(u64, u64, FaultKind)>; 4] = Default::default();
        for f in faults.as_slice() {
            windows[f.channel].push((first(f.t0), tick(f.t1), f.kind));
        }
        for w in &mut windows {
            w.sort_by_key(|&(k0, _, _)| k0);
        }
        Self {
            windows,
            next: [0; 4],
            last_good: [f64::NAN; 4],
        }
    }

    /// Back to tick 0 (no allocation).
    pub fn reset(&mut self) {
        self.next = [0; 4];
        self.last_good = [f64::NAN; 4];
    }

    /// Applies the faults to the slow sample `y` of tick `k` (ticks in increasing order);
    /// returns which channels a fault touched.
    pub fn apply(&mut self, k: u64, y: &mut [f64; 4]) -> [bool; 4] {
        let mut touched = [false; 4];
        for (c, v) in y.iter_mut().enumerate() {
            let w = &self.windows[c];
            let mut i = self.next[c];
            while i < w.len() && w[i].1 <= k {
                i += 1;
            }
            self.next[c] = i;
            match w.get(i).filter(|(k0, _, _)| *k0 <= k) {
                Some(&(_, _, kind)) => {
                    touched[c] = true;
                    *v = match kind {
                        FaultKind::Dropout => f64::NAN,
                        FaultKind::Stuck => self.last_good[c],
                        FaultKind::Spike(offset) => *v + offset,
                    };
                }
                None => self.last_good[c] = *v,
            }
        }
        touched
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(channel: usize, kind: FaultKind, t0: f64, t1: f64) -> Fault {
        Fault {
            channel,
            kind,
            t0,
            t1,
        }
    }

    #[test]
    fn windows_hold_the_ticks_of_their_time_span() {
        let list = FaultList::new(&[
            fault(3, FaultKind::Dropout, 0.1, 0.2),
            fault(1, FaultKind::Stuck, 0.05, 0.08),
            fault(0, FaultKind::Spike(1.0), 0.03, 0.031),
        ])
        .unwrap();
        let mut line = FaultLine::new(&list, 0.01);
        let mut counts = [0; 4];
        for k in 0..30u64 {
            let mut y = [k as f64; 4];
            let touched = line.apply(k, &mut y);
            for c in 0..4 {
                counts[c] += touched[c] as usize;
            }
            assert_eq!(y[3].is_nan(), (10..20).contains(&k), "dropout at {k}");
            let want1 = if (5..8).contains(&k) { 4.0 } else { k as f64 };
            assert_eq!(
                y[1], want1,
                "stuck at {k}: the last good sample is tick 4's"
            );
            assert_eq!(y[0], if k == 3 { 4.0 } else { k as f64 }, "spike at {k}");
            assert_eq!(y[2], k as f64);
        }
        assert_eq!(counts, [1, 3, 0, 10]);
    }

    #[test]
    fn bad_windows_are_refused_naming_the_channel() {
        let e = |f: &[Fault]| FaultList::new(f).unwrap_err().to_string();
        let err = e(&[fault(3, FaultKind::Dropout, 0.0, 1.0)]);
        assert!(err.contains("faults.yaw_rate.t0 = 0"), "{err}");
        let err = e(&[fault(0, FaultKind::Dropout, 2.0, 1.0)]);
        assert!(err.contains("faults.roll.t1 = 1"), "{err}");
        let err = e(&[fault(2, FaultKind::Spike(f64::NAN), 1.0, 2.0)]);
        assert!(err.contains("faults.roll_rate.offset"), "{err}");
        let err = e(&[
            fault(1, FaultKind::Stuck, 1.0, 3.0),
            fault(1, FaultKind::Dropout, 2.0, 4.0),
        ]);
        assert!(
            err.contains("faults.yaw.t0 = 2") && err.contains("other fault windows"),
            "{err}"
        );
        // the same span on two channels is fine, and touching windows do not overlap
        FaultList::new(&[
            fault(1, FaultKind::Stuck, 1.0, 3.0),
            fault(2, FaultKind::Stuck, 1.0, 3.0),
        ])
        .unwrap();
        FaultList::new(&[
            fault(1, FaultKind::Stuck, 1.0, 3.0),
            fault(1, FaultKind::Stuck, 3.0, 4.0),
        ])
        .unwrap();
        let many = [fault(0, FaultKind::Dropout, 1.0, 2.0); MAX_FAULTS + 1];
        assert!(e(&many).contains("at most 128"));
    }
}
