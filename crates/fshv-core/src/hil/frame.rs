//! The HIL wire format (docs/hil.md): one fixed little-endian binary frame per UDP
//! datagram, `no_std` and heap-free, encoded into and decoded from caller-owned bytes.
//!
//! The layout follows MAVLink's framing style — magic, version, message kind, payload
//! length and sequence number in a little-endian header, the payload, a checksum
//! trailer — rather than ArduPilot's JSON SITL interface: a microcontroller encodes and
//! checks a fixed binary frame in a few hundred instructions without a parser, and raw
//! little-endian `f64` carry the plant's values exactly, so a lock-stepped session
//! equals the in-process run bit for bit.
//!
//! ```text
//! offset  size  field
//!      0     4  magic "FSHV"
//!      4     1  version (1)
//!      5     1  kind (Kind)
//!      6     2  payload length N, u16 LE (0, 16 or 72 by kind)
//!      8     8  sequence number, u64 LE
//!     16     N  payload: N/8 f64 LE
//!   16+N     4  CRC-32 (ISO-HDLC, as zlib's crc32) of bytes 0..16+N, u32 LE
//! ```
//!
//! Every value is finite, with one exception: in a sensor or end frame, a vessel
//! channel (φ, ψ, p, r) may be NaN, a dropout of MODEL.md §18 (the channel delivered
//! nothing), so that firmware meets the plant's faults as the in-process controllers
//! do. Infinities, and NaN anywhere else (t, δ, δ̇, a command), are refused.
//!
//! ```
//! use fshv_core::hil::frame::{Body, Frame, MAX_FRAME_LEN};
//! let mut buf = [0u8; MAX_FRAME_LEN];
//! let n = Frame { seq: 7, body: Body::UC([0.25, -1.5]) }.encode(&mut buf).unwrap();
//! assert_eq!(n, 36);
//! let back = Frame::decode(&buf[..n]).unwrap();
//! assert_eq!(back, Frame { seq: 7, body: Body::UC([0.25, -1.5]) });
//! assert!(Frame::decode(&buf[..n - 1]).is_err()); // short, bad length or checksum: refused
//! ```
use core::fmt;

/// The first four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"FSHV";
/// The protocol version this codec speaks.
pub const VERSION: u8 = 1;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 16;
/// Bytes after the payload (the CRC-32).
pub const TRAILER_LEN: usize = 4;
/// Payload of a sensor frame: 9 f64.
pub const SENSORS_PAYLOAD_LEN: usize = 8 * 9;
/// Payload of a command: 2 f64.
pub const COMMAND_PAYLOAD_LEN: usize = 8 * 2;
/// The largest frame (a sensor frame, 92 bytes); a longer datagram is refused.
pub const MAX_FRAME_LEN: usize = HEADER_LEN + SENSORS_PAYLOAD_LEN + TRAILER_LEN;

/// What a frame is, byte 5 of the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Firmware → plant, no payload: "here I am, start the session".
    Hello = 1,
    /// Plant → firmware: the sensors of step `seq`; a command answering `seq` is expected.
    Sensors = 2,
    /// Plant → firmware: the session is over; the sensors at its end, no command expected.
    End = 3,
    /// Firmware → plant: δ_cmd [rudder, aileron], rad (a slow-loop client).
    DeltaCmd = 4,
    /// Firmware → plant: u_c [rudder, aileron] (a fast-loop client).
    UC = 5,
}

impl Kind {
    fn of(b: u8) -> Option<Self> {
        Some(match b {
            1 => Kind::Hello,
            2 => Kind::Sensors,
            3 => Kind::End,
            4 => Kind::DeltaCmd,
            5 => Kind::UC,
            _ => return None,
        })
    }

    /// Whether value `i` of this kind's payload may be NaN: a sensor or end frame's
    /// vessel channels φ, ψ, p, r (values 1 to 4), which a dropout empties (MODEL.md §18).
    pub const fn may_drop_out(self, i: usize) -> bool {
        matches!(self, Kind::Sensors | Kind::End) && matches!(i, 1..=4)
    }

    /// The payload length this kind carries, bytes.
    pub const fn payload_len(self) -> usize {
        match self {
            Kind::Hello => 0,
            Kind::Sensors | Kind::End => SENSORS_PAYLOAD_LEN,
            Kind::DeltaCmd | Kind::UC => COMMAND_PAYLOAD_LEN,
        }
    }
}

/// What the plant's sensors read at one step: the vessel at t_k (held over the tick, as
/// MODEL.md §9 samples it) and the flap drives at `t`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    /// Time of the step, s: t_k + j T_f (fast rate) or t_k (slow rate).
    pub t: f64,
    /// φ, rad.
    pub roll: f64,
    /// ψ, rad (not wrapped).
    pub yaw: f64,
    /// p, rad/s.
    pub roll_rate: f64,
    /// r, rad/s.
    pub yaw_rate: f64,
    /// δ [rudder, aileron], rad.
    pub delta: [f64; 2],
    /// δ̇ [rudder, aileron], rad/s.
    pub delta_rate: [f64; 2],
}

impl Sensors {
    /// The nine values in wire order.
    pub fn to_array(&self) -> [f64; 9] {
        [
            self.t,
            self.roll,
            self.yaw,
            self.roll_rate,
            self.yaw_rate,
            self.delta[0],
            self.delta[1],
            self.delta_rate[0],
            self.delta_rate[1],
        ]
    }

    /// From the nine values in wire order.
    pub fn from_array(v: [f64; 9]) -> Self {
        Self {
            t: v[0],
            roll: v[1],
            yaw: v[2],
            roll_rate: v[3],
            yaw_rate: v[4],
            delta: [v[5], v[6]],
            delta_rate: [v[7], v[8]],
        }
    }
}

/// A frame's content.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Body {
    /// See [`Kind::Hello`].
    Hello,
    /// See [`Kind::Sensors`].
    Sensors(Sensors),
    /// See [`Kind::End`].
    End(Sensors),
    /// See [`Kind::DeltaCmd`].
    DeltaCmd([f64; 2]),
    /// See [`Kind::UC`].
    UC([f64; 2]),
}

impl Body {
    /// Its kind.
    pub fn kind(&self) -> Kind {
        match self {
            Body::Hello => Kind::Hello,
            Body::Sensors(_) => Kind::Sensors,
            Body::End(_) => Kind::End,
            Body::DeltaCmd(_) => Kind::DeltaCmd,
            Body::UC(_) => Kind::UC,
        }
    }
}

/// One frame: a sequence number and a body. Sensor frames number the plant's steps from
/// 0; a command carries the number of the sensor frame it answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Sequence number.
    pub seq: u64,
    /// Content.
    pub body: Body,
}

/// Why bytes are not a frame (or a buffer cannot hold one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameError {
    /// Fewer bytes than a header and trailer.
    Short,
    /// More bytes than the frame's kind carries (or than [`MAX_FRAME_LEN`]).
    Oversized,
    /// The first four bytes are not [`MAGIC`].
    Magic,
    /// Another protocol version.
    Version,
    /// An unknown kind byte.
    Kind,
    /// The length field disagrees with the kind, or with the datagram's size.
    Length,
    /// The CRC-32 does not match.
    Checksum,
    /// A value is infinite, or NaN outside a sensor frame's vessel channels.
    NonFinite,
    /// The output buffer is smaller than the frame.
    BufferTooSmall,
}

impl FrameError {
    /// Every error, in declaration order (for per-reason counters).
    pub const ALL: [FrameError; 9] = [
        FrameError::Short,
        FrameError::Oversized,
        FrameError::Magic,
        FrameError::Version,
        FrameError::Kind,
        FrameError::Length,
        FrameError::Checksum,
        FrameError::NonFinite,
        FrameError::BufferTooSmall,
    ];

    /// A short name: `"short"`, `"oversized"`, `"magic"`, ...
    pub const fn name(self) -> &'static str {
        match self {
            FrameError::Short => "short",
            FrameError::Oversized => "oversized",
            FrameError::Magic => "magic",
            FrameError::Version => "version",
            FrameError::Kind => "kind",
            FrameError::Length => "length",
            FrameError::Checksum => "checksum",
            FrameError::NonFinite => "non_finite",
            FrameError::BufferTooSmall => "buffer_too_small",
        }
    }
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "not an fshv HIL frame: {}", self.name())
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FrameError {}

/// CRC-32/ISO-HDLC (reflected polynomial 0xEDB88320, as zlib, Ethernet, PNG), table
/// built at compile time: 1 KiB of flash, one lookup per byte.
const CRC_TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32/ISO-HDLC of `bytes` (equals Python's `zlib.crc32`).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

fn put(out: &mut [u8], at: usize, bytes: &[u8]) {
    if let Some(dst) = out.get_mut(at..at + bytes.len()) {
        dst.copy_from_slice(bytes);
    }
}

fn f64_at(bytes: &[u8], at: usize) -> f64 {
    match bytes
        .get(at..at + 8)
        .and_then(|s| <[u8; 8]>::try_from(s).ok())
    {
        Some(b) => f64::from_le_bytes(b),
        None => f64::NAN, // unreachable after the length checks; refused as non-finite
    }
}

impl Frame {
    /// The encoded length of this frame, bytes.
    pub fn len(&self) -> usize {
        HEADER_LEN + self.body.kind().payload_len() + TRAILER_LEN
    }

    /// Never empty: a frame has at least its header and trailer.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Writes the frame to the front of `out`; returns its length. Values are written as
    /// they are (the decoder refuses the non-finite ones a frame may not carry).
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, FrameError> {
        let n = self.len();
        if out.len() < n {
            return Err(FrameError::BufferTooSmall);
        }
        let kind = self.body.kind();
        put(out, 0, &MAGIC);
        put(out, 4, &[VERSION, kind as u8]);
        put(out, 6, &(kind.payload_len() as u16).to_le_bytes());
        put(out, 8, &self.seq.to_le_bytes());
        let mut write = |vals: &[f64]| {
            for (i, v) in vals.iter().enumerate() {
                put(out, HEADER_LEN + 8 * i, &v.to_le_bytes());
            }
        };
        match &self.body {
            Body::Hello => {}
            Body::Sensors(s) | Body::End(s) => write(&s.to_array()),
            Body::DeltaCmd(v) | Body::UC(v) => write(v),
        }
        let crc = crc32(out.get(..n - TRAILER_LEN).unwrap_or(&[]));
        put(out, n - TRAILER_LEN, &crc.to_le_bytes());
        Ok(n)
    }

    /// Reads one whole datagram. Refuses anything that is not exactly one valid frame of
    /// this version, with a finite payload but for a dropout's NaN (see the module).
    pub fn decode(bytes: &[u8]) -> Result<Frame, FrameError> {
        if bytes.len() < HEADER_LEN + TRAILER_LEN {
            return Err(FrameError::Short);
        }
        if bytes.len() > MAX_FRAME_LEN {
            return Err(FrameError::Oversized);
        }
        if bytes.get(0..4) != Some(&MAGIC[..]) {
            return Err(FrameError::Magic);
        }
        if bytes.get(4) != Some(&VERSION) {
            return Err(FrameError::Version);
        }
        let kind = bytes
            .get(5)
            .and_then(|&b| Kind::of(b))
            .ok_or(FrameError::Kind)?;
        let len = match bytes.get(6..8) {
            Some(&[a, b]) => u16::from_le_bytes([a, b]) as usize,
            _ => return Err(FrameError::Short),
        };
        if len != kind.payload_len() {
            return Err(FrameError::Length);
        }
        let n = HEADER_LEN + len + TRAILER_LEN;
        if bytes.len() > n {
            return Err(FrameError::Oversized);
        }
        if bytes.len() < n {
            return Err(FrameError::Length);
        }
        let crc = match bytes.get(n - TRAILER_LEN..n) {
            Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
            _ => return Err(FrameError::Short),
        };
        if crc32(bytes.get(..n - TRAILER_LEN).unwrap_or(&[])) != crc {
            return Err(FrameError::Checksum);
        }
        let seq = match bytes.get(8..16).and_then(|s| <[u8; 8]>::try_from(s).ok()) {
            Some(b) => u64::from_le_bytes(b),
            None => return Err(FrameError::Short),
        };
        let mut vals = [0.0f64; 9];
        for (i, v) in vals.iter_mut().take(len / 8).enumerate() {
            *v = f64_at(bytes, HEADER_LEN + 8 * i);
            let dropout = v.is_nan() && kind.may_drop_out(i);
            if !(v.is_finite() || dropout) {
                return Err(FrameError::NonFinite);
            }
        }
        let pair = [vals[0], vals[1]];
        let body = match kind {
            Kind::Hello => Body::Hello,
            Kind::Sensors => Body::Sensors(Sensors::from_array(vals)),
            Kind::End => Body::End(Sensors::from_array(vals)),
            Kind::DeltaCmd => Body::DeltaCmd(pair),
            Kind::UC => Body::UC(pair),
        };
        Ok(Frame { seq, body })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Sensors {
        Sensors {
            t: 0.0125,
            roll: -1e-3,
            yaw: 1.0471975511965976,
            roll_rate: f64::MIN_POSITIVE,
            yaw_rate: -0.0,
            delta: [0.1, -0.2],
            delta_rate: [f64::MAX, -3.5],
        }
    }

    fn every_frame() -> [Frame; 5] {
        [
            Frame {
                seq: 0,
                body: Body::Hello,
            },
            Frame {
                seq: 41,
                body: Body::Sensors(sample()),
            },
            Frame {
                seq: u64::MAX,
                body: Body::End(sample()),
            },
            Frame {
                seq: 1 << 40,
                body: Body::DeltaCmd([0.05, -0.0]),
            },
            Frame {
                seq: 3,
                body: Body::UC([1e-300, -7.25]),
            },
        ]
    }

    #[test]
    fn every_kind_round_trips_bit_for_bit() {
        for f in every_frame() {
            let mut buf = [0u8; MAX_FRAME_LEN];
            let n = f.encode(&mut buf).unwrap();
            assert_eq!(n, f.len());
            let back = Frame::decode(&buf[..n]).unwrap();
            assert_eq!(back.seq, f.seq);
            let bits = |b: &Body| match b {
                Body::Hello => [0u64; 9],
                Body::Sensors(s) | Body::End(s) => s.to_array().map(f64::to_bits),
                Body::DeltaCmd(v) | Body::UC(v) => {
                    let mut a = [0u64; 9];
                    a[0] = v[0].to_bits();
                    a[1] = v[1].to_bits();
                    a
                }
            };
            assert_eq!(back.body.kind(), f.body.kind());
            assert_eq!(bits(&back.body), bits(&f.body), "{f:?}"); // -0.0 kept
        }
        let lens = every_frame().map(|f| f.len());
        assert_eq!(lens, [20, 92, 92, 36, 36]);
    }

    #[test]
    fn the_header_is_the_documented_bytes() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let f = Frame {
            seq: 0x0102030405060708,
            body: Body::DeltaCmd([1.0, -2.0]),
        };
        let n = f.encode(&mut buf).unwrap();
        assert_eq!(
            &buf[..16],
            b"FSHV\x01\x04\x10\x00\x08\x07\x06\x05\x04\x03\x02\x01"
        );
        assert_eq!(&buf[16..24], &1.0f64.to_le_bytes());
        assert_eq!(&buf[24..32], &(-2.0f64).to_le_bytes());
        assert_eq!(
            u32::from_le_bytes(buf[32..36].try_into().unwrap()),
            crc32(&buf[..32])
        );
        assert_eq!(n, 36);
        // the standard CRC-32 check value
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn rejects_each_kind_of_bad_datagram() {
        let mut buf = [0u8; MAX_FRAME_LEN + 8];
        let f = Frame {
            seq: 9,
            body: Body::UC([0.5, 0.25]),
        };
        let n = f.encode(&mut buf).unwrap();
        let good = buf;
        let dec = |b: &[u8]| Frame::decode(b).unwrap_err();
        assert_eq!(dec(&[]), FrameError::Short);
        assert_eq!(dec(&good[..19]), FrameError::Short);
        assert_eq!(dec(&good[..n - 1]), FrameError::Length);
        assert_eq!(dec(&good[..n + 1]), FrameError::Oversized);
        assert_eq!(dec(&[0u8; MAX_FRAME_LEN + 1]), FrameError::Oversized);
        let mut b = good;
        b[0] = b'X';
        assert_eq!(dec(&b[..n]), FrameError::Magic);
        let mut b = good;
        b[4] = 2;
        assert_eq!(dec(&b[..n]), FrameError::Version);
        let mut b = good;
        b[5] = 99;
        assert_eq!(dec(&b[..n]), FrameError::Kind);
        let mut b = good;
        b[6] = 72; // a u_c frame claiming a sensor payload
        assert_eq!(dec(&b[..n]), FrameError::Length);
        for i in [8, 16, 31, 33] {
            let mut b = good;
            b[i] ^= 0x10; // one flipped bit anywhere: the CRC refuses it
            assert_eq!(dec(&b[..n]), FrameError::Checksum, "byte {i}");
        }
        let nan = Frame {
            seq: 1,
            body: Body::UC([f64::NAN, 0.0]),
        };
        let m = nan.encode(&mut buf).unwrap();
        assert_eq!(dec(&buf[..m]), FrameError::NonFinite);
        assert_eq!(
            f.encode(&mut [0u8; 35]).unwrap_err(),
            FrameError::BufferTooSmall
        );
        let names: [&str; 9] = FrameError::ALL.map(|e| e.name());
        assert_eq!(names[0], "short");
    }

    #[test]
    fn a_dropout_is_a_nan_in_a_vessel_channel_only() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        for (kind, make) in [
            (Kind::Sensors, Body::Sensors as fn(Sensors) -> Body),
            (Kind::End, Body::End),
        ] {
            for i in 0..9 {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut v = sample().to_array();
                    v[i] = bad;
                    let f = Frame {
                        seq: 3,
                        body: make(Sensors::from_array(v)),
                    };
                    let n = f.encode(&mut buf).unwrap();
                    let got = Frame::decode(&buf[..n]);
                    if bad.is_nan() && (1..=4).contains(&i) {
                        let Ok(Frame { body, .. }) = got else {
                            panic!("{kind:?} value {i}: {got:?}")
                        };
                        let (Body::Sensors(s) | Body::End(s)) = body else {
                            panic!("{body:?}")
                        };
                        let bits = |a: [f64; 9]| a.map(f64::to_bits);
                        assert_eq!(bits(s.to_array()), bits(v), "{kind:?} value {i}");
                    } else {
                        assert_eq!(got, Err(FrameError::NonFinite), "{kind:?} {i} {bad}");
                    }
                }
            }
        }
        for i in 0..2 {
            let mut v = [0.5, 0.25];
            v[i] = f64::NAN;
            for body in [Body::DeltaCmd(v), Body::UC(v)] {
                let n = Frame { seq: 1, body }.encode(&mut buf).unwrap();
                assert_eq!(Frame::decode(&buf[..n]), Err(FrameError::NonFinite));
            }
        }
    }

    #[test]
    fn random_bytes_never_panic_and_are_refused() {
        // a xorshift stream of datagrams of every length 0..=100
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for round in 0..20_000 {
            let len = round % 101;
            let mut b = [0u8; 101];
            for x in b.iter_mut().take(len) {
                *x = next() as u8;
            }
            if round % 2 == 0 && len >= 6 {
                b[..4].copy_from_slice(&MAGIC); // get past the magic sometimes
                b[4] = VERSION;
                b[5] = (next() % 6) as u8;
            }
            assert!(Frame::decode(&b[..len]).is_err(), "{:?}", &b[..len]);
        }
    }
}
