"""fshv.tune: known optima through the real machinery, determinism across workers and
executors, resuming (also after an interruption) equals an uninterrupted run, NSGA-II's
Pareto front, feasibility, and clear errors."""

import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import fshv
from fshv.tuning import GAIN_BOUNDS, INFEASIBLE_VALUE, apply_gains, search_space

pytest.importorskip("optuna")

SEA = fshv.SeaDistribution(hs=(0.5, 2.5), n_components=10)
UNC = fshv.Uncertainty(vessel=0.2, servo=0.1)
SF = fshv.Simulator(controller="state_feedback")
CHEAP = dict(n_runs=3, course_deg=30.0, duration=2.0, sea=SEA, uncertainty=UNC)


def log_distance(target):
    """A convex objective of the trial's gains (through the Monte Carlo result it gets)."""

    def objective(r):
        g = r.simulator.gains
        return sum((math.log(getattr(g, k)) - math.log(v)) ** 2 for k, v in target.items())

    return objective


def history(r):
    return repr(r.history.rows)


def test_cmaes_finds_the_known_optimum_of_a_convex_objective():
    target = {"kp_sf": 4.0, "kd_sf": 1.7}
    r = fshv.tune(
        SF, **CHEAP, objective=log_distance(target), gains=["kp_sf", "kd_sf"], trials=100, seed=1
    )
    for k, v in target.items():
        assert r.params[k] == pytest.approx(v, rel=0.05), (k, r.params)
    assert r.gains == apply_gains(SF.gains, r.params) and r.gains.kp_sf == r.params["kp_sf"]
    # trial 0 is the simulator's own gains
    assert r.start["kp_sf"] == SF.gains.kp_sf and r.start["trial"] == 0


def test_one_gain_with_a_real_metric_finds_the_grid_optimum():
    """One gain, a convex objective of a cheap configuration: p95 of the baseline's rms
    aileron command against k_d (too little damping: large corrections; too much: the
    fed-back noise of the waves), located on a grid first."""
    sim = SF.replace(gains=SF.gains.replace(kp_sf=4.0))
    kw = dict(n_runs=4, course_deg=30.0, duration=8.0, sea=SEA, seed=0)
    grid = np.geomspace(0.3, 20.0, 25)
    vals = []
    for kd in grid:
        r = fshv.monte_carlo(
            simulator=sim.replace(gains=sim.gains.replace(kd_sf=kd)), progress=False, **kw
        )
        vals.append(np.percentile(r.metrics["rms_u_c_a"], 95))
    i = int(np.argmin(vals))
    assert 0 < i < len(grid) - 1, "the optimum is inside the bounds"
    t = fshv.tune(
        sim,
        **{k: v for k, v in kw.items() if k != "seed"},
        objective="p95:rms_u_c_a",
        gains={"kd_sf": (0.3, 20.0)},
        trials=25,
        seed=0,
    )
    assert grid[i - 1] <= t.params["kd_sf"] <= grid[i + 1], (t.params, grid[i])
    assert t.tuning.objectives[0] <= min(vals) * 1.02


def test_same_seed_same_trials_for_any_workers_and_executor():
    kw = dict(**CHEAP, objective="p95:rms_roll_deg", gains=["kp_sf", "kd_sf"], trials=7, seed=3)
    ref = fshv.tune(SF, workers=1, **kw)
    assert history(fshv.tune(SF, workers=2, **kw)) == history(ref)
    with ThreadPoolExecutor(2) as ex:
        assert history(fshv.tune(SF, executor=ex, **kw)) == history(ref)
    assert history(fshv.tune(SF, workers=1, **{**kw, "seed": 4})) != history(ref)


def test_resumed_runs_equal_an_uninterrupted_one(tmp_path):
    kw = dict(**CHEAP, objective="p95:rms_roll_deg", gains=["kp_sf", "kd_sf", "eps"], seed=2)
    full = fshv.tune(SF, trials=11, **kw)
    state = str(tmp_path / "tune.state")
    part = fshv.tune(SF, trials=4, resume=state, **kw)
    assert len(part.history) == 4
    resumed = fshv.tune(SF, trials=11, resume=state, **kw)
    assert history(resumed) == history(full) and resumed.params == full.params
    # TuneResult.save writes the same state
    saved = str(tmp_path / "saved.state")
    part.save(saved)
    assert history(fshv.tune(SF, trials=11, resume=saved, **kw)) == history(full)
    with pytest.raises(ValueError, match="another tuning: n_runs"):
        fshv.tune(SF, trials=11, resume=state, **{**kw, "n_runs": 4})


def test_a_resumed_nsga2_front_equals_an_uninterrupted_one(tmp_path):
    # optuna's NSGA-II sampler holds a lock, which plain pickle refuses
    kw = dict(
        **CHEAP,
        objective=["p95:rms_heading_error_deg", "p95:max_delta_r_deg"],
        sampler="nsga2",
        gains=["kp_sf", "kd_sf"],
        seed=1,
    )
    full = fshv.tune(SF, trials=10, **kw)
    state = str(tmp_path / "nsga2.state")
    fshv.tune(SF, trials=6, resume=state, **kw)
    resumed = fshv.tune(SF, trials=10, resume=state, **kw)
    assert history(resumed) == history(full) and resumed.pareto == full.pareto
    assert os.listdir(tmp_path) == ["nsga2.state"]  # no temporary left behind


def test_an_interrupted_run_resumes_where_it_stopped(tmp_path):
    calls = []

    def objective(r):
        calls.append(1)
        if interrupt and len(calls) == 5:
            raise KeyboardInterrupt
        return float(np.percentile(r.metrics["rms_roll_deg"], 90))

    kw = dict(**CHEAP, objective=objective, gains=["kp_sf", "kd_sf"], seed=5)
    interrupt = False
    full = fshv.tune(SF, trials=9, **kw)
    calls.clear()
    interrupt = True
    state = str(tmp_path / "tune.state")
    with pytest.raises(KeyboardInterrupt):
        fshv.tune(SF, trials=9, resume=state, **kw)
    interrupt = False
    resumed = fshv.tune(SF, trials=9, resume=state, **kw)
    assert history(resumed) == history(full)


def test_two_objectives_give_a_pareto_front():
    objective = ["p95:rms_heading_error_deg", "p95:max_delta_r_deg"]
    r = fshv.tune(
        SF, **CHEAP, objective=objective, sampler="nsga2", gains=["kp_sf", "kd_sf"], trials=16
    )
    front = r.pareto
    assert front and all(p["feasible"] for p in front)
    ok = [h for h in r.history.rows if h["feasible"]]
    for p in front:  # nothing feasible dominates a point of the front
        assert not any(
            q["value_0"] <= p["value_0"]
            and q["value_1"] <= p["value_1"]
            and (q["value_0"], q["value_1"]) != (p["value_0"], p["value_1"])
            for q in ok
        )
    assert r.params == {k: front[0][k] for k in ("kp_sf", "kd_sf")}
    assert [p["value_0"] for p in front] == sorted(p["value_0"] for p in front)
    assert r.plot() is not None
    with pytest.raises(ValueError, match="nsga2"):
        fshv.tune(SF, **CHEAP, objective=objective, trials=2)


def test_constraints_divergence_and_fresh_draws(tmp_path):
    # the paper's slow gains diverge: trial 0 (the simulator's gains) is infeasible
    paper = fshv.Simulator(gains=fshv.Gains.paper())
    kw = dict(**CHEAP, objective="p95:rms_roll_deg", trials=6)
    r = fshv.tune(paper, **{**kw, "duration": 4.0}, gains=["alpha1", "alpha2"])
    h0 = r.history[0]
    assert not h0["feasible"] and h0["n_diverged"] == 3 and math.isnan(h0["value"])
    assert r._study.trials[0].value >= INFEASIBLE_VALUE
    # a time-scale bound no gains meet: no batch is run, nothing is feasible
    r = fshv.tune(fshv.Simulator(), **kw, constraints={"separation": 1e9}, gains=["alpha1", "k1_0"])
    assert r.gains is None and "no feasible trial" in r.summary()
    assert all(h["violation:separation"] > 0 for h in r.history.rows)
    # a deflection bound: every feasible trial meets it; the best is re-run on fresh draws
    r = fshv.tune(SF, **kw, constraints={"p95:max_delta_r_deg": 6.0}, gains=["kp_sf", "kd_sf"])
    for h in r.history.rows:
        assert h["feasible"] == (h["p95:max_delta_r_deg"] <= 6.0 and h["n_diverged"] == 0)
        # a broken metric constraint keeps the objective (History's doc)
        assert math.isfinite(h["value"]) or h["n_diverged"] > 0
    assert r.tuning.objectives[0] == min(h["value"] for h in r.history.rows if h["feasible"])
    assert r.fresh.objectives[0] != r.tuning.objectives[0]
    assert r.fresh.result.spec["seed"] == r.fresh_seed == 1
    assert "tuned, fresh" in r.summary()
    df = r.history.to_pandas()
    assert len(df) == 6 and {"kp_sf", "kd_sf", "value", "feasible"} <= set(df.columns)
    r.plot(str(tmp_path / "t.png"))
    assert (tmp_path / "t.png").stat().st_size > 5000


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(gains={"kp_sf": (0.0, 1.0)}), ValueError, r"bounds of 'kp_sf' = \(0, 1\)"),
        (dict(gains={"kp_sf": (2.0, 1.0)}), ValueError, "0 < low < high"),
        (dict(gains={"kp_sf": (1.0, math.inf)}), ValueError, "finite"),
        (dict(gains={"kp_sf": 3.0}), ValueError, "must be \\(low, high\\)"),
        (dict(gains=["k_p"]), ValueError, "unknown gain 'k_p'"),
        (dict(gains=["alpha1"]), ValueError, "not used by controller 'state_feedback'"),
        (dict(gains=["c1", "c1_r"]), ValueError, "not both"),
        (dict(objective="p95:rms_warp_deg"), ValueError, "unknown metric 'rms_warp_deg'"),
        (dict(objective="q95:rms_roll_deg"), ValueError, "unknown statistic 'q95'"),
        (dict(constraints={"p95:warp": 1.0}), ValueError, "unknown metric 'warp'"),
        (dict(constraints={"separation": math.nan}), ValueError, "finite"),
        (dict(objective=lambda r: math.nan), ValueError, "returned nan"),
        (dict(objective="p95:settling_time_s"), ValueError, "NaN in 3 of 3 runs"),
        (dict(sampler="grid"), ValueError, "invalid sampler = 'grid'"),
        (dict(trials=0), ValueError, "trials = 0"),
    ],
)
def test_bad_arguments_give_clear_errors(kwargs, error, match):
    kw = dict(**CHEAP, objective="p95:rms_roll_deg", gains=["kp_sf"], trials=2)
    with pytest.raises(error, match=match):
        fshv.tune(SF, **{**kw, **kwargs})


def test_default_objective_is_koyama_cost_when_the_metric_exists():
    if "koyama_cost" in fshv.METRIC_NAMES:
        r = fshv.tune(SF, **CHEAP, gains=["kp_sf"], trials=2)
        assert r.objective_names == ["p95:koyama_cost"]
    else:
        with pytest.raises(ValueError, match="name one"):
            fshv.tune(SF, **CHEAP, gains=["kp_sf"], trials=2)


def test_search_space_tables():
    for ctl in ("rise_dob", "state_feedback"):
        space = search_space(ctl)
        assert space and all(0 < lo < hi for lo, hi in space.values())
        defaults = fshv.Gains()
        for name, (lo, hi) in space.items():  # the defaults lie inside their bounds
            v = apply_gains(defaults, {})
            base, _, s = name.partition("_")
            x = getattr(v, base)[0 if s == "r" else 1] if s in ("r", "a") else getattr(v, name)
            assert lo <= x <= hi, name
    assert set(search_space("rise_dob")) == {"alpha1", "alpha2", "beta", "k1_0", "alpha3"}
    assert GAIN_BOUNDS["k1_0"][1] <= fshv.Gains().k1_max
    g = apply_gains(fshv.Gains(), {"c1_a": 9.0, "l": 100.0})
    assert g.c1 == (fshv.Gains().c1[0], 9.0) and g.l == (100.0, 100.0)


def test_without_optuna_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)
    with pytest.raises(ImportError, match=r"pip install fshv\[tune\]"):
        fshv.tune(SF, **CHEAP, objective="p95:rms_roll_deg", trials=1)


def test_cli_tune_writes_loadable_gains(capsys, tmp_path):
    from fshv.cli import main

    out = tmp_path / "tuned.json"
    args = ["tune", "--controller", "state_feedback", "--trials", "3", "--runs", "2"]
    args += ["--duration", "2", "--n-components", "10", "--gains", "kp_sf,kd_sf", "--out", str(out)]
    args += ["--objective", "p95:rms_roll_deg", "--constraint", "p95:max_delta_r_deg=30"]
    assert main(args) == 0
    cap = capsys.readouterr()
    assert "fshv tune state_feedback: 3 trials x 2 runs" in cap.out and "tuned, fresh" in cap.out
    assert "tune state_feedback: 3 of 3 trials done" in cap.err  # the progress summary
    g = fshv.Gains.load(str(out))
    assert g.alpha1 == fshv.Gains().alpha1 and g.c1 == fshv.Gains().c1  # untouched gains stay
    assert (
        main(
            [
                "compare",
                "--a",
                f"state_feedback:{out}",
                "--runs",
                "2",
                "--duration",
                "1",
                "--metrics",
                "rms_roll_deg",
                "--n-boot",
                "100",
                "--no-progress",
            ]
        )
        == 0
    )


def test_fair_study_tunes_both_alike_and_compares_on_fresh_draws():
    from fshv.studies.fair import fair_study

    s = fair_study(
        n_runs=2,
        trials=3,
        course_deg=30.0,
        duration=2.0,
        sea=SEA,
        objective="p95:rms_roll_deg",
        gains={"rise_dob": ["alpha1", "k1_0"], "state_feedback": ["kp_sf", "kd_sf"]},
        compare_runs=6,
        seed=4,
    )
    for ctl, r in s.tuned.items():
        assert r.simulator.controller == ctl and len(r.history) == 3
        assert r.objective_names == ["p95:rms_roll_deg"] and r.seed == 4
        assert r.tuning.result.spec["seed"] == 4
    c = s.comparison
    assert c.a.spec["seed"] == c.b.spec["seed"] == 5 and len(c.a) == 6  # fresh draws
    assert c.a.simulator.gains == s.tuned["rise_dob"].gains
    assert c.b.simulator.gains == s.tuned["state_feedback"].gains
    assert "tuned rise_dob against tuned state_feedback" in s.report()


def test_fair_study_runs_both_controllers_in_the_loop_it_is_given():
    """A shared closed loop (a scenario's plant, sensors, limits) and servo disturbance
    reach every tuning and the comparison; only controller and gains change."""
    from fshv.studies.fair import default_draws, fair_study

    base = fshv.Simulator(sensors=fshv.Sensors.typical(), plant_limits=fshv.FlapLimits.typical())
    s = fair_study(
        n_runs=2,
        trials=1,
        duration=1.0,
        compare_runs=2,
        simulator=base,
        servo_disturbance=(10.0, -5.0),
    )
    for ctl, r in s.tuned.items():
        assert r.simulator == base.replace(controller=ctl)
        assert r.tuning.result.spec["servo_disturbance"] == (10.0, -5.0)
        assert r.tuning.result.sea == default_draws()["sea"]
    c = s.comparison
    assert c.a.simulator == base.replace(gains=s.tuned["rise_dob"].gains)
    assert c.b.simulator.sensors == base.sensors and c.b.spec["servo_disturbance"] == (10.0, -5.0)


def test_paper_claims_over_seeds():
    from fshv.studies.fair import NOT_MEASURED, paper_claims
    from fshv.studies.paper import CLAIMS
    from fshv.studies.paper.cases import CASES

    out = paper_claims(5, duration=4.0, n_components=10, n_boot=200)
    assert set(out) == {case.key for case in CASES}
    for case in CASES:
        c, v = out[case.key]["comparison"], out[case.key]["verdicts"]
        assert c.a.spec["servo_disturbance"] == case.servo_disturbance and len(c.a) == 5
        assert np.all(c.a.params["hs"] == 1.5) and len(set(c.a.params["phase_seed"])) == 5
        for claim in CLAIMS:
            measured = all(m in fshv.METRIC_NAMES for m in claim.metrics)
            assert (v[claim.key] == NOT_MEASURED) == (not measured)
            if measured:
                assert v[claim.key] == c.verdict(list(claim.metrics))


@pytest.mark.parametrize(
    "flags, match",
    [
        (["--runs", "0"], "n_runs = 0"),
        (["--compare-runs", "0"], "compare_runs = 0"),
        (["--seed", "-1"], "seed = -1"),
        (["--seed", str(2**32)], "seed = 4294967296"),
    ],
)
def test_study_fair_refuses_bad_budgets_before_tuning(flags, match, capsys, tmp_path):
    from fshv.cli import main

    out = tmp_path / "fair.md"
    args = ["study", "koyama", "--trials", "2", "--duration", "1", "--no-progress", "--out"]
    assert main([*args, str(out), *flags]) == 2
    assert match in capsys.readouterr().err and not out.exists()


def test_tune_refuses_no_runs():
    with pytest.raises(ValueError, match="invalid n_runs = 0"):
        fshv.tune(SF, 0, 30.0, 1.0, objective="p95:rms_roll_deg", trials=2)
