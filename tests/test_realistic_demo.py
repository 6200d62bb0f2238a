"""`fshv demo --realistic` and the report's "beyond the paper" section: the numbers they
show are those of runs made here directly with the realistic settings written out (not
through the module's own helpers), and the section's verdicts follow from its numbers."""

import math
import pathlib
import re

import pytest

import fshv
from fshv import cli
from fshv.model.presets import SERVO_DISTURBANCE, TYPICAL_TURN_LIMITS, perturbed_plant
from fshv.studies import paper
from fshv.studies.paper import realistic

COURSE, DURATION, HS, SEED = 60.0, 20.0, 1.5, 3


def realistic_simulator(ctl):
    """The perturbed plant with the realistic settings, as docs/realistic.md gives them."""
    pv, ps = perturbed_plant()
    lim = fshv.FlapLimits.typical()
    return fshv.Simulator(
        controller=ctl,
        plant_vessel=pv,
        plant_servo=ps,
        plant_limits=lim,
        sensors=fshv.Sensors.typical(),
        delta_max=lim.delta_max,
        u_max=1.0,
        **TYPICAL_TURN_LIMITS,
    )


def direct_runs():
    """The demo's four runs, settings spelled out as docs/realistic.md gives them."""
    pv, ps = perturbed_plant()
    ideal_sea = fshv.Sea(HS, direction_deg=30.0, n_components=50, seed=SEED)
    real_sea = fshv.Sea(HS, direction_deg=30.0, n_components=50, seed=SEED, spreading="cos2")
    out = {}
    for ctl in ("rise_dob", "state_feedback"):
        base = fshv.Simulator(controller=ctl, plant_vessel=pv, plant_servo=ps)
        out[("ideal", ctl)] = base.run(
            COURSE, DURATION, sea=ideal_sea, servo_disturbance=SERVO_DISTURBANCE
        )
        out[("realistic", ctl)] = realistic_simulator(ctl).run(
            COURSE, DURATION, sea=real_sea, servo_disturbance=SERVO_DISTURBANCE, seed=SEED
        )
    return out


@pytest.fixture(scope="module")
def direct():
    return {k: dict(tr.metrics(), diverged=float(tr.diverged)) for k, tr in direct_runs().items()}


def parse_table(text):
    """{(controller, plant): {metric: value}} from the printed table."""
    lines = text.splitlines()
    head = next(i for i, ln in enumerate(lines) if "rise_dob/ideal" in ln)
    cols = [tuple(c.split("/")) for c in lines[head].split()]
    out = {c: {} for c in cols}
    for ln in lines[head + 1 : head + 1 + len(realistic.DEMO_METRICS)]:
        name, *vals = ln.split()
        for c, v in zip(cols, vals):
            out[c][name] = float(v)
    return out


def same(m1, m2):
    """Metrics dicts equal bit for bit (NaN equal to NaN, e.g. a run that did not settle)."""
    return m1.keys() == m2.keys() and all(
        (math.isnan(a) and math.isnan(b)) if isinstance(a, float) and math.isnan(a) else a == b
        for a, b in ((m1[k], m2[k]) for k in m1)
    )


def close(a, b):
    """Equal to the printed 4 significant digits (NaN equals NaN)."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == pytest.approx(b, rel=6e-4, abs=1e-12)


def test_cli_table_holds_both_plants_numbers(tmp_path, capsys, direct):
    png = tmp_path / "demo.png"
    argv = ["demo", "--realistic", "--duration", str(DURATION), "--seed", str(SEED)]
    assert cli.main(argv + ["--out", str(png)]) == 0
    text = capsys.readouterr().out
    table = parse_table(text)
    assert set(table) == {(c, p) for c in paper.CONTROLLERS for p in ("ideal", "realistic")}
    for (ctl, plant), row in table.items():
        assert list(row) == list(realistic.DEMO_METRICS)
        for k, v in row.items():
            assert close(v, direct[(plant, ctl)][k]), (plant, ctl, k, v)
    assert "what changes against the ideal plant" in text
    assert png.stat().st_size > 10_000


def test_comparison_returns_the_direct_runs_metrics(direct):
    got = realistic.realistic_comparison(COURSE, DURATION, HS, SEED)
    for plant in ("ideal", "realistic"):
        for ctl in paper.CONTROLLERS:
            assert same(got[plant][ctl], direct[(plant, ctl)]), (plant, ctl)


def test_the_ideal_column_is_the_plain_demo(tmp_path, capsys, direct):
    """`fshv demo` without the flag is unchanged and prints the ideal column's numbers."""
    cli.main(
        ["demo", "--duration", str(DURATION), "--seed", str(SEED), "--out", str(tmp_path / "d.png")]
    )
    text = capsys.readouterr().out
    for ctl_i, ctl in enumerate(paper.CONTROLLERS):
        row = next(ln for ln in text.splitlines() if ln.startswith("rms_heading_error_deg"))
        assert close(float(row.split()[1 + ctl_i]), direct[("ideal", ctl)]["rms_heading_error_deg"])


def test_the_realistic_plant_changes_the_run(direct):
    """Sensors and spreading act: the realistic metrics differ from the ideal ones, and the
    saturation fractions are 0 on the ideal plant (it has no limits)."""
    for ctl in paper.CONTROLLERS:
        i, r = direct[("ideal", ctl)], direct[("realistic", ctl)]
        assert i["rms_heading_error_deg"] != r["rms_heading_error_deg"]
        assert i["rms_u_c_r"] != r["rms_u_c_r"]
        for k in realistic.DEMO_METRICS:
            if "fraction" in k:
                assert i[k] == 0.0


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return paper.reproduce(str(tmp_path_factory.mktemp("paper_rz")), duration=20.0, figures=False)


@pytest.fixture(scope="module")
def section(study):
    text = pathlib.Path(study.report_path).read_text(encoding="utf-8")
    assert realistic.SECTION_TITLE in text
    return text.split(realistic.SECTION_TITLE, 1)[1].split("\n## ", 1)[0]


def realistic_rows(text):
    """{claim text: ([(verdict, [(proposed, standard), ...]) per case], overall)}."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) != 4 + len(paper.CASES) or cells[0] != "realistic":
            continue
        per_case = []
        for c in cells[3:-1]:
            m = re.match(r"(holds|does not hold|undecided)(: a tie)? \((.*)\)$", c)
            pairs = [tuple(float(x) for x in p.split(" vs ")) for p in m.group(3).split("; ")]
            # a tie is said exactly when every pair is equal
            assert bool(m.group(2)) == all(a == b for a, b in pairs), c
            per_case.append((m.group(1), pairs))
        out[cells[1]] = (per_case, cells[-1].strip("*"))
    return out


def test_section_is_labelled_beyond_the_paper(section):
    assert "Beyond the paper" in section
    assert "cos2" in section and "FlapLimits.typical()" in section


def test_section_verdicts_follow_from_its_numbers(study, section):
    rows = realistic_rows(section)
    assert set(rows) == {c.text for c in paper.CLAIMS}
    for claim in paper.CLAIMS:
        per_case, overall = rows[claim.text]
        k = 0
        for (verdict, pairs), case in zip(per_case, paper.CASES):
            m = study.realistic["metrics"][case.key]
            for (a, b), key in zip(pairs, claim.metrics):
                assert close(a, m["rise_dob"][key]) and close(b, m["state_feedback"][key])
            worst = lambda x: math.inf if math.isnan(x) else x  # noqa: E731
            better = all(worst(a) < worst(b) for a, b in pairs)
            undecided = all(math.isnan(a) and math.isnan(b) for a, b in pairs)
            expect = "undecided" if undecided else "holds" if better else "does not hold"
            assert verdict == expect, (claim.key, case.key)
            k += better
        n = len(paper.CASES)
        if all(v == "undecided" for v, _ in per_case):
            assert overall == "undecided"
            continue
        assert overall == (
            "holds" if k == n else "does not hold" if k == 0 else f"holds in {k} of {n} cases"
        )


def test_section_numbers_are_direct_realistic_runs(study):
    """One case rebuilt by hand: the study's case plant + the realistic settings, its sea
    cos2-spread, fast log for max u_c."""
    sea = fshv.Sea(1.5, direction_deg=30.0, n_components=50, seed=study.seed, spreading="cos2")
    for ctl in paper.CONTROLLERS:
        tr = realistic_simulator(ctl).run(
            -30.0,
            20.0,
            sea=sea,
            servo_disturbance=SERVO_DISTURBANCE,
            fast_log=True,
            seed=study.seed,
        )
        got = study.realistic["metrics"]["course-30_perturbed"][ctl]
        assert same(got, dict(paper.case_metrics(tr), diverged=float(tr.diverged)))


def test_ideal_section_is_untouched_by_the_realistic_runs(study):
    """The paper's own runs keep the ideal setting: no saturation anywhere."""
    for case in paper.CASES:
        for ctl in paper.CONTROLLERS:
            m = study.metrics[case.key][ctl]
            assert m["stop_fraction_r"] == m["rate_limit_fraction_a"] == 0.0
