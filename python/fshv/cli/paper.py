"""``fshv paper``: the paper's §4 study (:func:`fshv.studies.paper.reproduce`): figures,
report and a verdict per claim."""

from __future__ import annotations

import argparse
from typing import Any, Optional

from . import _common as common

#: ``fshv paper --sampling-seeds`` default: a seed of the 8 hold × T_s rows costs about 34
#: times one of ``--seeds`` (T_s = 1 ms is 10 times the ticks), and the paired differences
#: are many times their CIs, so 10 decide; docs/paper_study.md quotes a 50-seed run.
SAMPLING_SEEDS = 10


def add_parser(sub: Any) -> None:
    """Adds ``paper`` to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    pp = common.add_command(
        sub, "paper", "the paper's §4 study: Figures 3-12, report.md with verdicts, time scales"
    )
    common.add_out(pp, "paper", "output directory (created)")
    common.add_duration(pp)
    common.add_seed(pp, 1, of="phases")
    pp.add_argument(
        "--seeds",
        type=int,
        default=200,
        metavar="N",
        help="sea seeds per case of the statistical verdicts (0: none)",
    )
    pp.add_argument(
        "--sampling-seeds",
        type=int,
        default=SAMPLING_SEEDS,
        metavar="N",
        help="sea seeds per case of the control-amplitude verdicts for both command holds and "
        "T_s = 10, 5, 2, 1 ms (MODEL.md §15; 0: none)",
    )
    common.add_no_progress(pp)


def run(a: argparse.Namespace) -> Optional[int]:
    """Runs ``fshv paper``; None if ``a.cmd`` is not ``paper``.

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options.

    Returns
    -------
    int or None
        The exit code, 0.
    """
    if a.cmd != "paper":
        return None
    return paper(a.out, a.duration, a.seed, not a.no_progress, a.seeds, a.sampling_seeds)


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
        When an argument is invalid (:func:`fshv.cli.main` prints it and returns 2).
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
