//! The firmware's side (std): a UDP socket speaking [`frame`](super::frame), and
//! [`Firmware`], a configuration's controllers answering sensor frames exactly as
//! `sim::Engine` runs them (reference output, slow loop at each tick, fast loop at each
//! substep, reference step after the tick), so that a lock-stepped session over loopback
//! equals `Simulator::run` bit for bit.
use super::frame::{Body, Frame, Sensors, MAX_FRAME_LEN};
use super::options::Rate;
use crate::control::{CommandHold, ReferenceModel, StepFast, VesselMeasurement};
use crate::error::Result;
use crate::sim::{Fast, Simulator, Slow};
use nalgebra::Vector2;
use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

/// A firmware's socket to a [`PlantServer`](super::server::PlantServer).
pub struct Client {
    socket: UdpSocket,
    buf: [u8; MAX_FRAME_LEN + 1],
    /// Datagrams received that were not frames (skipped).
    pub malformed: u64,
}

impl Client {
    /// Binds an OS-assigned port of the same family, connects to `server` and says
    /// hello; every receive waits at most `timeout`.
    pub fn connect(server: impl ToSocketAddrs, timeout: Duration) -> io::Result<Self> {
        let server: SocketAddr = server
            .to_socket_addrs()?
            .next()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no server address"))?;
        let local: SocketAddr = if server.is_ipv4() {
            "127.0.0.1:0".parse().expect("a literal address")
        } else {
            "[::1]:0".parse().expect("a literal address")
        };
        let local = if server.ip().is_loopback() {
            local
        } else if server.is_ipv4() {
            "0.0.0.0:0".parse().expect("a literal address")
        } else {
            "[::]:0".parse().expect("a literal address")
        };
        let socket = UdpSocket::bind(local)?;
        super::enlarge_recv_buffer(&socket);
        socket.connect(server)?;
        socket.set_read_timeout(Some(timeout))?;
        let mut c = Self {
            socket,
            buf: [0; MAX_FRAME_LEN + 1],
            malformed: 0,
        };
        c.send(&Frame {
            seq: 0,
            body: Body::Hello,
        })?;
        Ok(c)
    }

    /// The socket (connected to the server), e.g. to set its options.
    pub fn socket(&self) -> &UdpSocket {
        &self.socket
    }

    /// Sends one frame.
    pub fn send(&mut self, f: &Frame) -> io::Result<()> {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = f
            .encode(&mut out)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))?;
        self.socket.send(&out[..n])?;
        Ok(())
    }

    /// The next frame from the server (datagrams that are not frames are counted in
    /// [`malformed`](Self::malformed) and skipped); a timeout is an error of kind
    /// [`TimedOut`](io::ErrorKind::TimedOut).
    pub fn recv(&mut self) -> io::Result<Frame> {
        loop {
            // a read timeout is EAGAIN on Linux ("resource temporarily unavailable"),
            // TimedOut elsewhere: one kind, saying what happened
            let n = self
                .socket
                .recv(&mut self.buf)
                .map_err(|e| match e.kind() {
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => io::Error::new(
                        io::ErrorKind::TimedOut,
                        "no frame from the server within the read timeout",
                    ),
                    _ => e,
                })?;
            match Frame::decode(&self.buf[..n.min(self.buf.len())]) {
                Ok(f) => return Ok(f),
                Err(_) => self.malformed += 1,
            }
        }
    }
}

/// The controllers of a configuration, as firmware answering sensor frames: the
/// reference model and slow loop, and for [`Rate::Fast`] the fast loop too, in `f64`,
/// its set-point δ_cmd reaching it through the configured [`CommandHold`] (MODEL.md
/// §15: held, or ramped over the tick's substeps) as in `sim::Engine`. The frames it
/// answers are what the plant's instruments measured (MODEL.md §13, on the server).
pub struct Firmware {
    slow: Slow<f64>,
    fast: Option<Fast<f64>>,
    refm: ReferenceModel<f64>,
    course: f64,
    m: u64,
    rate: Rate,
    delta_cmd: Vector2<f64>,
    /// Fast rate: the fast loop's δ_cmd at each substep.
    hold: CommandHold<f64>,
    u_c: Vector2<f64>,
    /// The last tick whose slow loop ran (None before the first frame).
    last_tick: Option<u64>,
    /// Samples a controller refused (its last command held).
    pub refused: u64,
}

impl Firmware {
    /// The controllers of `sim` steering to `course` (rad), for a client of `rate`.
    pub fn new(sim: &Simulator, course: f64, rate: Rate) -> Result<Self> {
        crate::error::check("course", course, true, "finite (rad)")?;
        let (slow, fast, refm) = sim.controllers::<f64>()?;
        Ok(Self {
            slow,
            fast: (rate == Rate::Fast).then_some(fast),
            refm,
            course,
            m: sim.config().fast_substeps as u64,
            rate,
            delta_cmd: Vector2::zeros(),
            hold: CommandHold::new(sim.config().command_hold, sim.config().fast_substeps),
            u_c: Vector2::zeros(),
            last_tick: None,
            refused: 0,
        })
    }

    /// The command answering the sensor frame of step `seq`. The slow loop runs at the
    /// first frame of each tick that comes (the tick's first substep, unless that frame
    /// was lost), and the reference advances by the ticks elapsed since the last one
    /// (one, unless frames were lost), so that it keeps the plant's time.
    pub fn answer(&mut self, seq: u64, s: &Sensors) -> Body {
        let tick = match self.rate {
            Rate::Slow => seq,
            Rate::Fast => seq / self.m,
        };
        if self.last_tick.is_none_or(|last| tick > last) {
            let elapsed = match self.last_tick {
                None => {
                    // the reference starts at the first heading measured, at tick 0
                    // an Err is a dropout of ψ at t = 0 (fshv's faults start at t0 > 0):
                    // the slow loop refuses the same sample below, which counts it once
                    let _ = self.refm.reset(s.yaw);
                    tick
                }
                Some(last) => tick - last,
            };
            for _ in 0..elapsed {
                if self.refm.step(self.course).is_err() {
                    self.refused += 1;
                    break;
                }
            }
            self.last_tick = Some(tick);
            let y = VesselMeasurement {
                roll: s.roll,
                yaw: s.yaw,
                roll_rate: s.roll_rate,
                yaw_rate: s.yaw_rate,
            };
            match self.slow.step(&y, &self.refm.output()) {
                Ok(out) => self.delta_cmd = out.delta_cmd,
                Err(_) => self.refused += 1,
            }
            // a refused sample holds the last command (the ramp then goes flat)
            self.hold.set(self.delta_cmd);
        }
        match self.fast.as_mut() {
            None => Body::DeltaCmd([self.delta_cmd[0], self.delta_cmd[1]]),
            Some(fast) => {
                let z1 = Vector2::new(s.delta[0], s.delta[1]);
                let z2 = Vector2::new(s.delta_rate[0], s.delta_rate[1]);
                let j = (seq % self.m) as usize;
                match fast.step_fast(&self.hold.at(j), &z1, &z2) {
                    Ok(out) => self.u_c = out.u_c,
                    Err(_) => self.refused += 1,
                }
                Body::UC([self.u_c[0], self.u_c[1]])
            }
        }
    }
}

/// What a client saw of a session.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClientReport {
    /// Sensor frames answered.
    pub answered: u64,
    /// Frames for a step already answered (repeats; skipped).
    pub repeated: u64,
    /// The end frame's sequence number and sensors.
    pub end: Option<(u64, Sensors)>,
    /// Samples the controllers refused.
    pub refused: u64,
    /// Datagrams that were not frames.
    pub malformed: u64,
}

/// Runs `fw` against the server behind `client` until its end frame.
pub fn run(client: &mut Client, fw: &mut Firmware) -> io::Result<ClientReport> {
    let mut rep = ClientReport::default();
    let mut next = 0u64;
    loop {
        let f = client.recv()?;
        match f.body {
            Body::End(s) => {
                rep.end = Some((f.seq, s));
                break;
            }
            Body::Sensors(s) if f.seq >= next => {
                let body = fw.answer(f.seq, &s);
                client.send(&Frame { seq: f.seq, body })?;
                rep.answered += 1;
                next = f.seq + 1;
            }
            _ => rep.repeated += 1,
        }
    }
    rep.refused = fw.refused;
    rep.malformed = client.malformed;
    Ok(rep)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensors(yaw: f64) -> Sensors {
        Sensors {
            roll: 0.0,
            yaw,
            roll_rate: 0.0,
            yaw_rate: 0.0,
            delta: [0.0; 2],
            delta_rate: [0.0; 2],
            t: 0.0,
        }
    }

    #[test]
    fn the_reference_keeps_the_plant_time_when_frames_are_lost() {
        let sim = Simulator::new(crate::sim::SimConfig::default()).unwrap();
        for rate in [Rate::Slow, Rate::Fast] {
            let m = if rate == Rate::Fast { 20 } else { 1 };
            let (mut all, mut lossy) = (
                Firmware::new(&sim, 1.0, rate).unwrap(),
                Firmware::new(&sim, 1.0, rate).unwrap(),
            );
            for seq in 0..=50 * m {
                all.answer(seq, &sensors(0.0));
                // tick 10 lost whole, and tick 20's first substep
                if seq / m != 10 && seq != 20 * m {
                    lossy.answer(seq, &sensors(0.0));
                }
            }
            let (a, b) = (all.refm.output(), lossy.refm.output());
            assert_eq!(a.yaw.to_bits(), b.yaw.to_bits(), "{rate:?}");
            assert!(a.yaw > 0.0);
        }
    }
}
