"""Manoeuvre suites (issue 22): every draw runs every item on the same draws, the
per-item metrics are single runs, and the suite reaches monte_carlo, compare, tune and
operability where a course does."""

import numpy as np
import pytest

import fshv
from fshv.manoeuvres import STANDARD, Manoeuvre, Suite

SEA = fshv.SeaDistribution(
    hs=(0.5, 2.5),
    n_components=20,
    spreading=("cos2s", (2.0, 20.0)),
    swell=fshv.SwellDistribution(hs=(0.3, 0.8), tp=(10.0, 14.0)),
)
SMALL = Suite(
    [
        Manoeuvre("keep_beam", 8.0, wave_heading_deg=90.0, weight=1.0),
        Manoeuvre("keep_ahead", 8.0, wave_heading_deg=180.0, weight=1.0),
        Manoeuvre("turn_30", 10.0, course_deg=30.0, weight=2.0),
    ]
)


@pytest.fixture(scope="module")
def result():
    return fshv.monte_carlo(6, SMALL, sea=SEA, uncertainty=fshv.Uncertainty(), progress=False)


def test_the_standard_suite_is_the_issues():
    kinds = [m.kind for m in STANDARD]
    assert kinds.count("course_keeping") == 5 and kinds.count("course_change") == 3
    assert kinds.count("steps") == 1
    assert [m.wave_heading_deg for m in STANDARD if m.kind == "course_keeping"] == [
        0.0,
        45.0,
        90.0,
        135.0,
        180.0,
    ]
    turns = {m.course_deg: m.duration_s for m in STANDARD if m.kind == "course_change"}
    assert turns == {10.0: 60.0, 60.0: 60.0, 150.0: 90.0}
    steps = STANDARD["steps_20"]
    assert steps.duration_s == 120.0 and {abs(c) for _, c in steps.course_steps} == {20.0}
    assert sum(STANDARD.weights) == pytest.approx(1.0)


def test_every_item_runs_on_the_same_draws(result):
    first = result.items["turn_30"]
    for name in SMALL.names:
        r = result.items[name]
        for k in ("hs", "phase_seed") if "phase_seed" in r.params else ("hs",):
            assert np.array_equal(r.params[k], first.params[k])
        for i in range(len(r)):
            d, d0 = r.draw(i), first.draw(i)
            assert (d["hs"], d["phase_seed"], d["noise_seed"]) == (
                d0["hs"],
                d0["phase_seed"],
                d0["noise_seed"],
            )
            for k in ("plant_vessel", "plant_servo", "servo_disturbance", "spreading"):
                assert d[k] == d0[k], k
            # the swell drawn relative to the wind sea turns with it, the rest is the draw's
            sw, sw0 = d["swell"], d0["swell"]
            assert (sw["hs"], sw["tp"], sw["phase_seed"]) == (
                sw0["hs"],
                sw0["tp"],
                sw0["phase_seed"],
            )
            offset = (sw["direction_deg"] - d["direction_deg"]) % 360.0
            assert offset == pytest.approx((sw0["direction_deg"] - d0["direction_deg"]) % 360.0)
    # course keeping fixes β (μ = ψ_c − β), the turn takes the draw's direction
    assert np.all(result.items["keep_beam"].params["direction_deg"] == 270.0)
    assert np.all(result.items["keep_ahead"].params["direction_deg"] == 180.0)
    assert len(set(first.params["direction_deg"])) == len(first)


def test_per_item_metrics_are_single_runs(result):
    for m in SMALL:  # each item's batch is of its own manoeuvre
        r = result.items[m.name]
        assert (r.course_deg, r.duration) == (m.course_deg, m.duration_s)
        assert r.course_steps_deg == m.course_steps
    for name in SMALL.names:
        for i in (0, 5):
            single = result.replay(i, item=name).metrics()
            row = result.row(i, item=name)
            for k, v in single.items():
                assert row[k] == v or (np.isnan(row[k]) and np.isnan(v)), (name, i, k)


def test_an_items_course_steps_reach_its_batch_and_replay():
    # SMALL has no item with steps: one that has, run alone
    m = Manoeuvre("zigzag", 10.0, course_deg=10.0, course_steps=((4.0, -10.0), (7.0, 5.0)))
    r = fshv.monte_carlo(2, Suite([m]), sea=SEA, uncertainty=fshv.Uncertainty(), progress=False)
    item = r.items["zigzag"]
    assert item.course_steps_deg == m.course_steps == ((4.0, -10.0), (7.0, 5.0))
    single = r.replay(1, item="zigzag").metrics()
    assert single == pytest.approx(r.row(1, item="zigzag"), nan_ok=True)
    unstepped = fshv.monte_carlo(
        2, 10.0, 10.0, sea=SEA, uncertainty=fshv.Uncertainty(), progress=False
    )
    assert not np.array_equal(
        item.metrics["rms_heading_error_deg"], unstepped.metrics["rms_heading_error_deg"]
    )


def test_the_suite_metrics_combine_the_items(result):
    w = dict(zip(SMALL.names, SMALL.weights))
    assert w == {"keep_beam": 0.25, "keep_ahead": 0.25, "turn_30": 0.5}
    items = result.items
    for m in ("rms_heading_error_deg", "rms_roll_deg", "koyama_cost", "rms_delta_rate_deg_s"):
        expect = sum(w[n] * items[n].metrics[m] for n in SMALL.names)
        np.testing.assert_array_equal(result.metrics[m], expect)
    # a peak and a limit fraction are the worst item's: a bound on them bounds every item
    for m in ("max_roll_deg", "max_heading_error_deg", "stop_fraction_r", "rate_limit_fraction_a"):
        expect = np.max([items[n].metrics[m] for n in SMALL.names], axis=0)
        np.testing.assert_array_equal(result.metrics[m], expect)
    np.testing.assert_array_equal(
        result.metrics["duration_s"], np.full(len(result), SMALL.simulated_s)
    )
    # settling: the turning items only (course keeping has nothing to settle to)
    np.testing.assert_array_equal(
        result.metrics["settling_time_s"], items["turn_30"].metrics["settling_time_s"]
    )
    assert result.n_diverged == 0 and len(result) == 6
    assert result.spec["sea"] == SEA.to_dict()  # the caller's, not an item's fixed one
    df = result.to_pandas()
    assert ("suite", "rms_roll_deg") in df.columns and ("turn_30", "rms_roll_deg") in df.columns


def test_a_suite_is_the_same_for_any_workers():
    a = fshv.monte_carlo(4, SMALL, sea=SEA, workers=1, progress=False)
    b = fshv.monte_carlo(4, SMALL, sea=SEA, workers=2, chunk_size=1, progress=False)
    for m in fshv.METRIC_NAMES:
        np.testing.assert_array_equal(a.metrics[m], b.metrics[m])


def test_compare_takes_a_suite():
    c = fshv.compare(
        fshv.Simulator(), fshv.Simulator(controller="state_feedback"), 4, SMALL, sea=SEA, n_boot=100
    )
    assert isinstance(c.a, fshv.batch.SuiteResult)
    d = c.paired["rms_roll_deg"]
    expect = c.a.metrics["rms_roll_deg"] - c.b.metrics["rms_roll_deg"]
    assert d.mean_diff == pytest.approx(float(np.mean(expect)), rel=1e-12)


def test_operability_takes_a_suite():
    o = fshv.operability(
        fshv.Simulator(), [1.0], [0.0, 90.0], {"rms_roll_deg": 0.5}, n_runs=3, course_deg=SMALL
    )
    r = o.results[(0, 1)]
    assert isinstance(r, fshv.batch.SuiteResult)
    # β = 90° for every item, relative to the course it ends on, the items' own β
    # overridden by the cell's
    assert np.all(r.items["turn_30"].params["direction_deg"] == 300.0)
    assert np.all(r.items["keep_ahead"].params["direction_deg"] == 270.0)
    assert np.all(o.results[(0, 0)].items["keep_ahead"].params["direction_deg"] == 0.0)
    assert o.fraction.shape == (1, 2)


def test_tune_takes_a_suite_and_is_the_same_for_any_workers():
    pytest.importorskip("optuna")
    kw = dict(
        sea=SEA,
        sampler="nsga2",
        trials=6,
        population_size=3,
        objective=["p95:rms_heading_error_deg", "p95:rms_roll_deg", "p95:max_delta_r_deg"],
        gains=["k1_0", "alpha1"],
    )
    a = fshv.tune(fshv.Simulator(), 3, SMALL, workers=1, **kw)
    b = fshv.tune(fshv.Simulator(), 3, SMALL, workers=2, **kw)
    assert a.history.rows == b.history.rows
    assert len(a.objective_names) == 3 and a.pareto


def test_bad_suites_are_refused_by_name():
    with pytest.raises(ValueError, match="duration_s"):
        Manoeuvre("x", 0.0)
    with pytest.raises(ValueError, match="weight"):
        Manoeuvre("x", 1.0, weight=-1.0)
    with pytest.raises(ValueError, match="name"):
        Manoeuvre("not a name", 1.0)
    with pytest.raises(ValueError, match="twice"):
        Suite([Manoeuvre("a", 1.0), Manoeuvre("a", 2.0)])
    with pytest.raises(ValueError, match="duration"):
        fshv.monte_carlo(2, SMALL, 60.0, progress=False)
    with pytest.raises(ValueError, match="course_steps"):
        fshv.monte_carlo(2, SMALL, course_steps=[(1.0, 5.0)], progress=False)
    with pytest.raises(ValueError, match=r"'s': course_steps\[1\].t_s = 3.0"):
        Manoeuvre("s", 10.0, course_deg=5.0, course_steps=((5.0, 1.0), (3.0, 2.0)))
    with pytest.raises(ValueError, match=r"course_steps\[0\].t_s = 10.0"):
        Manoeuvre("s", 10.0, course_steps=((10.0, 1.0),))
    with pytest.raises(ValueError, match="has no 'name'"):
        Suite.from_dict({"items": [{"duration_s": 1.0}]})
    with pytest.raises(ValueError, match="item="):
        fshv.monte_carlo(1, SMALL, progress=False).replay(0)
    assert Suite.from_dict(STANDARD.to_dict()) == STANDARD
