"""An int past a float's range (or past every Rust integer) is a ValueError naming the
field and its value at every public entry point, as everywhere else in the package: not
the bare OverflowError of ``float()`` or of pyo3's conversion, and not a TypeError
saying a number is not a number. Types that are wrong still name their field. The HIL
bindings have their own file (tests/test_hil_errors.py)."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import fshv
from fshv import Scenario, Simulator

HUGE = 10**400  # past f64 (1.8e308) and past u64/i128
SHORT = re.escape(repr(HUGE)[:60] + "...")  # the value as the messages cut it: 60 characters

PARAMETER_SETS = [
    fshv.Vessel,
    fshv.Servo,
    fshv.Gains,
    fshv.FlapLimits,
    fshv.Estimator,
    fshv.WaveGeometry,
]


def fields_of(cls):
    return [(cls, f.name) for f in dataclasses.fields(cls)]


@pytest.mark.parametrize(
    "cls, name", [pair for cls in PARAMETER_SETS for pair in fields_of(cls)], ids=str
)
def test_every_parameter_field_names_itself(cls, name):
    with pytest.raises(ValueError, match=rf"invalid \w+\.{name} = {SHORT}: beyond the range"):
        cls(**{name: HUGE})
    if name in cls._pairs:
        # one entry of a pair names its index
        with pytest.raises(ValueError, match=rf"\.{name}\[1\] = {SHORT}: beyond"):
            cls(**{name: (1.0, HUGE)})


def run(**changes):
    args = dict(course_deg=0.0, duration=0.5)
    args.update(changes)
    return Simulator().run(**args)


@pytest.mark.parametrize(
    "changes, field",
    [
        (dict(course_deg=HUGE), "course_deg"),
        (dict(duration=HUGE), "duration"),
        (dict(course_steps=[(HUGE, 10.0)]), r"course_steps\[0\]\.t_s"),
        (dict(course_steps=[(0.2, HUGE)]), r"course_steps\[0\]\.course_deg"),
        (dict(servo_disturbance=(0.0, HUGE)), r"servo_disturbance\[1\]"),
        (dict(initial={"roll": HUGE}), "roll"),
    ],
)
def test_a_run_names_the_huge_argument(changes, field):
    with pytest.raises(ValueError, match=rf"{field} = {SHORT}"):
        run(**changes)


def test_a_huge_seed_is_out_of_range_not_a_wrong_type():
    for seed in (HUGE, 2**64, -1):
        with pytest.raises(
            ValueError, match=r"invalid seed = .*: must be an integer in \[0, 2\*\*64\)"
        ):
            run(seed=seed)
        with pytest.raises(ValueError, match="invalid seed"):
            fshv.Sea(1.0, seed=seed)
    assert run(seed=2**64 - 1).yaw.size > 0  # the top of the range is a seed
    with pytest.raises(TypeError, match="seed must be an integer"):
        run(seed=1.0)


def test_a_huge_limit_is_a_number_out_of_range_not_a_wrong_pair():
    for name in ("u_max", "delta_max"):
        with pytest.raises(ValueError, match=rf"invalid {name} = {SHORT}: beyond"):
            Simulator(**{name: HUGE})
        with pytest.raises(ValueError, match=rf"invalid {name}\[0\] = {SHORT}: beyond"):
            Simulator(**{name: (HUGE, 0.1)})
        with pytest.raises(ValueError, match=rf"invalid {name} = {SHORT}"):
            Simulator().replace(**{name: HUGE})
        with pytest.raises(TypeError, match=f"{name} must be a number or a pair"):
            Simulator(**{name: "wide"})


@pytest.mark.parametrize("name", ["hs", "direction_deg", "tp", "gamma"])
def test_a_sea_names_the_huge_argument(name):
    args = dict(hs=1.0, spectrum="jonswap", tp=8.0, gamma=3.3)
    args[name] = HUGE
    with pytest.raises(ValueError, match=rf"{name} = {SHORT}: beyond"):
        fshv.Sea(**args)


def test_a_sea_takes_a_bool_for_scale_to_hs_not_any_truthy_object():
    with pytest.raises(TypeError, match="scale_to_hs must be a bool, got 'no'"):
        fshv.Sea(1.0, scale_to_hs="no")
    with pytest.raises(TypeError, match="scale_to_hs must be a bool"):
        fshv.Sea(1.0, scale_to_hs=1)
    for flag in (False, True, np.bool_(False)):
        fshv.Sea(1.0, scale_to_hs=flag)


def test_distributions_name_the_huge_bound():
    with pytest.raises(ValueError, match=rf"invalid hs\[1\] = {SHORT}: beyond"):
        fshv.SeaDistribution(hs=(0.5, HUGE))
    with pytest.raises(ValueError, match=rf"direction_deg = {SHORT}: beyond"):
        fshv.SeaDistribution(direction_deg=HUGE)
    with pytest.raises(ValueError, match=rf"tp\[0\] = {SHORT}: beyond"):
        fshv.SwellDistribution(hs=0.5, tp=(HUGE, 12.0))
    with pytest.raises(ValueError, match=rf"uncertainty\.u0 = {SHORT}: beyond"):
        fshv.Uncertainty(fields={"u0": HUGE})
    with pytest.raises(TypeError, match="fields must be a dict"):
        fshv.Uncertainty(fields=0.1)


def test_batches_name_the_huge_argument_and_the_wrong_executor_or_store():
    batch = dict(n_runs=2, course_deg=0.0, duration=0.5, progress=False)
    for name in ("course_deg", "duration"):
        with pytest.raises(ValueError, match=rf"{name} = {SHORT}: beyond"):
            fshv.monte_carlo(**{**batch, name: HUGE})
    with pytest.raises(ValueError, match=rf"invalid n_runs = {SHORT}"):
        fshv.monte_carlo(**{**batch, "n_runs": HUGE})
    with pytest.raises(TypeError, match="executor must be a concurrent.futures.Executor"):
        fshv.monte_carlo(**batch, executor=4)
    with pytest.raises(TypeError, match=r"store must be a path \(str or os.PathLike\), got int"):
        fshv.monte_carlo(**batch, store=4)
    # a suite too, before its store is opened or an item runs
    suite = fshv.manoeuvres.Suite([fshv.manoeuvres.Manoeuvre("hold", 0.5)])
    suite_batch = dict(n_runs=2, course_deg=suite, progress=False)
    with pytest.raises(TypeError, match=r"store must be a path"):
        fshv.monte_carlo(**suite_batch, store=4)
    with pytest.raises(TypeError, match="executor must be a concurrent.futures.Executor"):
        fshv.monte_carlo(**suite_batch, executor=4)


def test_operability_names_the_huge_entry():
    sim = Simulator()
    good = dict(hs=[1.0], wave_heading_deg=[0.0], criteria={"rms_roll_deg": 1.0})
    cases = [
        ("hs", [1.0, HUGE], r"hs\[1\]"),
        ("wave_heading_deg", [HUGE], r"wave_heading_deg\[0\]"),
        ("criteria", {"rms_roll_deg": HUGE}, r"criteria\['rms_roll_deg'\]"),
    ]
    for key, value, field in cases:
        with pytest.raises(ValueError, match=rf"{field} = {SHORT}: beyond"):
            fshv.operability(sim, **{**good, key: value}, n_runs=1, duration=0.5)
    with pytest.raises(ValueError, match=rf"course_deg = {SHORT}: beyond"):
        fshv.operability(sim, **good, n_runs=1, duration=0.5, course_deg=HUGE)
    with pytest.raises(TypeError, match="criteria must be a dict"):
        fshv.operability(sim, [1.0], [0.0], [("rms_roll_deg", 1.0)], n_runs=1)
    with pytest.raises(TypeError, match="hs must be a sequence of numbers"):
        fshv.operability(sim, 1.0, [0.0], {"rms_roll_deg": 1.0}, n_runs=1)


def test_tuning_names_the_huge_argument():
    pytest.importorskip("optuna")
    sim = Simulator()
    task = dict(n_runs=1, course_deg=0.0, duration=0.5, trials=1)
    with pytest.raises(ValueError, match=rf"course_deg = {SHORT}: beyond"):
        fshv.tune(sim, **{**task, "course_deg": HUGE})
    with pytest.raises(ValueError, match=rf"duration = {SHORT}: beyond"):
        fshv.tune(sim, **{**task, "duration": HUGE})
    with pytest.raises(TypeError, match="tune needs a duration"):
        fshv.tune(sim, **{**task, "duration": None})
    with pytest.raises(ValueError, match=r"bounds of 'k1_0' = .*beyond the range"):
        fshv.tune(sim, **task, gains={"k1_0": (1.0, HUGE)})
    with pytest.raises(ValueError, match=r"constraints\['mean_rms_roll_deg'\] = .*beyond"):
        fshv.tune(sim, **task, constraints={"mean_rms_roll_deg": HUGE})


@pytest.mark.parametrize(
    "line, key",
    [
        ("u0_m_s = 23.15", "plant.vessel.u0_m_s"),
        ("gate = 10.83", "controllers.estimator.gate"),
        ("u_max = 1.0", "controllers.u_max"),
    ],
)
def test_a_scenario_file_names_the_huge_key(line, key):
    text = Scenario.builtin("realistic").to_toml()
    assert line in text
    name = line.split(" = ")[0]
    huge = text.replace(line, f"{name} = {HUGE}", 1)
    with pytest.raises(fshv.scenario.ScenarioError, match=rf"{key}: {SHORT} is beyond"):
        Scenario.from_toml(huge)


def test_the_analysis_tools_name_the_huge_argument():
    pytest.importorskip("control")
    from fshv import analysis

    sim = Simulator()
    with pytest.raises(ValueError, match=rf"invalid course_deg = {SHORT}: beyond"):
        analysis.step_comparison(sim, course_deg=HUGE)
    with pytest.raises(ValueError, match=rf"invalid duration = {SHORT}: beyond"):
        analysis.step_comparison(sim, duration=HUGE)
    with pytest.raises(ValueError, match=rf"invalid k1 = {SHORT}: beyond"):
        analysis.time_scales(simulator=sim, k1=HUGE)
    with pytest.raises(ValueError, match=r"invalid omega = .*: an entry is beyond the range"):
        analysis.margins(sim, omega=[1.0, HUGE])
    with pytest.raises(ValueError, match=rf"invalid amplitude = {SHORT}: beyond"):
        analysis.frequency_response(sim, "rudder", [1.0], amplitude=HUGE)


def test_the_gains_a_tuner_applies_and_a_seas_elevation_name_the_huge_value():
    from fshv.tuning import apply_gains

    gains = fshv.Gains()
    for name in ("k1_0", "c1_r"):
        with pytest.raises(ValueError, match=rf"invalid {name} = {SHORT}: beyond"):
            apply_gains(gains, {name: HUGE})
    sea = fshv.Sea(1.0, n_components=5)
    with pytest.raises(ValueError, match=r"invalid t = .*: an entry is beyond the range"):
        sea.elevation([0.0, HUGE])
    with pytest.raises(ValueError, match=rf"invalid north = {SHORT}: beyond"):
        sea.elevation(0.0, north=HUGE)
    for field, call in (
        ("omega", lambda: fshv.Sea.from_components([HUGE], [0.1], [0.0], [0.0])),
        ("omega", lambda: sea.spectrum_density([1.0, HUGE])),
    ):
        with pytest.raises(ValueError, match=rf"invalid {field} = .*: an entry is beyond"):
            call()


def test_a_hil_frame_of_a_huge_value_or_seq_is_refused_by_name():
    from fshv.hil import U_C, encode

    with pytest.raises(ValueError, match=rf"invalid values\[0\] = {SHORT}: beyond the range"):
        encode(U_C, 1, (HUGE, 0.0))
    with pytest.raises(ValueError, match=rf"invalid seq = {SHORT}: must be in 0"):
        encode(U_C, HUGE, (0.0, 0.0))
