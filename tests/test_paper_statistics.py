"""The paper's claims over many sea seeds (fshv.paper.statistics, `fshv paper --seeds`):
the section is there, its verdicts follow from its own CI numbers, seeds=0 leaves it out,
and `fshv study koyama` tunes both controllers and writes its result."""

import json
import re

import pytest

import fshv
from fshv.cli import main
from fshv.stats import combine, verdict
from fshv.studies import paper
from fshv.studies.paper.statistics import TITLE, claim_verdict, overall_verdict

N = 8


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return paper.reproduce(
        str(tmp_path_factory.mktemp("stats")), duration=30.0, figures=False, seeds=N
    )


@pytest.fixture(scope="module")
def section(study):
    with open(study.report_path, encoding="utf-8") as fh:
        text = fh.read()
    return text.split(TITLE)[1].split("\n## ")[0]


def ci_rows(section):
    """{(case, metric): (n, mean, lo, hi, verdict)} of the section's CI table."""
    out = {}
    pat = r"^\| (\S+) \| `(\w+)` \| (\d+) \| (\S+) \| \[(\S+), (\S+)\] \| ([a-z ]+) \|$"
    for m in re.finditer(pat, section, flags=re.M):
        out[(m.group(1), m.group(2))] = (
            int(m.group(3)),
            *(float(m.group(i)) for i in (4, 5, 6)),
            m.group(7),
        )
    return out


def claim_rows(section):
    """{claim text: ([verdict per case], overall)} of the section's claims table."""
    out = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 2 + len(paper.CASES) and cells[-1].startswith("**"):
            out[cells[0]] = (cells[1:-1], cells[-1].strip("*"))
    return out


def test_section_is_there_with_every_claim_and_case(study, section):
    rows = claim_rows(section)
    assert set(rows) == {c.text for c in paper.CLAIMS}
    assert f"over {N} draws of the wave phases" in section
    ci = ci_rows(section)
    for case in paper.CASES:
        assert (case.key, "diverged") in ci
        for claim in paper.CLAIMS:
            for m in claim.metrics:
                if m in fshv.METRIC_NAMES:
                    n = ci[(case.key, m)][0]
                    assert 0 < n <= N  # NaN (unsettled) pairs are left out


def test_verdicts_follow_from_the_sections_own_ci(section):
    ci = ci_rows(section)
    assert ci
    for (case, metric), (_n, _mean, lo, hi, v) in ci.items():
        assert v == verdict(lo, hi, "a_lower"), (case, metric)
    rows = claim_rows(section)
    for claim in paper.CLAIMS:
        per_case, overall = rows[claim.text]
        missing = [m for m in claim.metrics if m not in fshv.METRIC_NAMES]
        for case, got in zip(paper.CASES, per_case):
            if missing:  # never judged on a stand-in
                assert got == f"not measured (needs metric {', '.join(missing)})"
                continue
            want = combine([ci[(case.key, m)][4] for m in claim.metrics])
            if ci[(case.key, "diverged")][4] == "does not hold":
                want = "does not hold"
            assert got == want, (claim.key, case.key)
        assert overall == overall_verdict(per_case)


def test_section_matches_the_comparisons_and_results_json(study):
    st = study.statistics
    for case in paper.CASES:
        c = st["comparisons"][case.key]
        assert len(c.a) == N
        for claim in paper.CLAIMS:
            assert st["verdicts"][claim.key][case.key] == claim_verdict(c, claim)
    with open(f"{study.out_dir}/results.json", encoding="utf-8") as fh:
        js = json.load(fh)
    assert js["statistics"]["seeds"] == N
    assert js["statistics"]["overall"] == st["overall"]


def test_seeds_zero_leaves_the_section_out(tmp_path):
    s = paper.reproduce(str(tmp_path), duration=2.0, figures=False, seeds=0)
    assert s.statistics is None
    assert TITLE not in (tmp_path / "report.md").read_text(encoding="utf-8")
    assert json.loads((tmp_path / "results.json").read_text())["statistics"] is None
    with pytest.raises(ValueError, match="invalid seeds = -1"):
        paper.reproduce(str(tmp_path), duration=2.0, figures=False, seeds=-1)


def test_overall_verdict_words():
    assert overall_verdict(["does not hold"] * 3) == "does not hold"
    assert overall_verdict(["holds", "does not hold", "undecided", "holds"]) == (
        "holds in 2, does not hold in 1, undecided in 1 of 4 cases"
    )


@pytest.mark.parametrize("even", [False, True])
def test_cli_study_fair_tiny_budget(tmp_path, capsys, even):
    pytest.importorskip("optuna")
    out = tmp_path / "fair.md"
    argv = ["study", "koyama", "--trials", "3", "--runs", "4", "--duration", "5"]
    argv += ["--compare-runs", "6", "--out", str(out), "--no-progress"]
    argv += ["--even-search"] if even else []
    assert main(argv) == 0
    text = out.read_text(encoding="utf-8")
    assert "# Fair verdict" in text and "## rise_dob tuned" in text
    assert "## state_feedback tuned" in text
    assert "fshv study koyama --trials 3 --runs 4 --duration 5" in text
    # each verdict in the table follows from its CI
    rows = re.findall(
        r"^\| `(\w+)` \| .* \| \[(\S+), (\S+)\] \| (\d+) \| ([a-z ]+) \|$", text, re.M
    )
    assert rows
    for _, lo, hi, n, v in rows:
        assert int(n) <= 6
        if v != "does not hold":  # a divergence excess can override
            assert v == verdict(float(lo), float(hi), "a_lower")
    assert "result:" in capsys.readouterr().out
    rise = "alpha1, alpha2, beta, k1_0, alpha3" + (", c1_r, c1_a, c2_r, c2_a, eps" if even else "")
    assert f"gains searched: rise_dob {rise}; state_feedback kp_sf, kd_sf, c1_r" in text
    assert ("--even-search" in text) == even


def test_even_search_gives_rise_dob_the_baselines_fast_gains():
    from fshv.studies.fair import EVEN_GAINS
    from fshv.tuning import DEFAULT_GAINS

    fast = {"c1_r", "c1_a", "c2_r", "c2_a", "eps"}
    assert EVEN_GAINS["state_feedback"] == DEFAULT_GAINS["state_feedback"]
    assert set(EVEN_GAINS["rise_dob"]) == set(DEFAULT_GAINS["rise_dob"]) | fast
    assert set(EVEN_GAINS["rise_dob"]) - set(DEFAULT_GAINS["rise_dob"]) == (
        set(EVEN_GAINS["state_feedback"]) - {"kp_sf", "kd_sf"}
    )
