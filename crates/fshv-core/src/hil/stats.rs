//! What a server session reports: its packet [`Counters`], wall-clock [`Timing`], the
//! [`Record`] of its frames and commands and the [`Report`] holding them. Re-exported
//! from [`server`](super::server).

use std::net::SocketAddr;

/// Packet counts of a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Sensor and end frames sent.
    pub frames_sent: u64,
    /// Commands applied at their step.
    pub applied: u64,
    /// Steps taken without their command (the newest one received held): lost or late.
    pub held: u64,
    /// Commands that came after their step was taken without them: held from the next
    /// step taken without its own, if newer than the one held.
    pub late: u64,
    /// Repeats of a command that already came, on time or late, within the last 8,192
    /// steps (ignored).
    pub duplicate: u64,
    /// Commands answering a frame not yet sent (ignored).
    pub out_of_order: u64,
    /// Valid frames of the wrong kind (e.g. u_c to a slow-rate session; ignored).
    pub wrong_kind: u64,
    /// Datagrams from another address than the session's client (ignored).
    pub foreign: u64,
    /// Datagrams that are not a frame, per [`FrameError`](super::frame::FrameError) in
    /// [`FrameError::ALL`](super::frame::FrameError::ALL) order.
    pub malformed: [u64; 9],
    /// Slow rate: fast-loop samples the server's controller refused (u_c held).
    pub fast_refused: u64,
}

impl Counters {
    /// Commands that never came: held steps whose command did not come late either.
    pub fn lost(&self) -> u64 {
        self.held.saturating_sub(self.late)
    }

    /// All malformed datagrams.
    pub fn malformed_total(&self) -> u64 {
        self.malformed.iter().sum()
    }
}

/// Wall-clock timing of a session: the period between consecutive sensor frames.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timing {
    /// The nominal step period, s (T_f or T_s; 0 when not real time).
    pub period_s: f64,
    /// Periods measured (frames sent − 1).
    pub samples: u64,
    /// Median period, s (from bins 1.1 % wide: within 0.55 %, whatever the session's
    /// length).
    pub p50_s: f64,
    /// 99th percentile of the period, s (binned as `p50_s`).
    pub p99_s: f64,
    /// Longest period, s.
    pub max_s: f64,
    /// Real time: steps whose frame went out a whole period or more after its slot.
    pub deadline_misses: u64,
    /// Wall-clock of the session from the hello to the end frame, s.
    pub elapsed_s: f64,
}

/// What a session did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// Steps taken.
    pub steps: u64,
    /// The client's address, if one came.
    pub client: Option<SocketAddr>,
    /// Why the session ended before its duration (stopped, client gone, plant diverged).
    pub stopped: Option<String>,
    /// Packet counts.
    pub counters: Counters,
    /// Timing.
    pub timing: Timing,
    /// Frames and commands, when [`ServerOptions::record`](super::server::ServerOptions::record).
    pub record: Option<Record>,
}

/// Every sensor frame a session sent and every command it applied.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    /// Sensor frames in [`Sensors::to_array`](super::frame::Sensors::to_array) order,
    /// steps 0..=n (the last the end's): what went on the wire, the measured values when
    /// the plant has a sensor model.
    pub sensors: Vec<[f64; 9]>,
    /// The command applied at each step 0..n (the held one where none came).
    pub commands: Vec<[f64; 2]>,
    /// Whether step n's command was held (none came in time).
    pub held: Vec<bool>,
    /// With a sensor model: the true states at each frame, as
    /// [`PlantLoop::truth`](super::server::PlantLoop::truth) (where the plant went, which
    /// the frames tell only through the sensors' noise, quantisation and delay). Empty
    /// without one: the frames are the states then.
    pub truth: Vec<[f64; 9]>,
}

/// The periods of a session in bounded memory, however long it runs: counts in
/// log-spaced bins 2^(1/64) wide (1.1 %) from 1 ns to 2^40 ns (≈ 18 min; shorter and
/// longer periods count in the end bins), 20 KiB. A quantile is its bin's geometric
/// centre, within 0.55 % of the exact one and clamped to the exact min and max.
#[derive(Debug, Clone)]
pub(crate) struct PeriodHistogram {
    bins: Vec<u64>,
    n: u64,
    min: f64,
    max: f64,
}

impl PeriodHistogram {
    const PER_OCTAVE: f64 = 64.0;
    const OCTAVES: usize = 40;
    const FLOOR_S: f64 = 1e-9;

    pub(crate) fn new() -> Self {
        Self {
            bins: vec![0; Self::OCTAVES * Self::PER_OCTAVE as usize],
            n: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    pub(crate) fn push(&mut self, period_s: f64) {
        let top = self.bins.len() - 1;
        let x = (period_s / Self::FLOOR_S).log2() * Self::PER_OCTAVE;
        // NaN and periods below the floor count in the first bin (`as` saturates)
        let i = (x.max(0.0) as usize).min(top);
        self.bins[i] += 1;
        self.n += 1;
        self.min = self.min.min(period_s);
        self.max = self.max.max(period_s);
    }

    /// Periods counted.
    pub(crate) fn len(&self) -> u64 {
        self.n
    }

    /// The longest period, s (NaN when none).
    pub(crate) fn max(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.max
        }
    }

    /// The q-quantile (the ⌈q n⌉-th smallest period), s; NaN when none.
    pub(crate) fn quantile(&self, q: f64) -> f64 {
        if self.n == 0 {
            return f64::NAN;
        }
        let rank = ((q * self.n as f64).ceil() as u64).clamp(1, self.n);
        let mut seen = 0;
        for (i, c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let centre = Self::FLOOR_S * ((i as f64 + 0.5) / Self::PER_OCTAVE).exp2();
                return centre.clamp(self.min, self.max);
            }
        }
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::PeriodHistogram;

    #[test]
    fn quantiles_are_within_a_bin_of_the_exact_ones() {
        let mut h = PeriodHistogram::new();
        assert!(h.quantile(0.5).is_nan() && h.max().is_nan());
        // 0.5 ms periods with a tail of late ones, as a real-time session has
        let mut periods: Vec<f64> = (0..10_000)
            .map(|i| 5e-4 * (1.0 + 1e-3 * (i % 97) as f64) + if i % 50 == 0 { 2e-3 } else { 0.0 })
            .collect();
        for &p in &periods {
            h.push(p);
        }
        periods.sort_by(f64::total_cmp);
        for q in [0.01, 0.5, 0.9, 0.99, 1.0] {
            let exact = periods[((q * 1e4) as usize).clamp(1, 10_000) - 1];
            let got = h.quantile(q);
            assert!(
                (got / exact - 1.0).abs() < 0.0055,
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(h.max(), periods[9_999]);
        assert_eq!(h.len(), 10_000);
        // out of range, zero and NaN periods land in the end bins without a panic
        for p in [0.0, -1.0, f64::NAN, 1e-12, 1e6] {
            h.push(p);
        }
        assert_eq!(h.len(), 10_005);
        assert!(h.quantile(0.5) > 4e-4 && h.quantile(0.5) < 6e-4);
    }
}
