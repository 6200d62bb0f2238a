"""The paper study (`fshv paper`, fshv.paper.reproduce): its files, and that the report's
numbers are the runs' numbers and its verdicts follow from them."""

import io
import json
import math
import pathlib
import re

import numpy as np
import pytest

import fshv
from fshv.analysis import time_scales
from fshv.cli import main
from fshv.model.presets import SERVO_DISTURBANCE, paper_sea, perturbed_plant
from fshv.studies import paper

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return paper.reproduce(str(tmp_path_factory.mktemp("paper")))


@pytest.fixture(scope="module")
def report(study):
    with open(study.report_path, encoding="utf-8") as fh:
        return fh.read()


def independent_run(course, plant, controller, duration=60.0, seed=1, gains=None):
    """The study's case built from fshv's public pieces, not from fshv.paper."""
    kw = {}
    dist = (0.0, 0.0)
    if plant == "perturbed":
        pv, ps = perturbed_plant()
        kw = dict(plant_vessel=pv, plant_servo=ps)
        dist = SERVO_DISTURBANCE
    sim = fshv.Simulator(controller=controller, gains=gains, **kw)
    return sim.run(course, duration, sea=paper_sea(seed), servo_disturbance=dist, fast_log=True)


def case_tables(text):
    """{case key: {metric: (proposed, standard)}} parsed from report.md."""
    out = {}
    text = text.split("## Metrics per case")[1].split("\n## ")[0]  # not the margins' ###
    for block in re.split(r"^### ", text, flags=re.M)[1:]:
        key = block.split(":", 1)[0]
        rows = {}
        for m in re.finditer(r"^\| .*?`(\w+)` \| (\S+) \| (\S+) \|$", block, flags=re.M):
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
        out[key] = rows
    return out


def verdict_rows(text):
    """{claim text: ([(verdict, [(proposed, standard), ...]) per case], overall)}."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) != 3 + len(paper.CASES) or not cells[-1].startswith("**"):
            continue
        per_case = []
        for c in cells[2:-1]:
            m = re.match(r"(holds|does not hold|undecided)(: a tie)? \((.*)\)$", c)
            pairs = [tuple(float(x) for x in p.split(" vs ")) for p in m.group(3).split("; ")]
            assert bool(m.group(2)) == all(a == b for a, b in pairs), c
            per_case.append((m.group(1), pairs))
        out[cells[0]] = (per_case, cells[-1].strip("*"))
    return out


def close(a, b):
    """Equal to the report's 4 significant digits."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == pytest.approx(b, rel=6e-4, abs=1e-12)


def test_writes_every_figure_as_a_non_empty_image(study):
    import matplotlib.image as mpimg

    expected = {"track.png", "waves.png", "paper_gains.png", "time_scales.png"}
    for case in paper.CASES:
        a = -30 if case.course_deg < 0 else 60
        n = {(-30, "roll"): 3, (-30, "yaw"): 4, (60, "roll"): 5, (60, "yaw"): 6}
        for what in ("roll", "yaw"):
            expected.add(f"fig{n[(a, what)]:02d}_{what}_{case.key}.png")
            expected.add(f"fig{n[(a, what)] + 4:02d}_timescales_{what}_{case.key}.png")
        expected.add(f"fig{11 if a < 0 else 12}_control_{case.key}.png")
    assert set(study.figures) == expected
    for name in study.figures:
        path = f"{study.out_dir}/{name}"
        with open(path, "rb") as fh:
            assert fh.read(8) == PNG, name
        img = mpimg.imread(path)
        assert img.shape[0] > 300 and img.shape[1] > 500, name
        assert float(np.std(img[..., :3])) > 0.01, name  # not a blank canvas
        assert f"({name})" in pathlib.Path(study.report_path).read_text(encoding="utf-8")


def test_report_numbers_are_the_runs_numbers(study, report):
    tables = case_tables(report)
    assert set(tables) == {c.key for c in paper.CASES}
    for case in paper.CASES:
        rows = tables[case.key]
        assert set(rows) == {k for k, _ in paper.TABLE_ROWS}
        for i, ctl in enumerate(paper.CONTROLLERS):
            tr = independent_run(case.course_deg, case.plant, ctl)
            m = tr.metrics()
            m["max_u_c_r"], m["max_u_c_a"] = np.max(np.abs(tr.fast.u_c), axis=0)
            m["k1_final"] = tr.k1[-1]
            turn_end = tr.t[np.argmax(np.abs(np.degrees(tr.yaw_ref) - case.course_deg) <= 1.0)]
            m["max_roll_turn_deg"] = np.max(np.abs(np.degrees(tr.roll[tr.t <= turn_end])))
            for key, _ in paper.TABLE_ROWS:
                assert close(rows[key][i], float(m[key])), (
                    case.key,
                    ctl,
                    key,
                    rows[key][i],
                    m[key],
                )


def test_results_json_matches_the_report(study, report):
    with open(f"{study.out_dir}/results.json", encoding="utf-8") as fh:
        res = json.load(fh)
    tables = case_tables(report)
    for case in paper.CASES:
        for i, ctl in enumerate(paper.CONTROLLERS):
            for key, _ in paper.TABLE_ROWS:
                v = res["metrics"][case.key][ctl][key]
                assert close(tables[case.key][key][i], float(v))
    assert res["overall"] == study.overall


def test_verdicts_follow_from_the_numbers(study, report):
    rows = verdict_rows(report)
    assert set(rows) == {c.text for c in paper.CLAIMS}
    for claim in paper.CLAIMS:
        per_case, overall = rows[claim.text]
        assert len(per_case) == len(paper.CASES)
        k = 0
        for (verdict, pairs), case in zip(per_case, paper.CASES):
            assert len(pairs) == len(claim.metrics)
            m = study.metrics[case.key]
            for (a, b), key in zip(pairs, claim.metrics):
                assert close(a, m["rise_dob"][key]) and close(b, m["state_feedback"][key])
            nan_inf = lambda x: math.inf if math.isnan(x) else x  # noqa: E731
            better = all(nan_inf(a) < nan_inf(b) for a, b in pairs)
            assert verdict == ("holds" if better else "does not hold"), (claim.key, case.key, pairs)
            k += better
        expect = (
            "holds"
            if k == len(paper.CASES)
            else "does not hold"
            if k == 0
            else f"holds in {k} of {len(paper.CASES)} cases"
        )
        assert overall == expect
        if overall != "holds":
            assert f"**{claim.text}: {overall}.**" in report  # said plainly


def test_verdict_rules():
    c = paper.CLAIMS[0]
    assert paper.judge(c, {"settling_time_s": 10.0}, {"settling_time_s": math.nan}) is True
    assert paper.judge(c, {"settling_time_s": math.nan}, {"settling_time_s": 10.0}) is False
    assert paper.judge(c, {"settling_time_s": math.nan}, {"settling_time_s": math.nan}) is None
    assert paper.judge(c, {"settling_time_s": 10.0}, {"settling_time_s": 10.0}) is False
    amp = next(x for x in paper.CLAIMS if x.key == "amplitude")
    assert (
        paper.judge(amp, {"max_u_c_r": 1, "max_u_c_a": 3}, {"max_u_c_r": 2, "max_u_c_a": 2})
        is False
    )
    assert paper.overall([True, True]) == "holds"
    assert paper.overall([False, None]) == "does not hold"
    assert paper.overall([True, False, None, True]) == "holds in 2 of 4 cases"
    assert paper.overall([None, None]) == "undecided"  # no case decided either way


def test_paper_gains_diverge_and_the_report_says_when(study, report):
    for key, course, sea in (
        ("course-30_sea", -30, True),
        ("course+60_sea", 60, True),
        ("course+60_calm", 60, False),
    ):
        tr = fshv.Simulator(gains=fshv.Gains.paper()).run(
            course, 60.0, sea=paper_sea(1) if sea else None
        )
        assert tr.diverged and tr.diverged_at < 60
        m = re.search(rf"^\| {re.escape(key)} \| True \| (\S+) \| (.+) \|$", report, flags=re.M)
        assert m, key
        assert float(m.group(1)) == pytest.approx(tr.diverged_at, abs=1e-9)
        assert m.group(2) == tr.diverged_reason
    assert "paper_gains.png" in study.figures


def test_time_scales_in_the_report(study, report):
    for name, gains in (("default", fshv.Gains()), ("paper", fshv.Gains.paper())):
        ts = time_scales(gains)
        assert study.time_scales[name]["separation"] == ts["separation"]
        assert ts["separation"] < 10
        assert f"> **Warning ({name} gains):** time scales poorly separated" in report
    line = next(x for x in report.splitlines() if x.startswith("| separation min"))
    d, p = (time_scales(g)["separation"] for g in (fshv.Gains(), fshv.Gains.paper()))
    assert line.endswith(f"| {paper.fmt(d)} | {paper.fmt(p)} |")
    eps_line = next(x for x in report.splitlines() if x.startswith("| ε* of Theorem 5"))
    assert (
        paper.fmt(time_scales(fshv.Gains())["eps_star"]) in eps_line and "not Hurwitz" in eps_line
    )


def test_servo_lag_is_the_fast_loop_delay(study):
    g = fshv.Gains()
    for case in paper.CASES:
        for i, s in enumerate(paper.SURFACES):
            assert study.servo_lag_s[case.key][s] == pytest.approx(
                g.c2[i] * g.eps / g.c1[i], abs=2e-3
            )


def test_sea_components_carry_the_spectrum(study):
    sc = paper.sea_check(study.sea)
    assert sc["hs_components"] == pytest.approx(1.5, rel=1e-12)
    assert sc["hs_spectrum"] == pytest.approx(1.5, rel=1e-3)
    peak = slice(10, 40)  # away from the open-ended first and last bands
    np.testing.assert_allclose(sc["density"][peak], sc["s_at_omega"][peak], rtol=0.05)


def test_runs_in_well_under_a_minute(study):
    assert study.timings["total_s"] < 60
    assert not any(tr.diverged for tr in study.runs.values())


def test_nothing_is_hard_coded(tmp_path, study):
    other = paper.reproduce(str(tmp_path), duration=40.0, seed=2, figures=False)
    assert other.figures == []
    with open(other.report_path, encoding="utf-8") as fh:
        tables = case_tables(fh.read())
    case = paper.CASES[-1]
    tr = independent_run(case.course_deg, case.plant, "rise_dob", duration=40.0, seed=2)
    assert close(tables[case.key]["rms_roll_deg"][0], tr.metrics()["rms_roll_deg"])
    assert (
        tables[case.key]["rms_roll_deg"][0]
        != case_tables(pathlib.Path(study.report_path).read_text(encoding="utf-8"))[case.key][
            "rms_roll_deg"
        ][0]
    )


def test_cli_paper_with_progress(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--duration", "30", "--seeds", "8"]) == 0
    cap = capsys.readouterr()  # stderr is not a terminal: no bar, one summary line
    assert re.fullmatch(r"fshv paper: (\d+) of \1 steps done in \d+\.\d\d s\n", cap.err), cap.err
    assert "report:" in cap.out and "lower control amplitude" in cap.out
    assert "over 8 sea seeds per case" in cap.out
    assert (tmp_path / "report.md").stat().st_size > 1000
    assert main(["paper", "--out", str(tmp_path / "x"), "--duration", "-1"]) == 2
    assert "invalid duration = -1.0" in capsys.readouterr().err
    y = ["paper", "--out", str(tmp_path / "y"), "--duration", "2", "--no-progress", "--seeds", "0"]
    assert main(y) == 0
    assert capsys.readouterr().err == ""


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("progress", [True, None])
def test_progress_bar_on_a_terminal(tmp_path, progress):
    term = Terminal()
    paper.reproduce(str(tmp_path), duration=2.0, figures=False, progress=progress, stream=term)
    out = term.getvalue()
    assert "fshv paper:" in out and "100%" in out and "done in" not in out


def test_no_progress_off_a_terminal_by_default(tmp_path):
    log = io.StringIO()
    paper.reproduce(str(tmp_path), duration=2.0, figures=False, stream=log)
    assert log.getvalue() == ""


def test_readme_quotes_this_study(study):
    """The README's summary of the study is this run's: verdicts, divergence time and
    time-scale separations (so the typed-in tables cannot drift from the code)."""
    import pathlib

    readme = (pathlib.Path(__file__).resolve().parent.parent / "README.md").read_text(
        encoding="utf-8"
    )
    phrase = {"holds": "holds in all 4 cases", "does not hold": "does not hold in any case"}
    for key in ("convergence", "transient_roll", "precision", "amplitude"):
        verdict = study.overall[key]
        assert phrase.get(verdict, verdict) in readme, (key, verdict)
    for traj in study.paper_gains.values():
        assert f"after {traj.diverged_at:.2f} s" in readme
    for name in ("default", "paper"):
        assert f"{study.time_scales[name]['separation']:.2f}" in readme


def rewritten_report(study, tmp_path):
    """The report of ``study`` written again (into ``tmp_path``) from today's objects."""
    import dataclasses

    path = paper.write_report(dataclasses.replace(study, out_dir=str(tmp_path)))
    return pathlib.Path(path).read_text(encoding="utf-8")


def test_report_quotes_the_paper_gains_from_gains_paper(study, report, tmp_path, monkeypatch):
    m = re.search(r"α1 = (\S+), α2 = (\S+), β = (\S+), k1\(0\) = ([^)\s]+)\)", report)
    g = fshv.Gains.paper()
    assert m and [float(x) for x in m.groups()] == [g.alpha1, g.alpha2, g.beta, g.k1_0]
    other = g.replace(alpha1=41.5, beta=13.0)
    monkeypatch.setattr(fshv.Gains, "paper", classmethod(lambda cls: other))
    assert "α1 = 41.5, α2 = 28, β = 13, k1(0) = 0" in rewritten_report(study, tmp_path)


def test_report_describes_the_perturbed_plant_from_scenarios(study, report, tmp_path, monkeypatch):
    from fshv.model import presets as scenarios

    assert f"({scenarios.describe_perturbation()})" in report
    assert "roll damping +20 %" in report and "servo a2 +10 % (rudder) / −10 % (aileron)" in report
    monkeypatch.setitem(scenarios.VESSEL_PERTURBATION, "k_p", 0.3)
    monkeypatch.setattr(scenarios, "SERVO_A2_PERTURBATION", (0.05, -0.25))
    pv, ps = perturbed_plant()
    assert pv.k_p == fshv.Vessel().k_p * 1.3 and ps.a2[1] == fshv.Servo().a2[1] * 0.75
    text = rewritten_report(study, tmp_path)
    assert "roll damping +30 %" in text and "servo a2 +5 % (rudder) / −25 % (aileron)" in text


def test_report_quotes_the_study_configuration(study, report):
    sim = study.nominal_simulator
    assert sim.fast_substeps == fshv.Simulator().fast_substeps
    assert f"T_s = {sim.slow_dt:g} s, T_f = {sim.fast_dt * 1e3:g} ms (m = {sim.fast_substeps})" in (
        report
    )
    assert f"Hs = {study.sea.hs:g} m ITTC, {len(study.sea)} components" in report


@pytest.mark.parametrize("m", [10, 40])
def test_servo_lag_reads_the_substeps_of_the_configuration(m):
    sim = fshv.Simulator(fast_substeps=m)
    tr = sim.run(60.0, 5.0, fast_log=True)
    g = sim.gains
    for i in range(2):
        lag = paper.servo_lag(tr, i, fast_substeps=sim.fast_substeps)
        assert lag == pytest.approx(g.c2[i] * g.eps / g.c1[i], abs=2e-3)
    assert math.isnan(paper.servo_lag(sim.run(60.0, 5.0), 0, fast_substeps=m))  # no fast log


def test_report_has_the_margins_section(study, report):
    section = report.split("## Stability margins (`fshv.analysis.margins`)")[1].split("\n## ")[0]
    assert study.margins[0] == "## Stability margins (`fshv.analysis.margins`)"
    assert "### Default gains" in section and "### Paper gains (eq. 79)" in section
    assert "| rise_dob |" in section and "| state_feedback |" in section


def test_report_notes_missing_python_control_in_one_line(study, tmp_path, monkeypatch):
    import dataclasses
    import sys

    from fshv.studies.paper.study import _margins_section

    monkeypatch.setitem(sys.modules, "control", None)  # import control raises ImportError
    lines = _margins_section()
    text = rewritten_report(dataclasses.replace(study, margins=lines), tmp_path)
    section = text.split("## Stability margins (`fshv.analysis.margins`)")[1].split("\n## ")[0]
    notes = [line for line in section.splitlines() if line.strip()]
    assert notes == [
        "Not computed: fshv.analysis.linearize and margins need python-control: "
        "pip install fshv[analysis]."
    ]


def test_a_tie_is_said_and_a_turn_that_does_not_end_is_not_timed():
    from fshv.studies.paper._format import verdict_cell as _verdict_cell
    from fshv.studies.paper.cases import CLAIMS
    from fshv.studies.paper.report import _turn_end

    amp = next(c for c in CLAIMS if "max_u_c_r" in c.metrics)
    tie = {"rise_dob": {"max_u_c_r": 1.0, "max_u_c_a": 1.0}}
    tie["state_feedback"] = dict(tie["rise_dob"])
    assert _verdict_cell(False, tie, amp) == "does not hold: a tie (1 vs 1; 1 vs 1)"
    tie["rise_dob"]["max_u_c_a"] = 2.0
    assert _verdict_cell(False, tie, amp) == "does not hold (1 vs 1; 2 vs 1)"
    # a 5 s run of a 60° course change: the reference is nowhere near the command yet
    tr = fshv.Simulator().run(60.0, 5.0)
    assert math.isnan(paper.turn_end_time(tr)) and _turn_end(math.nan) == "not within the run"
    m = paper.case_metrics(tr)
    assert m["max_roll_turn_deg"] == pytest.approx(np.max(np.abs(np.degrees(tr.roll))))


def test_servo_lag_refuses_another_m_than_the_runs():
    tr = fshv.Simulator(fast_substeps=10).run(60.0, 1.0, fast_log=True)
    assert paper.servo_lag(tr, 0, fast_substeps=10) > 0
    with pytest.raises(ValueError, match="fast_substeps = 20: the run has 10 fast samples"):
        paper.servo_lag(tr, 0, fast_substeps=20)
