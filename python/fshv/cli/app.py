"""Command line: ``fshv demo`` (a short study: both controllers, one turn in waves),
``fshv paper`` (the paper's §4 study: figures, report and verdicts),
``fshv montecarlo`` (many runs over drawn seas and plant uncertainty),
``fshv tune``, ``fshv compare``, ``fshv operability`` (:mod:`fshv.cli.stats`), and
``fshv hil`` (the plant served over UDP to firmware in the loop, docs/hil.md)."""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from .._util.interrupt import latched
from ..batch.montecarlo import SeaDistribution, Uncertainty, monte_carlo
from ..batch.store import stored_runs
from ..model.presets import SERVO_DISTURBANCE, perturbed_plant
from ..model.sea import Sea
from ..simulator import METRIC_NAMES, Simulator
from ._common import cli_pair, cli_range

#: ``fshv paper --sampling-seeds`` default: a seed of the 8 hold × T_s rows costs about 34
#: times one of ``--seeds`` (T_s = 1 ms is 10 times the ticks), and the paired differences
#: are many times their CIs, so 10 decide; docs/paper_study.md quotes a 50-seed run.
SAMPLING_SEEDS = 10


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
) -> int:
    """``fshv demo``: both controllers, one turn in waves with the perturbed plant; prints
    their metrics and writes a plot. With ``realistic``, the same on the ideal and the
    realistic plant (:func:`fshv.studies.paper.realistic.demo_realistic`).

    Parameters
    ----------
    out : str, optional
        The plot's file (PNG).
    course : float, optional
        Course command, deg.
    duration : float, optional
        Simulated time, s.
    hs : float, optional
        Significant wave height of the ITTC sea, m.
    seed : int, optional
        Decides the wave phases.
    realistic : bool, optional
        Compare the ideal plant with the realistic one (docs/realistic.md).

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid (:func:`main` prints it and returns 2).
    """
    if realistic:
        from ..studies.paper.realistic import demo_realistic

        return demo_realistic(out, course, duration, hs, seed)
    sea = Sea(hs, direction_deg=30.0, n_components=50, seed=seed)
    pv, ps = perturbed_plant()
    dist = SERVO_DISTURBANCE
    trajs = {}
    t0 = time.perf_counter()
    for ctl in ("rise_dob", "state_feedback"):
        sim = Simulator(controller=ctl, plant_vessel=pv, plant_servo=ps)
        trajs[ctl] = sim.run(course, duration, sea=sea, servo_disturbance=dist)
    elapsed = time.perf_counter() - t0
    keys = [k for k in METRIC_NAMES if k not in ("final_heading_error_deg", "duration_s")] + [
        "diverged"
    ]
    print(
        f"fshv demo: {course:g} deg course change, {duration:g} s, Hs = {hs:g} m ITTC sea (50 components),"
    )
    print(
        f"perturbed plant and servo bias d2 = {dist} rad/s^2; two runs in {elapsed * 1e3:.0f} ms\n"
    )
    print(_table({k: v.metrics() for k, v in trajs.items()}, keys))
    from ..studies.paper.realistic import beats_baseline

    r, s = trajs["rise_dob"].metrics(), trajs["state_feedback"].metrics()
    print("\nrise_dob vs state_feedback: " + beats_baseline(r, s))
    trajs["rise_dob"].plot(
        out, others=[trajs["state_feedback"]], title=f"{course:g}° course change in Hs = {hs:g} m"
    )
    print(f"plot written to {out}")
    return 0


def paper(
    out: str, duration: float, seed: int, progress: bool, seeds: int = 0, sampling_seeds: int = 0
) -> int:
    """``fshv paper``: :func:`fshv.studies.paper.reproduce`, then a verdict per claim.

    Parameters
    ----------
    out : str
        Output directory (created).
    duration : float
        Simulated time per run, s.
    seed : int
        Decides the wave phases.
    progress : bool
        A bar on a terminal, a summary line elsewhere; False: nothing.
    seeds : int, optional
        Sea seeds per case of the statistical verdicts (0: none).
    sampling_seeds : int, optional
        Sea seeds per case of the control-amplitude verdicts per command hold and T_s
        (0: none).

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid (:func:`main` prints it and returns 2).
    """
    from ..analysis import SEPARATION_WARN
    from ..studies.paper import CLAIMS, reproduce

    study = reproduce(
        out,
        duration=duration,
        seed=seed,
        progress=progress,
        seeds=seeds,
        sampling_seeds=sampling_seeds,
    )
    t = study.timings
    print(
        f"fshv paper: {len(study.runs) + len(study.paper_gains)} runs, {len(study.figures)} figures in {t['total_s']:.1f} s"
    )
    for claim in CLAIMS:
        print(f"  {claim.text:<32} {study.overall[claim.key]}")
    if study.statistics:
        print(f"over {seeds} sea seeds per case (95 % CI of the paired difference):")
        for claim in CLAIMS:
            print(f"  {claim.text:<32} {study.statistics['overall'][claim.key]}")
    if study.sampling:
        print(f"per command hold and T_s, over {sampling_seeds} sea seeds per case:")
        for row in study.sampling["rows"]:
            said = ", ".join(f"{k}: {v}" for k, v in row["overall"].items())
            print(
                f"  {row['hold']:<4} T_s = {row['slow_dt'] * 1e3:g} ms (m = {row['fast_substeps']}): {said}"
            )
    for key, tr in study.paper_gains.items():
        print(
            f"  paper gains (79), {key:<16} "
            + (f"diverged at {tr.diverged_at:.2f} s" if tr.diverged else "did not diverge")
        )
    for name in ("default", "paper"):
        ts = study.time_scales[name]
        print(
            f"  time scales, {name} gains: separation {ts['separation']:.3g}"
            + (
                f" (under {SEPARATION_WARN:g}: poorly separated)"
                if ts["separation"] < SEPARATION_WARN
                else ""
            )
        )
    print(f"report: {study.report_path}")
    return 0


def _add_montecarlo(sub: Any) -> None:
    """The ``montecarlo`` subcommand's options."""
    p = sub.add_parser(
        "montecarlo",
        help="many runs over drawn sea states and plant uncertainty: summary table (and plot)",
    )
    p.add_argument("--runs", type=int, default=1000, help="number of runs")
    p.add_argument("--course", type=float, default=60.0, help="course command, deg")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time per run, s")
    p.add_argument(
        "--hs",
        type=cli_range,
        default=(0.5, 2.5),
        help="significant wave height, m: VALUE or LOW:HIGH (default 0.5:2.5)",
    )
    p.add_argument(
        "--direction",
        type=cli_range,
        default=(0.0, 360.0),
        help="wave direction, deg: VALUE or LOW:HIGH (default 0:360)",
    )
    p.add_argument("--n-components", type=int, default=50, help="wave components per run")
    p.add_argument("--spectrum", default="ittc", choices=("ittc", "jonswap"))
    p.add_argument(
        "--uncertainty",
        type=float,
        default=0.2,
        help="relative uncertainty of every vessel parameter (uniform half-width)",
    )
    p.add_argument(
        "--servo-uncertainty",
        type=float,
        default=0.1,
        help="relative uncertainty of the servo's a2, b2",
    )
    p.add_argument(
        "--servo-bias",
        type=cli_pair,
        default=None,
        metavar="R,A",
        help="servo disturbance bias d2, rad/s^2",
    )
    p.add_argument("--controller", default="rise_dob", choices=("rise_dob", "state_feedback"))
    p.add_argument("--compare", action="store_true", help="run both controllers on the same draws")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="threads (default: every CPU)")
    p.add_argument("--chunk-size", type=int, default=None)
    p.add_argument(
        "--plot", default=None, metavar="PNG", help="write histograms and ECDFs of the main metrics"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--store",
        default=None,
        metavar="DIR",
        help="keep every finished chunk in this Parquet store and resume from it (with "
        "--compare, one store per controller in DIR/CONTROLLER); needs pip install fshv[store]",
    )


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
        When an option is invalid (:func:`main` prints it and returns 2).
    """
    sea = SeaDistribution(
        hs=a.hs, direction_deg=a.direction, spectrum=a.spectrum, n_components=a.n_components
    )
    unc = Uncertainty(vessel=a.uncertainty, servo=a.servo_uncertainty)
    controllers = ("rise_dob", "state_feedback") if a.compare else (a.controller,)
    print(
        f"fshv montecarlo: {a.runs} runs of a {a.course:g} deg course change, {a.duration:g} s; Hs {a.hs} m, "
        f"direction {a.direction} deg, {a.n_components} components ({a.spectrum}); plant +-{a.uncertainty:g} "
        f"(servo +-{a.servo_uncertainty:g}) relative, uniform; seed {a.seed}"
    )
    results = []
    for ctl in controllers:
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
            sea=sea,
            uncertainty=unc,
            simulator=Simulator(controller=ctl),
            seed=a.seed,
            workers=a.workers,
            chunk_size=a.chunk_size,
            progress=not a.no_progress,
            servo_disturbance=a.servo_bias,
            store=store,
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


def _add_hil(sub: Any) -> None:
    """The ``hil`` subcommand's options."""
    p = sub.add_parser(
        "hil", help="serve the plant over UDP to firmware in the loop (docs/hil.md): one session"
    )
    p.add_argument("--listen", default="127.0.0.1:0", metavar="HOST:PORT", help="address to bind")
    p.add_argument("--rate", default="fast", choices=("fast", "slow"), help="the client's loop")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--realtime", action="store_true", help="one step per T_f or T_s")
    pace.add_argument("--free", action="store_true", help="as fast as possible, no waiting")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time, s")
    p.add_argument("--controller", default="rise_dob", choices=("rise_dob", "state_feedback"))
    p.add_argument(
        "--sensors",
        default="none",
        choices=("none", "typical"),
        help="the plant's sensor model (MODEL.md §13): the frames carry measurements",
    )
    p.add_argument(
        "--command-hold",
        default="zoh",
        choices=("zoh", "ramp"),
        help="how δ_cmd reaches the fast loop (MODEL.md §15)",
    )
    p.add_argument("--noise-seed", type=int, default=0, help="sensor noise seed (as run's seed)")
    p.add_argument("--hs", type=float, default=0.0, help="significant wave height, m (0: calm)")
    p.add_argument("--direction", type=float, default=30.0, help="wave direction, deg")
    p.add_argument("--seed", type=int, default=1, help="wave phase seed")
    p.add_argument("--servo-bias", type=cli_pair, default=None, metavar="R,A")
    p.add_argument("--command-timeout", type=float, default=1.0, help="lock-step hold, s")
    p.add_argument(
        "--hello-timeout", type=float, default=None, help="give up without a client after, s"
    )


def hil(a: argparse.Namespace) -> int:
    """``fshv hil``: serves one session, then prints its report (Ctrl-C stops it).

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options of the ``hil`` subcommand.

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an option is invalid (:func:`main` prints it and returns 2).
    """
    from ..hil.server import PlantServer
    from ..model.params import Sensors

    host, _, port = a.listen.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"invalid --listen = {a.listen!r}: must be HOST:PORT")
    sea = Sea(a.hs, direction_deg=a.direction, n_components=50, seed=a.seed)  # hs 0: calm
    pace = "realtime" if a.realtime else "free" if a.free else "lockstep"
    sensors = Sensors.typical() if a.sensors == "typical" else None
    server = PlantServer(
        Simulator(controller=a.controller, sensors=sensors, command_hold=a.command_hold),
        a.duration,
        host=host,
        port=int(port),
        sea=sea,
        servo_disturbance=a.servo_bias,
        rate=a.rate,
        pace=pace,
        command_timeout=a.command_timeout,
        hello_timeout=a.hello_timeout,
        record=False,
        seed=a.noise_seed,
    )
    h, p = server.address
    print(f"fshv hil: listening on {h}:{p} ({a.rate} rate, {pace}), {a.duration:g} s", flush=True)
    try:
        r = server.serve()
    except KeyboardInterrupt:
        print("fshv hil: interrupted", file=sys.stderr)
        return 130
    c, t = r["counters"], r["timing"]
    print(f"steps {r['steps']} client {r['client']} stopped {r['stopped']}")
    print(
        "commands: "
        + ", ".join(f"{k} {c[k]}" for k in ("applied", "held", "late", "lost", "duplicate"))
        + f", out_of_order {c['out_of_order']}, wrong_kind {c['wrong_kind']}, malformed {c['malformed']}"
    )
    print(
        f"timing: period p50 {t['p50_s'] * 1e3:.4f} ms, p99 {t['p99_s'] * 1e3:.4f} ms, "
        f"max {t['max_s'] * 1e3:.4f} ms, deadline misses {t['deadline_misses']}, "
        f"elapsed {t['elapsed_s']:.3f} s"
    )
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    """The ``fshv`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0, or 2 after printing a ``ValueError``/``TypeError`` as
        ``fshv: error: ...``, or 130 after Ctrl-C (``fshv: interrupted``; with
        ``montecarlo --store``, how many runs are saved and how to resume).

    Raises
    ------
    SystemExit
        From argparse, for unknown options or ``--help``.
    """
    p = argparse.ArgumentParser(
        prog="fshv", description="FSHV course keeping: simulator and studies"
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("demo", help="one turn in waves, both controllers: summary table and a plot")
    d.add_argument("--out", default="fshv_demo.png", help="plot file (PNG)")
    d.add_argument("--course", type=float, default=60.0, help="course command, deg")
    d.add_argument("--duration", type=float, default=60.0, help="simulated time, s")
    d.add_argument("--hs", type=float, default=1.5, help="significant wave height, m")
    d.add_argument("--seed", type=int, default=1, help="wave phase seed")
    d.add_argument(
        "--realistic",
        action="store_true",
        help="also on the realistic plant: typical flap limits and sensors, cos2 sea, turn limits",
    )
    pp = sub.add_parser(
        "paper", help="the paper's §4 study: Figures 3-12, report.md with verdicts, time scales"
    )
    pp.add_argument("--out", default="paper", help="output directory (created)")
    pp.add_argument("--duration", type=float, default=60.0, help="simulated time per run, s")
    pp.add_argument("--seed", type=int, default=1, help="wave phase seed")
    pp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    pp.add_argument(
        "--seeds",
        type=int,
        default=200,
        help="sea seeds per case of the statistical verdicts (0: none)",
    )
    pp.add_argument(
        "--sampling-seeds",
        type=int,
        default=SAMPLING_SEEDS,
        help="sea seeds per case of the control-amplitude verdicts for both command holds and "
        "T_s = 10, 5, 2, 1 ms (MODEL.md §15; 0: none)",
    )
    _add_montecarlo(sub)
    from . import stats as _cli_stats

    _cli_stats.add_parsers(sub)
    from . import study as _cli_study

    _cli_study.add_parser(sub)
    _add_hil(sub)
    a = p.parse_args(argv)
    try:
        # a Ctrl-C that a finalizer swallows is still seen by the batches' loops
        with latched():
            return _dispatch(a)
    except (ValueError, TypeError) as e:
        print(f"fshv: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        # with a store the message says how many runs are saved and how to resume
        print(f"fshv: {str(e) or 'interrupted'}", file=sys.stderr)
        return 130


def _dispatch(a: argparse.Namespace) -> int:
    """Runs the parsed command; its exit code."""
    if a.cmd == "demo":
        return demo(a.out, a.course, a.duration, a.hs, a.seed, a.realistic)
    if a.cmd == "paper":
        return paper(a.out, a.duration, a.seed, not a.no_progress, a.seeds, a.sampling_seeds)
    if a.cmd == "montecarlo":
        return montecarlo(a)
    if a.cmd == "hil":
        return hil(a)
    from . import stats as _cli_stats
    from . import study as _cli_study

    code = _cli_stats.run(a)
    code = _cli_study.run(a) if code is None else code
    return 1 if code is None else code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
