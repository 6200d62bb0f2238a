"""`fshv demo --realistic` and the report's "beyond the paper" section: the numbers they
show are those of runs made here directly with the realistic settings written out (not
through the module's own helpers), the section's verdicts follow from its numbers, and
what they say the estimator changed (flap rates, heading, roll) is what the runs without
and with it give."""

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
#: The flap rates' safe lower bounds for (rms without the estimator) / (rms with it) on the
#: realistic plant, rudder and aileron, both controllers. Measured over the demo's turn
#: (20 and 60 s, sea seeds 1-8) and the report's cases: rudder 2.0-2.3x for rise_dob,
#: 3.1-4.0x for state_feedback; aileron 2.6-3.1x and 4.4-5.5x (the issue's >= 3x is for
#: the sensors alone: the realistic plant's rate limit and u_max = 1 already cap the
#: unfiltered chatter of rise_dob, docs/realistic.md).
MIN_FACTOR = {"rms_delta_rate_r_deg_s": 1.8, "rms_delta_rate_a_deg_s": 2.2}
FLAP_RATES = tuple(MIN_FACTOR)


def realistic_simulator(ctl, estimator=True):
    """The perturbed plant with the realistic settings, as docs/realistic.md gives them
    (``estimator=False``: the same without the estimator)."""
    pv, ps = perturbed_plant()
    lim = fshv.FlapLimits.typical()
    return fshv.Simulator(
        controller=ctl,
        plant_vessel=pv,
        plant_servo=ps,
        plant_limits=lim,
        sensors=fshv.Sensors.typical(),
        estimator=fshv.Estimator.typical() if estimator else None,
        delta_max=lim.delta_max,
        u_max=1.0,
        **TYPICAL_TURN_LIMITS,
    )


def test_the_settings_are_the_ones_written_out():
    """realistic_settings() is what realistic_simulator() spells out, with the estimator;
    estimator=False is the same without it."""
    pv, ps = perturbed_plant()
    for est in (True, False):
        built = fshv.Simulator(
            controller="rise_dob",
            plant_vessel=pv,
            plant_servo=ps,
            **realistic.realistic_settings(estimator=est),
        )
        assert built == realistic_simulator("rise_dob", est)
        assert built.config() == realistic_simulator("rise_dob", est).config()
    assert realistic.realistic_settings()["estimator"] == fshv.Estimator.typical()
    assert realistic.realistic_settings(estimator=False)["estimator"] is None


def direct_runs():
    """The demo's six runs, settings spelled out as docs/realistic.md gives them."""
    pv, ps = perturbed_plant()
    ideal_sea = fshv.Sea(HS, direction_deg=30.0, n_components=50, seed=SEED)
    real_sea = fshv.Sea(HS, direction_deg=30.0, n_components=50, seed=SEED, spreading="cos2")
    out = {}
    for ctl in ("rise_dob", "state_feedback"):
        base = fshv.Simulator(controller=ctl, plant_vessel=pv, plant_servo=ps)
        out[("ideal", ctl)] = base.run(
            COURSE, DURATION, sea=ideal_sea, servo_disturbance=SERVO_DISTURBANCE
        )
        for plant, est in (("realistic", True), (realistic.NO_ESTIMATOR, False)):
            out[(plant, ctl)] = realistic_simulator(ctl, est).run(
                COURSE, DURATION, sea=real_sea, servo_disturbance=SERVO_DISTURBANCE, seed=SEED
            )
    return out


@pytest.fixture(scope="module")
def direct():
    return {k: dict(tr.metrics(), diverged=float(tr.diverged)) for k, tr in direct_runs().items()}


def parse_table(text, first="rise_dob/ideal"):
    """{(controller, plant): {metric: value}} from the printed table whose header holds
    ``first`` (its rows: up to the blank line)."""
    lines = text.splitlines()
    head = next(i for i, ln in enumerate(lines) if first in ln.split())
    cols = [tuple(c.split("/")) for c in lines[head].split()]
    out = {c: {} for c in cols}
    for ln in lines[head + 1 :]:
        if not ln.strip():
            break
        name, *vals = ln.split()
        assert len(vals) == len(cols), ln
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
    assert set(FLAP_RATES) <= set(realistic.DEMO_METRICS)  # the flap-rate rows
    for (ctl, plant), row in table.items():
        assert list(row) == list(realistic.DEMO_METRICS)
        for k, v in row.items():
            assert close(v, direct[(plant, ctl)][k]), (plant, ctl, k, v)
    assert "what changes against the ideal plant" in text
    # the second table: the realistic plant without and with the estimator
    est = parse_table(text, f"rise_dob/{realistic.NO_ESTIMATOR}")
    assert set(est) == {
        (c, p) for c in paper.CONTROLLERS for p in (realistic.NO_ESTIMATOR, "realistic")
    }
    for (ctl, plant), row in est.items():
        assert list(row) == list(realistic.ESTIMATOR_METRICS)
        assert set(FLAP_RATES) <= set(row)
        for k, v in row.items():
            assert close(v, direct[(plant, ctl)][k]), (plant, ctl, k, v)
    said = text.split("what the estimator changes:", 1)[1]
    for ctl in paper.CONTROLLERS:
        line = next(ln for ln in said.splitlines() if ln.strip().startswith(f"{ctl}:"))
        a, b = direct[(realistic.NO_ESTIMATOR, ctl)], direct[("realistic", ctl)]
        for k, flap in zip(FLAP_RATES, ("rudder", "aileron")):
            m = re.search(flap + r" ([\d.]+) -> ([\d.]+) deg/s \(([\d.]+)x lower\)", line)
            assert m, line
            assert float(m.group(1)) == pytest.approx(a[k], rel=5e-3)
            assert float(m.group(2)) == pytest.approx(b[k], rel=5e-3)
            assert float(m.group(3)) == pytest.approx(a[k] / b[k], rel=5e-2)
    assert png.stat().st_size > 10_000


def test_comparison_returns_the_direct_runs_metrics(direct):
    got = realistic.realistic_comparison(COURSE, DURATION, HS, SEED)
    assert set(got) == {"ideal", "realistic", realistic.NO_ESTIMATOR}
    for plant in got:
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


def test_the_estimator_lowers_the_flap_rates(direct):
    """On the demo's realistic plant both controllers' rms flap rates fall with the
    estimator, by at least MIN_FACTOR."""
    for ctl in paper.CONTROLLERS:
        a, b = direct[(realistic.NO_ESTIMATOR, ctl)], direct[("realistic", ctl)]
        for k, bound in MIN_FACTOR.items():
            factor = a[k] / b[k]
            print(f"demo, {ctl}, {k}: {a[k]:.4g} -> {b[k]:.4g} deg/s, {factor:.2f}x lower")
            assert factor >= bound, (ctl, k, factor)
        assert b["held_ticks_slow"] == 0.0 and not b["diverged"]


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
    assert "Estimator.typical()" in section and "What the estimator changed" in section


def cells_of(line):
    return [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]


def section_table(text, header_start):
    """[(header cells), [row cells, ...]] of the section's table whose header starts
    with ``header_start``."""
    lines = text.splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.startswith(header_start))
    rows = []
    for ln in lines[i + 2 :]:
        if not ln.startswith("|"):
            break
        rows.append(cells_of(ln))
    return cells_of(lines[i]), rows


def test_section_flap_rate_columns_are_the_runs(study, section):
    head, rows = section_table(section, "| case | controller | stop r")
    assert head[-2:] == ["rms δ̇_r (°/s)", "rms δ̇_a (°/s)"]
    assert len(rows) == len(paper.CASES) * len(paper.CONTROLLERS)
    for case, ctl, *vals in rows:
        m = study.realistic["metrics"][case][ctl]
        for v, k in zip(vals[-2:], FLAP_RATES):
            assert close(float(v), m[k]), (case, ctl, k)


def estimator_table(section):
    """{(case, controller): {metric: (without, with)}} from "What the estimator changed"."""
    head, rows = section_table(section, "| case | controller | rms δ̇_r")
    keys = [k for k, _ in realistic.ESTIMATOR_COLUMNS]
    assert head[2 : 2 + len(keys)] == [t for _, t in realistic.ESTIMATOR_COLUMNS]
    out = {}
    for case, ctl, *vals in rows:
        out[(case, ctl)] = {k: tuple(float(x) for x in v.split(" → ")) for k, v in zip(keys, vals)}
        out[(case, ctl)]["rejected"] = float(vals[len(keys)])
    return out


def test_section_says_what_the_estimator_changed_from_the_runs(study, section):
    """The table's without → with numbers are the study's runs without and with the
    estimator; the rms flap rates fall by at least MIN_FACTOR in every case; the sentences'
    factors and changes are the table's."""
    table = estimator_table(section)
    raw = study.realistic[realistic.NO_ESTIMATOR]
    assert set(table) == {(c.key, ctl) for c in paper.CASES for ctl in paper.CONTROLLERS}
    for (case, ctl), row in table.items():
        a, b = raw["metrics"][case][ctl], study.realistic["metrics"][case][ctl]
        for k, _ in realistic.ESTIMATOR_COLUMNS:
            assert close(row[k][0], a[k]) and close(row[k][1], b[k]), (case, ctl, k)
        assert row["rejected"] == sum(b[k] for k in realistic.REJECTED)
        assert row["rejected"] <= 4 * 30  # the gate's false alarms stay rare (issue 21)
        for k, bound in MIN_FACTOR.items():
            factor = a[k] / b[k]
            print(f"report, {case}, {ctl}, {k}: {a[k]:.4g} -> {b[k]:.4g} deg/s, {factor:.2f}x")
            assert factor >= bound, (case, ctl, k, factor)
    for ctl in paper.CONTROLLERS:
        line = next(ln for ln in section.splitlines() if ln.startswith(f"- {ctl}: the estimator"))
        got = re.findall(r"([\d.]+)(?:–([\d.]+))?×", line)
        assert len(got) == 2, line
        for (lo, hi), k in zip(got, FLAP_RATES):
            f = [table[(c.key, ctl)][k][0] / table[(c.key, ctl)][k][1] for c in paper.CASES]
            assert float(lo) == pytest.approx(min(f), rel=0.05, abs=0.06)
            assert float(hi or lo) == pytest.approx(max(f), rel=0.05, abs=0.06)
        pct = re.findall(r"by ([−+]\d+) %(?: to ([−+]\d+) %)?", line)
        assert len(pct) == 2, line
        for (lo, hi), k in zip(pct, ("rms_heading_error_deg", "rms_roll_deg")):
            c = [
                100 * (table[(x.key, ctl)][k][1] / table[(x.key, ctl)][k][0] - 1)
                for x in paper.CASES
            ]
            num = lambda s: float(s.replace("−", "-"))  # noqa: E731
            assert num(lo) == pytest.approx(min(c), abs=1.0)
            assert num(hi or lo) == pytest.approx(max(c), abs=1.0)


def test_section_names_the_verdicts_the_estimator_changed(study, section):
    raw = study.realistic[realistic.NO_ESTIMATOR]
    part = section.split("What the estimator changed", 1)[1]
    changed = [
        c for c in paper.CLAIMS if raw["overall"][c.key] != study.realistic["overall"][c.key]
    ]
    for claim in paper.CLAIMS:
        said = f"- {claim.text}: {raw['overall'][claim.key]} without the estimator"
        assert (said in part) == (claim in changed), claim.key
    assert ("changes no claim's overall verdict" in part) == (not changed)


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
    cos2-spread, fast log for max u_c; with the estimator and without it."""
    sea = fshv.Sea(1.5, direction_deg=30.0, n_components=50, seed=study.seed, spreading="cos2")
    for ctl in paper.CONTROLLERS:
        for est in (True, False):
            tr = realistic_simulator(ctl, est).run(
                -30.0,
                20.0,
                sea=sea,
                servo_disturbance=SERVO_DISTURBANCE,
                fast_log=True,
                seed=study.seed,
            )
            rz = study.realistic if est else study.realistic[realistic.NO_ESTIMATOR]
            got = rz["metrics"]["course-30_perturbed"][ctl]
            assert same(got, dict(paper.case_metrics(tr), diverged=float(tr.diverged)))


def test_ideal_section_is_untouched_by_the_realistic_runs(study):
    """The paper's own runs keep the ideal setting: no saturation anywhere."""
    for case in paper.CASES:
        for ctl in paper.CONTROLLERS:
            m = study.metrics[case.key][ctl]
            assert m["stop_fraction_r"] == m["rate_limit_fraction_a"] == 0.0
