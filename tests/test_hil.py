"""The plant in the loop over loopback (127.0.0.1, OS-assigned ports; every wait bounded
by a socket timeout, none asserted on wall-clock): lock-stepped sessions equal the
in-process run bit for bit, with the Rust client and with a Python client speaking the
documented bytes, with MODEL.md §13's sensors (keyed by the noise seed) and §15's ramp; hostile datagrams are counted and ignored; a real-time session at
T_f = 0.5 ms reports its timing; the CLI serves a session; the FMU run by fmpy matches
the in-process plant."""

from __future__ import annotations

import math
import socket
import subprocess
import sys

import numpy as np
import pytest

import fshv
from fshv import Sea, Simulator, hil
from fshv.hil import DELTA_CMD, END, HELLO, SENSORS, U_C, PlantServer, decode, encode, run_client

DIST = {"bias": (10.0, -5.0), "amplitude": (2.0, 1.0), "frequency": (3.0, 7.0)}


@pytest.fixture(scope="module")
def sea() -> Sea:
    return Sea(2.0, direction_deg=30.0, n_components=30, seed=3)


def _slow_columns(tr):
    return np.column_stack(
        [tr.t, tr.roll, tr.yaw, tr.roll_rate, tr.yaw_rate, tr.delta, tr.delta_rate]
    )


def _measured_columns(tr, m):
    """What the controllers saw at each tick: y, and z at the tick's first substep."""
    y = tr.measured
    f = tr.fast
    return np.column_stack(
        [
            tr.t,
            y.roll,
            y.yaw,
            y.roll_rate,
            y.yaw_rate,
            f.measured_delta[::m],
            f.measured_delta_rate[::m],
        ]
    )


def _bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


PLANTS = {
    "ideal": {},
    "sensors": {"sensors": fshv.Sensors.typical()},
    "ramp": {"command_hold": "ramp"},
    # MODEL.md §18's faults, a dropout of each rate gyro among them: a dropout reaches the
    # firmware as a NaN it refuses (holding its last command), as in process
    "faults": {
        "sensors": fshv.Sensors(
            noise={"roll": 1e-3, "yaw_rate": 1e-3},
            faults={
                "yaw_rate": [("dropout", 0.3, 0.45)],
                "roll_rate": [("dropout", 0.7, 0.75)],
                "yaw": [("spike", 0.6, 0.62, 0.05)],
                "roll": [("stuck", 0.5, 0.8)],
            },
        )
    },
}


@pytest.mark.parametrize("plant", list(PLANTS))
@pytest.mark.parametrize("controller", ["rise_dob", "state_feedback"])
@pytest.mark.parametrize("rate", ["fast", "slow"])
def test_lockstep_session_equals_simulator_run_bit_for_bit(controller, rate, plant, sea):
    """Sensors: the frames carry what the instruments measured (the in-process run's
    ``measured`` and fast ``measured_delta*``, noise keyed by the same seed), the
    record's ``truth`` the states; the ramp: the fast loop's δ_cmd ramped on whichever
    side runs it (the server at the slow rate, the firmware at the fast rate)."""
    sim = Simulator(controller=controller, **PLANTS[plant])
    m = sim.fast_substeps
    tr = sim.run(40.0, 1.0, sea=sea, servo_disturbance=DIST, fast_log=True, seed=5)
    opts = {"sea": sea, "servo_disturbance": DIST, "rate": rate, "seed": 5}
    with PlantServer(sim, 1.0, **opts) as server:
        client = run_client(server.address, sim, 40.0, rate=rate)
        report = server.wait(timeout=60.0)
    assert report is not None and report["stopped"] is None
    c = report["counters"]
    assert c["held"] == 0 and c["malformed"] == 0 and c["applied"] == report["steps"]
    # ticks whose sample the slow loop refused: those of the dropouts' windows
    held = tr.metrics()["held_ticks_slow"]
    faults = PLANTS[plant]["sensors"].faults if plant == "faults" else {}
    dropped = sum(t1 - t0 for f in faults.values() for kind, t0, t1, *_ in f if kind == "dropout")
    assert held == round(dropped / sim.slow_dt) and (held > 0) == (plant == "faults")
    assert client["answered"] == report["steps"] and client["refused"] == held
    rec = report["record"]
    every = m if rate == "fast" else 1
    np.testing.assert_array_equal(_bits(rec["sensors"][::every]), _bits(_measured_columns(tr, m)))
    np.testing.assert_array_equal(_bits(rec["truth"][::every]), _bits(_slow_columns(tr)))
    if "sensors" in PLANTS[plant]:
        assert not np.array_equal(rec["sensors"], rec["truth"])  # measured, not the states
    else:
        assert rec["truth"] is rec["sensors"]
    if rate == "fast":
        np.testing.assert_array_equal(_bits(rec["commands"]), _bits(tr.fast.u_c[:-1]))
        np.testing.assert_array_equal(_bits(rec["sensors"][:, 5:7]), _bits(tr.fast.measured_delta))
        np.testing.assert_array_equal(_bits(rec["truth"][:, 5:7]), _bits(tr.fast.delta))
    else:
        np.testing.assert_array_equal(_bits(rec["commands"]), _bits(tr.delta_cmd[:-1]))


def test_a_recorded_session_with_sensors_replays_and_its_noise_is_the_seeds(sea):
    """The commands of a recorded sensor session, sent again by a Python firmware to a
    server of the same seed, give the same frames: those of the in-process run. Another
    seed measures the plant through other noise: other frames."""
    sim = Simulator(sensors=fshv.Sensors.typical(), command_hold="ramp")
    tr = sim.run(20.0, 0.3, sea=sea, seed=11, fast_log=True)
    opts = {"sea": sea, "rate": "slow"}
    with PlantServer(sim, 0.3, seed=11, **opts) as server:
        run_client(server.address, sim, 20.0, rate="slow")
        first = server.wait(timeout=60.0)
    assert first is not None
    rec = first["record"]

    def replay(seed):
        with PlantServer(sim, 0.3, seed=seed, **opts) as server:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.settimeout(10.0)
                s.connect(server.address)
                s.send(encode(HELLO, 0))
                while True:
                    kind, seq, _ = decode(s.recv(200))
                    if kind == END:
                        break
                    s.send(encode(DELTA_CMD, seq, tuple(rec["commands"][seq])))
            report = server.wait(timeout=60.0)
        assert report is not None and report["counters"]["applied"] == report["steps"]
        return report["record"]

    again = replay(11)
    np.testing.assert_array_equal(_bits(again["sensors"]), _bits(rec["sensors"]))
    np.testing.assert_array_equal(_bits(again["sensors"]), _bits(_measured_columns(tr, 20)))
    other = replay(12)
    assert not np.array_equal(other["sensors"][:, 1:], rec["sensors"][:, 1:])
    # from the same start (the server's fast loop then measures through other noise)
    np.testing.assert_array_equal(_bits(other["truth"][0]), _bits(rec["truth"][0]))


def test_a_python_client_of_the_documented_bytes_survives_hostile_datagrams(sea):
    """A slow-rate Python firmware answering with the in-process run's own δ_cmd, amid
    every sort of bad datagram: each is counted and ignored and the plant goes exactly
    where the in-process run went."""
    sim = Simulator()
    tr = sim.run(20.0, 0.3, sea=sea, servo_disturbance=DIST)
    with PlantServer(sim, 0.3, sea=sea, servo_disturbance=DIST, rate="slow") as server:
        addr = server.address
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.settimeout(10.0)
            s.connect(addr)
            s.send(encode(HELLO, 0))
            rounds = 0
            while True:
                kind, seq, values = decode(s.recv(200))
                if kind == END:
                    break
                assert kind == SENSORS and len(values) == 9
                good = encode(DELTA_CMD, seq, tuple(tr.delta_cmd[seq]))
                big = encode(DELTA_CMD, seq, (1.0, 1.0))
                for bad in (
                    b"",  # short
                    good[:10],  # short
                    big + b"\0" * 40,  # oversized
                    big[:-1] + bytes([big[-1] ^ 1]),  # checksum
                    b"MAVL" + big[4:],  # magic
                    big[:4] + b"\x02" + big[5:],  # version
                    encode(DELTA_CMD, seq + 3, (1.0, 1.0)),  # out of order (future)
                    encode(U_C, seq, (1.0, 1.0)),  # wrong kind for a slow session
                ):
                    s.send(bad)
                s.send(good)
                s.send(good)  # duplicate
                rounds += 1
        report = server.wait(timeout=60.0)
    assert report is not None
    c = report["counters"]
    n = report["steps"]
    assert rounds == n == len(tr.t) - 1
    assert (c["applied"], c["held"], c["lost"]) == (n, 0, 0)
    by = c["malformed_by_reason"]
    assert (by["short"], by["oversized"], by["checksum"], by["magic"], by["version"]) == (
        2 * n,
        n,
        n,
        n,
        n,
    )
    assert (c["out_of_order"], c["wrong_kind"], c["duplicate"]) == (n, n, n)
    rec = report["record"]
    np.testing.assert_array_equal(rec["sensors"].view(np.uint64), _slow_columns(tr).view(np.uint64))


def test_the_python_codec_refuses_what_the_server_refuses():
    f = encode(SENSORS, 5, tuple(float(i) for i in range(9)))
    assert len(f) == 92 and decode(f) == (SENSORS, 5, tuple(float(i) for i in range(9)))
    assert len(encode(HELLO, 0)) == 20 and len(encode(U_C, 1, (0.0, 1.0))) == 36
    for seq, err in ((-1, ValueError), (2**64, ValueError), (1.0, TypeError), (True, TypeError)):
        with pytest.raises(err, match="seq"):
            encode(U_C, seq, (0.0, 1.0))
    with pytest.raises(TypeError, match="values must be numbers"):
        encode(U_C, 1, ("a", 1.0))
    assert encode(U_C, np.uint64(2**64 - 1), (0.0, 1.0)) == encode(U_C, 2**64 - 1, (0.0, 1.0))
    for bad in (f[:19], f + b"\0", f[:-1] + b"\0", encode(U_C, 1, (math.nan, 0.0))):
        with pytest.raises(ValueError, match="not an fshv HIL frame"):
            decode(bad)
    with pytest.raises(ValueError, match="carries 2 values"):
        encode(U_C, 1, (1.0,))


def test_the_python_codec_takes_a_dropout_as_the_rust_one_does():
    """A NaN in a sensor or end frame's φ, ψ, p or r is a dropout (MODEL.md §18) and
    decodes, its bits kept; NaN anywhere else and any infinity is refused (as
    ``fshv_core::hil::frame``'s test of the same rule)."""
    for kind in (SENSORS, END):
        for i in range(9):
            for bad in (math.nan, math.inf, -math.inf):
                values = [0.125 * (j + 1) for j in range(9)]
                values[i] = bad
                frame = encode(kind, 4, values)
                if math.isnan(bad) and 1 <= i <= 4:
                    got = decode(frame)[2]
                    assert math.isnan(got[i]) and got[:i] + got[i + 1 :] == tuple(
                        values[:i] + values[i + 1 :]
                    )
                else:
                    with pytest.raises(ValueError, match="non_finite"):
                        decode(frame)
    for kind in (DELTA_CMD, U_C):
        with pytest.raises(ValueError, match="non_finite"):
            decode(encode(kind, 1, (0.0, math.nan)))


def test_realtime_at_half_a_millisecond_reports_its_timing():
    """10 s simulated at T_f = 0.5 ms, the fast loop in the Rust client: 20,000 steps in
    about 10 s of wall-clock. The machine is shared, so the timing is reported, not
    asserted tight; loopback loses nothing. The vessel keeps its course in calm water
    from rest, so its commands stay zero and no scheduling of the client (late commands
    held) can move the plant or end the session early: what is asserted holds on any
    load. (A turn closed over a loaded machine is a different plant: the fast loop then
    sees a varying delay, which the test must not depend on; docs/hil.md.)"""
    sim = Simulator()
    assert sim.fast_dt == 0.0005
    with PlantServer(sim, 10.0, pace="realtime", rate="fast", record=True) as server:
        client = run_client(server.address, sim, 0.0, rate="fast")
        report = server.wait(timeout=120.0)
    assert report is not None and report["stopped"] is None, report["stopped"]
    c, t = report["counters"], report["timing"]
    assert report["steps"] == 20_000 and c["applied"] + c["held"] == 20_000
    assert client["answered"] + client["repeated"] >= 20_000 and client["refused"] == 0
    assert c["lost"] == 0, c  # a late command is counted late; none vanishes on loopback
    assert t["period_s"] == 0.0005 and t["samples"] == 20_000
    assert 0 < t["p50_s"] <= t["p99_s"] <= t["max_s"]
    rec = report["record"]
    assert not rec["commands"].any() and not rec["sensors"][:, 1:].any()
    print(
        f"\nrealtime T_f = 0.5 ms, 10 s: period p50 {t['p50_s'] * 1e6:.1f} us, p99 "
        f"{t['p99_s'] * 1e6:.1f} us, max {t['max_s'] * 1e6:.1f} us; deadline misses "
        f"{t['deadline_misses']}; held {c['held']} (late {c['late']}, lost {c['lost']}); "
        f"wall-clock {t['elapsed_s']:.3f} s"
    )


def test_a_late_command_is_held_from_the_next_step_without_its_own():
    """A real-time slow-rate Python firmware that answers each sensor frame only once the
    next one is in: by causality every command comes after its step was taken (late,
    whatever the load). The server holds the newest late command, as a servo amplifier
    holds what it last received, never an older one, never one not yet sent. Each command
    carries its step in its value (δ_cmd_r = (n + 1)·1e-5 rad) to be traced."""
    sim = Simulator()
    with PlantServer(sim, 0.3, pace="realtime", rate="slow") as server:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.settimeout(10.0)
            s.connect(server.address)
            s.send(encode(HELLO, 0))
            pending = None
            while True:
                kind, seq, _ = decode(s.recv(200))
                if pending is not None:
                    s.send(encode(DELTA_CMD, pending, ((pending + 1) * 1e-5, 0.0)))
                if kind == END:
                    break
                pending = seq
        report = server.wait(timeout=60.0)
    assert report is not None and report["stopped"] is None
    c, n = report["counters"], report["steps"]
    assert n == 30 and (c["applied"], c["held"]) == (0, n) and c["lost"] == 0
    src = np.rint(report["record"]["commands"][:, 0] / 1e-5).astype(int) - 1  # -1: none yet
    assert src[0] == -1 and (np.diff(src) >= 0).all()  # never an older command
    assert (src < np.arange(n)).all()  # never one answering a step not yet taken
    assert src[-1] >= 1  # late commands were applied (not the first hold forever)


def test_server_lifecycle_and_refusals():
    sim = Simulator()
    server = PlantServer(sim, 0.1, hello_timeout=0.05)
    assert not server.running and server.address[1] > 0
    assert "PlantServer(127.0.0.1:" in repr(server)
    with pytest.raises(RuntimeError, match="not started"):
        server.wait(timeout=0.0)
    server.start()
    with pytest.raises(RuntimeError, match="already started"):
        server.start()
    report = server.wait(timeout=30.0)
    assert report is not None and report["stopped"] == "no client came"
    # stop() on a server waiting for its client ends it at once
    server = PlantServer(sim, 0.1).start()
    assert server.stop()["stopped"] == "stopped before a client came"
    with pytest.raises(ValueError, match="rate"):
        PlantServer(sim, 1.0, rate="medium")
    with pytest.raises(ValueError, match="pace"):
        PlantServer(sim, 1.0, pace="leisurely")
    with pytest.raises(ValueError, match="command_timeout"):
        PlantServer(sim, 1.0, command_timeout=-1.0)
    with pytest.raises(ValueError, match="duration"):
        PlantServer(sim, -1.0)
    with pytest.raises(TypeError, match="simulator"):
        PlantServer("sim", 1.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="seed"):
        PlantServer(sim, 1.0, seed=-1)
    with pytest.raises(OSError):
        run_client(("127.0.0.1", 9), sim, 10.0, timeout=0.05)  # nobody there


def test_cli_serves_one_session():
    sim = Simulator()
    cmd = [sys.executable, "-m", "fshv.cli", "hil", "--rate", "slow", "--duration", "0.05"]
    cmd += ["--sensors", "typical", "--command-hold", "ramp", "--noise-seed", "3"]
    p = subprocess.Popen([*cmd, "--hello-timeout", "30"], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout is not None
        first = p.stdout.readline()
        assert first.startswith("fshv hil: listening on 127.0.0.1:"), first
        port = int(first.split()[4].rsplit(":", 1)[1])
        run_client(("127.0.0.1", port), sim, 10.0, rate="slow")
        out, _ = p.communicate(timeout=60)
    finally:
        p.kill()
        p.wait()
    assert p.returncode == 0
    assert "steps 5 " in out and "applied 5, held 0" in out


@pytest.mark.parametrize("hs", ["-1", "nan"])
def test_cli_refuses_a_bad_sea_instead_of_serving_calm_water(hs, capsys):
    from fshv.cli import main

    assert main(["hil", "--hs", hs, "--hello-timeout", "0.1"]) == 2
    assert f"invalid hs = {'NaN' if hs == 'nan' else hs}" in capsys.readouterr().err


@pytest.mark.parametrize("sensors", [None, "typical"])
def test_fmu_run_by_fmpy_matches_the_in_process_plant(tmp_path, sea, sensors):
    """With a sensor model the FMU's outputs are the run's measurements (same seed)."""
    fmpy = pytest.importorskip("fmpy", reason="the [fmu] extra: pip install fshv[fmu]")
    pytest.importorskip("pythonfmu", reason="the [fmu] extra: pip install fshv[fmu]")
    from fshv.hil import build_fmu

    sim = Simulator(sensors=None if sensors is None else fshv.Sensors.typical())
    tr = sim.run(40.0, 2.0, sea=sea, servo_disturbance=DIST, seed=5, fast_log=True)
    fmu = build_fmu(tmp_path, sim, duration=2.0, sea=sea, servo_disturbance=DIST, seed=5)
    # FMPy's validator checks the model description against FMI 2.0 (pythonfmu alone
    # left ModelStructure/InitialUnknowns empty)
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu)) == []
    inp = np.zeros(
        len(tr.t), dtype=[("time", float), ("delta_cmd_r", float), ("delta_cmd_a", float)]
    )
    inp["time"], inp["delta_cmd_r"], inp["delta_cmd_a"] = (
        tr.t,
        tr.delta_cmd[:, 0],
        tr.delta_cmd[:, 1],
    )
    names = ["roll", "yaw", "roll_rate", "yaw_rate", "delta_r", "delta_a"]
    res = fmpy.simulate_fmu(
        str(fmu),
        stop_time=float(tr.t[-1]),
        step_size=sim.slow_dt,
        output_interval=sim.slow_dt,
        input=inp,
        output=names,
    )
    assert len(res) == len(tr.t)
    y = tr if sensors is None else tr.measured
    delta = tr.delta if sensors is None else tr.fast.measured_delta[:: sim.fast_substeps]
    want = {
        "roll": y.roll,
        "yaw": y.yaw,
        "roll_rate": y.roll_rate,
        "yaw_rate": y.yaw_rate,
        "delta_r": delta[:, 0],
        "delta_a": delta[:, 1],
    }
    if sensors is not None:
        assert np.abs(want["roll"] - tr.roll).max() > 1e-5  # noise: not the true states
    for name in names:
        np.testing.assert_allclose(res[name], want[name], rtol=0, atol=1e-9, err_msg=name)
    assert np.ptp(tr.yaw) > 0.01 and np.ptp(tr.delta[:, 0]) > 1e-3  # a plant in motion


def test_module_exports():
    assert set(hil.__all__) <= set(dir(hil))


STEPPER_THREADS = r"""
import threading
from fshv import _core
s = _core.Stepper({}, 40.0)
def stepping():
    for _ in range(20_000):
        s.step((0.0, 0.0))
t = threading.Thread(target=stepping)
t.start()
reads = 0
while t.is_alive():
    s.sensors()
    reads += s.done is not None
t.join()
print("done", reads > 0)
"""


def test_a_stepper_shared_by_two_threads_does_not_deadlock():
    # it did: step held the lock with the GIL released, sensors() held the GIL waiting
    # for the lock (the timeout only guards against that hang)
    p = subprocess.run(
        [sys.executable, "-c", STEPPER_THREADS], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0 and p.stdout.strip() == "done True", p.stdout + p.stderr


def test_a_long_repr_with_wide_characters_is_cut_not_panicked():
    with pytest.raises(TypeError, match="must be a real number"):
        fshv._core.sea_components("é" * 40, 0.0, 10, 0)


def test_build_fmu_takes_a_numpy_servo_disturbance(tmp_path):
    pytest.importorskip("pythonfmu", reason="the [fmu] extra: pip install fshv[fmu]")
    from fshv.hil import build_fmu

    path = build_fmu(tmp_path, Simulator(), 1.0, servo_disturbance=np.array([10.0, -5.0]))
    assert path.exists() and path.stat().st_size > 0


SERVER_THREADS = r"""
import socket, threading
import fshv
from fshv.hil import HELLO, PlantServer, encode
server = PlantServer(fshv.Simulator(), 600.0).start()
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
    s.connect(server.address)
    s.send(encode(HELLO, 0))
    s.recv(200)  # the session is under way; nobody answers it
    go, polls = [True], [0]
    def poll():
        while go[0]:
            server.running
            polls[0] += 1
    t = threading.Thread(target=poll)
    t.start()
    while polls[0] < 100:
        pass
    report = server.stop()
    go[0] = False
    t.join()
print("stopped", report["stopped"] is not None)
"""


def test_stopping_a_server_another_thread_polls_does_not_deadlock():
    # it did: stop() joined the serving thread holding the state lock, the poller held
    # the GIL waiting for that lock (the timeout only guards against that hang)
    p = subprocess.run(
        [sys.executable, "-c", SERVER_THREADS], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0 and p.stdout.strip() == "stopped True", p.stdout + p.stderr


def test_a_flood_of_foreign_datagrams_does_not_hold_off_the_command_timeout():
    server = PlantServer(Simulator(), 600.0, command_timeout=0.05).start()
    with (
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as client,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as flood,
    ):
        client.connect(server.address)
        client.send(encode(HELLO, 0))
        client.recv(200)  # then silent; the flood comes from another address
        sent = 0
        while server.running and sent < 5_000_000:
            flood.sendto(b"junk", server.address)
            sent += 1
        report = server.wait(60.0)
    assert report is not None and "fell silent" in report["stopped"], report
    assert report["counters"]["foreign"] > 0


def test_bad_client_timeouts_and_stepper_commands_are_refused():
    from fshv import _core

    with pytest.raises(ValueError, match="invalid timeout = 1e300"):
        fshv.hil.run_client(("127.0.0.1", 9), Simulator(), 0.0, timeout=1e300)
    s = _core.Stepper({}, 0.1)
    for bad in ((math.inf, 0.0), (0.0, math.nan)):
        with pytest.raises(ValueError, match="invalid command\\[[01]\\]"):
            s.step(bad)
    assert s.sensors()[0] == 0.0  # nothing stepped


def test_a_client_whose_server_is_silent_times_out_saying_so():
    """A socket that never answers: the client's read timeout is a TimeoutError (an
    OSError) that says what happened, not EAGAIN's "resource temporarily unavailable"."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:
        silent.bind(("127.0.0.1", 0))
        with pytest.raises(TimeoutError, match=r"no frame from the server within timeout = 0\.2 s"):
            run_client(silent.getsockname(), Simulator(), 0.0, timeout=0.2)
        assert decode(silent.recv(100))[0] == HELLO  # the client did say hello
