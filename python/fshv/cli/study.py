"""``fshv study fair``: the fair verdict on Pareto fronts over a manoeuvre suite
(:func:`fshv.studies.fair_pareto`), written as fair.json, report.md and a figure; and
``fshv study koyama``: the one-cost verdict of release 0.2 (:func:`fshv.studies.fair_study`),
one manoeuvre and Koyama's cost, as a short markdown result."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from typing import Any, Dict, List, Optional

from ..scenario import Scenario
from ..simulator import METRIC_NAMES
from ..studies.fronts import BUDGETS
from . import _common as common
from . import _scenario as scenarios

#: The tuning objective when ``koyama_cost`` is not a metric yet: p95 rms heading error,
#: with :data:`FALLBACK_CONSTRAINTS` (heading error alone rewards flap-slamming gains).
FALLBACK_OBJECTIVE = "p95:rms_heading_error_deg"
FALLBACK_CONSTRAINTS: Dict[str, float] = {"p95:max_delta_r_deg": 25.0}
#: Rows of the result's verdict table, when compared.
KEY_METRICS = (
    "koyama_cost",
    "rms_heading_error_deg",
    "max_heading_error_deg",
    "steady_rms_heading_error_deg",
    "settling_time_s",
    "rms_roll_deg",
    "max_roll_deg",
    "max_delta_r_deg",
    "max_delta_a_deg",
    "rms_u_c_r",
    "rms_u_c_a",
    "max_u_c_r",
    "max_u_c_a",
    "rms_u_c_fast_r",
    "rms_u_c_fast_a",
)


def default_objective() -> Any:
    """``(objective, constraints)`` of the study: :func:`fshv.tune`'s default
    (``p95:koyama_cost``) when that metric exists, else :data:`FALLBACK_OBJECTIVE` with
    :data:`FALLBACK_CONSTRAINTS`.

    Returns
    -------
    tuple
        The objective (None: tune's default) and the constraints dict.
    """
    if "koyama_cost" in METRIC_NAMES:
        return None, dict(FALLBACK_CONSTRAINTS)
    return FALLBACK_OBJECTIVE, dict(FALLBACK_CONSTRAINTS)


def add_parser(sub: Any) -> None:
    """Adds ``study`` (with its one study, ``fair``) to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    s = sub.add_parser(
        "study",
        help="documented studies: 'fair' (Pareto fronts, both controllers tuned alike), "
        "'koyama' (one cost, one manoeuvre)",
        description="documented studies: 'fair' (Pareto fronts over a manoeuvre suite, both "
        "controllers tuned alike), 'koyama' (Koyama's cost on one turn)",
    )
    ss = s.add_subparsers(dest="study", required=True)
    p = common.add_command(
        ss,
        "fair",
        "tune both controllers by NSGA-II on heading, roll and flap activity over the "
        "manoeuvre suite, with the same budget and draws, then compare their Pareto fronts "
        "on fresh draws (needs fshv[tune])",
    )
    full, quick = BUDGETS["default"], BUDGETS["quick"]
    p.add_argument(
        "--budget",
        choices=tuple(BUDGETS),
        default="default",
        help=f"default: {full.population} x {full.generations} trials of {full.draws} draws per "
        f"controller, {full.fresh} fresh draws; quick ({quick.population} x {quick.generations}, "
        f"{quick.draws} draws, {quick.fresh} fresh): a check that it runs (under 2 min)",
    )
    common.add_seed(p, 0, of="tuning")
    common.add_workers(p)
    common.add_out(p, "fair", "the directory of fair.json, report.md and fronts.png")
    common.add_no_progress(p)
    scenarios.add_scenario(p)
    f = common.add_command(
        ss,
        "koyama",
        "tune both controllers with the same budget, objective (Koyama's cost) and draws, "
        "then compare the tuned pair on fresh draws (needs fshv[tune])",
    )
    common.add_trials(f, per="controller")
    common.add_runs(f, 64, per="trial")
    common.add_duration(f)
    common.add_course(f)
    f.add_argument(
        "--compare-runs",
        type=int,
        default=200,
        metavar="N",
        help="fresh draws of the comparison",
    )
    common.add_seed(f, 0, of="tuning")
    f.add_argument(
        "--even-search",
        action="store_true",
        help="rise_dob also searches the fast gains the baseline searches (c1, c2, eps)",
    )
    common.add_workers(f)
    common.add_out(f, "fair.md", "the markdown result")
    common.add_no_progress(f)
    scenarios.add_scenario(f)


def fair_markdown(
    fs: Any,
    a: argparse.Namespace,
    objective: Any,
    constraints: Dict[str, float],
    scenario: Optional[Scenario] = None,
):
    """The study's markdown result.

    Parameters
    ----------
    fs : FairStudy
        What :func:`fshv.studies.fair_study` returned.
    a : argparse.Namespace
        The options (quoted as the command that reproduces it).
    objective, constraints
        As passed to the tunings.
    scenario : Scenario, optional
        The ``--scenario`` the study ran in (its summary is quoted).

    Returns
    -------
    str
        The markdown.
    """
    from ..studies.paper import fmt

    obj = objective or "p95:koyama_cost"
    cons = ", ".join(f"{k} ≤ {v:g}" for k, v in constraints.items()) or "none"
    name = getattr(a, "scenario", None) if scenario is not None else None
    cmd = (
        f"fshv study koyama --trials {a.trials} --runs {a.runs} --duration {a.duration:g} "
        f"--course {a.course:g} --compare-runs {a.compare_runs} --seed {a.seed} "
        + ("--even-search " if a.even_search else "")
        + (f"--scenario {shlex.quote(name)} " if name else "")
        + f"--out {shlex.quote(a.out)}"
    )
    drawn = (
        "Hs 0.5–2.5 m ITTC from every direction, default plant uncertainty"
        if not name
        else f"the scenario `{name}` (below)"
    )
    total = sum(fs.timings.values())
    c = fs.comparison
    L: List[str] = ["# Fair verdict: both controllers tuned alike", ""]
    L.append(
        f"Each controller tuned by `fshv.tune` (CMA-ES, {a.trials} trials × {a.runs} runs of "
        f"{a.duration:g} s, {a.course:g}° turn, {drawn}, the same draws for both: "
        f"seed {a.seed}); objective `{obj}`, "
        f"constraints {cons}, a diverged run makes a trial infeasible; gains searched: "
        + "; ".join(f"{k} {', '.join(r.params or {})}" for k, r in fs.tuned.items())
        + ". The tuned pair is then "
        f"compared on {len(c.a)} fresh draws (seed {a.seed + 1}); differences are "
        "tuned rise_dob − tuned state_feedback, bootstrap 95 % CI, lower is better."
    )
    L.append("")
    L.append(
        f"Command: `{cmd}`. Run time: {total:.0f} s ("
        + ", ".join(f"{k} {v:.0f} s" for k, v in fs.timings.items())
        + ")."
    )
    L.append("")
    if scenario is not None and name:
        L += ["```", scenario.summary(), "```", ""]
    L.append(
        "| metric | tuned rise_dob | tuned state_feedback | mean diff | 95 % CI | n | verdict |"
    )
    L.append("|---|---|---|---|---|---|---|")
    for m in [m for m in KEY_METRICS if m in c.paired]:
        p = c.paired[m]
        L.append(
            f"| `{m}` | {fmt(p.mean_a)} | {fmt(p.mean_b)} | {fmt(p.mean_diff)} | "
            f"[{fmt(p.ci_low)}, {fmt(p.ci_high)}] | {p.n} | {c.verdict(m)} |"
        )
    L.append("")
    L.append(
        f"Diverged on the fresh draws: rise_dob {c.a.n_diverged}, state_feedback {c.b.n_diverged}."
    )
    L.append("")
    for ctl, r in fs.tuned.items():
        L.append(f"## {ctl} tuned ({fs.timings.get(ctl, float('nan')):.0f} s)")
        L.append("")
        L.append("```")
        L.append(r.summary())
        L.append("```")
        L.append("")
    L.append("## Every compared metric")
    L.append("")
    L.append("```")
    L.append(c.table())
    L.append("```")
    L.append("")
    return "\n".join(L)


def run(a: argparse.Namespace) -> Optional[int]:
    """Runs ``fshv study …``; None if ``a.cmd`` is not ``study``.

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options.

    Returns
    -------
    int or None
        The exit code, 0.

    Raises
    ------
    ValueError
        Invalid options (:func:`fshv.cli.main` prints it, returns 2). No feasible gains
        is a failed goal, as for ``fshv tune``: a message and exit code 1.
    """
    if a.cmd != "study":
        return None
    if a.study == "fair":
        return _fair(a)
    from ..studies.fair import EVEN_GAINS, NoFeasibleGains, default_draws, fair_study

    objective, constraints = default_objective()
    sc = scenarios.effective(a, Scenario(**default_draws()), ())
    t0 = time.perf_counter()
    try:
        fs = fair_study(
            a.runs,
            a.trials,
            a.course,
            a.duration,
            objective=objective,
            constraints=constraints,
            gains=EVEN_GAINS if a.even_search else None,
            compare_runs=a.compare_runs,
            seed=a.seed,
            workers=a.workers,
            progress=not a.no_progress,
            simulator=sc.simulator(),
            **sc.draws(),
        )
    except NoFeasibleGains as e:
        print(f"fshv study koyama: {e}", file=sys.stderr)
        return 1
    text = fair_markdown(fs, a, objective, constraints, sc)
    with open(a.out, "w", encoding="utf-8") as fh:
        fh.write(text)
    print(f"fshv study koyama: {time.perf_counter() - t0:.1f} s")
    print(fs.comparison.table())
    print(f"result: {a.out}")
    return 0


def _fair(a: argparse.Namespace) -> int:
    """``fshv study fair``: the Pareto study in the scenario (default: the fair study's
    draws on the ideal plant), written to ``--out``."""
    from ..studies.fair import NoFeasibleGains, default_draws
    from ..studies.fair_pareto import fair_pareto

    sc = scenarios.effective(a, Scenario(**default_draws()), ())
    name = getattr(a, "scenario", None)
    cmd = (
        f"fshv study fair --budget {a.budget} --seed {a.seed} "
        + (f"--scenario {shlex.quote(name)} " if name else "")
        + f"--out {shlex.quote(a.out)}"
    )
    try:
        study = fair_pareto(
            sc.simulator(),
            budget=a.budget,
            seed=a.seed,
            workers=a.workers,
            progress=not a.no_progress,
            setup=f"scenario {name}" if name else "the fair study's draws on the ideal plant",
            **sc.draws(),
        )
    except NoFeasibleGains as e:
        print(f"fshv study fair: {e}", file=sys.stderr)
        return 1
    paths = study.save(a.out, cmd)
    print(f"fshv study fair: {study.elapsed_s:.1f} s")
    print(study.verdict)
    print("result: " + ", ".join(paths.values()))
    return 0
