"""Beyond the paper: the comparison on the realistic plant (docs/realistic.md).

The paper's plant is ideal: flaps without stops or rate limits, perfect sensors, a
long-crested sea and a linear reference filter. The realistic plant adds
:meth:`~fshv.FlapLimits.typical` (MODEL.md §12), :meth:`~fshv.Sensors.typical` (§13), a
``cos2`` short-crested sea of the same Hs, direction and seed (§14) and
:data:`~fshv.model.presets.TYPICAL_TURN_LIMITS` (§16); the controllers get the no-windup
setting of docs/realistic.md (``delta_max`` equal to the flap stops, ``u_max = 1``).

:func:`realistic_comparison` (``fshv demo --realistic``) runs one turn on both plants;
:func:`run_realistic` and :func:`realistic_section` judge the paper's claims on the
realistic plant for the study's cases (the "beyond the paper" section of ``report.md``).
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Tuple

from ...model.params import FlapLimits, Sensors
from ...model.presets import SERVO_DISTURBANCE, TYPICAL_TURN_LIMITS, perturbed_plant
from ...model.sea import Sea
from ...simulator import Simulator, Trajectory
from ._format import esc, fmt, verdict_cell
from .cases import CASES, CLAIMS, CONTROLLERS
from .measures import case_metrics, judge, overall
from .result import Study

#: The controllers' ``u_max`` of docs/realistic.md's no-windup setting: about twice the
#: command that cancels the servo bias d2 through b2, so the DOB keeps its authority.
REALISTIC_U_MAX = 1.0
#: The plants compared by :func:`realistic_comparison`.
PLANTS = ("ideal", "realistic")
#: The metrics ``fshv demo --realistic`` prints (``diverged`` as 0/1).
DEMO_METRICS: Tuple[str, ...] = (
    "rms_heading_error_deg",
    "max_heading_error_deg",
    "rms_roll_deg",
    "max_roll_deg",
    "max_delta_r_deg",
    "rms_u_c_r",
    "rms_u_c_a",
    "settling_time_s",
    "stop_fraction_r",
    "stop_fraction_a",
    "rate_limit_fraction_r",
    "rate_limit_fraction_a",
    "diverged",
)


def realistic_settings() -> Dict[str, Any]:
    """The realistic plant's :class:`~fshv.Simulator` arguments: typical flap limits and
    sensors, typical turn limits, and the controllers' no-windup ``delta_max``/``u_max``.

    Returns
    -------
    dict
        Keyword arguments for ``Simulator(...)`` or ``Simulator.replace(...)``.
    """
    lim = FlapLimits.typical()
    return dict(
        plant_limits=lim,
        sensors=Sensors.typical(),
        delta_max=lim.delta_max,
        u_max=REALISTIC_U_MAX,
        **TYPICAL_TURN_LIMITS,
    )


def short_crested(sea: Sea) -> Sea:
    """The same sea (Hs, spectrum, direction, components, seed), ``cos2``-spread.

    Parameters
    ----------
    sea : Sea
        A sea of a spectrum (not :meth:`Sea.from_components`).

    Returns
    -------
    Sea
        Its short-crested version.

    Raises
    ------
    ValueError
        For a sea of given components (it has no spectrum to spread).
    """
    if sea.seed is None:
        raise ValueError("sea: a sea of given components cannot be re-spread (no spectrum)")
    return Sea(
        sea.hs,
        direction_deg=sea.direction_deg,
        n_components=sea.n_components,
        seed=sea.seed,
        spectrum=sea.spectrum,
        spreading="cos2",
        **sea._extra,
    )


def realistic_comparison(
    course: float = 60.0,
    duration: float = 60.0,
    hs: float = 1.5,
    seed: int = 1,
    *,
    runs: Optional[Dict[Tuple[str, str], Trajectory]] = None,
) -> Dict[str, Dict[str, Dict[str, float]]]:
    """``fshv demo``'s turn (perturbed plant, servo bias d2, ITTC sea towards 30°, 50
    components) for both controllers, on the ideal and on the realistic plant.

    Parameters
    ----------
    course : float, optional
        Course command, deg.
    duration : float, optional
        Simulated time, s.
    hs : float, optional
        Significant wave height, m (the realistic sea: the same, ``cos2``-spread).
    seed : int, optional
        The wave phases' seed, and the sensor noise's.
    runs : dict, optional
        When given, filled with the trajectories by ``(plant, controller)``.

    Returns
    -------
    dict
        ``{plant: {controller: metrics}}`` for plants ``"ideal"``, ``"realistic"``:
        :meth:`Trajectory.metrics` with ``diverged`` as 0.0/1.0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid.
    """
    sea = Sea(hs, direction_deg=30.0, n_components=50, seed=seed)
    seas = {"ideal": sea, "realistic": short_crested(sea)}
    pv, ps = perturbed_plant()
    out: Dict[str, Dict[str, Dict[str, float]]] = {}
    for plant in PLANTS:
        extra = realistic_settings() if plant == "realistic" else {}
        for ctl in CONTROLLERS:
            sim = Simulator(controller=ctl, plant_vessel=pv, plant_servo=ps, **extra)
            tr = sim.run(
                course, duration, sea=seas[plant], servo_disturbance=SERVO_DISTURBANCE, seed=seed
            )
            m = tr.metrics()
            m["diverged"] = float(tr.diverged)
            out.setdefault(plant, {})[ctl] = m
            if runs is not None:
                runs[(plant, ctl)] = tr
    return out


def beats_baseline(proposed: Dict[str, float], standard: Dict[str, float]) -> str:
    """Whether ``rise_dob`` beats the baseline on rms heading error and rms roll, in words
    (what ``fshv demo`` says).

    Parameters
    ----------
    proposed, standard : dict of str to float
        :meth:`Trajectory.metrics` of the two runs.

    Returns
    -------
    str
        The phrase.
    """
    better = (
        proposed["rms_heading_error_deg"] < standard["rms_heading_error_deg"]
        and proposed["rms_roll_deg"] < standard["rms_roll_deg"]
    )
    if better:
        return "smaller rms heading error and rms roll"
    return "does NOT beat the baseline on both rms heading error and rms roll"


def what_changes(metrics: Dict[str, Dict[str, Dict[str, float]]]) -> List[str]:
    """One sentence per controller, and one on the comparison, on what the realistic plant
    changes against the ideal one (from :func:`realistic_comparison`'s numbers).

    Parameters
    ----------
    metrics : dict
        What :func:`realistic_comparison` returned.

    Returns
    -------
    list of str
        The sentences.
    """
    lines = []
    for ctl in CONTROLLERS:
        i, r = metrics["ideal"][ctl], metrics["realistic"][ctl]
        sat = max(r[k] for k in DEMO_METRICS if "fraction" in k)
        lines.append(
            f"{ctl}: rms heading error {i['rms_heading_error_deg']:.3g} -> "
            f"{r['rms_heading_error_deg']:.3g} deg, rms roll {i['rms_roll_deg']:.3g} -> "
            f"{r['rms_roll_deg']:.3g} deg, rms u_c rudder {i['rms_u_c_r']:.3g} -> "
            f"{r['rms_u_c_r']:.3g}; flap limits act in up to {sat:.1%} of the substeps"
            + ("; DIVERGED" if r["diverged"] else "")
        )
    for plant in PLANTS:
        m = metrics[plant]
        lines.append(
            f"{plant} plant, rise_dob vs state_feedback: "
            + beats_baseline(m["rise_dob"], m["state_feedback"])
        )
    return lines


def run_realistic(study: Study) -> None:
    """The study's cases and controllers on the realistic plant, in the study's sea
    ``cos2``-spread; fills ``study.realistic`` with ``metrics``, ``verdicts`` and
    ``overall`` like the study's own (:func:`~fshv.studies.paper.case_metrics`,
    :func:`~fshv.studies.paper.judge`, :func:`~fshv.studies.paper.overall`).

    Parameters
    ----------
    study : Study
        The study, its ideal runs done.
    """
    sea = short_crested(study.sea)
    settings = realistic_settings()
    metrics: Dict[str, Dict[str, Dict[str, float]]] = {}
    for case in CASES:
        for ctl in CONTROLLERS:
            tr = (
                case.simulator(ctl)
                .replace(**settings)
                .run(
                    case.course_deg,
                    study.duration,
                    sea=sea,
                    servo_disturbance=case.servo_disturbance,
                    fast_log=True,
                    seed=study.seed,
                )
            )
            m = case_metrics(tr)
            m["diverged"] = float(tr.diverged)
            metrics.setdefault(case.key, {})[ctl] = m
    verdicts = {
        claim.key: {
            case.key: judge(
                claim, metrics[case.key]["rise_dob"], metrics[case.key]["state_feedback"]
            )
            for case in CASES
        }
        for claim in CLAIMS
    }
    study.realistic = {
        "metrics": metrics,
        "verdicts": verdicts,
        "overall": {k: overall(list(v.values())) for k, v in verdicts.items()},
    }


def _deg(pair: Tuple[float, float]) -> str:
    return "/".join(f"{math.degrees(x):.4g}" for x in pair)


#: The heading of the report's section.
SECTION_TITLE = "## Beyond the paper: the claims on the realistic plant"


def realistic_section(study: Study) -> List[str]:
    """The report's "beyond the paper" section (markdown lines) from ``study.realistic``.

    Parameters
    ----------
    study : Study
        The study after :func:`run_realistic`.

    Returns
    -------
    list of str
        The lines; none when the realistic runs were not made.
    """

    rz = getattr(study, "realistic", None)
    if not rz:
        return []
    s = realistic_settings()
    lim = s["plant_limits"]
    L = [SECTION_TITLE, ""]
    L.append(
        "**Beyond the paper**: not the paper's setting, which the sections above keep. The same cases "
        "on the realistic plant of docs/realistic.md: flap limits `FlapLimits.typical()` "
        f"(stops {_deg(lim.delta_max)}°, rates {_deg(lim.rate_max)}°/s, rudder/aileron), sensors `Sensors.typical()`, "
        "the study's sea with `cos2` spreading (same Hs, direction, seed), turn limits "
        f"`TYPICAL_TURN_LIMITS` ({', '.join(f'{k} = {math.degrees(v):.4g}°' for k, v in TYPICAL_TURN_LIMITS.items())}, /s and /s²), "
        f"controllers with `delta_max` = the stops and `u_max` = {s['u_max']:g}; sensor noise seed "
        f"{study.seed}. Judged exactly as above."
    )
    L.append("")
    L.append("| plant | claim | measure | " + " | ".join(c.key for c in CASES) + " | overall |")
    L.append("|---|---|---|" + "---|" * len(CASES) + "---|")
    for claim in CLAIMS:
        cells = []
        for case in CASES:
            cells.append(
                verdict_cell(rz["verdicts"][claim.key][case.key], rz["metrics"][case.key], claim)
            )
        L.append(
            f"| realistic | {claim.text} | {esc(claim.measure)} | "
            + " | ".join(cells)
            + f" | **{rz['overall'][claim.key]}** |"
        )
    L.append("")
    L.append("(cells: verdict (proposed vs standard))")
    L.append("")
    for claim in CLAIMS:
        ideal, real = study.overall[claim.key], rz["overall"][claim.key]
        if ideal != real:
            L.append(f"- {claim.text}: {ideal} on the ideal plant, {real} on the realistic one.")
    at_clamp = [
        f"{c.key}/{ctl}"
        for c in CASES
        for ctl in CONTROLLERS
        if max(rz["metrics"][c.key][ctl][k] for k in ("max_u_c_r", "max_u_c_a")) >= s["u_max"]
    ]
    if at_clamp:
        L.append(
            f"- u_c reaches the controllers' clamp u_max = {s['u_max']:g} in {', '.join(at_clamp)}: "
            "there the max |u_c| of the amplitude claim is the clamp, not the controller's demand "
            "(the sensor noise on δ̇ through the fast loop's gain, docs/realistic.md)."
        )
    div = [
        f"{c.key}/{ctl}"
        for c in CASES
        for ctl in CONTROLLERS
        if rz["metrics"][c.key][ctl]["diverged"]
    ]
    L.append(f"- Diverged on the realistic plant: {', '.join(div) if div else 'none'}.")
    L.append("")
    L.append("| case | controller | stop r | stop a | rate limit r | rate limit a |")
    L.append("|---|---|---|---|---|---|")
    for case in CASES:
        for ctl in CONTROLLERS:
            m = rz["metrics"][case.key][ctl]
            L.append(
                f"| {case.key} | {ctl} | {fmt(m['stop_fraction_r'])} | {fmt(m['stop_fraction_a'])} "
                f"| {fmt(m['rate_limit_fraction_r'])} | {fmt(m['rate_limit_fraction_a'])} |"
            )
    L.append("")
    L.append("(shares of the fast substeps at a flap stop / with the rate clamp acting)")
    L.append("")
    return L


def comparison_table(metrics: Dict[str, Dict[str, Dict[str, float]]]) -> str:
    """:func:`realistic_comparison`'s numbers as ``fshv demo --realistic`` prints them: a
    row per metric of :data:`DEMO_METRICS`, a column per controller and plant.

    Parameters
    ----------
    metrics : dict
        What :func:`realistic_comparison` returned.

    Returns
    -------
    str
        The table (4 significant digits).
    """
    cols = [(ctl, plant) for ctl in CONTROLLERS for plant in PLANTS]
    w = max(len(k) for k in DEMO_METRICS) + 2
    lines = [" " * w + "".join(f"{f'{c}/{p}':>26}" for c, p in cols)]
    for k in DEMO_METRICS:
        lines.append(f"{k:<{w}}" + "".join(f"{metrics[p][c][k]:>26.4g}" for c, p in cols))
    return "\n".join(lines)


def demo_realistic(
    out: str = "fshv_demo.png",
    course: float = 60.0,
    duration: float = 60.0,
    hs: float = 1.5,
    seed: int = 1,
) -> int:
    """``fshv demo --realistic``: :func:`realistic_comparison` printed as one table, what
    changes against the ideal plant, and the realistic runs' plot.

    Parameters
    ----------
    out : str, optional
        The plot's file (PNG): both controllers on the realistic plant.
    course : float, optional
        Course command, deg.
    duration : float, optional
        Simulated time, s.
    hs : float, optional
        Significant wave height of the ITTC sea, m.
    seed : int, optional
        The wave phases' and the sensor noise's seed.

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid.
    """
    runs: Dict[Tuple[str, str], Trajectory] = {}
    metrics = realistic_comparison(course, duration, hs, seed, runs=runs)
    s = realistic_settings()
    print(
        f"fshv demo --realistic: {course:g} deg course change, {duration:g} s, Hs = {hs:g} m ITTC sea "
        f"(50 components, seed {seed}), perturbed plant, servo bias d2 = {SERVO_DISTURBANCE} rad/s^2"
    )
    print(
        "ideal plant: as `fshv demo`; realistic plant: FlapLimits.typical(), Sensors.typical(), "
        f"cos2 spreading, TYPICAL_TURN_LIMITS, controllers' delta_max = stops, u_max = {s['u_max']:g}\n"
    )
    print(comparison_table(metrics))
    print("\nwhat changes against the ideal plant:")
    for line in what_changes(metrics):
        print(f"  {line}")
    runs[("realistic", "rise_dob")].plot(
        out,
        others=[runs[("realistic", "state_feedback")]],
        title=f"{course:g}° course change in Hs = {hs:g} m, realistic plant",
    )
    print(f"plot written to {out}")
    return 0
