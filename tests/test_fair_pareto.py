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

pytest.importorskip("optuna")

#: A suite small enough for the tests: one course-keeping item and one turn.
SUITE = Suite(
    [
        Manoeuvre("keep_beam", 8.0, wave_heading_deg=90.0),
        Manoeuvre("turn_30", 10.0, course_deg=30.0),
    ]
)
OBJECTIVES = ["p95:rms_heading_error_deg", "p95:rms_roll_deg", "p95:rms_delta_rate_deg_s"]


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
    assert len(d["reference_point"]) == k == 3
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
    assert diff["ci_low"] <= diff["ci_high"] and {"mean", "ci_low", "ci_high"} <= set(diff)
    assert diff["estimate"] == pytest.approx(
        d["rise_dob"]["hypervolume"]["value"] - d["state_feedback"]["hypervolume"]["value"]
    )
    for key in ("rise_over_baseline", "baseline_over_rise"):
        assert 0.0 <= d["coverage"][key] <= 1.0
    assert d["budget"] == {"population": 6, "generations": 2, "draws": 2, "fresh": 6, "trials": 12}
    half = d["hypervolume_at_half_budget"]
    assert {"rise_dob", "state_feedback", "converged"} <= set(half)
    assert d["elapsed_s"] > 0 and isinstance(d["verdict"], str) and d["verdict"]


def test_the_fronts_are_the_fresh_draws_statistics(study):
    for f in study.fronts.values():
        assert f.per_draw.shape == (len(f.gains), 6, 3)
        np.testing.assert_array_equal(f.objectives, np.percentile(f.per_draw, 95, axis=1))


def test_the_same_seed_gives_identical_fronts(study):
    from fshv.studies import fair_pareto

    again = fair_pareto(budget="quick", suite=SUITE, workers=2)
    for c in study.fronts:
        np.testing.assert_array_equal(again.fronts[c].objectives, study.fronts[c].objectives)
        assert again.fronts[c].gains == study.fronts[c].gains
    assert again.hv_difference == study.hv_difference


def test_one_front_on_two_disjoint_fresh_draws_differs_by_nothing_but_noise(study):
    """The null case of the CI, on the study's own front and runs: rise_dob's members run
    on two disjoint sets of fresh draws (two seeds' streams) of the same distribution."""
    f = study.fronts["rise_dob"]
    sim = fshv.Simulator(controller="rise_dob")
    draws = fshv.studies.default_draws()

    def values(seed):
        out = []
        for g in f.gains:
            r = fshv.monte_carlo(
                24,
                SUITE,
                simulator=sim.replace(gains=fshv.tuning.apply_gains(sim.gains, g)),
                seed=seed,
                progress=False,
                **draws,
            )
            out.append(np.stack([r.metrics[o.split(":")[1]] for o in OBJECTIVES], axis=1))
        return np.array(out)

    a, b = values(101), values(202)
    ref = reference_point(np.percentile(a, 95, axis=1), np.percentile(b, 95, axis=1))
    d = hypervolume_difference_ci(a, b, ref, n_boot=400)
    assert d.ci_low <= 0.0 <= d.ci_high


def test_the_cli_writes_the_study(tmp_path, capsys, monkeypatch):
    import importlib

    # the module (fshv.studies.fair_pareto, the attribute, is the function)
    fp = importlib.import_module("fshv.studies.fair_pareto")

    seen = {}
    real = fp.fair_pareto

    def small(simulator, **kw):
        seen["simulator"], seen["draws"] = simulator, {k: kw[k] for k in ("sea", "uncertainty")}
        return real(simulator, **{**kw, "suite": SUITE})

    monkeypatch.setattr(fp, "fair_pareto", small)
    out = tmp_path / "out"
    argv = ["study", "fair", "--budget", "quick", "--scenario", "realistic", "--out", str(out)]
    assert main([*argv, "--no-progress", "--workers", "1"]) == 0
    sc = fshv.Scenario.builtin("realistic")
    # the Simulator the command builds is the scenario's
    assert seen["simulator"].config() == sc.simulator().config()
    assert seen["draws"] == {"sea": sc.sea, "uncertainty": sc.uncertainty} or (
        seen["draws"]["sea"].to_dict() == sc.sea.to_dict()
    )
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
