"""The statistical subcommands of ``fshv``: ``tune``, ``compare`` and ``operability``."""

from __future__ import annotations

import argparse
import time
from typing import Any, Dict, List, Optional, Tuple

from ..batch.montecarlo import SeaDistribution, Uncertainty
from ..model.params import Gains
from ..simulator import Simulator
from ._common import cli_range

CONTROLLERS = ("rise_dob", "state_feedback")


def controller_spec(text: str) -> Simulator:
    """``"rise_dob"`` or ``"rise_dob:tuned.json"`` (gains of :meth:`Gains.save`) → a
    Simulator (an argparse type).

    Parameters
    ----------
    text : str
        ``CONTROLLER[:GAINS.json]``.

    Returns
    -------
    Simulator
        That controller with those gains (default gains without a file).

    Raises
    ------
    argparse.ArgumentTypeError
        An unknown controller, or a gains file that does not load.
    """
    name, _, path = text.partition(":")
    if name not in CONTROLLERS:
        raise argparse.ArgumentTypeError(
            f"unknown controller {name!r}: {' or '.join(CONTROLLERS)}, optionally :GAINS.json"
        )
    try:
        gains = Gains.load(path) if path else None
    except (OSError, ValueError, TypeError) as e:
        raise argparse.ArgumentTypeError(f"gains file {path!r}: {e}") from None
    return Simulator(controller=name, gains=gains)


def _key_value(text: str) -> Tuple[str, float]:
    key, sep, value = text.rpartition("=")
    try:
        if not sep:
            raise ValueError
        return key, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=NUMBER") from None


def _floats(text: str) -> List[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of numbers"
        ) from None


def _draw_options(p: argparse.ArgumentParser, runs: int, course: float) -> None:
    p.add_argument("--runs", type=int, default=runs, help=f"runs per batch (default {runs})")
    p.add_argument("--course", type=float, default=course, help="course command, deg")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time per run, s")
    p.add_argument("--n-components", type=int, default=50, help="wave components per run")
    p.add_argument("--spectrum", default="ittc", choices=("ittc", "jonswap"))
    p.add_argument(
        "--uncertainty", type=float, default=0.2, help="relative plant uncertainty (uniform)"
    )
    p.add_argument("--servo-uncertainty", type=float, default=0.1, help="of the servo's a2, b2")
    p.add_argument("--seed", type=int, default=0, help="seeds the draws")
    p.add_argument("--workers", type=int, default=None, help="threads (default: every CPU)")
    p.add_argument("--plot", default=None, metavar="PNG", help="write a figure")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _controller_option(p: argparse.ArgumentParser, flag: str, default: str) -> None:
    p.add_argument(
        flag,
        type=controller_spec,
        default=controller_spec(default),
        help=f"CONTROLLER[:GAINS.json] (default {default})",
    )


def _sea_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--hs", type=cli_range, default=(0.5, 2.5), help="m: VALUE or LOW:HIGH")
    p.add_argument(
        "--direction", type=cli_range, default=(0.0, 360.0), help="deg: VALUE or LOW:HIGH"
    )


def add_parsers(sub: Any) -> None:
    """Adds ``tune``, ``compare`` and ``operability`` to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    t = sub.add_parser("tune", help="robust gain tuning over Monte Carlo draws (needs fshv[tune])")
    _controller_option(t, "--controller", "rise_dob")
    t.add_argument("--trials", type=int, default=100)
    t.add_argument("--out", default="tuned.json", help="the best gains (JSON, Gains.load)")
    t.add_argument(
        "--objective",
        action="append",
        default=None,
        help="STAT:METRIC to minimise (default p95:koyama_cost); twice: a Pareto front",
    )
    t.add_argument(
        "--constraint",
        action="append",
        type=_key_value,
        default=[],
        help="STAT:METRIC=MAX or separation=MIN (repeatable)",
    )
    t.add_argument(
        "--gains",
        default=None,
        help="comma-separated gains to search (from fshv.tuning import GAIN_BOUNDS)",
    )
    t.add_argument(
        "--sampler",
        default=None,
        choices=("cmaes", "nsga2", "tpe", "random"),
        help="default cmaes (nsga2 for two objectives)",
    )
    t.add_argument(
        "--state", default=None, help="state file: resumed if present, written every trial"
    )
    _draw_options(t, runs=64, course=60.0)
    _sea_options(t)
    c = sub.add_parser("compare", help="two controllers on the same draws: paired CIs and verdicts")
    _controller_option(c, "--a", "rise_dob")
    _controller_option(c, "--b", "state_feedback")
    c.add_argument("--metrics", default=None, help="comma-separated (default: every directed one)")
    c.add_argument("--n-boot", type=int, default=9999, help="bootstrap resamples")
    _draw_options(c, runs=200, course=60.0)
    _sea_options(c)
    o = sub.add_parser("operability", help="fraction of runs meeting criteria per Hs and heading")
    _controller_option(o, "--controller", "rise_dob")
    o.add_argument("--hs", type=_floats, default=[0.5, 1.0, 1.5, 2.0, 2.5], help="m, e.g. 0.5,1,2")
    o.add_argument(
        "--headings",
        type=_floats,
        default=[0, 45, 90, 135, 180, 225, 270, 315],
        help="relative wave headings, deg (0 following, 90 starboard beam, 180 head)",
    )
    o.add_argument(
        "--criterion",
        action="append",
        type=_key_value,
        default=[],
        help="METRIC=MAX (repeatable; default rms_roll_deg=2)",
    )
    _draw_options(o, runs=16, course=0.0)


def _uncertainty(a: argparse.Namespace) -> Uncertainty:
    return Uncertainty(vessel=a.uncertainty, servo=a.servo_uncertainty)


def _sea(a: argparse.Namespace) -> SeaDistribution:
    return SeaDistribution(
        hs=a.hs, direction_deg=a.direction, spectrum=a.spectrum, n_components=a.n_components
    )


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

    sim = a.controller
    objective = (
        None if a.objective is None else (a.objective if len(a.objective) > 1 else a.objective[0])
    )
    sampler = a.sampler or ("nsga2" if a.objective and len(a.objective) == 2 else "cmaes")
    t0 = time.perf_counter()
    r = tune(
        sim,
        a.runs,
        a.course,
        a.duration,
        sea=_sea(a),
        uncertainty=_uncertainty(a),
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
    t0 = time.perf_counter()
    c = compare(
        a.a,
        a.b,
        a.runs,
        a.course,
        a.duration,
        sea=_sea(a),
        uncertainty=_uncertainty(a),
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
    print(c.table())
    if a.plot:
        c.plot(a.plot)
        print(f"plot written to {a.plot}")
    return 0


def _operability(a: argparse.Namespace) -> int:
    from ..stats.operability import operability

    criteria: Dict[str, float] = dict(a.criterion) or {"rms_roll_deg": 2.0}
    o = operability(
        a.controller,
        a.hs,
        a.headings,
        criteria,
        n_runs=a.runs,
        course_deg=a.course,
        duration=a.duration,
        seed=a.seed,
        workers=a.workers,
        uncertainty=_uncertainty(a),
        spectrum=a.spectrum,
        n_components=a.n_components,
        progress=not a.no_progress,
    )
    crit = ", ".join(f"{k} <= {v:g}" for k, v in criteria.items())
    print(f"fshv operability {a.controller.controller}: fraction of {a.runs} runs with {crit}")
    print(o.table().to_string(float_format=lambda x: f"{x:.3f}"))
    if a.plot:
        o.plot(a.plot)
        print(f"plot written to {a.plot}")
    return 0
