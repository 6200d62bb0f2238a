import math
import pickle

import numpy as np
import pytest

import fshv

# Kept independent of fshv._core.LOG_COLUMNS on purpose: it is what the golden vector and
# the README promise, and test_log_columns_are_the_exported_ones checks the export by it.
COLUMNS_1D = ["t", "roll", "yaw", "roll_rate", "yaw_rate", "north", "east", "k1", "yaw_ref"]
COLUMNS_2D = {
    "delta": ("delta_r", "delta_a"),
    "delta_rate": ("delta_rate_r", "delta_rate_a"),
    "delta_cmd": ("delta_cmd_r", "delta_cmd_a"),
    "u_c": ("u_c_r", "u_c_a"),
    "f2_hat": ("f2_hat_r", "f2_hat_a"),
    "wave_moment": ("wave_moment_roll", "wave_moment_yaw"),
}


def golden_sea(comp):
    return fshv.Sea.from_components(
        comp["omega_rad_s"], comp["amplitude_m"], comp["phase_rad"], comp["direction_rad"]
    )


def test_matches_the_golden_vector(golden):
    comp, ref = golden
    tr = fshv.Simulator().run(60.0, 20.0, sea=golden_sea(comp), servo_disturbance=(10.0, -5.0))
    assert len(tr) == 2001 and not tr.diverged
    ours = {name: getattr(tr, name)[::10] for name in COLUMNS_1D}
    for arr, (a, b) in COLUMNS_2D.items():
        ours[a] = getattr(tr, arr)[::10, 0]
        ours[b] = getattr(tr, arr)[::10, 1]
    for name in ref.dtype.names:
        scale = max(np.max(np.abs(ref[name])), 1e-300)
        err = np.max(np.abs(ours[name] - ref[name]))
        assert err <= 1e-9 * scale, (name, err, scale)


def test_calm_water_turn():
    tr = fshv.Simulator().run(course_deg=60, duration=40)
    assert abs(math.degrees(tr.yaw[-1]) - 60) < 0.02
    assert np.max(np.abs(np.degrees(tr.roll))) < 0.1
    m = tr.metrics()
    assert m["max_roll_deg"] == pytest.approx(np.max(np.abs(np.degrees(tr.roll))), rel=1e-12)
    assert m["diverged"] == 0.0 and 0 < m["settling_time_s"] < 40


def test_arrays_shapes_and_dtypes():
    tr = fshv.Simulator(slow_dt=0.02, fast_substeps=40).run(10, 3.0, fast_log=True)
    n = 150
    for name in COLUMNS_1D:
        a = getattr(tr, name)
        assert a.shape == (n + 1,) and a.dtype == np.float64
    for name in COLUMNS_2D:
        a = getattr(tr, name)
        assert a.shape == (n + 1, 2) and a.dtype == np.float64
    np.testing.assert_allclose(tr.t, np.arange(n + 1) * 0.02, atol=1e-12)
    assert len(tr.fast) == n * 40 + 1
    np.testing.assert_allclose(tr.fast.t[::40], tr.t, atol=1e-12)
    np.testing.assert_array_equal(tr.fast.delta[::40], tr.delta)
    np.testing.assert_array_equal(tr.fast.u_c[::40], tr.u_c)
    assert tr.diverged is False and tr.diverged_at is None


def test_metrics_are_the_arrays_metrics():
    tr = fshv.Simulator().run(
        -30,
        30,
        sea=fshv.Sea(1.5, seed=3),
        servo_disturbance={"bias": (2.0, 1.0), "amplitude": 3.0, "frequency": 2.0},
    )
    m = tr.metrics()
    err = np.degrees((tr.yaw_ref - tr.yaw + np.pi) % (2 * np.pi) - np.pi)
    assert m["rms_heading_error_deg"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-9)
    assert m["max_heading_error_deg"] == pytest.approx(np.max(np.abs(err)), rel=1e-9)
    assert m["rms_roll_deg"] == pytest.approx(np.sqrt(np.mean(np.degrees(tr.roll) ** 2)), rel=1e-9)
    assert m["max_delta_r_deg"] == pytest.approx(
        np.max(np.abs(np.degrees(tr.delta[:, 0]))), rel=1e-12
    )
    assert m["rms_u_c_a"] == pytest.approx(np.sqrt(np.mean(tr.u_c[:, 1] ** 2)), rel=1e-9)
    off = np.abs(np.degrees(tr.yaw) + 30) > 1
    last_out = np.nonzero(off)[0][-1]
    assert m["settling_time_s"] == pytest.approx(tr.t[last_out + 1])


def test_initial_state_and_reference_start():
    tr = fshv.Simulator().run(0.0, 5.0, initial={"yaw": 0.1, "roll": 0.02, "yaw_rate": 0.01})
    assert tr.yaw[0] == 0.1 and tr.roll[0] == 0.02 and tr.yaw_rate[0] == 0.01
    assert tr.yaw_ref[0] == 0.1


def test_paper_gains_diverge_and_are_reported():
    tr = fshv.Simulator(gains=fshv.Gains.paper()).run(60, 30)
    assert tr.diverged and 0 < tr.diverged_at < 30
    assert np.all(np.isfinite(tr.roll)) and np.all(np.abs(tr.roll) <= np.pi / 2)
    assert tr.t[-1] < tr.diverged_at
    assert tr.metrics()["diverged"] == 1.0


def perturbed():
    return fshv.scenarios.perturbed_plant()


@pytest.mark.parametrize("course", [-30.0, 60.0])
@pytest.mark.parametrize("seed", [1, 2])
def test_rise_dob_beats_the_baseline_in_waves(course, seed):
    pv, ps = perturbed()
    sea = fshv.Sea(1.5, direction_deg=30, seed=seed)
    m = {}
    for ctl in ("rise_dob", "state_feedback"):
        sim = fshv.Simulator(controller=ctl, plant_vessel=pv, plant_servo=ps)
        m[ctl] = sim.run(course, 60, sea=sea, servo_disturbance=(10.0, -5.0)).metrics()
    assert m["rise_dob"]["rms_heading_error_deg"] < m["state_feedback"]["rms_heading_error_deg"]
    assert m["rise_dob"]["rms_roll_deg"] < m["state_feedback"]["rms_roll_deg"]


def test_plant_uncertainty_changes_the_plant_only():
    pv, ps = perturbed()
    a = fshv.Simulator().run(60, 10)
    b = fshv.Simulator(plant_vessel=pv, plant_servo=ps).run(60, 10)
    c = fshv.Simulator(vessel=pv, servo=ps).run(60, 10)  # controllers and plant both perturbed
    assert not np.array_equal(a.yaw, b.yaw) and not np.array_equal(b.yaw, c.yaw)
    assert a.delta_cmd[1, 0] != c.delta_cmd[1, 0] or a.delta_cmd[2, 0] != c.delta_cmd[2, 0]


def test_state_feedback_has_no_observer():
    tr = fshv.Simulator(controller="state_feedback").run(60, 5, servo_disturbance=(10, -5))
    assert np.all(tr.f2_hat == 0.0) and np.all(tr.k1 == 0.0)
    tr = fshv.Simulator().run(60, 5, servo_disturbance=(10, -5))
    assert abs(tr.f2_hat[-1, 0] - 10) < 1.0 and abs(tr.f2_hat[-1, 1] + 5) < 1.0


def test_decimation_keeps_every_kth_sample_and_full_metrics():
    sim = fshv.Simulator()
    full = sim.run(60, 10, sea=fshv.Sea(1.0))
    dec = sim.run(60, 10, sea=fshv.Sea(1.0), decimate=7)
    np.testing.assert_array_equal(dec.yaw, full.yaw[::7])
    a, b = dec.metrics(), full.metrics()
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), k


def test_simulator_pickles_and_compares():
    sim = fshv.Simulator(controller="state_feedback", slow_dt=0.02, fast_substeps=4)
    clone = pickle.loads(pickle.dumps(sim))
    assert clone == sim and "state_feedback" in repr(clone)
    np.testing.assert_array_equal(clone.run(20, 2).yaw, sim.run(20, 2).yaw)
    assert sim.replace(controller="rise_dob").controller == "rise_dob"


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(fast_substeps=3), "fast_substeps = 3"),
        (dict(fast_substeps=0), "fast_substeps = 0"),
        (dict(slow_dt=0.0), "slow_dt = 0"),
        (dict(slow_dt=-1.0), "slow_dt = -1"),
        (dict(slow_dt=float("nan")), "slow_dt = NaN"),
        (dict(controller="pid"), "controller"),
        (dict(reference_wn=0.0), "reference_wn = 0"),
        (dict(plant_vessel={"u0": -2.0}), "plant_vessel.u0 = -2"),
        (dict(plant_servo={"b2": (1.0, -1.0)}), "plant_servo.b2[1] (aileron) = -1"),
    ],
)
def test_bad_simulator_arguments(kwargs, field):
    with pytest.raises(ValueError) as e:
        fshv.Simulator(**kwargs)
    assert field in str(e.value)


@pytest.mark.parametrize(
    "args, kwargs, field",
    [
        ((60, 0.0), {}, "duration = 0"),
        ((60, -5.0), {}, "duration = -5"),
        ((60, 1e9), {}, "duration"),
        ((60, float("inf")), {}, "duration = inf"),
        ((float("nan"), 5.0), {}, "course"),
        ((60, 5.0), dict(servo_disturbance=(float("nan"), 0.0)), "servo_disturbance.bias[0]"),
        ((60, 5.0), dict(servo_disturbance={"bias": 1.0, "phase": 2.0}), "phase"),
        ((60, 5.0), dict(initial={"roll": 2.0}), "initial.roll = 2"),
        ((60, 5.0), dict(initial={"pitch": 0.0}), "pitch"),
        ((60, 5.0), dict(decimate=0), "decimate = 0"),
    ],
)
def test_bad_run_arguments(args, kwargs, field):
    with pytest.raises(ValueError) as e:
        fshv.Simulator().run(*args, **kwargs)
    assert field in str(e.value)


def test_bad_run_types():
    with pytest.raises(TypeError):
        fshv.Simulator().run("sixty", 5.0)
    with pytest.raises(TypeError):
        fshv.Simulator().run(60, 5.0, sea="rough")
    with pytest.raises(TypeError):
        fshv.Simulator(vessel=3)


def test_a_too_slow_fast_loop_diverges_cleanly():
    # T_f = 2 ms is too slow for the fast poles (−305 rad/s) sampled with a ZOH.
    tr = fshv.Simulator(slow_dt=0.02, fast_substeps=10).run(10, 3.0, fast_log=True)
    assert tr.diverged and tr.diverged_at < 3.0
    assert np.all(np.isfinite(tr.delta)) and np.all(np.isfinite(tr.fast.u_c))
    assert tr.fast.t[-1] < tr.diverged_at


def test_a_capsizing_plant_is_a_divergence_not_a_crash():
    # A plant that rolls over: huge destabilising GM; the run stops, arrays finite.
    tr = fshv.Simulator(plant_vessel={"gm_t": -50.0}).run(60, 30)
    assert tr.diverged and "90" in tr.diverged_reason
    assert np.all(np.abs(tr.roll) <= np.pi / 2)


def test_log_columns_are_the_exported_ones():
    from fshv import _core

    measured = ["measured_roll", "measured_yaw", "measured_roll_rate", "measured_yaw_rate"]
    assert [n for n, w in _core.LOG_COLUMNS if w == 1] == COLUMNS_1D + measured
    assert [n for n, w in _core.LOG_COLUMNS if w == 2] == list(COLUMNS_2D)
    assert _core.FAST_LOG_COLUMNS == (
        ("t", 1),
        ("delta", 2),
        ("delta_rate", 2),
        ("u_c", 2),
        ("measured_delta", 2),
        ("measured_delta_rate", 2),
    )
    assert 8 * sum(w for _, w in _core.LOG_COLUMNS) == _core.BYTES_PER_SAMPLE
    tr = fshv.Simulator().run(10, 1.0, fast_log=True)
    for name, width in _core.LOG_COLUMNS:
        # the measured columns are grouped: tr.measured.roll is column measured_roll
        obj, attr = (tr.measured, name[9:]) if name in measured else (tr, name)
        assert getattr(obj, attr).shape == ((len(tr),) if width == 1 else (len(tr), 2)), name
    assert set(tr.to_dict()) == {n for n, _ in _core.LOG_COLUMNS}
    assert len(tr.fast.delta) == len(tr.fast.t)


def test_shared_facts_come_from_the_core():
    from fshv import _core

    # the tick count: within 1e-9 of a tick rounds, else ceil (the core's one rule)
    assert _core.ticks(1.0, 0.01) == 100
    assert _core.ticks(1.005, 0.01) == 101
    with pytest.raises(ValueError, match="slow_dt"):
        _core.ticks(1.0, 0.0)
    sea = fshv.Sea(1.5)
    assert _core.hs_from_amplitudes(sea.components()["amplitude"]) == pytest.approx(1.5, rel=1e-12)
    assert _core.STEADY_WINDOW == 0.75


def test_gamma_is_refused_with_the_ittc_spectrum_whatever_its_value():
    for gamma in (3.0, 3.3):
        with pytest.raises(ValueError, match="gamma = 3.*applies to spectrum=.jonswap. only"):
            fshv.Sea(1.5, gamma=gamma)
    assert len(fshv.Sea(1.5, spectrum="jonswap")) == 50  # gamma not given: 3.3
    assert fshv.Sea(1.5, spectrum="jonswap") == fshv.Sea(1.5, spectrum="jonswap", gamma=3.3)


def test_a_plant_dict_names_its_own_fields():
    with pytest.raises(TypeError, match="unknown plant_vessel field"):
        fshv.Simulator(plant_vessel={"nope": 1.0})


def test_the_u_c_panel_draws_every_substep_when_the_fast_log_is_kept():
    from fshv._util.plotting import plot_trajectory

    for fast_log, n, label in ((True, 2001, "u_c,R rise_dob"), (False, 101, "first substep")):
        tr = fshv.Simulator().run(30.0, 1.0, fast_log=fast_log)
        fig = plot_trajectory(tr)
        ax = next(a for a in fig.axes if any("u_c,R" in ln.get_label() for ln in a.get_lines()))
        line = next(ln for ln in ax.get_lines() if "u_c,R" in ln.get_label())
        assert len(line.get_xdata()) == n and label in line.get_label()
