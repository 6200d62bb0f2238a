"""Adversarial input: only ValueError or TypeError may come out of the public API, never a
panic (pyo3's PanicException), a crash, or garbage. Numerical failure during a run is the
documented ``diverged`` outcome."""

import math
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fshv

ALLOWED = (ValueError, TypeError)

nasty_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [0.0, -0.0, -1.0, 1e308, -1e308, 5e-324, float("nan"), float("inf"), -float("inf")]
    ),
)
nasty = st.one_of(
    nasty_floats,
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.none(),
    st.text(max_size=5),
    st.lists(nasty_floats, max_size=3),
    st.tuples(nasty_floats, nasty_floats),
    st.dictionaries(st.text(max_size=4), nasty_floats, max_size=2),
)
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def only_allowed(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ALLOWED:
        return None


@FAST
@given(field=st.sampled_from(list(fshv.Vessel.__dataclass_fields__.keys())), value=nasty)
def test_vessel_fields(field, value):
    v = only_allowed(fshv.Vessel, **{field: value})
    if v is not None:
        assert all(math.isfinite(x) for x in v.to_dict().values())


def as_stored(value, pair):
    """What a parameter object holds for an accepted input: floats; for a per-surface
    field a (rudder, aileron) tuple, a number meaning both."""
    if not pair:
        return float(value)
    return (float(value),) * 2 if np.ndim(value) == 0 else tuple(float(x) for x in value)


def assert_holds(obj, given):
    """``obj`` holds the ``given`` fields as floats, every other field at its default, and
    nothing non-finite."""
    default = type(obj)().to_dict()
    for name, v in obj.to_dict().items():
        flat = v if isinstance(v, tuple) else (v,)
        assert all(type(x) is float and math.isfinite(x) for x in flat), (name, v)
        if name in given:
            assert v == as_stored(given[name], isinstance(default[name], tuple)), (name, v)
        else:
            assert v == default[name], name


@FAST
@given(field=st.sampled_from(list(fshv.Gains.__dataclass_fields__.keys())), value=nasty)
def test_gains_fields(field, value):
    g = only_allowed(fshv.Gains, **{field: value})
    if g is not None:
        assert_holds(g, {field: value})


@FAST
@given(a2=nasty, b2=nasty)
def test_servo_fields(a2, b2):
    s = only_allowed(fshv.Servo, a2=a2, b2=b2)
    if s is not None:
        assert_holds(s, {"a2": a2, "b2": b2})
        assert all(x > 0 for x in s.a2)  # MODEL.md §3's sign fix


@FAST
@given(field=st.sampled_from(list(fshv.WaveGeometry.__dataclass_fields__.keys())), value=nasty)
def test_geometry_fields(field, value):
    w = only_allowed(fshv.WaveGeometry, **{field: value})
    if w is not None:
        assert_holds(w, {field: value})


@FAST
@given(
    hs=nasty,
    direction=nasty,
    n=st.one_of(nasty, st.integers(-5, 200)),
    seed=st.one_of(nasty, st.integers(0, 2**64 - 1)),
    spectrum=st.sampled_from(["ittc", "jonswap", "x", ""]),
)
def test_sea_constructor(hs, direction, n, seed, spectrum):
    sea = only_allowed(
        fshv.Sea, hs, direction_deg=direction, n_components=n, seed=seed, spectrum=spectrum
    )
    if sea is not None:
        c = sea.components()
        assert all(np.all(np.isfinite(a)) for a in c.values())
        assert abs(4 * math.sqrt(np.sum(c["amplitude"] ** 2) / 2) - sea.hs) <= 1e-9 * max(sea.hs, 1)


arrays = st.one_of(
    st.lists(nasty_floats, max_size=4),
    st.builds(lambda n: np.ones((n, 2)), st.integers(0, 3)),
    st.builds(lambda n: np.arange(2 * n, dtype=float)[::2], st.integers(0, 4)),  # non-contiguous
    st.builds(lambda n: np.ones(n, dtype=np.int32), st.integers(0, 3)),
    st.just("abc"),
    st.just(None),
    st.just([[1.0], [2.0]]),
)


@FAST
@given(w=arrays, a=arrays, p=arrays, d=arrays)
def test_sea_from_components(w, a, p, d):
    sea = only_allowed(fshv.Sea.from_components, w, a, p, d)
    if sea is not None:
        z = only_allowed(sea.elevation, [0.0, 1.0])
        assert z is None or np.all(np.isfinite(z))


@FAST
@given(t=st.one_of(arrays, nasty), north=nasty, east=nasty)
def test_sea_elevation(t, north, east):
    sea = fshv.Sea(1.0, n_components=3)
    z = only_allowed(sea.elevation, t, north=north, east=east)
    if z is not None:
        assert np.shape(z) == np.shape(np.asarray(t, dtype=float))
        assert np.all(np.isfinite(z))
        # ζ = Σ a_j cos θ_j: never beyond the sum of the amplitudes
        assert np.all(np.abs(z) <= np.sum(sea.components()["amplitude"]) + 1e-12)


sim_kwargs = st.fixed_dictionaries(
    {},
    optional={
        "controller": st.one_of(st.sampled_from(["rise_dob", "state_feedback", "pid"]), nasty),
        "slow_dt": nasty,
        "fast_substeps": st.one_of(st.integers(-3, 41), nasty),
        "reference_wn": nasty,
        "reference_zeta": nasty,
        "plant_vessel": st.one_of(
            st.none(),
            st.dictionaries(st.sampled_from(["u0", "gm_t", "iz", "bogus"]), nasty, max_size=2),
        ),
        "plant_servo": st.one_of(st.none(), st.fixed_dictionaries({"a2": nasty})),
        "gains": st.one_of(st.none(), st.fixed_dictionaries({"beta": nasty})),
        "vessel": nasty,
    },
)


@FAST
@given(kw=sim_kwargs)
def test_simulator_constructor(kw):
    sim = only_allowed(fshv.Simulator, **kw)
    if sim is None:
        return
    default = fshv.Simulator()
    for name in ("controller", "slow_dt", "fast_substeps", "reference_wn", "reference_zeta"):
        got = getattr(sim, name)
        assert got == kw.get(name, getattr(default, name)), name
        assert type(got) is type(getattr(default, name)), name
    assert sim.controller in ("rise_dob", "state_feedback")
    assert math.isfinite(sim.fast_dt) and sim.fast_dt == sim.slow_dt / sim.fast_substeps > 0
    assert sim.gains == fshv.Gains(**(kw.get("gains") or {}))
    assert sim.vessel == fshv.Vessel()  # "vessel" only ever valid as None here
    for name, cls in (("plant_vessel", fshv.Vessel), ("plant_servo", fshv.Servo)):
        fields = kw.get(name)
        assert getattr(sim, name) == (None if fields is None else cls(**fields)), name
    assert fshv.Simulator(**sim.arguments()) == sim


run_kwargs = st.fixed_dictionaries(
    {"course_deg": nasty, "duration": st.one_of(nasty, st.floats(0.0, 0.3))},
    optional={
        "servo_disturbance": st.one_of(
            nasty,
            st.fixed_dictionaries(
                {}, optional={"bias": nasty, "amplitude": nasty, "frequency": nasty, "oops": nasty}
            ),
        ),
        "initial": st.one_of(
            nasty,
            st.dictionaries(
                st.sampled_from(["roll", "yaw", "roll_rate", "yaw_rate", "pitch"]),
                nasty,
                max_size=3,
            ),
        ),
        "decimate": st.one_of(nasty, st.integers(-2, 5)),
        "fast_log": st.one_of(st.booleans(), nasty),
        "sea": st.one_of(st.none(), st.just("rough"), st.just(fshv.Sea(2.0, n_components=5))),
    },
)


@FAST
@given(kw=run_kwargs)
def test_run(kw):
    sim = fshv.Simulator()
    tr = only_allowed(sim.run, **kw)
    if tr is not None:
        for name, arr in tr.to_dict().items():
            assert np.all(np.isfinite(arr)), name
        assert tr.diverged or len(tr) >= 1


@FAST
@given(
    gains=st.fixed_dictionaries(
        {
            "alpha1": st.floats(0.01, 1e4),
            "alpha2": st.floats(0.01, 1e4),
            "beta": st.floats(0, 1e4),
            "k1_0": st.floats(0, 1e3),
        }
    ),
    course=st.floats(-720, 720),
    hs=st.one_of(st.just(0.0), st.floats(0.01, 8)),
)
def test_wild_but_valid_gains_end_in_a_finite_log(gains, course, hs):
    """Any valid configuration runs to the end or diverges cleanly: finite samples only."""
    g = fshv.Gains(**gains, k1_max=max(gains["k1_0"], 100.0))
    tr = fshv.Simulator(gains=g).run(course, 3.0, sea=fshv.Sea(hs, n_components=5))
    for name, arr in tr.to_dict().items():
        assert np.all(np.isfinite(arr)), name
    assert np.all(np.abs(tr.roll) <= np.pi / 2)
    if tr.diverged:
        assert tr.diverged_at <= 3.0 + 1e-9 and len(tr) <= round(tr.diverged_at / 0.01)


def test_tiny_values_are_named_readably():
    with pytest.raises(ValueError, match="hs = 5e-324"):
        fshv.Sea(5e-324)
    with pytest.raises(ValueError, match="omega = 10000000"):
        fshv.Sea.from_components([1e7], [0.1], [0.0], [0.0])


def test_memory_limits_give_a_clear_error_suggesting_decimation():
    with pytest.raises(ValueError, match="decimate"):
        fshv.Simulator().run(10, 86400.0)  # 8.6 million samples
    with pytest.raises(ValueError, match="duration"):
        fshv.Simulator().run(10, 1e7, decimate=10**6)  # 1e9 ticks
    with pytest.raises(ValueError, match="fast_log"):
        fshv.Simulator().run(10, 10000.0, fast_log=True)


def test_one_hour_decimated_run_stays_small():
    sea = fshv.Sea(1.5, n_components=50, seed=5)
    tr = fshv.Simulator().run(60, 3600.0, sea=sea, decimate=100)
    assert len(tr) == 3601 and not tr.diverged
    assert sum(a.nbytes for a in tr.to_dict().values()) < 1_000_000
    assert tr.metrics()["duration_s"] == pytest.approx(3600.0)


def test_threads_share_one_simulator_and_match_sequential_runs():
    sim = fshv.Simulator()
    seas = [fshv.Sea(1.5, n_components=20, seed=s) for s in range(6)]
    expected = [sim.run(60, 20, sea=s).yaw for s in seas]
    got = [None] * len(seas)

    def work(i):
        got[i] = sim.run(60, 20, sea=seas[i]).yaw

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(seas))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(expected, got):
        np.testing.assert_array_equal(a, b)


def test_the_gil_is_released_during_a_run():
    """While a long run works in Rust, this thread keeps running Python code: with the GIL
    held it could not run at all until the run ends."""
    sim = fshv.Simulator()
    sea = fshv.Sea(1.5, n_components=50, seed=1)
    done = threading.Event()
    box = {}

    def work():
        box["tr"] = sim.run(60, 600.0, sea=sea, decimate=10)
        done.set()

    th = threading.Thread(target=work)
    ticks = 0
    th.start()
    while not done.is_set():
        ticks += 1
        sum(range(100))
    th.join()
    assert len(box["tr"]) == 6001
    assert ticks > 1000, f"the main thread ran only {ticks} iterations during the run"


INTERRUPT_SCRIPT = r"""
import sys, time, fshv
sim = fshv.Simulator()
sea = fshv.Sea(1.5, n_components=200, seed=1)
print("ready", flush=True)
t0 = time.perf_counter()
try:
    sim.run(60, 36000.0, sea=sea, decimate=1000)
except KeyboardInterrupt:
    print(f"interrupted {time.perf_counter() - t0:.3f}", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


def interrupt(script, after):
    """Runs ``script`` in a fresh interpreter, sends SIGINT ``after`` s after it prints
    "ready"; returns (exit code, the next line it prints, seconds from SIGINT to it)."""
    import signal
    import subprocess
    import sys
    import time

    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(after)
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline()
        waited = time.perf_counter() - sent
        p.communicate(timeout=30)
    finally:
        p.kill()  # a run that did not stop must not outlive the test
        p.wait()
    return p.returncode, line, waited


# The runs interrupted below would take hours; stopping at all is the event asserted.
# How long it took is printed (5-20 ms on the project's machine: within the 20 ms signal
# poll and the runs' own cancel poll), with a bound only against a hang.
STOPPED_WITHIN_S = 20.0


def test_ctrl_c_stops_a_long_run_promptly():
    code, line, waited = interrupt(INTERRUPT_SCRIPT, 0.5)
    assert code == 3 and line.startswith("interrupted"), line
    print(f"\nrun: SIGINT to KeyboardInterrupt {waited * 1e3:.0f} ms")
    assert waited < STOPPED_WITHIN_S, f"took {waited:.2f} s to stop"


MC_INTERRUPT_SCRIPT = r"""
import os, sys, time, fshv
def threads():
    return len(os.listdir("/proc/self/task"))
base = threads()
print("ready", flush=True)
t0 = time.perf_counter()
try:
    fshv.monte_carlo(100000, 60.0, 600.0, sea=fshv.SeaDistribution(hs=(0.5, 2.5)), workers=2, progress=False)
except KeyboardInterrupt:
    stopped = time.perf_counter()
    for _ in range(100):
        if threads() <= base:
            break
        time.sleep(0.01)
    print(f"interrupted threads={threads()} base={base}", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


def test_ctrl_c_stops_a_long_monte_carlo_promptly_and_leaves_no_threads():
    code, line, waited = interrupt(MC_INTERRUPT_SCRIPT, 1.0)
    assert code == 3, line
    fields = dict(kv.split("=") for kv in line.split()[1:])
    assert int(fields["threads"]) <= int(fields["base"]), line
    print(f"\nmonte_carlo: SIGINT to KeyboardInterrupt {waited * 1e3:.0f} ms")
    assert waited < STOPPED_WITHIN_S, f"took {waited:.2f} s to stop"


@FAST
@given(
    hs=st.one_of(nasty, st.tuples(nasty, nasty)),
    direction=st.one_of(nasty, st.tuples(nasty, nasty)),
    n=st.one_of(nasty, st.integers(-2, 60)),
    spectrum=st.sampled_from(["ittc", "jonswap", "?"]),
)
def test_sea_distribution_arguments(hs, direction, n, spectrum):
    d = only_allowed(
        fshv.SeaDistribution, hs=hs, direction_deg=direction, spectrum=spectrum, n_components=n
    )
    if d is None:
        return
    for got, value in ((d.hs, hs), (d.direction_deg, direction)):
        want = (float(value),) * 2 if np.ndim(value) == 0 else tuple(float(x) for x in value)
        assert got == want and all(math.isfinite(x) for x in got) and got[0] <= got[1]
    assert d.hs[0] >= 0 and d.spectrum == spectrum and spectrum in ("ittc", "jonswap")
    assert d.n_components == n
    same = fshv.SeaDistribution(d.hs, d.direction_deg, spectrum=spectrum, n_components=n)
    assert d == same


@FAST
@given(
    vessel=nasty,
    servo=nasty,
    dist=st.one_of(st.none(), nasty),
    distribution=st.sampled_from(["uniform", "normal", "cauchy"]),
    fields=st.one_of(
        st.none(),
        st.dictionaries(st.sampled_from(["n_delta_r", "u0", "a2_r", "warp"]), nasty, max_size=2),
    ),
)
def test_uncertainty_arguments(vessel, servo, dist, distribution, fields):
    u = only_allowed(
        fshv.Uncertainty,
        vessel=vessel,
        servo=servo,
        servo_disturbance=dist,
        distribution=distribution,
        fields=fields,
    )
    if u is None:
        return
    assert u.distribution == distribution and distribution in ("uniform", "normal")
    widths = u.to_dict()
    fields = fields or {}
    assert set(widths["vessel"]) == set(fshv.Vessel.__dataclass_fields__)
    # None is accepted as "no uncertainty" (the binding reads it as 0)
    for group, overall in (("vessel", vessel), ("servo", servo)):
        for name, w in widths[group].items():
            assert w == fields.get(name, overall), name
            assert w is None or (math.isfinite(w) and w >= 0), name


@FAST
@given(
    n=st.one_of(nasty, st.integers(-2, 6)),
    course=nasty,
    duration=st.one_of(nasty, st.floats(0.0, 0.5)),
    seed=st.one_of(nasty, st.integers(0, 2**64 - 1)),
    workers=st.one_of(st.none(), nasty, st.integers(-1, 3)),
    chunk=st.one_of(st.none(), nasty, st.integers(-1, 3)),
    keep=st.sampled_from(["metrics", "trajectories", "all"]),
    decimate=st.one_of(st.none(), nasty, st.integers(-1, 3)),
)
def test_monte_carlo_arguments(n, course, duration, seed, workers, chunk, keep, decimate):
    r = only_allowed(
        fshv.monte_carlo,
        n,
        course,
        duration,
        sea=fshv.SeaDistribution(hs=(0.5, 1.0), n_components=5),
        uncertainty=fshv.Uncertainty(0.1, 0.1),
        seed=seed,
        workers=workers,
        chunk_size=chunk,
        progress=False,
        keep=keep,
        decimate=decimate,
    )
    if r is not None:
        assert len(r) == n
        for i in range(len(r)):
            only_allowed(r.replay, i)
        for bad in (-1, 1.5, "0", None):
            with pytest.raises(ALLOWED):
                r.replay(bad)
        with pytest.raises(IndexError, match=f"run {len(r)} is not in this batch"):
            r.replay(len(r))  # out of range, as a sequence says it


def test_monte_carlo_memory_bounds_are_clear():
    with pytest.raises(ValueError, match="decimate"):
        fshv.monte_carlo(10_000, 60, 600.0, keep="trajectories", decimate=1, progress=False)
    with pytest.raises(ValueError, match="n_runs"):
        fshv.monte_carlo(10**9, 60, 1.0, progress=False)


# Defects an independent review found, each now refused or reported.


def test_a_simulator_refuses_attribute_assignment():
    sim = fshv.Simulator()
    with pytest.raises(AttributeError, match="immutable"):
        sim.gains = fshv.Gains.paper()
    assert sim.gains == fshv.Gains()


def test_a_missing_controller_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="controller"):
        fshv.Simulator(controller=None)


def test_a_missing_slow_dt_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="slow_dt"):
        fshv.Simulator(slow_dt=None)


def test_an_absurd_reference_bandwidth_is_refused_with_its_value():
    with pytest.raises(ValueError, match="reference_wn = 1e300"):
        fshv.Simulator(reference_wn=1e300)


def test_a_peak_period_with_the_ittc_spectrum_is_refused():
    with pytest.raises(ValueError, match="tp = 5"):
        fshv.Sea(1.5, spectrum="ittc", tp=5.0)


def test_a_tiny_jonswap_peak_period_is_refused():
    with pytest.raises(ValueError, match="tp"):
        fshv.Sea(1.5, spectrum="jonswap", tp=1e-5)


def test_a_nan_wave_direction_is_refused():
    with pytest.raises(ValueError, match="direction_deg = nan"):
        fshv.Sea(1.5, direction_deg=float("nan"))


def test_an_impossible_batch_wave_height_is_named_in_the_error():
    with pytest.raises(ValueError, match="sea.hs"):
        fshv.monte_carlo(2, 60, 1.0, sea=fshv.SeaDistribution(hs=(150.0, 200.0)), progress=False)


def test_numpy_scalars_are_accepted_as_plain_floats():
    assert fshv.Servo(a2=np.int64(15)).a2 == (15.0, 15.0)
    c1 = fshv.Gains(c1=(np.float32(6.5), 5)).c1
    assert c1 == (6.5, 5.0) and all(type(x) is float for x in c1)


def test_an_overflowing_component_count_is_a_value_error():
    with pytest.raises(ValueError, match="n_components"):
        fshv.Sea(1.0, n_components=2**70)


@pytest.mark.parametrize("tp", [0.6, 6.0, 200.0])
def test_jonswap_components_sit_around_their_peak(tp):
    c = fshv.Sea(2.0, n_components=40, spectrum="jonswap", tp=tp).components()
    wp = 2 * math.pi / tp
    median = np.median(c["omega"])
    assert 0.8 < median / wp < 1.3, (median, wp)
    assert abs(4 * math.sqrt(np.sum(c["amplitude"] ** 2) / 2) - 2.0) < 1e-9


def test_a_controller_failure_is_a_divergence_with_its_reason():
    # α1 = 1e300: e2 overflows once the heading error is non-zero; the RISE step refuses
    # to return a non-finite command and the run stops there, cleanly.
    tr = fshv.Simulator(gains=fshv.Gains(alpha1=1e300)).run(60, 5)
    assert tr.diverged and "slow controller" in tr.diverged_reason
    assert all(np.all(np.isfinite(a)) for a in tr.to_dict().values())
    assert math.isnan(tr.metrics()["settling_time_s"])


SWALLOWED_SCRIPT = r"""
import os, signal, sys
from concurrent.futures import Future
import fshv
from fshv.batch import montecarlo

class Swallow:
    # Ctrl-C while a finalizer runs: Python prints "Exception ignored in" and drops it
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):
            pass

calls = [0]
real = montecarlo.run_chunk
def run_chunk(*args):
    out = real(*args)
    calls[0] += 1
    if calls[0] == 2:
        Swallow()
    return out

class Sync:  # an executor that runs each chunk as it is submitted
    def submit(self, fn, *args):
        f = Future()
        f.set_result(fn(*args))
        return f

montecarlo.run_chunk = run_chunk
for name, kw in (("loop", {}), ("executor", {"executor": Sync()})):
    calls[0] = 0
    try:
        fshv.monte_carlo(400, 30.0, 0.1, chunk_size=4, workers=1, progress=False, **kw)
        print(name, "finished", calls[0])
    except KeyboardInterrupt:
        print(name, "interrupted", calls[0])
"""


def test_a_ctrl_c_a_finalizer_swallows_still_stops_a_batch():
    import subprocess
    import sys

    p = subprocess.run(
        [sys.executable, "-c", SWALLOWED_SCRIPT], capture_output=True, text=True, timeout=120
    )
    assert "Exception ignored" in p.stderr, p.stderr  # the interrupt was swallowed there
    lines = p.stdout.split("\n")
    # stopped right after the chunk it was pressed in, not after all 100
    assert lines[0] == "loop interrupted 2", p.stdout + p.stderr
    assert lines[1].startswith("executor interrupted"), p.stdout + p.stderr


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_a_non_finite_course_is_named_in_degrees_as_given(bad):
    for call in (
        lambda: fshv.Simulator().run(bad, 1.0),
        lambda: fshv.monte_carlo(2, bad, 1.0, progress=False),
    ):
        with pytest.raises(ValueError, match=r"invalid course_deg = .*: must be finite \(deg\)"):
            call()


def test_ctrl_c_in_any_cli_command_exits_130_with_a_message():
    import signal
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "fshv.cli", "montecarlo", "--runs", "100000"]
    cmd += ["--duration", "600", "--no-progress"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().startswith("fshv montecarlo:")  # under way
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        p.kill()  # a hung batch of 100,000 long runs must not outlive the test
        p.wait()
    assert p.returncode == 130 and err.rstrip().endswith("fshv: interrupted"), err
    # no traceback of the command's; Python's own report of an interrupt it swallowed in
    # a finalizer ("Exception ignored in", which the latch then acted on) may precede it
    assert err.count("Traceback") == err.count("Exception ignored"), err


SWALLOWED_BEFORE_A_CHUNK = r"""
import os, signal
import fshv
from fshv.batch import montecarlo

class Swallow:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):
            pass

real = montecarlo.run_chunk
def run_chunk(*args):
    Swallow()  # swallowed just before the chunk: no signal is pending during it
    return real(*args)

montecarlo.run_chunk = run_chunk
try:
    # one chunk of 2,000 runs of an hour: hours, unless the batch's poll sees the latch
    fshv.monte_carlo(2000, 30.0, 3600.0, chunk_size=2000, workers=1, progress=False)
    print("finished")
except KeyboardInterrupt:
    print("interrupted")
"""


def test_a_ctrl_c_swallowed_just_before_a_chunk_stops_that_chunk():
    import subprocess
    import sys

    p = subprocess.Popen(
        [sys.executable, "-c", SWALLOWED_BEFORE_A_CHUNK],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        out, err = p.communicate(timeout=120)  # only a guard: the chunk alone takes hours
    finally:
        p.kill()
        p.wait()
    assert "Exception ignored" in err and out.strip() == "interrupted", out + err
