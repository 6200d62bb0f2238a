"""Sampling effects in the verdicts (fshv.paper.sampling, `fshv paper --sampling-seeds`):
8 rows (hold × T_s) at T_f = 0.5 ms with the T_s, m and hold they say, verdicts that follow
from their own CI numbers, the same draws as the main section, 0 leaves it out."""

import dataclasses
import itertools
import json
import re

import pytest

import fshv
from fshv.cli import main
from fshv.stats import DOES_NOT_HOLD, HOLDS, UNDECIDED, combine, verdict
from fshv.studies import paper
from fshv.studies.paper.sampling import (
    FAST_DT,
    SLOW_DTS,
    SUBTITLE,
    amplitude_claims,
    fast_substeps,
    sampling_section,
)
from fshv.studies.paper.sampling import HOLDS as COMMAND_HOLDS
from fshv.studies.paper.statistics import TITLE, overall_verdict

N = 2
VERDICTS = {HOLDS, DOES_NOT_HOLD, UNDECIDED}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sampling"))
    return paper.reproduce(out, duration=3.0, figures=False, seeds=N, sampling_seeds=N)


@pytest.fixture(scope="module")
def section(study):
    with open(study.report_path, encoding="utf-8") as fh:
        text = fh.read()
    return text.split(SUBTITLE)[1].split("\n## ")[0]


def test_substeps_at_the_same_t_f_are_even():
    assert [fast_substeps(t) for t in SLOW_DTS] == [20, 10, 4, 2]
    assert fshv.Simulator().fast_dt == FAST_DT
    for bad, why in ((0.0015, "= 3 "), (0.00075, "= 1.5 "), (0.0005, "= 1 ")):
        with pytest.raises(ValueError, match=f"invalid slow_dt = {bad!r} s: T_s / T_f {why}"):
            fast_substeps(bad)


def test_the_amplitude_claims_are_the_u_c_claims_of_the_paper():
    claims = amplitude_claims()
    assert [c.text for c in claims] == ["lower control amplitude", "less control energy (4b)"]
    assert {m for c in claims for m in c.metrics} == {
        "max_u_c_r",
        "max_u_c_a",
        "rms_u_c_fast_r",
        "rms_u_c_fast_a",
    }
    assert all(m in fshv.METRIC_NAMES for c in claims for m in c.metrics)


def test_each_row_ran_the_hold_t_s_and_m_it_names(study):
    st = study.sampling
    rows = st["rows"]
    assert [(r["hold"], r["slow_dt"]) for r in rows] == list(
        itertools.product(COMMAND_HOLDS, SLOW_DTS)
    )
    for r in rows:
        assert set(r["comparisons"]) == {c.key for c in paper.CASES}
        for c in r["comparisons"].values():
            for res, ctl in ((c.a, "rise_dob"), (c.b, "state_feedback")):
                sim = res.simulator
                assert sim.controller == ctl and sim.command_hold == r["hold"]
                assert sim.slow_dt == r["slow_dt"]
                assert sim.fast_substeps == r["fast_substeps"]
                assert sim.fast_dt == pytest.approx(FAST_DT, rel=1e-12)
            assert len(c.a) == N and set(c.paired) == {
                m for cl in amplitude_claims() for m in cl.metrics
            }
        for claim, per_case in r["verdicts"].items():
            assert set(per_case.values()) <= VERDICTS
            assert r["overall"][claim] == overall_verdict(list(per_case.values()))


def test_the_zoh_row_at_10_ms_is_the_main_sections_and_the_ramp_lowers_the_peaks(study):
    rows = {(r["hold"], r["slow_dt"]): r for r in study.sampling["rows"]}
    zoh, ramp = rows[("zoh", 0.01)], rows[("ramp", 0.01)]
    for case in paper.CASES:
        main_c = study.statistics["comparisons"][case.key]
        for m in ("max_u_c_r", "max_u_c_a", "rms_u_c_fast_r"):
            assert zoh["comparisons"][case.key].paired[m] == main_c.paired[m]
        # MODEL.md §15: the ramp removes the hold's spikes, for both controllers
        for side in ("mean_a", "mean_b"):
            z = getattr(zoh["comparisons"][case.key].paired["max_u_c_r"], side)
            assert getattr(ramp["comparisons"][case.key].paired["max_u_c_r"], side) < z


def table_rows(section):
    """{claim text: [(hold, T_s ms, m, [cell per case], overall)]} of the subsection."""
    out, claim = {}, None
    for line in section.splitlines():
        head = re.match(r"^\*\*(.+)\*\* \(", line)
        if head:
            claim = head.group(1)
            out[claim] = []
        cells = [c.strip() for c in line.strip("|").split("|")]
        if claim and len(cells) == 4 + len(paper.CASES) and cells[-1].startswith("**"):
            out[claim].append(
                (cells[0], float(cells[1]), int(cells[2]), cells[3:-1], cells[-1].strip("*"))
            )
    return out


CELL = re.compile(r"(\w+) (\S+) \[(\S+), (\S+)\]")


def test_the_tables_have_8_rows_whose_verdicts_follow_from_their_cis(study, section):
    tables = table_rows(section)
    assert list(tables) == [c.text for c in amplitude_claims()]
    for rows in tables.values():
        assert [(h, ts, m) for h, ts, m, _, _ in rows] == [
            (h, t * 1e3, fast_substeps(t)) for h, t in itertools.product(COMMAND_HOLDS, SLOW_DTS)
        ]
        for (_h, _ts, _m, cells, overall), row in zip(rows, study.sampling["rows"]):
            per_case = []
            for cell, case in zip(cells, paper.CASES):
                v, rest = cell.split(": ", 1)
                assert v in VERDICTS, cell
                surf = CELL.findall(rest)
                assert [s[0] for s in surf] == ["rudder", "aileron"], cell
                for _, mean, lo, hi in surf:
                    assert float(lo) <= float(mean) <= float(hi)
                want = combine([verdict(float(lo), float(hi), "a_lower") for _, _, lo, hi in surf])
                if row["comparisons"][case.key].divergence.verdict("a_lower") == DOES_NOT_HOLD:
                    want = DOES_NOT_HOLD  # the proposed controller diverges more often
                assert v == want, cell
                per_case.append(v)
            assert overall == overall_verdict(per_case)
    assert f"over {N} draws of the wave phases" in section
    assert "the hold makes" in section or "at every T_s" in section
    # under the main section's title, not a second one
    with open(study.report_path, encoding="utf-8") as fh:
        report = fh.read()
    assert report.count(TITLE) == 1 and report.index(TITLE) < report.index(SUBTITLE)


def test_results_json_and_the_title_when_the_main_section_is_skipped(study):
    with open(f"{study.out_dir}/results.json", encoding="utf-8") as fh:
        js = json.load(fh)["sampling"]
    assert js["seeds"] == N and len(js["rows"]) == 8
    assert [r["fast_substeps"] for r in js["rows"]] == [20, 10, 4, 2] * 2
    assert js["rows"][0]["overall"] == study.sampling["rows"][0]["overall"]
    alone = sampling_section(dataclasses.replace(study, statistics=None))
    assert alone[0] == TITLE and SUBTITLE in alone


def test_sampling_seeds_zero_leaves_it_out_and_negative_is_refused(tmp_path):
    s = paper.reproduce(str(tmp_path), duration=2.0, figures=False, seeds=0, sampling_seeds=0)
    assert s.sampling is None
    assert SUBTITLE not in (tmp_path / "report.md").read_text(encoding="utf-8")
    assert json.loads((tmp_path / "results.json").read_text())["sampling"] is None
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match=f"invalid sampling_seeds = {bad!r}"):
            paper.reproduce(str(tmp_path), duration=2.0, figures=False, sampling_seeds=bad)


def test_cli_passes_sampling_seeds(monkeypatch, tmp_path):
    import fshv.cli.paper

    seen = {}

    class Stop(Exception):
        pass

    def fake(out, **kw):
        seen.update(kw)
        raise Stop

    monkeypatch.setattr(paper, "reproduce", fake)
    with pytest.raises(Stop):
        main(["paper", "--out", str(tmp_path), "--sampling-seeds", "7"])
    assert seen["sampling_seeds"] == 7
    with pytest.raises(Stop):
        main(["paper", "--out", str(tmp_path)])
    assert seen["sampling_seeds"] == fshv.cli.paper.SAMPLING_SEEDS > 0
