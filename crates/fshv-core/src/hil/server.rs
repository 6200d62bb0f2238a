//! The plant server (docs/hil.md): MODEL.md's plant behind a UDP socket.
//!
//! A session: the firmware sends [`Hello`](super::frame::Body::Hello); the server
//! answers with the sensor frame of step 0 and, for each step n, applies the command
//! answering n (when none came in time, it holds the newest command received, on time
//! or late: what a servo amplifier does) and sends the sensors of step n + 1, until the duration is simulated; a last
//! [`End`](super::frame::Body::End) frame carries the final sensors.
//!
//! A step is one fast substep T_f for a fast-loop client ([`Rate::Fast`], commands u_c)
//! and one slow tick T_s for a slow-loop client ([`Rate::Slow`], commands δ_cmd; the
//! server runs the configured fast loop, `Dob` for `rise_dob`, `ServoFeedback` for the
//! baseline, at T_f as `sim::Engine` does, δ_cmd reaching it through the configured
//! command hold of MODEL.md §15). The vessel is sampled at t_k and held over the tick
//! (MODEL.md §9), the flaps at every substep; with a sensor model (MODEL.md §13) the
//! frames carry those samples as measured, the noise keyed by the options' noise seed.
use super::frame::{Body, Frame, FrameError, Kind, MAX_FRAME_LEN};
use crate::error::check;
use crate::sea::{Components, WaveField};
use crate::sim::{RunOptions, Simulator, MAX_FAST_LOGGED};
use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub use super::options::{Pace, Rate, ServerOptions};
pub use super::session::{replay, PlantLoop, Stepper};
use super::stats::PeriodHistogram;
pub use super::stats::{Counters, Record, Report, Timing};

/// A failure of the server itself (not of a packet: those are counted).
#[derive(Debug)]
pub enum HilError {
    /// A refused configuration or options.
    Invalid(crate::Error),
    /// The socket failed.
    Io(std::io::Error),
}

impl core::fmt::Display for HilError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            HilError::Invalid(e) => write!(f, "{e}"),
            HilError::Io(e) => write!(f, "HIL socket: {e}"),
        }
    }
}

impl std::error::Error for HilError {}

impl From<crate::Error> for HilError {
    fn from(e: crate::Error) -> Self {
        HilError::Invalid(e)
    }
}

impl From<std::io::Error> for HilError {
    fn from(e: std::io::Error) -> Self {
        HilError::Io(e)
    }
}

/// The plant behind a bound UDP socket, for one session ([`serve`](Self::serve)).
pub struct PlantServer {
    sim: Simulator,
    field: WaveField,
    opts: RunOptions,
    cfg: ServerOptions,
    socket: UdpSocket,
}

/// How long a blocking receive waits at most, so that `stop` is seen promptly.
const POLL: Duration = Duration::from_millis(20);
/// How long the server still reads commands after its end frame.
const DRAIN: Duration = Duration::from_millis(20);

impl PlantServer {
    /// Validates everything and binds `addr` (port 0: the OS picks one, see
    /// [`local_addr`](Self::local_addr)).
    pub fn bind(
        addr: impl ToSocketAddrs,
        sim: Simulator,
        sea: &Components,
        opts: RunOptions,
        cfg: ServerOptions,
    ) -> core::result::Result<Self, HilError> {
        cfg.validate()?;
        let field = sim.wave_field(sea)?;
        let steps = PlantLoop::new(&sim, &field, &opts, cfg.rate)?.steps();
        check(
            "duration",
            opts.duration,
            !cfg.record || steps < MAX_FAST_LOGGED as u64,
            "short enough to record at most 10 million steps: turn record off or shorten the session",
        )?;
        let socket = UdpSocket::bind(addr)?;
        super::enlarge_recv_buffer(&socket);
        Ok(Self {
            sim,
            field,
            opts,
            cfg,
            socket,
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Runs one session: waits for a client's hello, then steps the plant to the end of
    /// the duration, or until `stop` is set, the plant diverges or a lock-stepped client
    /// falls silent. Bad packets are counted in the report, never fatal.
    pub fn serve(&self, stop: &AtomicBool) -> core::result::Result<Report, HilError> {
        let cfg = &self.cfg;
        let mut lp = PlantLoop::new(&self.sim, &self.field, &self.opts, cfg.rate)?;
        let mut rep = Report::default();
        let mut rx = Receiver {
            socket: &self.socket,
            buf: [0u8; MAX_FRAME_LEN + 1],
            client: None,
            expect: cfg.rate.command_kind(),
            came: [Came::Not; WINDOW],
            held_from: None,
            fresher: None,
        };
        let Some(client) = rx.hello(cfg.hello_timeout_s, stop, &mut rep.counters)? else {
            rep.stopped = Some(if stop.load(Ordering::Relaxed) {
                "stopped before a client came".into()
            } else {
                "no client came".into()
            });
            return Ok(rep);
        };
        rep.client = Some(client);
        let simcfg = self.sim.config();
        let period = match (cfg.pace, cfg.rate) {
            (Pace::RealTime, Rate::Fast) => simcfg.slow_dt / simcfg.fast_substeps as f64,
            (Pace::RealTime, Rate::Slow) => simcfg.slow_dt,
            _ => 0.0,
        };
        self.socket.set_nonblocking(cfg.pace != Pace::LockStep)?;
        let period_d = Duration::from_secs_f64(period);
        let mut record = cfg.record.then(|| Record {
            sensors: Vec::with_capacity(lp.steps() as usize + 1),
            commands: Vec::with_capacity(lp.steps() as usize),
            held: Vec::with_capacity(lp.steps() as usize),
            truth: Vec::with_capacity(if lp.has_sensor_model() {
                lp.steps() as usize + 1
            } else {
                0
            }),
        });
        // bounded memory: a session without a record may run for days
        let mut periods = PeriodHistogram::new();
        let mut out = [0u8; MAX_FRAME_LEN];
        let mut hold = [0.0f64; 2];
        let mut silent = 0;
        let t0 = Instant::now();
        let mut last_sent: Option<Instant> = None;
        loop {
            let seq = lp.seq();
            let s = lp.sensors();
            if let Some(r) = record.as_mut() {
                r.sensors.push(s.to_array());
                if lp.has_sensor_model() {
                    r.truth.push(lp.truth().to_array());
                }
            }
            let end = lp.done() || rep.stopped.is_some();
            let slot = t0 + Duration::from_nanos((period_d.as_nanos() as u64).saturating_mul(seq));
            if cfg.pace == Pace::RealTime && !end {
                sleep_until(slot);
            }
            let now = Instant::now();
            if cfg.pace == Pace::RealTime && now >= slot + period_d {
                rep.timing.deadline_misses += 1;
            }
            if let Some(prev) = last_sent {
                periods.push((now - prev).as_secs_f64());
            }
            last_sent = Some(now);
            let body = if end { Body::End(s) } else { Body::Sensors(s) };
            let n = Frame { seq, body }.encode(&mut out).unwrap_or(0);
            self.socket.send_to(&out[..n], client)?;
            rep.counters.frames_sent += 1;
            if end {
                // commands still on their way are counted (late or repeats), not lost
                let cur = lp.seq();
                let _ = rx.command(
                    cur,
                    Instant::now() + DRAIN,
                    Pace::Free,
                    stop,
                    &mut rep.counters,
                );
                break;
            }
            let deadline = match cfg.pace {
                Pace::LockStep => now + Duration::from_secs_f64(cfg.command_timeout_s),
                Pace::RealTime => slot + period_d,
                Pace::Free => now,
            };
            let got = rx.command(seq, deadline, cfg.pace, stop, &mut rep.counters)?;
            match got {
                Some(c) => {
                    hold = c;
                    rep.counters.applied += 1;
                    silent = 0;
                }
                None => {
                    // the freshest late command, if one came since: what the amplifier
                    // last received is what it holds
                    if let Some((k, c)) = rx.fresher.take() {
                        hold = c;
                        rx.held_from = Some(k);
                    }
                    rep.counters.held += 1;
                    silent += 1;
                }
            }
            rx.advance(seq, got.is_some());
            if let Some(r) = record.as_mut() {
                r.commands.push(hold);
                r.held.push(got.is_none());
            }
            lp.apply(hold)?;
            rep.steps += 1;
            if stop.load(Ordering::Relaxed) {
                rep.stopped = Some("stopped".into());
            } else if cfg.pace == Pace::LockStep && silent >= 3 {
                rep.stopped = Some(format!(
                    "the client fell silent ({} s without a command, three times running)",
                    cfg.command_timeout_s
                ));
            } else if let Some(why) = lp.stopped() {
                rep.stopped = Some(format!("the plant stopped: {why}"));
            }
        }
        rep.counters.fast_refused = lp.fast_refused();
        rep.timing.elapsed_s = t0.elapsed().as_secs_f64();
        rep.timing.period_s = period;
        rep.timing.samples = periods.len();
        rep.timing.p50_s = periods.quantile(0.5);
        rep.timing.p99_s = periods.quantile(0.99);
        rep.timing.max_s = periods.max();
        rep.record = record;
        Ok(rep)
    }
}

/// Sleeps to `t`: the OS sleep to within 150 µs of it (its timer slack), then yields.
fn sleep_until(t: Instant) {
    const SPIN: Duration = Duration::from_micros(150);
    loop {
        let now = Instant::now();
        if now >= t {
            return;
        }
        let left = t - now;
        if left > SPIN {
            std::thread::sleep(left - SPIN);
        } else {
            std::thread::yield_now();
        }
    }
}

/// The server's side of the socket: classifies every datagram.
struct Receiver<'s> {
    socket: &'s UdpSocket,
    buf: [u8; MAX_FRAME_LEN + 1],
    client: Option<SocketAddr>,
    expect: Kind,
    /// Per step (index seq mod [`WINDOW`]) of the last `WINDOW` taken: whether its
    /// command came, on time or late, so that a repeat counts as a duplicate.
    came: [Came; WINDOW],
    /// The step whose command is held (applied on time, or late).
    held_from: Option<u64>,
    /// The newest late command fresher than the held one: held at the next step taken
    /// without its own command.
    fresher: Option<(u64, [f64; 2])>,
}

/// Steps whose commands are told apart from repeats: 8,192, 4 s at T_f = 0.5 ms (more
/// than a client socket's 4 MiB buffer holds). An older command counts as late.
const WINDOW: usize = 8192;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Came {
    Not,
    OnTime,
    Late,
}

enum Got {
    Datagram(usize, SocketAddr),
    Nothing,
}

impl Receiver<'_> {
    /// One datagram, waiting at most `wait` (blocking socket) or not at all (non-blocking).
    fn recv(&mut self, wait: Duration) -> std::io::Result<Got> {
        if !wait.is_zero() {
            self.socket
                .set_read_timeout(Some(wait.max(Duration::from_micros(1))))?;
        }
        match self.socket.recv_from(&mut self.buf) {
            Ok((n, from)) => Ok(Got::Datagram(n, from)),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(Got::Nothing)
            }
            // ICMP port unreachable from a client that went away, on some systems
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => Ok(Got::Nothing),
            Err(e) => Err(e),
        }
    }

    fn decode(&self, n: usize, c: &mut Counters) -> Option<Frame> {
        match Frame::decode(&self.buf[..n.min(self.buf.len())]) {
            Ok(f) => Some(f),
            Err(e) => {
                let i = FrameError::ALL.iter().position(|x| *x == e).unwrap_or(0);
                c.malformed[i] += 1;
                None
            }
        }
    }

    fn hello(
        &mut self,
        timeout_s: f64,
        stop: &AtomicBool,
        c: &mut Counters,
    ) -> std::io::Result<Option<SocketAddr>> {
        let t0 = Instant::now();
        self.socket.set_nonblocking(false)?;
        while !stop.load(Ordering::Relaxed) && t0.elapsed().as_secs_f64() < timeout_s {
            if let Got::Datagram(n, from) = self.recv(POLL)? {
                match self.decode(n, c) {
                    Some(Frame {
                        body: Body::Hello, ..
                    }) => {
                        self.client = Some(from);
                        return Ok(Some(from));
                    }
                    Some(_) => c.wrong_kind += 1,
                    None => {}
                }
            }
        }
        Ok(None)
    }

    /// The command answering step `seq`, if it comes by `deadline`; everything else that
    /// arrives meanwhile is classified and counted.
    fn command(
        &mut self,
        seq: u64,
        deadline: Instant,
        pace: Pace,
        stop: &AtomicBool,
        c: &mut Counters,
    ) -> std::io::Result<Option<[f64; 2]>> {
        loop {
            let now = Instant::now();
            let left = deadline.saturating_duration_since(now);
            let wait = match pace {
                Pace::LockStep => left.min(POLL),
                _ => Duration::ZERO,
            };
            match self.recv(wait)? {
                Got::Datagram(n, from) => {
                    if let Some(v) = self.classify(n, from, seq, c) {
                        return Ok(Some(v));
                    }
                    // a flood of other datagrams must not keep the step from timing out
                    // or the session from stopping
                    if left.is_zero() || stop.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                }
                Got::Nothing => {
                    if left.is_zero() || stop.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    if pace != Pace::LockStep {
                        std::thread::sleep(left.min(Duration::from_micros(50)));
                    }
                }
            }
        }
    }

    fn classify(
        &mut self,
        n: usize,
        from: SocketAddr,
        seq: u64,
        c: &mut Counters,
    ) -> Option<[f64; 2]> {
        if Some(from) != self.client {
            c.foreign += 1;
            return None;
        }
        let f = self.decode(n, c)?;
        let v = match (f.body, self.expect) {
            (Body::DeltaCmd(v), Kind::DeltaCmd) | (Body::UC(v), Kind::UC) => v,
            _ => {
                c.wrong_kind += 1;
                return None;
            }
        };
        if f.seq == seq {
            return Some(v);
        }
        if f.seq > seq {
            c.out_of_order += 1;
        } else {
            let back = seq - 1 - f.seq; // 0: the step just taken
            let slot = &mut self.came[(f.seq % WINDOW as u64) as usize];
            if (back as usize) < WINDOW && *slot != Came::Not {
                c.duplicate += 1;
            } else {
                if (back as usize) < WINDOW {
                    *slot = Came::Late;
                }
                c.late += 1;
                let newest = self.fresher.map(|(k, _)| k).or(self.held_from);
                if newest.is_none_or(|h| f.seq > h) {
                    self.fresher = Some((f.seq, v));
                }
            }
        }
        None
    }

    /// Step `seq` is taken, with (`applied`) or without its command.
    fn advance(&mut self, seq: u64, applied: bool) {
        self.came[(seq % WINDOW as u64) as usize] = if applied { Came::OnTime } else { Came::Not };
        if applied {
            self.held_from = Some(seq);
            self.fresher = None; // older than this step's own command
        }
    }
}
