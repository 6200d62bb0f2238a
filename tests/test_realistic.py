"""The realistic plant from Python: the plant's flap limits (MODEL.md §12) and their
interplay with the controllers' own limits, the sensors (§13), the reference's turn
limits (§16) and §16's measured case."""

import math
import pathlib
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import fshv
from fshv.model.presets import TYPICAL_TURN_LIMITS

DATA = pathlib.Path(__file__).resolve().parent / "data"
DEG = math.pi / 180


@pytest.fixture(scope="module")
def hs3():
    """MODEL.md §16's sea: Hs 3 m, 50 components travelling towards 30°."""
    c = np.genfromtxt(DATA / "hs3_components.csv", delimiter=",", names=True)
    return fshv.Sea.from_components(
        c["omega_rad_s"], c["amplitude_m"], c["phase_rad"], c["direction_rad"]
    )


def s16_plant():
    """MODEL.md §16's perturbed plant, as written there (not scenarios.perturbed_plant())."""
    v = fshv.Vessel()
    pv = v.replace(
        k_p=v.k_p * 0.8,
        n_r=v.n_r * 1.2,
        n_p=v.n_p * 1.1,
        n_delta_r=v.n_delta_r * 0.85,
        k_delta_a=v.k_delta_a * 1.15,
    )
    ps = fshv.Servo(a2=(15.27 * 1.2, 38.27 * 0.8), b2=(22.18 * 0.9, 32.45 * 1.1))
    return {"plant_vessel": pv, "plant_servo": ps}


D2 = (10.0, -5.0)  # the study's servo bias, rad/s²
CONTROLLERS = ("rise_dob", "state_feedback")


# --- the parameter objects ---------------------------------------------------------


def test_flap_limits_object():
    t = fshv.FlapLimits.typical()
    assert t.delta_max == pytest.approx((25 * DEG, 15 * DEG), rel=1e-15)
    assert t.rate_max == pytest.approx((30 * DEG, 30 * DEG), rel=1e-15)
    assert fshv.FlapLimits(delta_max=0.3) == fshv.FlapLimits(delta_max=(0.3, 0.3))
    assert fshv.FlapLimits().delta_max is None and fshv.FlapLimits().rate_max is None
    assert t.replace(rate_max=None).rate_max is None
    assert pickle.loads(pickle.dumps(t)) == t and hash(t) == hash(fshv.FlapLimits.typical())
    assert "rate_max=(0.5235987755982988" in repr(t)
    with pytest.raises(AttributeError):
        t.delta_max = None  # type: ignore[misc]
    with pytest.raises(ValueError, match=r"plant_limits\.delta_max\[0\] \(rudder\) = 0"):
        fshv.FlapLimits(delta_max=(0.0, 0.3))
    with pytest.raises(ValueError, match=r"plant_limits\.rate_max\[1\] \(aileron\) = -1"):
        fshv.FlapLimits(rate_max=(1.0, -1.0))
    with pytest.raises(TypeError, match=r"plant_limits\.rate_max"):
        fshv.FlapLimits(rate_max="fast")


def test_sensors_object():
    s = fshv.Sensors.typical()
    assert s.noise["roll"] == pytest.approx(0.05 * DEG, rel=1e-15)
    assert s.quantum["delta_a"] == pytest.approx(0.05 * DEG, rel=1e-15)
    assert s.delay == {"roll": 1, "yaw": 1, "roll_rate": 1, "yaw_rate": 1}
    assert s.bias == {}
    assert pickle.loads(pickle.dumps(s)) == s and hash(s) == hash(fshv.Sensors.typical())
    assert s.replace(delay={}) != s and s.replace(delay={}).delay == {}
    with pytest.raises(TypeError):
        s.noise["roll"] = 1.0  # type: ignore[index]
    assert repr(fshv.Sensors(delay={"yaw": 2})) == "Sensors(delay={'yaw': 2})"
    with pytest.raises(ValueError, match=r"sensors\.noise\.roll = -1"):
        fshv.Sensors(noise={"roll": -1.0})
    with pytest.raises(ValueError, match=r"sensors\.quantum\.delta_r = 0"):
        fshv.Sensors(quantum={"delta_r": 0.0})
    with pytest.raises(ValueError, match="unknown sensors.bias channel 'pitch'"):
        fshv.Sensors(bias={"pitch": 0.1})
    with pytest.raises(TypeError, match=r"sensors\.delay\.yaw must be an integer"):
        fshv.Sensors(delay={"yaw": 1.5})
    with pytest.raises(ValueError, match=r"sensors\.delay\.yaw = -1"):
        fshv.Sensors(delay={"yaw": -1})


def test_simulator_takes_them_and_names_bad_values():
    sim = fshv.Simulator(
        plant_limits=fshv.FlapLimits.typical(),
        sensors=fshv.Sensors.typical(),
        **TYPICAL_TURN_LIMITS,
    )
    assert TYPICAL_TURN_LIMITS == {"reference_r_max": 5 * DEG, "reference_a_max": 2 * DEG}
    assert sim.config()["plant_limits"]["delta_max"] == fshv.FlapLimits.typical().delta_max
    assert pickle.loads(pickle.dumps(sim)) == sim
    assert sim.replace(sensors=None).sensors is None
    # dicts of the fields work as for the other parameter objects
    assert fshv.Simulator(plant_limits={"rate_max": 0.5}).plant_limits == fshv.FlapLimits(
        rate_max=0.5
    )
    assert fshv.Simulator(sensors={"delay": {"yaw": 1}}).sensors == fshv.Sensors(delay={"yaw": 1})
    with pytest.raises(ValueError, match="reference_r_max = -1"):
        fshv.Simulator(reference_r_max=-1.0)
    with pytest.raises(ValueError, match="reference_a_max = 0"):
        fshv.Simulator(reference_a_max=0.0)
    with pytest.raises(TypeError, match="reference_r_max"):
        fshv.Simulator(reference_r_max="5")
    with pytest.raises(TypeError, match="plant_limits must be a fshv.FlapLimits"):
        fshv.Simulator(plant_limits=0.3)
    with pytest.raises(TypeError, match="seed must be an integer"):
        fshv.Simulator().run(10, 1.0, seed=1.5)


# --- flap limits (MODEL.md §12) ------------------------------------------------------


def test_the_limits_hold_at_every_fast_sample_and_the_metrics_count_them(hs3):
    lim = fshv.FlapLimits.typical()
    # the baseline's 350° turn on §16's plant meets both the stops and the rate limit
    sim = fshv.Simulator(controller="state_feedback", plant_limits=lim, **s16_plant())
    tr = sim.run(350, 60, sea=hs3, servo_disturbance=D2, fast_log=True)
    m = tr.metrics()
    assert not tr.diverged
    d, r = tr.fast.delta[1:], tr.fast.delta_rate[1:]  # the state after each substep
    dm, rm = np.array(lim.delta_max), np.array(lim.rate_max)
    assert np.all(np.abs(d) <= dm) and np.all(np.abs(r) <= rm)
    at_stop = np.abs(d) == dm
    for i, s in enumerate("ra"):
        assert m[f"stop_fraction_{s}"] == np.count_nonzero(at_stop[:, i]) / len(d)
        assert m[f"max_delta_rate_{s}_deg_s"] == np.max(np.abs(r[:, i])) / DEG
        # the rate clamp leaves |δ̇| = δ̇_max, unless the stop then zeroes δ̇
        at_rate = np.count_nonzero(np.abs(r[:, i]) == rm[i])
        stopped = np.count_nonzero(at_stop[:, i] & (r[:, i] == 0))
        assert at_rate <= m[f"rate_limit_fraction_{s}"] * len(d) <= at_rate + stopped
    assert m["stop_fraction_r"] > 0.05 and m["rate_limit_fraction_r"] > 0.05


def test_without_limits_the_fractions_are_zero(hs3):
    tr = fshv.Simulator().run(60, 10, sea=hs3, fast_log=True)
    m = tr.metrics()
    for k in ("stop_fraction_r", "stop_fraction_a", "rate_limit_fraction_r"):
        assert m[k] == 0.0
    assert m["max_delta_rate_r_deg_s"] == np.max(np.abs(tr.fast.delta_rate[1:, 0])) / DEG > 0


def _no_windup(tr, sim):
    """Heading settled within 1° of the command, RISE gain and DOB estimate bounded."""
    m = tr.metrics()
    assert not tr.diverged, tr.diverged_reason
    assert math.isfinite(m["settling_time_s"]) and abs(m["final_heading_error_deg"]) < 1.0
    assert np.all(np.abs(tr.delta_cmd) <= np.array(sim.delta_max) + 1e-12)
    return m


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_controller_limits_equal_to_the_plants_give_no_windup(hs3, controller):
    # docs/realistic.md: delta_max = the stops, u_max = 1 (twice the command that cancels
    # the study's d2 bias through b2), so that the DOB's estimate stays bounded.
    lim = fshv.FlapLimits.typical()
    sim = fshv.Simulator(
        controller=controller, plant_limits=lim, delta_max=lim.delta_max, u_max=1.0
    )
    tr = sim.run(150, 120, sea=hs3, servo_disturbance=D2)
    _no_windup(tr, sim)
    assert np.max(tr.k1) < sim.gains.k1_max  # the RISE integral (44) does not rail
    assert np.max(np.abs(tr.f2_hat)) < 20.0  # rad/s²: d2 (10) plus the waves' share
    # Where the stops really act: the 350° turn on §16's plant without turn limits
    sim = sim.replace(**s16_plant())
    tr = sim.run(350, 120, sea=hs3, servo_disturbance=D2)
    m = _no_windup(tr, sim)
    assert m["stop_fraction_a"] > 0.1  # the aileron sits on its stop 15 % of the time
    assert np.max(np.abs(tr.f2_hat)) < 25.0
    if controller == "rise_dob":
        # without u_max the DOB winds up: it sees the stop as a disturbance it cannot
        # reject and its estimate grows by orders of magnitude (measured 2e5 rad/s²)
        wound = sim.replace(u_max=None).run(350, 120, sea=hs3, servo_disturbance=D2)
        assert np.max(np.abs(wound.f2_hat)) > 1e4
        # and without any controller limit the heading is lost (MODEL.md §16)
        lost = sim.replace(u_max=None, delta_max=None).run(350, 120, sea=hs3, servo_disturbance=D2)
        assert lost.diverged


# --- turn limits (MODEL.md §16) ------------------------------------------------------


@pytest.mark.parametrize("course", [10.0, 150.0, 350.0, -720.0])
def test_turn_limits_bound_the_reference_of_a_run(course):
    sim = fshv.Simulator(**TYPICAL_TURN_LIMITS)
    tr = sim.run(course, 400 if abs(course) > 400 else 120, decimate=1)
    r, a = TYPICAL_TURN_LIMITS["reference_r_max"], TYPICAL_TURN_LIMITS["reference_a_max"]
    ts = sim.slow_dt
    rate = np.diff(tr.yaw_ref) / ts
    acc = np.diff(rate) / ts
    # The state is projected exactly after each step; ψ_d's differences average the RK4
    # stages in between, where ψ̇_d may pass r_max by up to a_max T_s (a step reaching the
    # limit) and ψ̈_d pass a_max by the filter's jerk (≤ ω³|ψ_c|) times T_s.
    slack = sim.reference_wn**3 * abs(course) * DEG * ts
    assert np.max(np.abs(rate)) <= r + a * ts
    assert np.max(np.abs(acc)) <= a + slack
    # it reaches the command and stops there, without overshoot (ζ = 1)
    assert tr.yaw_ref[-1] == pytest.approx(course * DEG, abs=1e-6)
    over = (tr.yaw_ref - course * DEG) * math.copysign(1, course)
    assert np.max(over) < 1e-6


def test_without_turn_limits_the_run_is_the_linear_filters(hs3):
    a = fshv.Simulator().run(150, 20, sea=hs3)
    b = fshv.Simulator(reference_r_max=None, reference_a_max=None).run(150, 20, sea=hs3)
    assert a.yaw.tobytes() == b.yaw.tobytes() and a.yaw_ref.tobytes() == b.yaw_ref.tobytes()
    # the linear filter of §7 asks for 14°/s on a 150° turn, the limited one for 5°/s
    assert np.max(np.diff(a.yaw_ref)) / 0.01 / DEG > 13


def test_section_16_measured_case(hs3):
    """MODEL.md §16: 120 s from rest, its sea, d2 = (10, −5), flap limits 25°/15° and
    30°/s, its perturbed plant, 150° and 350°, with and without the turn limits."""
    out = {}
    for turn in (False, True):
        for course in (150, 350):
            for c in CONTROLLERS:
                sim = fshv.Simulator(
                    controller=c,
                    plant_limits=fshv.FlapLimits.typical(),
                    **s16_plant(),
                    **(TYPICAL_TURN_LIMITS if turn else {}),
                )
                out[turn, course, c] = sim.run(course, 120, sea=hs3, servo_disturbance=D2)
    # with the turn limits both controllers complete both turns
    for course in (150, 350):
        for c in CONTROLLERS:
            tr = out[True, course, c]
            assert not tr.diverged and abs(tr.metrics()["final_heading_error_deg"]) < 1.0
    # §16's figures at 350°: rise_dob 0.85° max roll against the baseline's 10.1°
    # (measured here: 0.846° and 10.120°)
    assert out[True, 350, "rise_dob"].metrics()["max_roll_deg"] == pytest.approx(0.85, abs=0.01)
    assert out[True, 350, "state_feedback"].metrics()["max_roll_deg"] == pytest.approx(
        10.1, abs=0.05
    )
    # without them: at 150° both still complete; at 350° rise_dob loses control (roll past
    # 90°, at 86.15 s here) while the baseline holds with max roll 10.3° (10.291° here)
    for c in CONTROLLERS:
        assert not out[False, 150, c].diverged
    lost = out[False, 350, "rise_dob"]
    assert lost.diverged and "rolled past 90" in lost.diverged_reason
    base = out[False, 350, "state_feedback"]
    assert not base.diverged
    assert base.metrics()["max_roll_deg"] == pytest.approx(10.3, abs=0.05)


# --- sensors (MODEL.md §13) ----------------------------------------------------------


def test_noise_and_bias_have_the_set_statistics():
    sig, bias = 1e-3, 5e-4
    sim = fshv.Simulator(
        sensors=fshv.Sensors(noise={"roll": sig, "yaw_rate": 2 * sig}, bias={"roll": bias})
    )
    tr = sim.run(0, 100, seed=3)  # a steady run: 10,001 samples
    n = len(tr)
    assert n == 10_001
    e = tr.measured.roll - tr.roll
    assert abs(e.mean() - bias) < 4 * sig / math.sqrt(n)
    assert abs(e.std() / sig - 1) < 4 / math.sqrt(2 * n)
    e = tr.measured.yaw_rate - tr.yaw_rate
    assert abs(e.mean()) < 4 * 2 * sig / math.sqrt(n)
    assert abs(e.std() / (2 * sig) - 1) < 4 / math.sqrt(2 * n)
    assert tr.measured.yaw.tobytes() == tr.yaw.tobytes()  # a channel not set is exact


def test_quantised_values_lie_on_the_grid_and_a_delay_is_an_exact_shift(hs3):
    q = 0.01 * DEG
    sim = fshv.Simulator(
        sensors=fshv.Sensors(quantum={"delta_r": q, "yaw": q}, delay={"roll": 3, "delta_a": 5})
    )
    tr = sim.run(60, 10, sea=hs3, fast_log=True)
    for v in (tr.fast.measured_delta[:, 0], tr.measured.yaw):
        k = v / q
        assert np.all(np.abs(k - np.round(k)) < 1e-9)
    assert np.max(np.abs(tr.measured.yaw - tr.yaw)) <= q / 2 * (1 + 1e-9)
    assert tr.measured.roll[3:].tobytes() == tr.roll[:-3].tobytes()
    assert np.all(tr.measured.roll[:3] == tr.roll[0])
    md, d = tr.fast.measured_delta[:, 1], tr.fast.delta[:, 1]
    assert md[5:].tobytes() == d[:-5].tobytes()


def test_the_seed_keys_the_noise_and_never_the_sea(hs3):
    sim = fshv.Simulator(sensors=fshv.Sensors.typical())
    a, b, c = (sim.run(60, 5, sea=hs3, seed=s, fast_log=True) for s in (1, 1, 2))
    assert a.measured.roll.tobytes() == b.measured.roll.tobytes()
    assert a.yaw.tobytes() == b.yaw.tobytes()
    assert a.fast.measured_delta_rate.tobytes() == b.fast.measured_delta_rate.tobytes()
    assert a.measured.roll.tobytes() != c.measured.roll.tobytes()
    assert a.yaw.tobytes() != c.yaw.tobytes()
    # the sea is the sea's seed alone: at t = 0 (same state) the wave moment is the same
    plain = fshv.Simulator().run(60, 5, sea=hs3)
    assert (
        a.wave_moment[0].tobytes() == c.wave_moment[0].tobytes() == plain.wave_moment[0].tobytes()
    )
    # without sensors the measurements are the states and the seed changes nothing
    p2 = fshv.Simulator().run(60, 5, sea=hs3, seed=7)
    assert plain.measured.yaw.tobytes() == plain.yaw.tobytes()
    assert plain.yaw.tobytes() == p2.yaw.tobytes()
    assert set(plain.to_dict()) == {n for n, _ in fshv._core.LOG_COLUMNS}


# --- Monte Carlo with sensors --------------------------------------------------------

SEA = fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0), n_components=10)
UNC = fshv.Uncertainty(vessel=0.2, servo=0.1, servo_disturbance=(2.0, 1.0))
NOISY = fshv.Simulator(sensors=fshv.Sensors.typical(), plant_limits=fshv.FlapLimits.typical())


def _batch(sim=NOISY, **kw):
    kw.setdefault("progress", False)
    return fshv.monte_carlo(8, 60.0, 3.0, sea=SEA, uncertainty=UNC, simulator=sim, seed=4, **kw)


def _same(a, b):
    assert set(a.params) == set(b.params) and set(a.metrics) == set(b.metrics)
    for k in a.params:
        assert a.params[k].tobytes() == b.params[k].tobytes(), k
    for k in a.metrics:
        assert a.metrics[k].tobytes() == b.metrics[k].tobytes(), k


def test_noisy_batches_are_deterministic_and_replay_exactly():
    ref = _batch(workers=1, chunk_size=8)
    assert "noise_seed" in ref.params and len(set(ref.params["noise_seed"])) == 8
    for workers, chunk in [(2, 3), (1, 1)]:
        _same(ref, _batch(workers=workers, chunk_size=chunk))
    with ThreadPoolExecutor(2) as ex:
        _same(ref, _batch(executor=ex, chunk_size=3))
    for i in (0, 5):
        tr = ref.replay(i)
        assert tr.metrics() == pytest.approx(ref.row(i), nan_ok=True, rel=0, abs=0)
        assert ref.draw(i)["noise_seed"] == ref.params["noise_seed"][i]
    # noise changes no other draw: the sea and the plant are those of the plain batch
    plain = _batch(sim=fshv.Simulator(), workers=1)
    assert "noise_seed" not in plain.params
    for k in plain.params:
        assert plain.params[k].tobytes() == ref.params[k].tobytes(), k
    # the metrics carry the limit metrics
    assert set(fshv._core.defaults()["metric_names"][-6:]) <= set(ref.metrics)


# --- the realistic plant with the estimator (MODEL.md §17, docs/realistic.md) ---------


def test_the_estimator_lowers_the_flap_rates_on_the_realistic_plant():
    """docs/realistic.md's `fshv demo --realistic` case (60° turn, 60 s, Hs 1.5 m cos2 sea
    towards 30°, seed 1, perturbed plant, d2): the realistic plant without and with
    `Estimator.typical()`, and without sensors. With the estimator both controllers' rms
    flap rates fall (measured here: rudder 2.1x for rise_dob, 3.8x for state_feedback;
    aileron 2.9x and 5.3x; the plant's rate limit and u_max = 1 already cap the unfiltered
    chatter, so the factors are below the sensors-alone >= 3x of issue 21), they come within
    2.5x of the sensor-free run's (1.3-1.9x), and heading and roll barely move."""
    from fshv.model.presets import SERVO_DISTURBANCE, perturbed_plant
    from fshv.studies.paper import realistic

    pv, ps = perturbed_plant()
    settings = realistic.realistic_settings()
    sea = fshv.Sea(1.5, direction_deg=30.0, n_components=50, seed=1, spreading="cos2")
    for c in CONTROLLERS:
        # the realistic plant without its sensors and estimator, then with each
        perfect = {**settings, "sensors": None, "estimator": None}
        base = fshv.Simulator(controller=c, plant_vessel=pv, plant_servo=ps, **perfect)
        raw = base.replace(sensors=settings["sensors"])
        m = {}
        for name, sim in (
            ("perfect", base),
            ("raw", raw),
            ("estimated", raw.replace(estimator=settings["estimator"])),
        ):
            tr = sim.run(60.0, 60.0, sea=sea, servo_disturbance=SERVO_DISTURBANCE, seed=1)
            assert not tr.diverged
            m[name] = tr.metrics()
        raw, est, perfect = m["raw"], m["estimated"], m["perfect"]
        for k, bound in (("rms_delta_rate_r_deg_s", 1.8), ("rms_delta_rate_a_deg_s", 2.2)):
            factor, vs_perfect = raw[k] / est[k], est[k] / perfect[k]
            print(
                f"{c} {k}: {raw[k]:.4g} -> {est[k]:.4g} deg/s ({factor:.2f}x lower), "
                f"perfect sensors {perfect[k]:.4g} ({vs_perfect:.2f}x)"
            )
            assert factor >= bound
            assert vs_perfect <= 2.5
        for k in ("rms_heading_error_deg", "rms_roll_deg"):
            print(f"{c} {k}: {raw[k]:.4g} -> {est[k]:.4g}")
            assert est[k] <= 1.15 * raw[k]
        assert est["held_ticks_slow"] == 0.0
        # the gate's false alarms (no fault injected): about 0.1 % of each channel's samples
        assert all(est[k] <= 30 for k in realistic.REJECTED)
