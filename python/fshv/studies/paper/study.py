"""The paper's §4 study, reproduced: ``fshv paper --out DIR`` or :func:`reproduce`.

Course commands −30° and 60° in an Hs = 1.5 m ITTC sea (equivalent energy division), the
proposed controller (``rise_dob``) against the standard singular-perturbation one
(``state_feedback``), each with the nominal plant and with the perturbed plant of
:mod:`fshv.model.presets` plus its servo disturbance. Writes Figures 3–12 like the paper's, a
track plot, the sea and its spectrum, the paper-gains divergence and the time-scale
analysis as PNGs, and ``report.md`` (with ``results.json``) whose every number and verdict
is computed from these runs.

The four claims of the paper's §4 and how each is judged here, per case (proposed
better than standard, strictly):

1. faster convergence: ``settling_time_s`` (heading within 1° of the command for good;
   not settled counts as slowest);
2. smaller transient roll: max |φ| during the turn, i.e. until the reference heading is
   within 1° of the command (the same window for both controllers);
3. higher steady-state precision: ``steady_rms_heading_error_deg`` (rms of ψ_c − ψ over the
   last quarter of the run);
4. lower control amplitude: max |u_c| over every fast substep, on both surfaces (Figs. 11,
   12); and, as the paper's "less energy consumption", rms u_c on both surfaces (4b).
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import IO, Callable, List, Optional

from ..._util.progress import Progress
from ...analysis import MARGINS_TITLE, margins_report, time_scales
from ...model.params import Gains
from ...model.presets import (
    paper_sea,
    perturbed_plant,
)
from .cases import CASES, CLAIMS, CONTROLLERS, COURSES, SURFACES, Case
from .figures import FIGURE_MAKERS
from .measures import case_metrics, judge, overall, servo_lag
from .realistic import run_realistic
from .report import write_report
from .result import Study
from .sampling import sampling_over_seeds
from .statistics import claims_over_seeds


def _margins_section() -> List[str]:
    """The report's margins section (markdown lines), or, without python-control, its
    heading and a one-line note saying how to get it."""
    try:
        return margins_report()
    except ImportError as e:
        return [MARGINS_TITLE, "", f"Not computed: {e}.", ""]


def _paper_gain_runs(study: Study, step: Callable[[str], None]) -> None:
    """Eq. (79)'s gains with the proposed controller, nominal plant: in the study's sea
    for each course, and in calm water for the 60° turn."""
    for course in COURSES:
        case = Case(course, "nominal")
        study.paper_gains[f"course{course:+g}_sea"] = case.simulator("rise_dob", Gains.paper()).run(
            course, study.duration, sea=study.sea
        )
        step(f"paper gains, {course:g}° in waves")
    study.paper_gains["course+60_calm"] = (
        Case(60.0, "nominal").simulator("rise_dob", Gains.paper()).run(60.0, study.duration)
    )
    step("paper gains, 60° in calm water")


def reproduce(
    out_dir: str = "paper",
    *,
    duration: float = 60.0,
    seed: int = 1,
    n_components: int = 50,
    figures: bool = True,
    progress: Optional[bool] = None,
    stream: Optional[IO[str]] = None,
    seeds: int = 0,
    sampling_seeds: int = 0,
) -> Study:
    """Runs the paper's §4 study and writes ``report.md``, ``results.json`` and (with
    ``figures``) the PNGs into ``out_dir``.

    Parameters
    ----------
    out_dir : str, optional
        Output directory (created).
    duration : float, optional
        Simulated time per run, s.
    seed : int, optional
        Decides the wave phases of the study's sea.
    n_components : int, optional
        Wave components of the sea.
    figures : bool, optional
        Also draw and write the PNGs.
    progress : bool or None, optional
        True: a progress bar on a terminal, a one-line summary elsewhere; None (default):
        the bar on a terminal, nothing elsewhere; False: nothing.
    stream : file-like, optional
        Where the progress goes (default ``sys.stderr``).
    seeds : int, optional
        Sea seeds per case of the report's statistical verdicts
        (``fshv.studies.paper.statistics``); 0 (default, fast) leaves that section out.
    sampling_seeds : int, optional
        Sea seeds per case of the control-amplitude verdicts for both command holds and
        T_s = 10, 5, 2, 1 ms (``fshv.studies.paper.sampling``); 0 (default) leaves them out.

    Returns
    -------
    Study
        The runs, metrics, verdicts, analysis and the files written.

    Raises
    ------
    ValueError
        When ``duration`` is not finite and positive, ``seeds`` or ``sampling_seeds`` is
        negative, or a sea argument is invalid.
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"invalid duration = {duration!r}: must be finite and > 0 (s)")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 0:
        raise ValueError(f"invalid seeds = {seeds!r}: must be an integer >= 0 (0 skips)")
    if (
        isinstance(sampling_seeds, bool)
        or not isinstance(sampling_seeds, int)
        or sampling_seeds < 0
    ):
        raise ValueError(
            f"invalid sampling_seeds = {sampling_seeds!r}: must be an integer >= 0 (0 skips)"
        )
    os.makedirs(out_dir, exist_ok=True)
    stream = stream if stream is not None else sys.stderr
    n_fig = len(FIGURE_MAKERS) if figures else 0
    n_steps = (
        len(CASES) * len(CONTROLLERS) + 3 + 1 + n_fig + 1 + 1 + (seeds > 0) + (sampling_seeds > 0)
    )
    bar = Progress(n_steps, progress, stream, desc="fshv paper")
    try:
        t_all = time.perf_counter()
        sea = paper_sea(seed=seed, n_components=n_components)
        study = Study(out_dir=out_dir, duration=float(duration), seed=seed, sea=sea)

        t0 = time.perf_counter()
        for case in CASES:
            for ctl in CONTROLLERS:
                sim = case.simulator(ctl)
                study.simulators[(case.key, ctl)] = sim
                tr = sim.run(
                    case.course_deg,
                    duration,
                    sea=sea,
                    servo_disturbance=case.servo_disturbance,
                    fast_log=True,
                )
                study.runs[(case.key, ctl)] = tr
                study.metrics.setdefault(case.key, {})[ctl] = case_metrics(tr)
                bar.step(f"run {case.key} {ctl}")
        _paper_gain_runs(study, bar.step)
        for course in COURSES:
            study.default_gains_ref[f"course{course:+g}_sea"] = study.runs[
                (Case(course, "nominal").key, "rise_dob")
            ]
        study.timings["runs_s"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        nom = study.nominal_simulator
        study.time_scales["default"] = time_scales(nom.gains, nom.vessel, nom.servo)
        study.time_scales["paper"] = time_scales(Gains.paper(), nom.vessel, nom.servo)
        pv, ps = perturbed_plant()
        study.time_scales["default_perturbed"] = time_scales(
            nom.gains, nom.vessel, nom.servo, plant_vessel=pv, plant_servo=ps
        )
        study.margins = _margins_section()
        bar.step("time-scale and margin analysis")
        for case in CASES:
            tr = study.runs[(case.key, "rise_dob")]
            m = study.simulators[(case.key, "rise_dob")].fast_substeps
            study.servo_lag_s[case.key] = {
                s: servo_lag(tr, i, fast_substeps=m) for i, s in enumerate(SURFACES)
            }
        for claim in CLAIMS:
            study.verdicts[claim.key] = {
                case.key: judge(
                    claim,
                    study.metrics[case.key]["rise_dob"],
                    study.metrics[case.key]["state_feedback"],
                )
                for case in CASES
            }
            study.overall[claim.key] = overall(list(study.verdicts[claim.key].values()))
        run_realistic(study)
        bar.step("beyond the paper: the realistic plant")
        study.timings["analysis_s"] = time.perf_counter() - t0
        if seeds:
            study.statistics = claims_over_seeds(
                seeds, duration=duration, n_components=n_components, seed=seed
            )
            bar.step(f"verdicts over {seeds} seeds")
        if sampling_seeds:
            study.sampling = sampling_over_seeds(
                sampling_seeds, duration=duration, n_components=n_components, seed=seed
            )
            bar.step(f"sampling effects over {sampling_seeds} seeds")

        t0 = time.perf_counter()
        if figures:
            for name, maker in FIGURE_MAKERS:
                study.figures.extend(maker(study))
                bar.step(f"figure {name}")
        study.timings["figures_s"] = time.perf_counter() - t0
        study.timings["total_s"] = time.perf_counter() - t_all
        write_report(study)
        bar.step("report.md")
    finally:
        bar.close()
    return study
