//! The simulated plant in the loop with real firmware (docs/hil.md).
//!
//! - [`frame`] (`no_std`, heap-free): the wire format, one fixed little-endian binary
//!   frame per UDP datagram — what a microcontroller links;
//! - [`server`] (std): [`PlantServer`](server::PlantServer), the plant of MODEL.md
//!   (vessel, servo, waves, flap limits and sensors when configured) behind a UDP
//!   socket, lock-stepped to its client, in real time or as fast as possible, with its timing and packet counts; [`PlantLoop`](server::PlantLoop),
//!   the plant stepped by commands (what the server, [`replay`](server::replay) and the
//!   in-process [`Stepper`](server::Stepper) of the FMU share);
//! - [`client`] (std): a firmware-side socket and [`Firmware`](client::Firmware), the
//!   configured controllers answering sensor frames exactly as `sim::Engine` runs them,
//!   so a lock-stepped session equals `Simulator::run` bit for bit.
//!
//! Inside, each module uses only those before it (`tests/layers.rs` checks): `frame`;
//! `options` (the session's [`Rate`](server::Rate), [`Pace`](server::Pace) and
//! [`ServerOptions`](server::ServerOptions)); `stats` (what a session reports); `session`
//! (the plant loop, replay and the stepper); `server`; `client`. The server re-exports
//! what the private ones define.
pub mod frame;

#[cfg(feature = "std")]
pub mod client;
#[cfg(feature = "std")]
mod options;
#[cfg(feature = "std")]
pub mod server;
#[cfg(feature = "std")]
mod session;
#[cfg(feature = "std")]
mod stats;

/// The receive buffer asked of the OS for each HIL socket (server and client), bytes.
/// Linux's default (208 KiB) holds 256 frames (it counts ≈ 830 B a small datagram):
/// 128 ms at T_f = 0.5 ms, so a client descheduled that long on a shared machine would
/// lose frames on loopback. 4 MiB holds about 5,000 (2.5 s); the OS may cap it (Linux:
/// `net.core.rmem_max`).
pub const RECV_BUFFER_BYTES: usize = 4 << 20;

/// Asks for [`RECV_BUFFER_BYTES`] on `socket` (std has no setter; `socket2` does), or
/// what the OS allows: Linux caps the request, some systems refuse one above their limit,
/// so halves are tried down to the default. A smaller buffer only makes a long stall
/// lose frames, which the server counts.
#[cfg(feature = "std")]
fn enlarge_recv_buffer(socket: &std::net::UdpSocket) {
    let s = socket2::SockRef::from(socket);
    let mut bytes = RECV_BUFFER_BYTES;
    while bytes >= 256 << 10 && s.set_recv_buffer_size(bytes).is_err() {
        bytes /= 2;
    }
}
