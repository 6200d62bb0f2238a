"""fshv.monte_carlo: determinism (threads, chunks, prefixes, executors, a real Dask
cluster), replay, draw ranges, nominal controllers, divergence, the result's API, CLI."""

import io
import pickle
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import fshv
from fshv.batch import montecarlo

SEA = fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0), n_components=20)
UNC = fshv.Uncertainty(vessel=0.2, servo=0.1, servo_disturbance=(2.0, 1.0))


def batch(n=12, duration=4.0, **kw):
    kw.setdefault("sea", SEA)
    kw.setdefault("uncertainty", UNC)
    kw.setdefault("progress", False)
    kw.setdefault("seed", 11)
    return fshv.monte_carlo(n, 60.0, duration, **kw)


def same(a, b, n=None):
    """Bitwise equality of every metric and parameter (NaN included), first n runs."""
    sl = slice(None) if n is None else slice(0, n)
    assert set(a.metrics) == set(b.metrics) and set(a.params) == set(b.params)
    for k in a.metrics:
        assert a.metrics[k][sl].tobytes() == b.metrics[k][sl].tobytes(), k
    for k in a.params:
        assert a.params[k][sl].tobytes() == b.params[k][sl].tobytes(), k
    assert a.diverged_at[sl].tobytes() == b.diverged_at[sl].tobytes()


@pytest.fixture(scope="module")
def reference():
    return batch(workers=1, chunk_size=12)


def test_bitwise_identical_across_workers_chunks_and_prefixes(reference):
    for workers, chunk in [(2, 5), (3, 1), (2, None), (1, 7)]:
        same(reference, batch(workers=workers, chunk_size=chunk))
    same(reference, batch(5, workers=2), n=5)
    assert len(batch(0)) == 0
    # another seed draws other runs
    other = batch(seed=12)
    assert not np.array_equal(other.params["hs"], reference.params["hs"])


def test_bitwise_identical_through_an_executor(reference):
    with ThreadPoolExecutor(3) as ex:
        same(reference, batch(executor=ex, chunk_size=4))
    # what executors receive pickles and runs anywhere
    spec = reference.spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    part = montecarlo.run_chunk(pickle.loads(pickle.dumps(spec)), 3, 6)
    assert (
        part["metrics"]["rms_roll_deg"].tobytes()
        == reference.metrics["rms_roll_deg"][3:6].tobytes()
    )


def test_bitwise_identical_on_a_dask_cluster_of_processes(reference, dask_client):
    ex = dask_client.get_executor()
    r = batch(executor=ex, chunk_size=3)
    pids = set(dask_client.run(lambda: __import__("os").getpid()).values())
    assert len(pids) == 2 and __import__("os").getpid() not in pids, (
        "the chunks ran in worker processes"
    )
    same(reference, r)


def test_replay_equals_the_batch_row(reference):
    for i in (0, 7, 11):
        tr = reference.replay(i)
        assert isinstance(tr, fshv.Trajectory) and len(tr) == 401
        row = reference.row(i)
        m = tr.metrics()
        assert set(m) == set(row)
        for k in m:
            assert np.float64(m[k]).tobytes() == np.float64(row[k]).tobytes(), (i, k, m[k], row[k])
    d = reference.draw(7)
    assert (
        d["hs"] == reference.params["hs"][7]
        and d["phase_seed"] == reference.params["phase_seed"][7]
    )
    with pytest.raises(IndexError):
        reference.replay(12)


def test_trajectories_are_kept_decimated_and_equal_the_replay():
    r = batch(4, keep="trajectories", decimate=5)
    assert len(r.trajectories) == 4 and all(len(t) == 81 for t in r.trajectories)
    full = r.replay(2)
    np.testing.assert_array_equal(r.trajectories[2].yaw, full.yaw[::5])
    np.testing.assert_array_equal(r.trajectories[2].delta, full.delta[::5])
    assert batch(4).trajectories is None
    with pytest.raises(ValueError, match="decimate"):
        batch(2, decimate=3)


def test_draws_stay_inside_their_ranges():
    sea = fshv.SeaDistribution(hs=(1.0, 2.0), direction_deg=(10.0, 80.0), n_components=10)
    unc = fshv.Uncertainty(
        vessel=0.1,
        servo=0.05,
        servo_disturbance=3.0,
        fields={"n_delta_r": 0.3, "u0": 0.0, "b2": 0.2},
    )
    r = fshv.monte_carlo(300, 10.0, 0.05, sea=sea, uncertainty=unc, progress=False)
    p = r.params
    assert np.all((p["hs"] >= 1.0) & (p["hs"] <= 2.0)) and np.ptp(p["hs"]) > 0.9
    assert np.all((p["direction_deg"] >= 10.0) & (p["direction_deg"] <= 80.0))
    v = fshv.Vessel()
    for name, rel in [("k_p", 0.1), ("iz", 0.1), ("n_delta_r", 0.3)]:
        f = p[name] / getattr(v, name)
        assert (
            np.all((f >= 1 - rel) & (f <= 1 + rel))
            and f.min() < 1 - 0.9 * rel
            and f.max() > 1 + 0.9 * rel
        ), name
    assert "u0" not in p and "x_g" not in p, "unperturbed fields are not reported"
    s = fshv.Servo()
    assert np.all(np.abs(p["b2_r"] / s.b2[0] - 1) <= 0.2) and np.all(
        np.abs(p["a2_a"] / s.a2[1] - 1) <= 0.05
    )
    assert np.all(np.abs(p["d2_bias_r"]) <= 3.0) and np.all(np.abs(p["d2_bias_a"]) <= 3.0)
    assert p["phase_seed"].dtype == np.uint64 and len(set(p["phase_seed"].tolist())) == 300
    fixed = fshv.monte_carlo(
        5, 10.0, 0.05, sea=fshv.SeaDistribution(hs=1.2, direction_deg=30.0), progress=False
    )
    assert np.all(fixed.params["hs"] == 1.2) and np.all(fixed.params["direction_deg"] == 30.0)


def test_the_uncertainty_leaves_the_controllers_nominal(reference):
    # the plant moves, the controllers' model does not
    for i in (0, 5):
        d = reference.draw(i)
        sim = reference.simulator.replace(
            plant_vessel=fshv.Vessel(**d["plant_vessel"]),
            plant_servo=fshv.Servo(**d["plant_servo"]),
        )
        assert sim.vessel == fshv.Vessel() and sim.servo == fshv.Servo()
        assert sim.plant_vessel != fshv.Vessel() and sim.plant_servo != fshv.Servo()
    assert reference.spec["config"]["vessel"] == fshv.Vessel().to_dict()
    assert reference.spec["config"]["plant_vessel"] is None
    # without uncertainty, every run is the plain simulator in its drawn sea
    r = batch(3, uncertainty=None)
    assert set(r.params) == {"hs", "direction_deg", "phase_seed"}
    d = r.draw(1)
    assert d["plant_vessel"] == fshv.Vessel().to_dict()
    sea = fshv.Sea(d["hs"], d["direction_deg"], 20, d["phase_seed"])
    tr = fshv.Simulator().run(60.0, 4.0, sea=sea)
    assert tr.metrics()["rms_roll_deg"] == r.metrics["rms_roll_deg"][1]


def test_a_diverged_run_is_counted_and_never_stops_the_batch():
    r = batch(6, duration=20.0, simulator=fshv.Simulator(gains=fshv.Gains.paper()))
    assert r.n_diverged == 6 and np.all(r.metrics["diverged"] == 1.0)
    assert np.all(np.isfinite(r.diverged_at)) and np.all(r.diverged_at < 20.0)
    assert all(isinstance(x, str) for x in r.diverged_reason)
    assert "diverged: 6 of 6 runs" in r.summary_table()
    ok = batch(3)
    assert (
        ok.n_diverged == 0 and np.all(np.isnan(ok.diverged_at)) and ok.diverged_reason == [None] * 3
    )


def test_summary_pandas_and_plot(reference, tmp_path):
    s = reference.summary()
    x = reference.metrics["rms_roll_deg"]
    assert s["rms_roll_deg"]["mean"] == pytest.approx(np.mean(x))
    assert s["rms_roll_deg"]["p95"] == pytest.approx(np.percentile(x, 95))
    assert s["rms_roll_deg"]["std"] == pytest.approx(np.std(x)) and s["rms_roll_deg"]["n"] == 12
    assert set(s) == set(fshv.METRIC_NAMES) | {"diverged"}
    pd = pytest.importorskip("pandas")
    df = reference.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 12
    assert {"hs", "k_p", "rms_roll_deg", "diverged"} <= set(df.columns)
    other = batch(simulator=fshv.Simulator(controller="state_feedback"))
    fig = reference.plot(str(tmp_path / "mc.png"), others=[other])
    assert (tmp_path / "mc.png").stat().st_size > 10_000 and len(fig.axes) == 2 * len(
        montecarlo.MAIN_METRICS
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(sea=None, uncertainty=None, n=-1), "n_runs = -1"),
        (dict(keep="all"), "keep"),
        (dict(workers=0), "workers = 0"),
        (dict(chunk_size=0), "chunk_size = 0"),
        (dict(duration=-1.0), "duration = -1"),
        (dict(seed=-3), "seed = -3"),
    ],
)
def test_bad_arguments_raise_value_errors_naming_them(kwargs, match):
    n = kwargs.pop("n", 2)
    duration = kwargs.pop("duration", 1.0)
    with pytest.raises(ValueError, match=match):
        batch(n, duration=duration, **kwargs)


def test_a_surface_own_uncertainty_wins_over_both_surfaces_in_any_order():
    for fields in ({"a2_r": 0.5, "a2": 0.1}, {"a2": 0.1, "a2_r": 0.5}):
        servo = fshv.Uncertainty(fields=fields).to_dict()["servo"]
        assert (servo["a2_r"], servo["a2_a"]) == (0.5, 0.1), fields


def test_bad_distributions_raise_value_errors_naming_the_field():
    with pytest.raises(ValueError, match=r"sea.hs \(high\) = 1"):
        fshv.SeaDistribution(hs=(2.0, 1.0))
    with pytest.raises(ValueError, match="sea.n_components"):
        fshv.SeaDistribution(n_components=0)
    with pytest.raises(ValueError, match="spectrum"):
        fshv.SeaDistribution(spectrum="bretschneider")
    with pytest.raises(ValueError, match=r"uncertainty.n_r = 1.5"):
        fshv.Uncertainty(fields={"n_r": 1.5})
    with pytest.raises(ValueError, match=r"uncertainty.u0 = 0.5"):
        fshv.Uncertainty(vessel=0.5, distribution="normal")
    with pytest.raises(ValueError, match="unknown uncertainty field"):
        fshv.Uncertainty(fields={"warp": 0.1})
    with pytest.raises(ValueError, match="distribution"):
        fshv.Uncertainty(distribution="cauchy")
    with pytest.raises(TypeError):
        fshv.SeaDistribution(hs="big")


def test_normal_uncertainty_and_jonswap_seas_replay_exactly():
    sea = fshv.SeaDistribution(hs=(1.0, 3.0), spectrum="jonswap", n_components=15)
    unc = fshv.Uncertainty(0.1, 0.05, distribution="normal")
    r = fshv.monte_carlo(
        3,
        -30.0,
        3.0,
        sea=sea,
        uncertainty=unc,
        seed=5,
        progress=False,
        servo_disturbance={"bias": (1.0, 0.5), "amplitude": 2.0, "frequency": 3.0},
    )
    for i in range(3):
        m = r.replay(i).metrics()
        assert all(np.float64(m[k]).tobytes() == np.float64(r.metrics[k][i]).tobytes() for k in m)


class Terminal(io.StringIO):
    """Captured output that says it is a terminal, so tqdm draws its bar."""

    def isatty(self):
        return True


def test_progress_bar_on_a_terminal(monkeypatch):
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    batch(6, progress=True, chunk_size=2, workers=1)
    out = term.getvalue()
    assert "monte_carlo rise_dob:" in out and "0/6" in out and "6/6" in out and "100%" in out
    assert "done in" not in out  # the bar, not the summary


def test_progress_off_a_terminal_is_one_summary_line(capsys):
    batch(6, progress=True, chunk_size=2, workers=1)
    err = capsys.readouterr().err
    assert re.fullmatch(r"monte_carlo rise_dob: 6 of 6 runs done in \d+\.\d\d s\n", err), err
    batch(6, progress=False, chunk_size=2, workers=1)
    assert capsys.readouterr().err == ""


def test_cli_in_a_pipe_prints_one_progress_line_not_fifty():
    """``fshv montecarlo --runs 1000`` in a CI log: stderr is a pipe, so no bar (the old
    one printed a line per chunk, 50 of them) but a single summary line."""
    cmd = [sys.executable, "-m", "fshv.cli", "montecarlo", "--runs", "1000"]
    cmd += ["--duration", "0.5", "--n-components", "5", "--workers", "2"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("monte_carlo rise_dob: 1000 of 1000 runs"), lines
    assert "diverged: " in p.stdout and "1000 runs in" in p.stdout


def test_cli_montecarlo_compare(capsys, tmp_path):
    from fshv.cli import main

    png = tmp_path / "mc.png"
    code = main(
        [
            "montecarlo",
            "--runs",
            "8",
            "--duration",
            "3",
            "--hs",
            "0.5:2.5",
            "--uncertainty",
            "0.2",
            "--compare",
            "--n-components",
            "10",
            "--plot",
            str(png),
        ]
    )
    out = capsys.readouterr()
    assert code == 0 and png.exists()
    assert (
        "rise_dob: 8 runs" in out.out
        and "state_feedback: 8 runs" in out.out
        and "same draws" in out.out
    )
    assert out.out.count("diverged: 0 of 8 runs") == 2
    assert out.err.count("8 of 8 runs done") == 2  # one summary per controller, no bar
    assert main(["montecarlo", "--runs", "2", "--hs", "3:1", "--no-progress"]) == 2
    assert "sea.hs (high)" in capsys.readouterr().err


def test_arguments_after_the_duration_are_keyword_only():
    with pytest.raises(TypeError, match="positional"):
        fshv.monte_carlo(2, 60.0, 1.0, SEA)
    assert len(fshv.monte_carlo(2, 60.0, 1.0, sea=SEA, progress=False)) == 2


# --- short-crested and combined seas (MODEL.md §14) ---------------------------------

SHORT = fshv.SeaDistribution(
    hs=(0.5, 2.5),
    direction_deg=(0.0, 360.0),
    n_components=20,
    spreading=("cos2s", (2.0, 15.0)),
    swell=fshv.SwellDistribution(
        hs=(0.2, 1.0), tp=(9.0, 14.0), direction_deg=(30.0, 90.0), n_components=8
    ),
)


@pytest.fixture(scope="module")
def short_reference():
    return batch(8, duration=3.0, sea=SHORT, workers=1, chunk_size=8)


def test_a_short_crested_combined_batch_is_deterministic_and_replays(short_reference):
    r = short_reference
    for workers, chunk in [(2, 3), (3, 1)]:
        same(r, batch(8, duration=3.0, sea=SHORT, workers=workers, chunk_size=chunk))
    for i in (0, 5):
        m = r.replay(i).metrics()
        assert all(np.float64(m[k]).tobytes() == np.float64(r.metrics[k][i]).tobytes() for k in m)
    # the replayed sea is the wind sea spread by the drawn s plus the drawn swell
    d = r.draw(5)
    assert d["spreading"] == ("cos2s", r.params["spreading_s"][5])
    assert d["swell"]["phase_seed"] == r.params["swell_phase_seed"][5]
    # the spread sea is not the long-crested one of the same draws
    long = batch(8, duration=3.0, sea=SEA, workers=1)
    assert not np.array_equal(long.metrics["rms_roll_deg"], r.metrics["rms_roll_deg"])


def test_short_crested_draws_stay_in_their_ranges_and_come_after_the_others(reference):
    r = batch(200, duration=0.05, sea=SHORT)
    p = r.params
    assert np.all((p["spreading_s"] >= 2.0) & (p["spreading_s"] <= 15.0))
    assert np.ptp(p["spreading_s"]) > 12.0
    assert np.all((p["swell_hs"] >= 0.2) & (p["swell_hs"] <= 1.0))
    assert np.all((p["swell_tp"] >= 9.0) & (p["swell_tp"] <= 14.0))
    off = p["swell_direction_deg"] - p["direction_deg"]
    assert np.all((off >= 30.0) & (off <= 90.0)), "relative to each run's wind sea"
    assert p["swell_phase_seed"].dtype == np.uint64
    # every earlier draw is the one the batch without spreading and swell makes
    plain = batch(200, duration=0.05, sea=SEA)
    for k in plain.params:
        assert plain.params[k].tobytes() == p[k].tobytes(), k
    # without the features no new columns; a fixed spreading draws and records nothing
    assert set(reference.params) == set(plain.params)
    fixed = fshv.SeaDistribution(hs=1.0, spreading="cos2", n_components=10)
    assert set(batch(2, duration=0.05, sea=fixed).params) == set(
        batch(2, duration=0.05, sea=fshv.SeaDistribution(hs=1.0, n_components=10)).params
    )
    absolute = fshv.SeaDistribution(
        hs=1.0, swell={"hs": 0.5, "tp": 11.0, "direction_deg": (200.0, 210.0), "relative": False}
    )
    a = batch(50, duration=0.05, sea=absolute).params["swell_direction_deg"]
    assert np.all((a >= 200.0) & (a <= 210.0))


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(spreading=("cos2s", (0.0, 3.0))), ValueError, r"sea\.spreading\.s \(low\) = 0"),
        (dict(spreading=("cos2s", (5.0, 3.0))), ValueError, r"sea\.spreading\.s \(high\) = 3"),
        (dict(spreading=("cos2s", -1.0)), ValueError, r"sea\.spreading\.s = -1"),
        (dict(spreading=("cos2s", float("nan"))), ValueError, r"sea\.spreading\.s = NaN"),
        (dict(spreading=("cos2s", (1.0, 2.0, 3.0))), ValueError, r"sea\.spreading\.s must have 2"),
        (dict(spreading=("cos2s", "wide")), TypeError, r"sea\.spreading\.s must be a real"),
        (dict(spreading="cos4"), ValueError, r"sea\.spreading = \"cos4\" is unknown"),
        (dict(spreading=("cos2s",)), ValueError, r"sea\.spreading must be"),
        (dict(swell={"hs": 1.0}), TypeError, r"tp"),
        (dict(swell={"hs": 1.0, "tp": 0.0}), ValueError, r"sea\.swell\.tp \(low\) = 0"),
        (dict(swell={"hs": (2.0, 1.0), "tp": 9.0}), ValueError, r"sea\.swell\.hs \(high\) = 1"),
        (dict(swell={"hs": 1.0, "tp": 9.0, "gamma": 0.5}), ValueError, r"sea\.swell\.gamma = 0.5"),
        (
            dict(swell={"hs": 1.0, "tp": 9.0, "spreading": ("cos2s", 0.0)}),
            ValueError,
            r"sea\.swell\.spreading\.s = 0",
        ),
        (dict(swell={"hs": 1.0, "tp": 9.0, "warp": 1}), TypeError, r"warp"),
        (dict(swell=3.0), TypeError, r"swell must be a fshv.SwellDistribution"),
    ],
)
def test_bad_spreading_and_swell_name_the_field(kwargs, error, match):
    with pytest.raises(error, match=match):
        fshv.SeaDistribution(hs=1.0, **kwargs)


def test_uncertainty_widths_are_numbers_none_is_refused():
    # 0 is no uncertainty; None is not read as 0
    assert fshv.Uncertainty(vessel=0.0).to_dict()["vessel"]["u0"] == 0.0
    for kwargs in ({"vessel": None}, {"servo": None}, {"fields": {"u0": None}}):
        with pytest.raises(TypeError, match="must be a real number"):
            fshv.Uncertainty(**kwargs)


def test_a_failed_batch_still_closes_its_progress(capsys):
    from concurrent.futures import Future

    class Failing:
        """An executor whose every chunk fails (a lost cluster, say)."""

        def submit(self, fn, *args):
            f = Future()
            f.set_exception(RuntimeError("worker lost"))
            return f

    with pytest.raises(RuntimeError, match="worker lost"):
        fshv.monte_carlo(8, 30.0, 0.1, executor=Failing(), chunk_size=4, progress=True)
    # off a terminal the bar is a summary line, written when it closes
    assert "monte_carlo rise_dob: 0 of 8 runs done in" in capsys.readouterr().err


def test_the_ecdf_levels_off_at_the_fraction_of_runs_that_settled():
    r = fshv.monte_carlo(8, 30.0, 2.0, progress=False)
    r.metrics["settling_time_s"] = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, np.nan, np.nan])
    fig = r.plot(metrics=["settling_time_s"])
    (line,) = fig.axes[1].get_lines()
    assert line.get_ydata()[-1] == pytest.approx(6 / 8)  # 2 of 8 never settled
