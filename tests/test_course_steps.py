"""Course steps (issue 22's manoeuvre suite): a run turns to each commanded course, a
batch with steps replays exactly and does not depend on its threads, its store records
the steps, bad steps are refused naming the field, and the flap-activity metric of both
surfaces is what its definition says."""

import math
import pickle

import numpy as np
import pytest

import fshv
from fshv import _core

SEA = fshv.SeaDistribution(hs=(0.5, 2.0), n_components=10)
STEPS = [(4.0, -10.0), (7.5, 20.0)]


def command_deg(t, course_deg, steps):
    """The command in force at each tick time (the core's rule: a step within 1e-9 of
    a tick is that tick)."""
    out = np.full(len(t), float(course_deg))
    for t_s, course in steps:
        out[t >= t_s - 1e-9 * t_s] = course
    return out


@pytest.fixture(scope="module")
def turns():
    return fshv.Simulator().run(30.0, 110.0, course_steps=[(30.0, -20.0), (60.0, 10.0)])


def test_a_run_turns_to_each_commanded_course(turns):
    yaw, t = np.degrees(turns.yaw), turns.t
    # settled on each command just before the next step, and at the end
    for t_end, course in [(29.99, 30.0), (59.99, -20.0), (110.0, 10.0)]:
        assert abs(yaw[np.searchsorted(t, t_end - 1e-9)] - course) < 0.1, (t_end, course)
    assert turns.course_deg == 30.0 and turns.course_steps_deg == ((30.0, -20.0), (60.0, 10.0))
    m = turns.metrics()
    err = command_deg(t, 30.0, turns.course_steps_deg) - yaw
    assert m["final_heading_error_deg"] == pytest.approx(err[-1], abs=1e-12)
    steady = t >= 0.75 * 110.0 - 1e-9
    assert m["steady_rms_heading_error_deg"] == pytest.approx(
        math.sqrt(np.mean(err[steady] ** 2)), rel=1e-12
    )
    # settled after the last step: the first sample from which it stays within 1°
    out = np.flatnonzero(np.abs(err) > 1.0)
    assert t[out[-1]] > 60.0 and m["settling_time_s"] == t[out[-1] + 1]


def test_without_steps_a_run_is_the_one_command_run():
    sim = fshv.Simulator()
    sea = fshv.Sea(1.0, 30.0, 10, seed=3)
    a = sim.run(20.0, 3.0, sea=sea)
    for none in (None, [], ()):
        b = sim.run(20.0, 3.0, sea=sea, course_steps=none)
        assert b.course_steps_deg == ()
        for k, v in a.to_dict().items():
            assert v.tobytes() == b.to_dict()[k].tobytes(), k
        for k, v in a.metrics().items():
            assert np.array_equal(v, b.metrics()[k], equal_nan=True), k


def test_a_step_takes_effect_at_its_tick():
    sim = fshv.Simulator()
    one = sim.run(30.0, 8.0)
    stepped = sim.run(30.0, 8.0, course_steps=[(5.0, 60.0)])
    # t_s = 5 s is tick k: the reference moves from sample k + 1 on
    k = round(5.0 / sim.slow_dt)
    assert one.yaw_ref[: k + 1].tobytes() == stepped.yaw_ref[: k + 1].tobytes()
    assert stepped.yaw_ref[k + 1] > one.yaw_ref[k + 1]


def test_the_flap_activity_of_both_surfaces_is_its_formula(turns):
    m = turns.metrics()
    r, a = m["rms_delta_rate_r_deg_s"], m["rms_delta_rate_a_deg_s"]
    assert m["rms_delta_rate_deg_s"] == pytest.approx(math.sqrt((r**2 + a**2) / 2), abs=1e-12)
    res = fshv.monte_carlo(3, 30.0, 5.0, sea=SEA, seed=1, progress=False)
    r, a = res.metrics["rms_delta_rate_r_deg_s"], res.metrics["rms_delta_rate_a_deg_s"]
    np.testing.assert_allclose(
        res.metrics["rms_delta_rate_deg_s"], np.sqrt((r**2 + a**2) / 2), rtol=0, atol=1e-12
    )


def _batch(workers, **kw):
    kw.setdefault("course_steps", STEPS)
    return fshv.monte_carlo(
        6, 30.0, 10.0, sea=SEA, seed=2, progress=False, workers=workers, chunk_size=2, **kw
    )


@pytest.fixture(scope="module")
def stepped():
    return _batch(1)


def test_a_batch_with_steps_replays_exactly_and_whatever_its_threads(stepped):
    two = _batch(2)
    for k in stepped.metrics:
        assert stepped.metrics[k].tobytes() == two.metrics[k].tobytes(), k
    assert stepped.course_steps_deg == tuple(STEPS)
    for i in (0, 3, 5):
        row, again = stepped.row(i), stepped.replay(i)
        assert again.course_steps_deg == tuple(STEPS)
        for k, v in again.metrics().items():
            assert np.array_equal(v, row[k], equal_nan=True), (i, k)
    # the steps change the runs, not the draws
    plain = _batch(1, course_steps=None)
    assert "course_steps" not in plain.spec and plain.course_steps_deg == ()
    for k in stepped.params:
        assert stepped.params[k].tobytes() == plain.params[k].tobytes(), k
    assert not np.array_equal(
        stepped.metrics["final_heading_error_deg"], plain.metrics["final_heading_error_deg"]
    )
    # a pickled result keeps them
    assert pickle.loads(pickle.dumps(stepped)).course_steps_deg == tuple(STEPS)


def test_a_store_records_the_steps_and_refuses_other_steps(stepped, tmp_path):
    pytest.importorskip("pyarrow")
    d = tmp_path / "store"
    stored = _batch(1, store=d)
    loaded = fshv.MonteCarloResult.load(d)
    assert loaded.course_steps_deg == tuple(STEPS)
    assert loaded.replay(4).metrics()["rms_roll_deg"] == stepped.metrics["rms_roll_deg"][4]
    assert stored.metrics["rms_roll_deg"].tobytes() == stepped.metrics["rms_roll_deg"].tobytes()
    with pytest.raises(fshv.batch.StoreMismatchError, match=r"course_steps_deg\[1\]\[1\]=20.0"):
        _batch(1, store=d, course_steps=[(4.0, -10.0), (7.5, 21.0)])
    with pytest.raises(fshv.batch.StoreMismatchError, match="course_steps="):
        _batch(1, store=d, course_steps=None)
    # a batch without steps keeps the specification it had before steps existed
    spec = fshv.batch.store.specification(_batch(1, course_steps=None).spec, 30.0)
    assert "course_steps_deg" not in spec and "course_steps" not in spec["batch"]


@pytest.mark.parametrize(
    "steps, error, field",
    [
        ([(5.0, 1.0), (5.0, 2.0)], ValueError, r"course_steps\[1\]\.t_s = 5"),
        ([(2.0, 1.0), (1.0, 2.0)], ValueError, r"course_steps\[1\]\.t_s = 1"),
        ([(math.nan, 1.0)], ValueError, r"course_steps\[0\]\.t_s = NaN"),
        ([(0.0, 1.0)], ValueError, r"course_steps\[0\]\.t_s = 0"),
        ([(-1.0, 1.0)], ValueError, r"course_steps\[0\]\.t_s = -1"),
        ([(10.0, 1.0)], ValueError, r"course_steps\[0\]\.t_s = 10: must be before the end"),
        ([(12.0, 1.0)], ValueError, r"course_steps\[0\]\.t_s = 12"),
        ([(1.0, math.nan)], ValueError, r"course_steps\[0\]\.course_deg = nan"),
        ([(1.0, math.inf)], ValueError, r"course_steps\[0\]\.course_deg = inf"),
        (
            [(i + 1.0, 0.0) for i in range(_core.MAX_COURSE_STEPS + 1)],
            ValueError,
            f"course_steps = {_core.MAX_COURSE_STEPS + 1}",
        ),
        ([(1.0,)], TypeError, r"course_steps\[0\] must be a \(t_s, course_deg\) pair"),
        ([(1.0, 2.0, 3.0)], TypeError, r"course_steps\[0\] must be"),
        ([5.0], TypeError, r"course_steps\[0\] must be"),
        ("ab", TypeError, "course_steps must be a sequence"),
        ({1.0: 2.0}, TypeError, "course_steps must be a sequence"),
        ([(1.0, "x")], TypeError, r"course_steps\[0\]\.course_deg must be a real number"),
        ([("1", 2.0)], TypeError, r"course_steps\[0\]\.t_s must be a real number"),
    ],
)
def test_bad_steps_are_refused_naming_the_field(steps, error, field):
    with pytest.raises(error, match=field):
        fshv.Simulator().run(0.0, 10.0, course_steps=steps)
    with pytest.raises(error, match=field):
        fshv.monte_carlo(2, 0.0, 10.0, course_steps=steps, progress=False)


def test_the_binding_refuses_what_python_would_and_never_panics():
    core = fshv.Simulator()._core
    assert _core.MAX_COURSE_STEPS == 16  # the figure Simulator.run's docs and tour.md give
    with pytest.raises(ValueError, match=r"course_steps\[0\]\.course = NaN"):
        core.run(0.0, 2.0, course_steps=[(1.0, math.nan)])
    with pytest.raises(TypeError, match=r"course_steps\[0\] must be a \(t_s, course\) pair"):
        core.run(0.0, 2.0, course_steps=["ab"])
    with pytest.raises(TypeError, match="course_steps must be a sequence"):
        core.run(0.0, 2.0, course_steps=3.0)
    with pytest.raises(TypeError, match="course_steps must be a sequence"):
        _core.check_batch({"course": 0.0, "duration": 1.0, "course_steps": {"a": 1}})
    too_many = _core.MAX_COURSE_STEPS + 1
    with pytest.raises(ValueError, match=f"course_steps = {too_many}"):
        _core.check_batch(
            {
                "course": 0.0,
                "duration": 99.0,
                "course_steps": [(i + 1, 0.0) for i in range(too_many)],
            }
        )
    # a numpy array of pairs is a sequence of pairs
    d = core.run(0.0, 2.0, course_steps=np.array([[1.0, 0.1]]))
    assert d["metrics"]["final_heading_error_deg"] > 5.0  # 0.1 rad ahead, barely turned
