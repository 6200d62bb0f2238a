"""The statistical subcommands of ``fshv``: ``tune``, ``compare`` and ``operability``."""

from __future__ import annotations

import argparse
import time
from typing import Any, Dict, Optional, Tuple

from ..scenario import Scenario
from . import _common as common
from . import _scenario as scenarios
from ._common import CONTROLLERS, controller_spec

#: The flags of ``compare`` and ``tune`` that set a part of the scenario (``operability``:
#: not ``--hs``, its grid).
DRAW_FLAGS = ("hs", "direction", "n_components", "spectrum", "uncertainty", "servo_uncertainty")
OPERABILITY_FLAGS = ("n_components", "spectrum", "uncertainty", "servo_uncertainty")

__all__ = ["CONTROLLERS", "controller_spec", "add_parsers", "run"]


def _key_value(text: str) -> Tuple[str, float]:
    key, sep, value = text.rpartition("=")
    try:
        if not sep:
            raise ValueError
        return key, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=NUMBER") from None


def _draw_options(p: argparse.ArgumentParser, runs: int, course: float, per: str) -> None:
    common.add_runs(p, runs, per=per)
    common.add_course(p, course)
    common.add_duration(p)
    common.add_draw_options(p)
    common.add_seed(p, 0)
    common.add_workers(p)
    common.add_plot(p)
    common.add_no_progress(p)
    scenarios.add_scenario(p)


def _sea_options(p: argparse.ArgumentParser) -> None:
    common.add_hs(p, (0.5, 2.5), form="range")
    common.add_direction(p, (0.0, 360.0), form="range")


def add_parsers(sub: Any) -> None:
    """Adds ``tune``, ``compare`` and ``operability`` to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    t = common.add_command(
        sub, "tune", "robust gain tuning over Monte Carlo draws (needs fshv[tune])"
    )
    common.add_controller(t, "rise_dob")
    common.add_trials(t)
    common.add_out(t, "tuned.json", "the best gains (JSON, Gains.load)")
    t.add_argument(
        "--objective",
        action="append",
        default=None,
        metavar="STAT:METRIC",
        help="to minimise (default: p95:koyama_cost); twice or more: a Pareto front",
    )
    t.add_argument(
        "--constraint",
        action="append",
        type=_key_value,
        default=[],
        metavar="STAT:METRIC=MAX",
        help="STAT:METRIC=MAX or separation=MIN (repeatable; default: none)",
    )
    t.add_argument(
        "--gains",
        default=None,
        metavar="NAME,NAME,...",
        help="comma-separated gains to search (default: the controller's, "
        "from fshv.tuning import GAIN_BOUNDS)",
    )
    t.add_argument(
        "--sampler",
        default=None,
        choices=("cmaes", "nsga2", "tpe", "random"),
        help="the optimiser (default: cmaes, nsga2 for two or more objectives)",
    )
    t.add_argument(
        "--state",
        default=None,
        metavar="FILE",
        help="state file: resumed if present, written every trial (default: none)",
    )
    _draw_options(t, runs=64, course=60.0, per="trial")
    _sea_options(t)
    cp = common.add_command(
        sub, "compare", "two controllers on the same draws: paired CIs and verdicts"
    )
    common.add_controller(cp, "rise_dob", flag="--a")
    common.add_controller(cp, "state_feedback", flag="--b")
    cp.add_argument(
        "--metrics",
        default=None,
        metavar="NAME,NAME,...",
        help="comma-separated (default: every directed one)",
    )
    cp.add_argument("--n-boot", type=int, default=9999, metavar="N", help="bootstrap resamples")
    _draw_options(cp, runs=200, course=60.0, per="controller")
    _sea_options(cp)
    o = common.add_command(
        sub, "operability", "fraction of runs meeting criteria per Hs and heading"
    )
    common.add_controller(o, "rise_dob")
    common.add_hs(o, [0.5, 1.0, 1.5, 2.0, 2.5], form="grid")
    o.add_argument(
        "--headings",
        type=common.cli_floats,
        default=[0, 45, 90, 135, 180, 225, 270, 315],
        metavar="DEG,DEG,...",
        help="relative wave headings, deg (0 following, 90 starboard beam, 180 head)",
    )
    o.add_argument(
        "--criterion",
        action="append",
        type=_key_value,
        default=[],
        metavar="METRIC=MAX",
        help="repeatable (default: rms_roll_deg=2)",
    )
    _draw_options(o, runs=16, course=0.0, per="grid cell")


def run(a: argparse.Namespace) -> Optional[int]:
    """Runs a statistical subcommand; None if ``a.cmd`` is not one of them.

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
    ValueError, TypeError
        Invalid options (:func:`fshv.cli.main` prints them and returns 2).
    """
    if a.cmd == "tune":
        return _tune(a)
    if a.cmd == "compare":
        return _compare(a)
    if a.cmd == "operability":
        return _operability(a)
    return None


def _tune(a: argparse.Namespace) -> int:
    from ..tuning.tune import tune

    sc = scenarios.effective(a, Scenario(), DRAW_FLAGS)
    sim = sc.simulator(a.controller.controller, a.controller.gains)
    objective = (
        None if a.objective is None else (a.objective if len(a.objective) > 1 else a.objective[0])
    )
    sampler = a.sampler or ("nsga2" if a.objective and len(a.objective) >= 2 else "cmaes")
    t0 = time.perf_counter()
    r = tune(
        sim,
        a.runs,
        a.course,
        a.duration,
        **sc.draws(),
        objective=objective,
        constraints=dict(a.constraint),
        trials=a.trials,
        sampler=sampler,
        seed=a.seed,
        workers=a.workers,
        gains=None if a.gains is None else [g.strip() for g in a.gains.split(",")],
        resume=a.state,
        progress=not a.no_progress,
    )
    dt = time.perf_counter() - t0
    print(
        f"fshv tune {sim.controller}: {len(r.history)} trials x {a.runs} runs of "
        f"{a.duration:g} s ({sampler}, seed {a.seed}) in {dt:.1f} s"
    )
    print(r.summary())
    if r.gains is None:
        return 1
    r.gains.save(a.out)
    print(f"gains written to {a.out}")
    if a.plot:
        r.plot(a.plot)
        print(f"plot written to {a.plot}")
    return 0


def _compare(a: argparse.Namespace) -> int:
    from ..stats.comparison import compare

    metrics = None if a.metrics is None else [m.strip() for m in a.metrics.split(",")]
    sc = scenarios.effective(a, Scenario(), DRAW_FLAGS)
    t0 = time.perf_counter()
    cmp = compare(
        sc.simulator(a.a.controller, a.a.gains),
        sc.simulator(a.b.controller, a.b.gains),
        a.runs,
        a.course,
        a.duration,
        **sc.draws(),
        seed=a.seed,
        workers=a.workers,
        metrics=metrics,
        n_boot=a.n_boot,
        progress=not a.no_progress,
    )
    print(
        f"fshv compare: {a.runs} common draws, {a.course:g} deg, {a.duration:g} s, seed {a.seed}, "
        f"in {time.perf_counter() - t0:.1f} s"
    )
    print(cmp.table())
    if a.plot:
        cmp.plot(a.plot)
        print(f"plot written to {a.plot}")
    return 0


def _operability(a: argparse.Namespace) -> int:
    from ..stats.operability import operability

    criteria: Dict[str, float] = dict(a.criterion) or {"rms_roll_deg": 2.0}
    sc = scenarios.effective(a, Scenario(), OPERABILITY_FLAGS)
    o = operability(
        sc.simulator(a.controller.controller, a.controller.gains),
        a.hs,
        a.headings,
        criteria,
        n_runs=a.runs,
        course_deg=a.course,
        duration=a.duration,
        seed=a.seed,
        workers=a.workers,
        uncertainty=sc.uncertainty,
        sea=scenarios.sea_of(sc),
        servo_disturbance=sc.servo_disturbance,
        progress=not a.no_progress,
    )
    crit = ", ".join(f"{k} <= {v:g}" for k, v in criteria.items())
    print(f"fshv operability {a.controller.controller}: fraction of {a.runs} runs with {crit}")
    print(o.table().to_string(float_format=lambda x: f"{x:.3f}"))
    if a.plot:
        o.plot(a.plot)
        print(f"plot written to {a.plot}")
    return 0
