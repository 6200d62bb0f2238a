"""The commands that run the simulator: ``fshv demo`` (a short study: both controllers,
one turn in waves) and ``fshv montecarlo`` (many runs over drawn seas and plant
uncertainty)."""

from __future__ import annotations

import argparse
import os
import time
from typing import Any, Dict, Optional, Sequence

from ..batch.montecarlo import monte_carlo
from ..batch.store import stored_runs
from ..scenario import Scenario
from ..simulator import METRIC_NAMES
from . import _common as common
from . import _scenario as scenarios

#: The flags of ``demo`` and ``montecarlo`` that set a part of the scenario.
DEMO_FLAGS = ("hs",)
MONTECARLO_FLAGS = ("hs", "direction", "n_components", "spectrum", "uncertainty")
MONTECARLO_FLAGS += ("servo_uncertainty", "servo_bias")


def add_parsers(sub: Any) -> None:
    """Adds ``demo`` and ``montecarlo`` to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    d = common.add_command(
        sub, "demo", "one turn in waves, both controllers: summary table and a plot"
    )
    common.add_course(d)
    common.add_duration(d)
    common.add_hs(d, 1.5)
    common.add_seed(d, 1, of="phases")
    plot = common.add_plot(d, default="fshv_demo.png")
    common.add_old_spelling(d, "--out", plot)
    d.add_argument(
        "--realistic",
        action="store_true",
        help=(
            "also on the realistic plant: typical flap limits, sensors and estimator, cos2 sea, "
            "turn limits; and that plant without the estimator (takes no --scenario)"
        ),
    )
    scenarios.add_scenario(d)
    p = common.add_command(
        sub,
        "montecarlo",
        "many runs over drawn sea states and plant uncertainty: summary table (and plot)",
    )
    common.add_controller(p, "rise_dob")
    p.add_argument(
        "--compare",
        action="store_true",
        help="run both controllers, their stock gains, on the same draws (--controller ignored)",
    )
    common.add_runs(p, 1000)
    common.add_course(p)
    common.add_duration(p)
    common.add_hs(p, (0.5, 2.5), form="range")
    common.add_direction(p, (0.0, 360.0), form="range")
    common.add_draw_options(p)
    common.add_servo_bias(p)
    common.add_seed(p, 0)
    common.add_workers(p)
    p.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        metavar="N",
        help="runs per chunk (default: the batch chooses)",
    )
    common.add_plot(p)
    common.add_no_progress(p)
    p.add_argument(
        "--store",
        default=None,
        metavar="DIR",
        help="keep every finished chunk in this Parquet store and resume from it (with "
        "--compare, one store per controller in DIR/CONTROLLER); needs pip install fshv[store]",
    )
    scenarios.add_scenario(p)


def run(a: argparse.Namespace) -> Optional[int]:
    """Runs ``demo`` or ``montecarlo``; None if ``a.cmd`` is neither.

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
    if a.cmd == "demo":
        if a.realistic:
            for flag in ("scenario", "save_scenario"):
                if getattr(a, flag) is not None:
                    raise common.UsageError(
                        "--realistic compares its own two plants: use --scenario realistic "
                        "without --realistic for the realistic plant alone",
                        "--" + flag.replace("_", "-"),
                    )
            return demo(a.plot, a.course, a.duration, a.hs, a.seed, True)
        sc, sea = scenarios.single_run(a, Scenario.builtin("paper"), DEMO_FLAGS, a.seed)
        chosen = sc if a.scenario is not None else None
        return demo(a.plot, a.course, a.duration, a.hs, a.seed, scenario=chosen, sea=sea)
    if a.cmd == "montecarlo":
        return montecarlo(a)
    return None


def _table(rows: Dict[str, Dict[str, float]], keys: Sequence[str]) -> str:
    names = list(rows)
    w = max(len(k) for k in keys) + 2
    head = " " * w + "".join(f"{n:>18}" for n in names)
    lines = [head]
    for k in keys:
        cells = "".join(f"{rows[n][k]:>18.4g}" for n in names)
        lines.append(f"{k:<{w}}{cells}")
    return "\n".join(lines)


def demo(
    out: str = "fshv_demo.png",
    course: float = 60.0,
    duration: float = 60.0,
    hs: float = 1.5,
    seed: int = 1,
    realistic: bool = False,
    *,
    scenario: Optional[Scenario] = None,
    sea: Any = None,
) -> int:
    """``fshv demo``: both controllers, one turn in waves with the perturbed plant; prints
    their metrics and writes a plot. With ``realistic``, the same on the ideal and the
    realistic plant (:func:`fshv.studies.paper.realistic.demo_realistic`); with
    ``scenario``, in that scenario (its summary printed).

    Parameters
    ----------
    out : str, optional
        The plot's file (PNG; ``--plot``).
    course : float, optional
        Course command, deg.
    duration : float, optional
        Simulated time, s.
    hs : float, optional
        Significant wave height of the ITTC sea, m.
    seed : int, optional
        Decides the wave phases.
    realistic : bool, optional
        Compare the ideal plant with the realistic one (docs/realistic.md), and the
        realistic plant without the estimator with it.
    scenario : Scenario, optional
        The set-up (default: the builtin ``paper``, its sea of Hs ``hs``).
    sea : Sea, optional
        The run's sea (default ``scenario.single_sea(seed, hs=hs)``).

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid (:func:`fshv.cli.main` prints it and returns 2).
    """
    if realistic:
        from ..studies.paper.realistic import demo_realistic

        return demo_realistic(out, course, duration, hs, seed)
    sc = Scenario.builtin("paper") if scenario is None else scenario
    if sea is None:
        sea = sc.single_sea(seed, hs=None if scenario is not None else hs)
    dist = sc.servo_disturbance
    trajs = {}
    t0 = time.perf_counter()
    for ctl in ("rise_dob", "state_feedback"):
        trajs[ctl] = sc.simulator(ctl).run(course, duration, sea=sea, servo_disturbance=dist)
    elapsed = time.perf_counter() - t0
    keys = [k for k in METRIC_NAMES if k not in ("final_heading_error_deg", "duration_s")] + [
        "diverged"
    ]
    if scenario is None:  # the paper's set-up, as it always said
        print(
            f"fshv demo: {course:g} deg course change, {duration:g} s, Hs = {hs:g} m ITTC sea (50 components),"
        )
        print(
            f"perturbed plant and servo bias d2 = {dist} rad/s^2; two runs in {elapsed * 1e3:.0f} ms\n"
        )
    else:
        print(
            f"fshv demo: {course:g} deg course change, {duration:g} s, scenario {sc.name or '(unnamed)'} "
            f"(above); two runs in {elapsed * 1e3:.0f} ms\n"
        )
    print(_table({k: v.metrics() for k, v in trajs.items()}, keys))
    from ..studies.paper.realistic import beats_baseline

    r, s = trajs["rise_dob"].metrics(), trajs["state_feedback"].metrics()
    print("\nrise_dob vs state_feedback: " + beats_baseline(r, s))
    sea_hs = 0.0 if sea is None else sea.hs
    trajs["rise_dob"].plot(
        out,
        others=[trajs["state_feedback"]],
        title=f"{course:g}° course change in Hs = {sea_hs:.3g} m",
    )
    print(f"plot written to {out}")
    return 0


def montecarlo(a: argparse.Namespace) -> int:
    """``fshv montecarlo``: runs the batch(es), prints the summary table(s).

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options of the ``montecarlo`` subcommand.

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an option is invalid (:func:`fshv.cli.main` prints it and returns 2).
    """
    ctls = common.CONTROLLERS if a.compare else [a.controller.controller]
    sc = scenarios.effective(a, Scenario(), MONTECARLO_FLAGS)
    if a.scenario is None:
        print(
            f"fshv montecarlo: {a.runs} runs of a {a.course:g} deg course change, {a.duration:g} s; Hs {a.hs} m, "
            f"direction {a.direction} deg, {a.n_components} components ({a.spectrum}); plant +-{a.uncertainty:g} "
            f"(servo +-{a.servo_uncertainty:g}) relative, uniform; seed {a.seed}"
        )
    else:
        print(
            f"fshv montecarlo: {a.runs} runs of a {a.course:g} deg course change, {a.duration:g} s, "
            f"seed {a.seed}, in the scenario above"
        )
    gains = None if a.compare else a.controller.gains
    sims = [sc.simulator(ctl, gains) for ctl in ctls]
    results = []
    for sim in sims:
        ctl = sim.controller
        store, done = None, 0
        if a.store is not None:
            store = os.path.join(a.store, ctl) if a.compare else a.store
            # reported once the batch has accepted the store (it may be another batch's)
            done = stored_runs(store, a.runs)
        t0 = time.perf_counter()
        r = monte_carlo(
            a.runs,
            a.course,
            a.duration,
            simulator=sim,
            seed=a.seed,
            workers=a.workers,
            chunk_size=a.chunk_size,
            progress=not a.no_progress,
            store=store,
            **sc.draws(),
        )
        dt = time.perf_counter() - t0
        ran = len(r) - done
        head = f"{len(r)} runs" + (f" ({done} from the store, {ran} run now)" if done else "")
        print(f"\n{ctl}: {head} in {dt:.2f} s ({ran / max(dt, 1e-9):.0f} runs/s)")
        print(r.summary_table())
        results.append(r)
    if a.compare:
        s = [r.summary(["rms_heading_error_deg", "rms_roll_deg"]) for r in results]
        print(
            "\nsame draws, mean rms heading error / rms roll: "
            + ", ".join(
                f"{r.controller} {x['rms_heading_error_deg']['mean']:.4g} / {x['rms_roll_deg']['mean']:.4g} deg"
                for r, x in zip(results, s)
            )
        )
    if a.plot:
        results[0].plot(a.plot, others=results[1:])
        print(f"plot written to {a.plot}")
    return 0
