//! The plant server over loopback (127.0.0.1, OS-assigned ports; every wait bounded by a
//! receive timeout, never a wall-clock assertion): a lock-stepped session run by the
//! configured f64 controllers equals `Simulator::run` bit for bit, for a fast-loop and a
//! slow-loop client and for the baseline, with MODEL.md §13's sensors and §15's ramped
//! command hold too; its record replays bit for bit; hostile datagrams are counted and
//! ignored and leave the plant where the in-process run has it.
#![cfg(feature = "std")]

use fshv_core::control::HoldKind;
use fshv_core::hil::client::{self, Client, Firmware};
use fshv_core::hil::frame::{Body, Frame, MAX_FRAME_LEN};
use fshv_core::hil::server::{replay, Pace, PlantServer, Rate, Report, ServerOptions};
use fshv_core::plant::sensors::SensorSpec;
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{ControllerKind, Log, RunOptions, ServoDisturbance, SimConfig, Simulator};
use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

const TIMEOUT: Duration = Duration::from_secs(10);

fn setup(controller: ControllerKind) -> (Simulator, Components, RunOptions, f64) {
    setup_with(controller, SensorSpec::NONE, HoldKind::Zoh)
}

/// [`setup`] with a sensor model and a command hold (noise seed 7 in the options).
fn setup_with(
    controller: ControllerKind,
    sensors: SensorSpec,
    command_hold: HoldKind,
) -> (Simulator, Components, RunOptions, f64) {
    let sim = Simulator::new(SimConfig {
        controller,
        sensors,
        command_hold,
        ..Default::default()
    })
    .unwrap();
    let sea = Components::equal_energy(Spectrum::Ittc, 2.0, 30, 0.5, 3, true).unwrap();
    let o = RunOptions {
        duration: 1.5,
        disturbance: ServoDisturbance {
            bias: [10.0, -5.0],
            amplitude: [2.0, 1.0],
            frequency: [3.0, 7.0],
        },
        fast_log: true,
        noise_seed: 7,
        ..Default::default()
    };
    (sim, sea, o, 40f64.to_radians())
}

/// Every configuration a session must match the in-process run in: each controller
/// with the ideal plant, with the typical sensors, with the ramp, and with both.
fn every_setup() -> Vec<(Simulator, Components, RunOptions, f64)> {
    let mut v = Vec::new();
    for controller in [ControllerKind::RiseDob, ControllerKind::StateFeedback] {
        for (sensors, hold) in [
            (SensorSpec::NONE, HoldKind::Zoh),
            (SensorSpec::TYPICAL, HoldKind::Zoh),
            (SensorSpec::NONE, HoldKind::Ramp),
            (SensorSpec::TYPICAL, HoldKind::Ramp),
        ] {
            v.push(setup_with(controller, sensors, hold));
        }
    }
    v
}

/// Serves one session on a thread while `client` runs; returns both outcomes.
fn session<C: Send>(
    server: PlantServer,
    client: impl FnOnce(std::net::SocketAddr) -> C + Send,
) -> (Report, C) {
    let addr = server.local_addr().unwrap();
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let h = s.spawn(|| server.serve(&stop).unwrap());
        let c = client(addr);
        (h.join().unwrap(), c)
    })
}

/// One session of `sim`'s own controllers (`rate`) against a server of `cfg`.
fn firmware_session(
    sim: &Simulator,
    sea: &Components,
    o: RunOptions,
    cfg: ServerOptions,
    course: f64,
) -> (Report, client::ClientReport) {
    let server = PlantServer::bind("127.0.0.1:0", sim.clone(), sea, o, cfg).unwrap();
    session(server, |addr| {
        let mut c = Client::connect(addr, TIMEOUT).unwrap();
        let mut fw = Firmware::new(sim, course, cfg.rate).unwrap();
        client::run(&mut c, &mut fw).unwrap()
    })
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The record's slow samples (every `every`-th frame) against the log's, bit for bit:
/// the frames against what the controllers measured (the log's `measured_*` and the fast
/// log's `measured_delta*`, the states themselves without sensors) and, with sensors, the
/// record's truth against the log's states.
fn same_as_log(rep: &Report, log: &Log, every: usize) {
    let r = rep.record.as_ref().unwrap();
    assert_eq!(r.sensors.len(), (log.t.len() - 1) * every + 1);
    let fast = log.fast.as_ref().unwrap();
    let m = (fast.t.len() - 1) / (log.t.len() - 1);
    let at_ticks = |v: &[[f64; 2]]| -> Vec<[f64; 2]> { v.iter().step_by(m).copied().collect() };
    let measured = [
        &log.t,
        &log.measured_roll,
        &log.measured_yaw,
        &log.measured_roll_rate,
        &log.measured_yaw_rate,
    ];
    let md = at_ticks(&fast.measured_delta);
    let mdr = at_ticks(&fast.measured_delta_rate);
    same_columns(&r.sensors, every, measured, &md, &mdr, "frames");
    if r.truth.is_empty() {
        assert_eq!(bits(&log.measured_roll), bits(&log.roll), "no sensors");
    } else {
        assert_eq!(r.truth.len(), r.sensors.len());
        let truth = [&log.t, &log.roll, &log.yaw, &log.roll_rate, &log.yaw_rate];
        same_columns(&r.truth, every, truth, &log.delta, &log.delta_rate, "truth");
    }
}

fn same_columns(
    frames: &[[f64; 9]],
    every: usize,
    slow: [&Vec<f64>; 5],
    delta: &[[f64; 2]],
    delta_rate: &[[f64; 2]],
    what: &str,
) {
    let col = |i: usize| -> Vec<f64> { frames.iter().step_by(every).map(|s| s[i]).collect() };
    for (i, c) in slow.iter().enumerate() {
        assert_eq!(bits(&col(i)), bits(c), "{what}: column {i}");
    }
    for s in 0..2 {
        let d: Vec<f64> = delta.iter().map(|v| v[s]).collect();
        let dr: Vec<f64> = delta_rate.iter().map(|v| v[s]).collect();
        assert_eq!(bits(&col(5 + s)), bits(&d), "{what}: delta[{s}]");
        assert_eq!(bits(&col(7 + s)), bits(&dr), "{what}: delta_rate[{s}]");
    }
}

#[test]
fn lockstep_fast_client_equals_the_in_process_run_bit_for_bit() {
    for (sim, sea, o, course) in every_setup() {
        let log = sim.run(&{ RunOptions { course, ..o } }, &sea).unwrap();
        let (rep, crep) = firmware_session(&sim, &sea, o, ServerOptions::default(), course);
        assert_eq!(rep.stopped, None);
        let m = sim.config().fast_substeps;
        assert_eq!(rep.steps as usize, (log.t.len() - 1) * m);
        assert_eq!(rep.counters.applied, rep.steps);
        assert_eq!((rep.counters.held, rep.counters.malformed_total()), (0, 0));
        assert_eq!(crep.answered, rep.steps);
        same_as_log(&rep, &log, m);
        // every substep: δ, δ̇ as measured (and true), the vessel's held over the tick,
        // and the u_c applied, against the fast log
        let r = rep.record.as_ref().unwrap();
        let fast = log.fast.as_ref().unwrap();
        let truth = if r.truth.is_empty() {
            &r.sensors
        } else {
            &r.truth
        };
        for (i, (s, x)) in r.sensors.iter().zip(truth).enumerate() {
            assert_eq!(s[0].to_bits(), fast.t[i].to_bits());
            assert_eq!(bits(&s[5..7]), bits(&fast.measured_delta[i]), "substep {i}");
            assert_eq!(
                bits(&s[7..9]),
                bits(&fast.measured_delta_rate[i]),
                "substep {i}"
            );
            assert_eq!(bits(&x[5..7]), bits(&fast.delta[i]), "substep {i}");
            assert_eq!(bits(&x[7..9]), bits(&fast.delta_rate[i]), "substep {i}");
            assert_eq!(bits(&s[1..5]), bits(&r.sensors[i / m * m][1..5]), "held y");
        }
        for (i, u) in r.commands.iter().enumerate() {
            assert_eq!(bits(u), bits(&fast.u_c[i]), "u_c at substep {i}");
        }
        // the record replays in process bit for bit
        let again = replay(&sim, &sea, &o, Rate::Fast, &r.commands).unwrap();
        assert_eq!(again.len(), r.sensors.len());
        assert!(again
            .iter()
            .zip(&r.sensors)
            .all(|(a, b)| bits(a) == bits(b)));
    }
}

#[test]
fn lockstep_slow_client_gets_the_fast_loop_on_the_server_bit_for_bit() {
    for (sim, sea, o, course) in every_setup() {
        let log = sim.run(&{ RunOptions { course, ..o } }, &sea).unwrap();
        let cfg = ServerOptions {
            rate: Rate::Slow,
            ..Default::default()
        };
        let (rep, _) = firmware_session(&sim, &sea, o, cfg, course);
        assert_eq!(rep.stopped, None);
        assert_eq!(rep.steps as usize, log.t.len() - 1);
        same_as_log(&rep, &log, 1);
        let r = rep.record.as_ref().unwrap();
        for (i, c) in r.commands.iter().enumerate() {
            assert_eq!(bits(c), bits(&log.delta_cmd[i]), "delta_cmd at tick {i}");
        }
        let again = replay(&sim, &sea, &o, Rate::Slow, &r.commands).unwrap();
        assert!(again
            .iter()
            .zip(&r.sensors)
            .all(|(a, b)| bits(a) == bits(b)));
        if !r.truth.is_empty() {
            // the noise is the noise seed's: another one measures the same plant otherwise
            assert!(r.sensors.iter().zip(&r.truth).any(|(a, b)| a != b));
            let other = RunOptions { noise_seed: 8, ..o };
            let again = replay(&sim, &sea, &other, Rate::Slow, &r.commands).unwrap();
            assert_eq!(again.len(), r.sensors.len());
            assert!(again.iter().zip(&r.sensors).any(|(a, b)| a != b));
        }
    }
}

/// Sends `n` bytes of garbage of every sort to the server, from the client's socket and
/// from another one.
fn hostile(sock: &UdpSocket, other: &UdpSocket, server: std::net::SocketAddr, seq: u64, k: u64) {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let send = |b: &[u8]| {
        sock.send_to(b, server).unwrap();
    };
    let good = Frame {
        seq,
        body: Body::UC([1e3, -1e3]), // would move the plant a lot if applied
    };
    let n = good.encode(&mut buf).unwrap();
    send(&[]); // empty
    send(&buf[..7]); // short
    let mut big = [0u8; 200];
    big[..n].copy_from_slice(&buf[..n]);
    send(&big); // oversized
    let mut bad = buf;
    bad[20] ^= 1;
    send(&bad[..n]); // checksum
    let mut bad = buf;
    bad[0] = b'G';
    send(&bad[..n]); // magic
    let nan = Frame {
        seq,
        body: Body::UC([f64::NAN, 0.0]),
    };
    let m = nan.encode(&mut buf).unwrap();
    send(&buf[..m]); // non-finite
    for (s, body) in [
        (seq + 5, Body::UC([1e3, 1e3])), // out of order: from the future
        (seq.wrapping_sub(1), Body::UC([1e3, 1e3])), // duplicate (or late at seq 0)
        (seq, Body::DeltaCmd([0.3, 0.3])), // wrong kind
        (seq, Body::Hello),              // wrong kind
    ] {
        if s == u64::MAX {
            continue;
        }
        let m = Frame { seq: s, body }.encode(&mut buf).unwrap();
        send(&buf[..m]);
    }
    let m = good.encode(&mut buf).unwrap();
    if k % 2 == 0 {
        other.send_to(&buf[..m], server).unwrap(); // a stranger's command
    }
}

#[test]
fn hostile_datagrams_are_counted_and_ignored_and_never_move_the_plant() {
    let (sim, sea, o, course) = setup(ControllerKind::RiseDob);
    let o = RunOptions { duration: 0.2, ..o };
    let log = sim.run(&{ RunOptions { course, ..o } }, &sea).unwrap();
    let server = PlantServer::bind(
        "127.0.0.1:0",
        sim.clone(),
        &sea,
        o,
        ServerOptions::default(),
    )
    .unwrap();
    let (rep, sent) = session(server, |addr| {
        let mut c = Client::connect(addr, TIMEOUT).unwrap();
        // a second socket of the firmware's own, to inject from the client's address
        let other = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut fw = Firmware::new(&sim, course, Rate::Fast).unwrap();
        let mut rounds = 0u64;
        loop {
            let f = c.recv().unwrap();
            let Body::Sensors(s) = f.body else { break };
            // garbage before the answer, then the answer, then its duplicate
            hostile(c.socket(), &other, addr, f.seq, rounds);
            let body = fw.answer(f.seq, &s);
            c.send(&Frame { seq: f.seq, body }).unwrap();
            c.send(&Frame { seq: f.seq, body }).unwrap();
            rounds += 1;
        }
        rounds
    });
    assert_eq!(rep.stopped, None);
    let k = &rep.counters;
    assert_eq!(rep.steps, sent);
    assert_eq!((k.applied, k.held), (sent, 0));
    // per round: empty + short (short), oversized, checksum, magic, non-finite
    let by = |name: &str| {
        let i = fshv_core::hil::frame::FrameError::ALL
            .iter()
            .position(|e| e.name() == name)
            .unwrap();
        k.malformed[i]
    };
    assert_eq!(by("short"), 2 * sent);
    assert_eq!(by("oversized"), sent);
    assert_eq!(by("checksum"), sent);
    assert_eq!(by("magic"), sent);
    assert_eq!(by("non_finite"), sent);
    assert_eq!(k.out_of_order, sent);
    assert_eq!(k.wrong_kind, 2 * sent);
    assert_eq!(k.foreign, sent.div_ceil(2));
    // the seq − 1 resend (from seq 1 on) and the answer's own repeat (the last one read
    // after the end frame)
    assert_eq!((k.duplicate, k.late), (2 * sent - 1, 0));
    // and the plant went exactly where the in-process run went
    same_as_log(&rep, &log, sim.config().fast_substeps);
}

#[test]
fn a_silent_client_ends_a_lockstep_session_with_held_commands() {
    let (sim, sea, o, _) = setup(ControllerKind::RiseDob);
    let cfg = ServerOptions {
        command_timeout_s: 0.2,
        ..Default::default()
    };
    let server = PlantServer::bind("127.0.0.1:0", sim, &sea, o, cfg).unwrap();
    let (rep, _) = session(server, |addr| {
        let mut c = Client::connect(addr, TIMEOUT).unwrap();
        // answer nothing but, once step 0 was taken without it, step 0: late
        let mut frames = 0;
        loop {
            let f = c.recv().unwrap();
            if matches!(f.body, Body::End(_)) {
                break frames;
            }
            if f.seq == 1 {
                c.send(&Frame {
                    seq: 0,
                    body: Body::UC([1.0, 1.0]),
                })
                .unwrap();
            }
            frames += 1;
        }
    });
    assert_eq!(
        (rep.steps, rep.counters.held, rep.counters.applied),
        (3, 3, 0)
    );
    assert_eq!((rep.counters.late, rep.counters.lost()), (1, 2));
    assert!(rep.stopped.unwrap().contains("silent"));
    // the late command for step 0 is what the amplifier last received: held from step 1
    let r = rep.record.unwrap();
    assert!(r.held.iter().all(|&h| h));
    assert_eq!(r.commands, [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]);
}

#[test]
fn free_pace_runs_to_the_end_without_waiting() {
    let (sim, sea, o, course) = setup(ControllerKind::RiseDob);
    let o = RunOptions {
        duration: 0.05,
        ..o
    };
    let cfg = ServerOptions {
        pace: Pace::Free,
        rate: Rate::Slow,
        ..Default::default()
    };
    let (rep, crep) = firmware_session(&sim, &sea, o, cfg, course);
    assert_eq!(rep.steps, 5);
    assert_eq!(rep.counters.applied + rep.counters.held, 5);
    assert!(crep.end.is_some());
}

#[test]
fn a_server_nobody_calls_stops_when_told() {
    let (sim, sea, o, _) = setup(ControllerKind::RiseDob);
    let cfg = ServerOptions {
        hello_timeout_s: 0.05,
        ..Default::default()
    };
    let server = PlantServer::bind("127.0.0.1:0", sim.clone(), &sea, o, cfg).unwrap();
    let rep = server.serve(&AtomicBool::new(false)).unwrap();
    assert_eq!((rep.steps, rep.client), (0, None));
    assert_eq!(rep.stopped.as_deref(), Some("no client came"));
    let server = PlantServer::bind(
        "127.0.0.1:0",
        sim.clone(),
        &sea,
        o,
        ServerOptions::default(),
    )
    .unwrap();
    let rep = server.serve(&AtomicBool::new(true)).unwrap();
    assert_eq!(rep.stopped.as_deref(), Some("stopped before a client came"));
    let bad = ServerOptions {
        command_timeout_s: f64::NAN,
        ..Default::default()
    };
    let e = PlantServer::bind("127.0.0.1:0", sim, &sea, o, bad)
        .err()
        .unwrap();
    assert!(e.to_string().contains("command_timeout"), "{e}");
}

/// A client that does not read for a while (a firmware descheduled on a shared machine)
/// still gets every frame sent meanwhile: 2,000 sensor frames, a second of T_f = 0.5 ms,
/// sent before it reads one. With the OS's default receive buffer (Linux: 256 small
/// datagrams) all but 256 would be lost; the sockets ask for `RECV_BUFFER_BYTES`.
#[test]
fn a_client_that_stalls_a_second_loses_no_frame() {
    const N: u64 = 2_000;
    let rmem_max = std::fs::read_to_string("/proc/sys/net/core/rmem_max")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok());
    if rmem_max.is_some_and(|m| m < 2 << 20) {
        eprintln!("skipped: net.core.rmem_max = {rmem_max:?} caps the buffer below 2 MiB");
        return;
    }
    let plant = UdpSocket::bind("127.0.0.1:0").unwrap(); // stands in for the server
    plant.set_read_timeout(Some(TIMEOUT)).unwrap();
    let mut c = Client::connect(plant.local_addr().unwrap(), TIMEOUT).unwrap();
    let mut buf = [0u8; MAX_FRAME_LEN];
    let (_, firmware) = plant.recv_from(&mut buf).unwrap(); // its hello
    let mut out = [0u8; MAX_FRAME_LEN];
    for seq in 0..N {
        let f = Frame {
            seq,
            body: Body::DeltaCmd([seq as f64, 0.0]),
        };
        let n = f.encode(&mut out).unwrap();
        plant.send_to(&out[..n], firmware).unwrap();
    }
    for seq in 0..N {
        assert_eq!(c.recv().unwrap().seq, seq, "frame {seq} lost or reordered");
    }
    assert_eq!(c.malformed, 0);
}

/// Steps 5 and 6 taken without their commands (lock-stepped, each after a short command
/// timeout); then command 5 comes twice, late, and 6 never: one late, one duplicate, one
/// lost. A repeat of a late command must not count as late again: it would hide the
/// lost one.
#[test]
fn a_repeated_late_command_is_a_duplicate_and_the_lost_one_is_counted() {
    let (sim, sea, mut o, _) = setup(ControllerKind::RiseDob);
    o.duration = 0.1; // 10 slow steps
    let cfg = ServerOptions {
        rate: Rate::Slow,
        command_timeout_s: 0.05,
        ..Default::default()
    };
    let server = PlantServer::bind("127.0.0.1:0", sim, &sea, o, cfg).unwrap();
    let (rep, _) = session(server, |addr| {
        let mut c = Client::connect(addr, TIMEOUT).unwrap();
        let answer = |c: &mut Client, seq: u64| {
            c.send(&Frame {
                seq,
                body: Body::DeltaCmd([seq as f64 * 1e-3, 0.0]),
            })
            .unwrap()
        };
        loop {
            let f = c.recv().unwrap();
            match f.body {
                Body::End(_) => break,
                _ if f.seq == 5 || f.seq == 6 => {} // stalled
                _ if f.seq == 7 => {
                    answer(&mut c, 5);
                    answer(&mut c, 5);
                    answer(&mut c, 7);
                }
                _ => answer(&mut c, f.seq),
            }
        }
    });
    assert_eq!(rep.stopped, None);
    let k = rep.counters;
    assert_eq!((rep.steps, k.applied, k.held), (10, 8, 2));
    assert_eq!((k.late, k.duplicate, k.lost()), (1, 1, 1));
    let r = rep.record.unwrap();
    // step 6 held step 4's command (5's came later), 7 applied its own
    assert_eq!(r.commands[6], [4e-3, 0.0]);
    assert_eq!(r.commands[7], [7e-3, 0.0]);
}
