"""fshv.compare (paired statistics on common draws, verdicts), fshv.operability (the
heading convention), Gains.save/load, and their CLI commands."""

import json
import math
import pathlib
import re
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from scipy import stats

import fshv
from fshv.stats import (
    DOES_NOT_HOLD,
    HOLDS,
    UNDECIDED,
    better,
    combine,
    compare_results,
    paired,
    verdict,
    wave_direction_deg,
)

SEA = fshv.SeaDistribution(hs=(0.5, 2.5), n_components=20)
UNC = fshv.Uncertainty(vessel=0.2, servo=0.1)
RISE, SF = fshv.Simulator(), fshv.Simulator(controller="state_feedback")


def rows(c):
    """A comparison's numbers as text (NaN compares equal this way)."""
    return repr(c.rows())


def test_bootstrap_ci_of_the_mean_covers_the_known_mean_95_percent_of_the_time():
    rng = np.random.default_rng(7)
    reps, n, mu = 200, 30, 1.5
    covered = 0
    for k in range(reps):
        a = rng.normal(mu, 1.0, n) + rng.normal(0, 2.0, n)  # sea-to-sea scatter shared ...
        b = a - rng.normal(mu, 1.0, n)  # ... so a − b ~ N(mu, 1)
        p = paired("rms_roll_deg", a, b, n_boot=999, seed=k)
        assert p.n == n and p.n_excluded == 0
        covered += p.ci_low <= mu <= p.ci_high
    lo, hi = stats.binom.interval(0.999, reps, 0.95)
    assert lo <= covered <= hi, f"covered {covered} of {reps}, band [{lo}, {hi}]"


def test_a_controller_against_itself_differs_by_exactly_zero_and_is_undecided():
    c = fshv.compare(RISE, RISE, 10, 60.0, 3.0, sea=SEA, uncertainty=UNC, n_boot=200)
    for m, p in c.paired.items():
        if p.n == 0:  # settling_time_s: no run settles in 3 s, every pair NaN
            assert p.n_excluded == 10 and m == "settling_time_s"
            continue
        assert p.mean_diff == 0.0 and p.median_diff == 0.0, m
        assert p.ci_low == p.ci_high == 0.0 and p.median_ci_low == p.median_ci_high == 0.0
        assert p.p_value == 1.0 and p.frac_a_better == 0.0 and p.frac_tied == 1.0
        assert c.verdict(m) == UNDECIDED
    assert c.divergence.mean_diff == 0.0


def test_rise_against_the_baseline_on_common_draws():
    c = fshv.compare(RISE, SF, 16, 60.0, 10.0, sea=SEA, uncertainty=UNC, n_boot=500, seed=3)
    p = c.paired["rms_roll_deg"]
    d = c.a.metrics["rms_roll_deg"] - c.b.metrics["rms_roll_deg"]
    assert p.mean_diff == pytest.approx(d.mean()) and p.median_diff == pytest.approx(np.median(d))
    assert p.ci_low < p.mean_diff < p.ci_high and p.frac_a_better == np.mean(d < 0)
    assert p.p_value == pytest.approx(stats.wilcoxon(d).pvalue)
    assert c.verdict("rms_roll_deg") == HOLDS  # RISE + DOB rolls less (measured: all 16 draws)
    assert c.verdict("rms_u_c_r") == DOES_NOT_HOLD  # ... with more servo command
    assert c.verdict("rms_roll_deg", claim="a_higher") == DOES_NOT_HOLD
    # same draws: identical seas, phases and relative plant perturbations
    for k in c.a.params:
        np.testing.assert_array_equal(c.a.params[k], c.b.params[k])
    other = fshv.monte_carlo(16, 60.0, 10.0, sea=SEA, simulator=SF, seed=4, progress=False)
    with pytest.raises(ValueError, match="same draws: seed = 3 in a, 4 in b"):
        compare_results(c.a, other)
    # the same seas but another manoeuvre, or nominal plants: not pairs either
    kw = dict(sea=SEA, simulator=SF, seed=3, progress=False)
    turn = fshv.monte_carlo(16, 30.0, 10.0, uncertainty=UNC, **kw)
    with pytest.raises(ValueError, match="same draws: course"):
        compare_results(c.a, turn)
    nominal = fshv.monte_carlo(16, 60.0, 10.0, **kw)
    with pytest.raises(ValueError, match="same draws: uncertainty"):
        compare_results(c.a, nominal)


def test_compare_is_identical_for_any_workers_and_executor():
    kw = dict(sea=SEA, uncertainty=UNC, n_boot=300, seed=5)
    ref = fshv.compare(RISE, SF, 9, 30.0, 3.0, workers=1, **kw)
    assert rows(fshv.compare(RISE, SF, 9, 30.0, 3.0, workers=2, **kw)) == rows(ref)
    with ThreadPoolExecutor(2) as ex:
        assert rows(fshv.compare(RISE, SF, 9, 30.0, 3.0, executor=ex, **kw)) == rows(ref)


def test_nan_pairs_are_excluded_and_divergence_counts_against_its_controller():
    a = [1.0, 2.0, 3.0, math.nan, 7.0, 1.0]
    b = [2.0, 1.0, 4.0, 5.0, 9.0, 1.0]
    p = paired("max_roll_deg", a, b, diverged_a=[0, 0, 0, 0, 1, 0], n_boot=200)
    # pairs: a better, b better, a better, NaN (unknown), a diverged (b better), tie
    assert p.n == 4 and p.n_excluded == 2 and p.n_diverged_a == 1 and p.n_diverged_b == 0
    assert p.mean_diff == pytest.approx(np.mean([-1.0, 1.0, -1.0, 0.0]))
    assert p.frac_a_better == pytest.approx(2 / 5) and p.frac_tied == pytest.approx(1 / 5)
    # few non-zero differences: the exact sign test (2 of 3 negative)
    assert p.p_value == pytest.approx(stats.binomtest(1, 3, 0.5).pvalue)
    # "abs" metrics compare magnitudes; undirected ones give no fraction
    q = paired("final_heading_error_deg", [-3.0, 1.0], [2.0, -2.0], n_boot=200)
    assert q.mean_diff == pytest.approx(0.0) and q.frac_a_better == 0.5
    assert math.isnan(paired("duration_s", [1.0, 2.0], [1.0, 3.0], n_boot=200).frac_a_better)


def test_a_diverging_controller_is_not_better():
    paper = fshv.Simulator(gains=fshv.Gains.paper())
    c = fshv.compare(paper, RISE, 6, 60.0, 3.0, sea=SEA, n_boot=200)
    assert c.a.n_diverged == 6 and c.b.n_diverged == 0
    p = c.paired["rms_roll_deg"]
    assert p.n == 0 and p.n_excluded == 6 and p.frac_a_better == 0.0 and p.n_diverged_a == 6
    assert c.verdict("rms_roll_deg") == DOES_NOT_HOLD and c.divergence.mean_diff == 1.0


def test_verdicts_and_the_direction_table():
    assert verdict(-2.0, -1.0) == HOLDS and verdict(1.0, 2.0) == DOES_NOT_HOLD
    assert verdict(-1.0, 1.0) == UNDECIDED and verdict(math.nan, 1.0) == UNDECIDED
    assert verdict(1.0, 2.0, "a_higher") == HOLDS
    assert combine([HOLDS, HOLDS]) == HOLDS and combine([HOLDS, UNDECIDED]) == UNDECIDED
    assert combine([HOLDS, DOES_NOT_HOLD]) == DOES_NOT_HOLD and combine([]) == UNDECIDED
    with pytest.raises(ValueError, match="claim"):
        verdict(0.0, 1.0, "smaller")
    for m in fshv.METRIC_NAMES:
        assert better(m) in ("lower", "abs", None)
    assert better("koyama_cost") == "lower" and better("rms_delta_rate_r_deg_s") == "lower"
    assert better("settling_time_s") == "lower" and better("duration_s") is None


def test_table_pandas_plot_and_bad_arguments(tmp_path):
    c = fshv.compare(RISE, SF, 6, 60.0, 3.0, sea=SEA, metrics=["rms_roll_deg", "max_roll_deg"])
    assert list(c.paired) == ["rms_roll_deg", "max_roll_deg"]
    t = c.table()
    assert "rms_roll_deg" in t and "verdict" in t and "a = rise_dob, b = state_feedback" in t
    df = c.to_pandas()
    assert list(df.index) == ["rms_roll_deg", "max_roll_deg"]
    assert {"mean_diff", "ci_low", "ci_high", "p_value", "frac_a_better", "verdict"} <= set(df)
    c.plot(str(tmp_path / "c.png"))
    assert (tmp_path / "c.png").stat().st_size > 5000
    with pytest.raises(ValueError, match="unknown metric"):
        fshv.compare(RISE, SF, 2, 60.0, 1.0, metrics=["rms_warp"])
    with pytest.raises(ValueError, match="n_boot"):
        paired("rms_roll_deg", [1.0, 2.0], [1.0, 2.0], n_boot=10)
    with pytest.raises(ValueError, match="pair up"):
        paired("rms_roll_deg", [1.0, 2.0], [1.0])
    with pytest.raises(TypeError, match="b must be a fshv.Simulator"):
        fshv.compare(RISE, "state_feedback", 2, 60.0, 1.0)
    with pytest.raises(KeyError, match="not compared"):
        c.verdict("rms_u_c_r")


def test_wave_heading_convention_beam_seas_roll_more_than_head_seas():
    assert wave_direction_deg(0.0, 0.0) == 0.0  # following: the waves travel with the vessel
    assert wave_direction_deg(0.0, 180.0) == 180.0  # head seas: towards the vessel
    assert wave_direction_deg(0.0, 90.0) == 270.0  # from starboard (east), towards port (west)
    assert wave_direction_deg(60.0, 90.0) == 330.0
    o = fshv.operability(
        RISE,
        [1.0, 2.0],
        [0.0, 90.0, 180.0, 270.0],
        {"rms_roll_deg": 0.1},
        n_runs=4,
        duration=10.0,
        n_components=20,
    )
    roll = {k: float(np.mean(r.metrics["rms_roll_deg"])) for k, r in o.results.items()}
    for i in range(2):
        assert roll[(i, 1)] > 20 * roll[(i, 2)] and roll[(i, 3)] > 20 * roll[(i, 0)]
        assert roll[(i, 1)] == pytest.approx(roll[(i, 3)], rel=1e-6)  # port mirrors starboard
    assert roll[(1, 1)] > roll[(0, 1)]  # a higher sea rolls more
    np.testing.assert_array_equal(o.fraction, [[1, 0, 1, 0], [1, 0, 1, 0]])
    assert o.fraction.shape == (2, 4) and o.fraction_by_criterion["rms_roll_deg"].shape == (2, 4)
    # the cell's sea really travels towards ψ − β
    assert np.all(o.results[(0, 1)].params["direction_deg"] == 270.0)


def test_operability_fraction_table_plot_and_errors(tmp_path):
    crit = {"rms_roll_deg": 0.3, "max_heading_error_deg": 5.0}
    o = fshv.operability(
        RISE, [1.5], [45.0, 90.0], crit, n_runs=6, duration=5.0, n_components=20, seed=2
    )
    r = o.results[(0, 1)]
    meets = (r.metrics["rms_roll_deg"] <= 0.3) & (r.metrics["max_heading_error_deg"] <= 5.0)
    assert o.fraction[0, 1] == np.mean(meets)
    assert np.all(o.fraction <= o.fraction_by_criterion["rms_roll_deg"])
    df = o.table()
    assert list(df.index) == [1.5] and list(df.columns) == [45.0, 90.0]
    assert df.loc[1.5, 90.0] == o.fraction[0, 1]
    fig = o.plot(str(tmp_path / "op.png"))
    assert fig.axes[0].name == "polar" and (tmp_path / "op.png").stat().st_size > 5000
    paper = fshv.Simulator(gains=fshv.Gains.paper())
    assert fshv.operability(paper, [1.0], [90.0], crit, n_runs=2, duration=3.0).fraction[0, 0] == 0
    with pytest.raises(ValueError, match="unknown criterion metric"):
        fshv.operability(RISE, [1.0], [0.0], {"rms_warp": 1.0})
    with pytest.raises(ValueError, match="hs must not be empty"):
        fshv.operability(RISE, [], [0.0], crit)
    with pytest.raises(ValueError, match="invalid hs entry -1"):
        fshv.operability(RISE, [-1.0], [0.0], crit)
    with pytest.raises(ValueError, match="criteria"):
        fshv.operability(RISE, [1.0], [0.0], {})
    # the map draws rings and sectors between neighbours: in order, each once, < 360°
    for hs, heads, what in (
        ([2.0, 0.5], [0.0], "hs"),
        ([1.0], [180.0, 0.0, 90.0], "wave_heading_deg"),
        ([1.0], [0.0, 0.0], "wave_heading_deg"),
    ):
        with pytest.raises(ValueError, match=f"invalid {what} = .*strictly increasing"):
            fshv.operability(RISE, hs, heads, crit)
    with pytest.raises(ValueError, match="less than 360"):
        fshv.operability(RISE, [1.0], [0.0, 360.0], crit)
    with pytest.raises(ValueError, match="criterion rms_roll_deg = nan"):
        fshv.operability(RISE, [1.0], [0.0], {"rms_roll_deg": math.nan})


def test_operability_takes_the_cells_sea_and_servo_disturbance():
    """A sea template (a scenario's: spreading, swell) gives every cell its sea but Hs and
    direction; each cell is the batch of that sea."""
    from fshv.stats.operability import wave_direction_deg

    crit = {"rms_roll_deg": 1.0}
    template = fshv.SeaDistribution(
        n_components=20, spreading="cos2", swell=fshv.SwellDistribution(hs=0.5, tp=11.0)
    )
    kw = dict(duration=3.0, seed=4, servo_disturbance=(10.0, -5.0))
    o = fshv.operability(RISE, [1.0], [90.0], crit, n_runs=3, sea=template, **kw)
    sea = template.replace(hs=1.0, direction_deg=wave_direction_deg(0.0, 90.0))
    r = fshv.monte_carlo(3, 0.0, simulator=RISE, sea=sea, progress=False, **kw)
    got = o.results[(0, 0)].metrics["rms_roll_deg"]
    np.testing.assert_array_equal(got, r.metrics["rms_roll_deg"])
    assert o.results[(0, 0)].spec["servo_disturbance"] == (10.0, -5.0)
    with pytest.raises(ValueError, match="takes n_components from sea"):
        fshv.operability(RISE, [1.0], [0.0], crit, sea=template, n_components=20)


def test_operability_sectors_cover_the_circle_once():
    from fshv.stats.operability import _edges

    for heads in ([0.0, 350.0], [0.0, 90.0, 180.0, 270.0], [0.0, 30.0, 60.0], [45.0]):
        e = _edges(np.array(heads), wrap=True)
        assert np.all(np.diff(e) > 0) and e[-1] - e[0] <= 360.0, (heads, e)
        assert all(lo < h < hi for lo, h, hi in zip(e[:-1], heads, e[1:])), (heads, e)
    np.testing.assert_array_equal(_edges(np.array([0.0, 350.0]), True), [-5.0, 175.0, 355.0])


def test_gains_save_and_load(tmp_path):
    g = fshv.Gains(alpha1=2.5, c1=(3.0, 4.0), l=(900.0, 700.0), kd_sf=0.1 + 0.2)
    p = tmp_path / "g.json"
    g.save(str(p))
    assert fshv.Gains.load(str(p)) == g  # exact: JSON keeps every float's digits
    assert json.loads(p.read_text())["gains"]["c1"] == [3.0, 4.0]
    p.write_text(json.dumps({"alpha1": 3.0}))  # a plain object: the rest default
    assert fshv.Gains.load(str(p)) == fshv.Gains(alpha1=3.0)
    p.write_text(json.dumps({"alpha1": -1.0}))
    with pytest.raises(ValueError, match="alpha1 = -1"):
        fshv.Gains.load(str(p))
    p.write_text(json.dumps({"warp": 1.0}))
    with pytest.raises(TypeError, match="warp"):
        fshv.Gains.load(str(p))
    p.write_text("[1, 2")
    with pytest.raises(ValueError, match="not JSON"):
        fshv.Gains.load(str(p))


def test_cli_compare_and_operability(capsys, tmp_path):
    from fshv.cli import main

    g = tmp_path / "sf.json"
    fshv.Gains(kp_sf=4.0).save(str(g))
    args = ["compare", "--a", "rise_dob", "--b", f"state_feedback:{g}", "--runs", "6"]
    args += ["--duration", "3", "--n-components", "10", "--n-boot", "200", "--no-progress"]
    assert main(args + ["--metrics", "rms_roll_deg,rms_u_c_r"]) == 0
    out = capsys.readouterr().out
    assert "6 common draws" in out and "rms_roll_deg" in out and "rms_u_c_r" in out
    png = tmp_path / "op.png"
    args = ["operability", "--hs", "1,2", "--headings", "0,90", "--runs", "2", "--duration", "3"]
    args += ["--n-components", "10", "--criterion", "rms_roll_deg=0.5", "--plot", str(png)]
    assert main(args + ["--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "rms_roll_deg <= 0.5" in out and "wave_heading_deg" in out and png.exists()
    assert main(["compare", "--runs", "2", "--duration", "1", "--metrics", "warp"]) == 2
    assert "unknown metric" in capsys.readouterr().err
    assert main(["compare", "--a", "pid"]) == 2  # a parse error: main returns, no SystemExit
    assert "unknown controller 'pid'" in capsys.readouterr().err


DOC = pathlib.Path(__file__).resolve().parent.parent / "docs" / "comparison.md"
DOC_BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


@pytest.mark.parametrize("i", range(len(DOC_BLOCKS)))
def test_comparison_doc_examples_run(i, tmp_path, monkeypatch):
    if "fshv.tune(" in DOC_BLOCKS[i]:
        pytest.importorskip("optuna")
    monkeypatch.chdir(tmp_path)
    exec(compile(DOC_BLOCKS[i], f"docs/comparison.md block {i}", "exec"), {"__name__": "doc"})


def test_the_function_and_its_module_have_different_names():
    """``fshv.compare`` is the function; its module is ``fshv.stats.comparison`` (no
    shadowing: ``fshv.stats.verdict`` is reachable as the docs name it)."""
    import inspect

    import fshv.stats.comparison

    assert inspect.isfunction(fshv.compare) and inspect.ismodule(fshv.stats.comparison)
    assert fshv.compare is fshv.stats.compare is fshv.stats.comparison.compare
    assert fshv.Comparison is fshv.stats.comparison.Comparison
    assert fshv.stats.verdict is verdict


def test_the_diverged_metric_is_compared_on_every_pair():
    a = fshv.monte_carlo(6, 60.0, 3.0, sea=SEA, simulator=RISE, seed=2, progress=False)
    b = fshv.monte_carlo(6, 60.0, 3.0, sea=SEA, simulator=SF, seed=2, progress=False)
    a.metrics["diverged"] = np.array([1, 1, 0, 0, 0, 0], dtype=a.metrics["diverged"].dtype)
    c = compare_results(a, b, ["diverged", "rms_roll_deg"], n_boot=200)
    p = c.paired["diverged"]
    assert p.n == 6 and p.n_excluded == 0 and p.mean_diff == pytest.approx(2 / 6)
    assert p == c.divergence
    assert c.paired["rms_roll_deg"].n_excluded == 2  # the other metrics leave them out


def test_a_run_that_never_settled_counts_as_settling_at_its_end():
    # b never settles in 6 of 16 draws: leaving those pairs out would hide its worst draws
    a = fshv.monte_carlo(16, 60.0, 3.0, sea=SEA, simulator=RISE, seed=4, progress=False)
    b = fshv.monte_carlo(16, 60.0, 3.0, sea=SEA, simulator=SF, seed=4, progress=False)
    ta = np.linspace(10.0, 11.5, 16)
    a.metrics["settling_time_s"] = ta
    b.metrics["settling_time_s"] = np.where(np.arange(16) < 6, np.nan, ta + 0.5)
    a.metrics["duration_s"] = b.metrics["duration_s"] = np.full(16, 60.0)
    a.metrics["diverged"] = b.metrics["diverged"] = np.zeros(16, a.metrics["diverged"].dtype)
    p = compare_results(a, b, ["settling_time_s"], n_boot=500).paired["settling_time_s"]
    assert p.n == 16 and p.n_excluded == 0
    d = np.where(np.arange(16) < 6, ta - 60.0, -0.5)
    assert p.mean_diff == pytest.approx(d.mean()) and p.verdict() == HOLDS
    # both unsettled: a tie at the run's end
    a.metrics["settling_time_s"] = np.where(np.arange(16) < 6, np.nan, ta)
    p = compare_results(a, b, ["settling_time_s"], n_boot=500).paired["settling_time_s"]
    assert p.n == 16 and p.frac_tied == pytest.approx(6 / 16)
