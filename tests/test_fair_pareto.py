"""The fair study on Pareto fronts (issue 22) at its quick budget: fair.json's fields, the
fronts' sizes, the verdict's numbers, determinism, and the bootstrap's null case on the
study's own machinery."""

import json

import numpy as np
import pytest

import fshv
from fshv.cli import main
from fshv.manoeuvres import Manoeuvre, Suite
from fshv.stats import hypervolume, hypervolume_difference_ci, reference_point
from fshv.studies.fronts import CONVERGED_WITHIN
from fshv.tuning import PARETO_OBJECTIVES

pytest.importorskip("optuna")

#: A suite small enough for the tests: one course-keeping item and one turn.
SUITE = Suite(
    [
        Manoeuvre("keep_beam", 8.0, wave_heading_deg=90.0),
        Manoeuvre("turn_30", 10.0, course_deg=30.0),
    ]
)
OBJECTIVES = list(PARETO_OBJECTIVES)


@pytest.fixture(scope="module")
def study():
    from fshv.studies import fair_pareto

    return fair_pareto(budget="quick", suite=SUITE, workers=1)


def test_fair_json_has_the_issues_fields(study, tmp_path):
    paths = study.save(tmp_path / "fair", "fshv study fair --budget quick")
    d = json.loads((tmp_path / "fair" / "fair.json").read_text())
    assert set(paths) == {"json", "report", "figure"}
    assert (tmp_path / "fair" / "report.md").read_text().startswith("# Fair verdict")
    assert (tmp_path / "fair" / "fronts.png").stat().st_size > 1000
    k = len(d["objectives"])
    assert len(d["reference_point"]) == k == len(OBJECTIVES)
    for c in ("rise_dob", "state_feedback"):
        front = np.array(d[c]["front"])
        assert front.shape[0] >= 2 and front.shape[1] == k
        assert 0 <= d[c]["knee"]["index"] < len(front)
        assert d[c]["knee"]["objectives"] == front[d[c]["knee"]["index"]].tolist()
        # the reference is 1.1 x the worst of each objective over both fronts
        assert d[c]["hypervolume"]["value"] == hypervolume(front, d["reference_point"])
    both = np.vstack([d["rise_dob"]["front"], d["state_feedback"]["front"]])
    np.testing.assert_allclose(d["reference_point"], 1.1 * both.max(axis=0), rtol=1e-15)
    diff = d["hypervolume_difference"]
    assert (diff["a"], diff["b"]) == ("rise_dob", "state_feedback")
    assert diff["mean"] == pytest.approx(
        d["rise_dob"]["hypervolume"]["value"] - d["state_feedback"]["hypervolume"]["value"]
    )
    assert d["budget"] == {"population": 8, "generations": 2, "draws": 2, "fresh": 8, "trials": 16}
    half = d["hypervolume_at_half_budget"]
    ratios = [half[c]["ratio_to_full"] for c in ("rise_dob", "state_feedback")]
    assert d["converged"]["value"] == all(r >= 1 - CONVERGED_WITHIN for r in ratios)
    assert d["elapsed_s"] > 0 and isinstance(d["verdict"], str) and d["verdict"]


def test_the_knee_is_nearest_the_utopia_point_over_both_fronts(study):
    both = np.vstack([f.objectives for f in study.fronts.values()])
    lo, hi = both.min(axis=0), both.max(axis=0)
    for f in study.fronts.values():
        scaled = (f.objectives - lo) / np.where(hi > lo, hi - lo, 1.0)
        assert f.knee == int(np.argmin(np.linalg.norm(scaled, axis=1)))


def test_the_coverage_is_of_the_fresh_fronts(study):
    from fshv.stats import coverage, nondominated

    a, b = (study.fronts[c].objectives for c in ("rise_dob", "state_feedback"))
    assert nondominated(a).all() and nondominated(b).all()  # the fresh draws' own fronts
    assert study.coverage["rise_over_baseline"] == coverage(a, b)
    assert study.coverage["baseline_over_rise"] == coverage(b, a)


def test_the_fronts_are_the_tuners_statistics_on_the_fresh_draws(study):
    """A member's front values are what fshv.tune's Statistic gives of a batch of it on
    the fresh draws (the same for both controllers): nothing of the study's own."""
    from fshv.tuning import Statistic

    draws = fshv.studies.default_draws()
    for c, f in study.fronts.items():
        sim = fshv.Simulator(controller=c)
        sim = sim.replace(gains=fshv.tuning.apply_gains(sim.gains, f.gains[0]))
        n = study.budget.fresh
        r = fshv.monte_carlo(
            n, SUITE, simulator=sim, seed=study.fresh_seed, progress=False, **draws
        )
        assert f.objectives[0].tolist() == [Statistic(o)(r) for o in OBJECTIVES]
        assert f.per_draw.shape == (len(f.gains), n, len(OBJECTIVES))


def test_the_readout_and_the_verdict_on_hand_made_fronts():
    from fshv.studies.fair_pareto import _readout, _verdict
    from fshv.studies.fronts import Front

    def front(c, objs, knee):
        o = np.array(objs, float)
        return Front(c, [{}] * len(o), o, o[:, None, :].repeat(3, axis=1), o, {}, knee)

    # rise_dob: better heading and roll but busier flaps; the baseline reaches calmer flaps
    fr = front("rise_dob", [[0.1, 0.2, 5.0], [0.05, 0.1, 9.0]], 0)
    fb = front("state_feedback", [[0.4, 1.0, 2.0], [0.3, 0.8, 6.0]], 1)
    fronts = {"rise_dob": fr, "state_feedback": fb}
    r = _readout(fronts, OBJECTIVES)
    at_b = r["rise_dob_at_state_feedback_knee"]  # within the baseline knee's 6.0
    assert at_b["activity_limit"] == 6.0 and at_b["members_within"] == 1
    assert at_b["best"][OBJECTIVES[0]] == {"member": 0, "objectives": [0.1, 0.2, 5.0]}
    at_r = r["state_feedback_at_rise_dob_knee"]  # within rise_dob's knee's 5.0
    assert at_r["members_within"] == 1 and at_r["best"][OBJECTIVES[1]]["member"] == 0
    diff = hypervolume_difference_ci(fr.per_draw, fb.per_draw, [1.0, 2.0, 10.0], n_boot=100)
    text = _verdict(
        fronts, diff, {"rise_over_baseline": 0.5, "baseline_over_rise": 0.0}, r, True, OBJECTIVES
    )
    assert text.startswith("The rise_dob front covers more")
    assert f"Only state_feedback's front reaches {OBJECTIVES[2]} below 5" in text
    assert "its best p95:rms_heading_error_deg is 0.1, lower than the knee's 0.3" in text
    assert "may not have converged" not in text
    assert "may not have converged" in _verdict(
        fronts, diff, {"rise_over_baseline": 0.5, "baseline_over_rise": 0.0}, r, False, OBJECTIVES
    )


def test_the_same_seed_gives_identical_fronts(study):
    from fshv.studies import fair_pareto

    again = fair_pareto(budget="quick", suite=SUITE, workers=2)
    for c in study.fronts:
        np.testing.assert_array_equal(again.fronts[c].objectives, study.fronts[c].objectives)
        assert again.fronts[c].gains == study.fronts[c].gains
    assert again.hv_difference == study.hv_difference


def test_one_front_on_two_disjoint_fresh_draws_differs_by_nothing_but_noise(study):
    """The null case of the CI on the study's own front and runs: rise_dob's members on
    two disjoint sets of fresh draws (two seeds' streams) of the same distribution. A
    95 % interval contains 0 in 4 or 5 of 5 such pairs with probability 0.977; a biased or
    too narrow interval would not."""
    f = study.fronts["rise_dob"]
    sim = fshv.Simulator(controller="rise_dob")
    draws = fshv.studies.default_draws()

    def values(seed):
        out = []
        for g in f.gains:
            r = fshv.monte_carlo(
                48,
                SUITE,
                simulator=sim.replace(gains=fshv.tuning.apply_gains(sim.gains, g)),
                seed=seed,
                progress=False,
                **draws,
            )
            out.append(np.stack([r.metrics[o.split(":")[1]] for o in OBJECTIVES], axis=1))
        return np.array(out)

    contained = 0
    for k in range(5):
        a, b = values(1000 + k), values(2000 + k)
        ref = reference_point(np.percentile(a, 95, axis=1), np.percentile(b, 95, axis=1))
        d = hypervolume_difference_ci(a, b, ref, n_boot=1000)
        contained += d.ci_low <= 0.0 <= d.ci_high
    assert contained >= 4


def test_the_cli_writes_the_study(tmp_path, capsys, monkeypatch):
    import importlib

    # the module (fshv.studies.fair_pareto, the attribute, is the function)
    fp = importlib.import_module("fshv.studies.fair_pareto")

    seen = {}
    real = fp.fair_pareto

    def small(simulator, **kw):
        seen["simulator"] = simulator
        seen["draws"] = {k: kw[k] for k in ("sea", "uncertainty", "servo_disturbance")}
        return real(simulator, **{**kw, "suite": SUITE})

    monkeypatch.setattr(fp, "fair_pareto", small)
    out = tmp_path / "out"
    argv = ["study", "fair", "--budget", "quick", "--scenario", "realistic", "--out", str(out)]
    assert main([*argv, "--no-progress", "--workers", "1"]) == 0
    sc = fshv.Scenario.builtin("realistic")
    # the Simulator the command builds is the scenario's
    assert seen["simulator"].config() == sc.simulator().config()
    assert seen["draws"]["sea"].to_dict() == sc.sea.to_dict()
    u = seen["draws"]["uncertainty"]
    assert (u is None and sc.uncertainty is None) or u.to_dict() == sc.uncertainty.to_dict()
    assert seen["draws"]["servo_disturbance"] == sc.servo_disturbance
    assert (out / "fair.json").exists() and "fshv study fair --budget quick" in (
        out / "report.md"
    ).read_text()
    assert "fshv study fair:" in capsys.readouterr().out


def test_bad_budgets_are_refused_by_name():
    from fshv.studies import Budget, fair_pareto

    with pytest.raises(ValueError, match="budget"):
        fair_pareto(budget="huge")
    with pytest.raises(ValueError, match="budget.generations"):
        Budget(generations=1)
    with pytest.raises(ValueError, match="two or more objectives"):
        fair_pareto(budget="quick", suite=SUITE, objectives=["p95:rms_roll_deg"])


def test_a_fronts_table_is_sorted_by_its_objectives_and_keeps_member_indices():
    from fshv.studies.fronts import Front

    objs = np.array([[3.0, 1.0], [1.0, 3.0], [2.0, 2.0]])
    f = Front(
        "rise_dob",
        [{"k": 30.0}, {"k": 10.0}, {"k": 20.0}],
        objs,
        np.zeros((3, 1, 2)),
        objs,
        {},
        knee=2,
    )
    rows = f.table(["a", "b"]).splitlines()[2:]
    assert [r.split("|")[1].strip() for r in rows] == ["1", "knee", "0"]
    assert [float(r.split("|")[2]) for r in rows] == [1.0, 2.0, 3.0]
    assert [float(r.split("|")[4]) for r in rows] == [10.0, 20.0, 30.0]
