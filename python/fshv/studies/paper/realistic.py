"""Beyond the paper: the comparison on the realistic plant (docs/realistic.md).

The paper's plant is ideal: flaps without stops or rate limits, perfect sensors, a
long-crested sea and a linear reference filter. The realistic plant adds
:meth:`~fshv.FlapLimits.typical` (MODEL.md §12), :meth:`~fshv.Sensors.typical` (§13) read
through the slow estimator :meth:`~fshv.Estimator.typical` (§17), as a real autopilot
does, a ``cos2`` short-crested sea of the same Hs, direction and seed (§14) and
:data:`~fshv.model.presets.TYPICAL_TURN_LIMITS` (§16); the controllers get the no-windup
setting of docs/realistic.md (``delta_max`` equal to the flap stops, ``u_max = 1``).

:func:`realistic_comparison` (``fshv demo --realistic``) runs one turn on both plants, and
on the realistic one without the estimator (:data:`NO_ESTIMATOR`); :func:`run_realistic`
and :func:`realistic_section` judge the paper's claims on the realistic plant for the
study's cases (the "beyond the paper" section of ``report.md``) and say what the estimator
changed.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ...model.params import Estimator, FlapLimits, Sensors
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
#: The plants compared by :func:`realistic_comparison` (the demo's main table).
PLANTS = ("ideal", "realistic")
#: The key of the realistic plant without the estimator (sensors straight to the
#: controllers) in :func:`realistic_comparison`'s result and ``study.realistic``.
NO_ESTIMATOR = "no_estimator"
#: The metrics ``fshv demo --realistic`` prints (``diverged`` as 0/1).
DEMO_METRICS: Tuple[str, ...] = (
    "rms_heading_error_deg",
    "max_heading_error_deg",
    "rms_roll_deg",
    "max_roll_deg",
    "max_delta_r_deg",
    "rms_delta_rate_r_deg_s",
    "rms_delta_rate_a_deg_s",
    "rms_u_c_r",
    "rms_u_c_a",
    "settling_time_s",
    "stop_fraction_r",
    "stop_fraction_a",
    "rate_limit_fraction_r",
    "rate_limit_fraction_a",
    "diverged",
)
#: The metrics of the demo's second table, the realistic plant without and with the
#: estimator: the rms ones and the rate limit's.
ESTIMATOR_METRICS = tuple(k for k in DEMO_METRICS if k.startswith(("rms_", "rate_limit")))


def realistic_settings(estimator: bool = True) -> Dict[str, Any]:
    """The realistic plant's :class:`~fshv.Simulator` arguments: typical flap limits,
    sensors, slow estimator and turn limits, the controllers' no-windup ``delta_max``/``u_max``.

    Parameters
    ----------
    estimator : bool, optional
        ``estimator=Estimator.typical()`` (default); False: ``estimator=None``, the sensors
        straight to the controllers (what the estimator is compared with).

    Returns
    -------
    dict
        Keyword arguments for ``Simulator(...)`` or ``Simulator.replace(...)``.
    """
    lim = FlapLimits.typical()
    return dict(
        plant_limits=lim,
        sensors=Sensors.typical(),
        estimator=Estimator.typical() if estimator else None,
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
    components) for both controllers, on the ideal and on the realistic plant, and on the
    realistic plant without the estimator (:data:`NO_ESTIMATOR`).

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
        ``{plant: {controller: metrics}}`` for plants ``"ideal"``, ``"realistic"`` and
        ``"no_estimator"``: :meth:`Trajectory.metrics` with ``diverged`` as 0.0/1.0.

    Raises
    ------
    ValueError, TypeError
        When an argument is invalid.
    """
    sea = Sea(hs, direction_deg=30.0, n_components=50, seed=seed)
    spread = short_crested(sea)
    seas = {"ideal": sea, "realistic": spread, NO_ESTIMATOR: spread}
    settings: Dict[str, Dict[str, Any]] = {
        "ideal": {},
        "realistic": realistic_settings(),
        NO_ESTIMATOR: realistic_settings(estimator=False),
    }
    pv, ps = perturbed_plant()
    out: Dict[str, Dict[str, Dict[str, float]]] = {}
    for plant, extra in settings.items():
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


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else math.inf


def _what_the_estimator_changes(metrics: Dict[str, Dict[str, Dict[str, float]]]) -> List[str]:
    """One sentence per controller: :func:`realistic_comparison`'s ``"no_estimator"``
    against its ``"realistic"`` numbers."""
    lines = []
    for ctl in CONTROLLERS:
        a, b = metrics[NO_ESTIMATOR][ctl], metrics["realistic"][ctl]
        ra, rb = a["rms_delta_rate_r_deg_s"], b["rms_delta_rate_r_deg_s"]
        aa, ab = a["rms_delta_rate_a_deg_s"], b["rms_delta_rate_a_deg_s"]
        lines.append(
            f"{ctl}: rms flap rate rudder {ra:.3g} -> {rb:.3g} deg/s ({_ratio(ra, rb):.2g}x lower), "
            f"aileron {aa:.3g} -> {ab:.3g} deg/s ({_ratio(aa, ab):.2g}x lower); rms heading error "
            f"{a['rms_heading_error_deg']:.3g} -> {b['rms_heading_error_deg']:.3g} deg, rms roll "
            f"{a['rms_roll_deg']:.3g} -> {b['rms_roll_deg']:.3g} deg"
        )
    return lines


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
    :func:`~fshv.studies.paper.judge`, :func:`~fshv.studies.paper.overall`), and
    ``study.realistic["no_estimator"]`` with the same for the realistic plant without the
    estimator (``realistic_settings(estimator=False)``).

    Parameters
    ----------
    study : Study
        The study, its ideal runs done.
    """
    sea = short_crested(study.sea)
    study.realistic = _judged_runs(study, sea, realistic_settings())
    study.realistic[NO_ESTIMATOR] = _judged_runs(study, sea, realistic_settings(estimator=False))


def _judged_runs(study: Study, sea: Sea, settings: Dict[str, Any]) -> Dict[str, Any]:
    """The study's cases and controllers with ``settings`` in ``sea``: their metrics,
    verdicts and overall verdicts."""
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
    return {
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
        f"(stops {_deg(lim.delta_max)}°, rates {_deg(lim.rate_max)}°/s, rudder/aileron), sensors `Sensors.typical()` "
        "read through the slow estimator `Estimator.typical()` (MODEL.md §17, as a real autopilot does), "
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
    at_clamp = _at_clamp(rz["metrics"], s["u_max"])
    if at_clamp:
        L.append(
            f"- u_c reaches the controllers' clamp u_max = {s['u_max']:g} in {', '.join(at_clamp)}: "
            "there the max |u_c| of the amplitude claim is the clamp, not the controller's demand."
        )
    div = [
        f"{c.key}/{ctl}"
        for c in CASES
        for ctl in CONTROLLERS
        if rz["metrics"][c.key][ctl]["diverged"]
    ]
    L.append(f"- Diverged on the realistic plant: {', '.join(div) if div else 'none'}.")
    L.append("")
    L.append(
        "| case | controller | stop r | stop a | rate limit r | rate limit a "
        "| rms δ̇_r (°/s) | rms δ̇_a (°/s) |"
    )
    L.append("|---|---|---|---|---|---|---|---|")
    for case in CASES:
        for ctl in CONTROLLERS:
            m = rz["metrics"][case.key][ctl]
            L.append(
                f"| {case.key} | {ctl} | {fmt(m['stop_fraction_r'])} | {fmt(m['stop_fraction_a'])} "
                f"| {fmt(m['rate_limit_fraction_r'])} | {fmt(m['rate_limit_fraction_a'])} "
                f"| {fmt(m['rms_delta_rate_r_deg_s'])} | {fmt(m['rms_delta_rate_a_deg_s'])} |"
            )
    L += [
        "",
        "(shares of the fast substeps at a flap stop / with the rate clamp acting; rms flap "
        "rates at the slow ticks)",
        "",
    ]
    L.extend(_estimator_lines(rz, s["u_max"]))
    return L


def _at_clamp(metrics: Dict[str, Dict[str, Dict[str, float]]], u_max: float) -> List[str]:
    """``case/controller`` of the runs whose max |u_c| reaches ``u_max``."""
    return [
        f"{c.key}/{ctl}"
        for c in CASES
        for ctl in CONTROLLERS
        if max(metrics[c.key][ctl][k] for k in ("max_u_c_r", "max_u_c_a")) >= u_max
    ]


#: The metrics of the section's "what the estimator changed" table: (key, column title).
ESTIMATOR_COLUMNS: Tuple[Tuple[str, str], ...] = (
    ("rms_delta_rate_r_deg_s", "rms δ̇_r (°/s)"),
    ("rms_delta_rate_a_deg_s", "rms δ̇_a (°/s)"),
    ("rms_heading_error_deg", "rms heading error (°)"),
    ("rms_roll_deg", "rms roll (°)"),
)
#: The rejection counts the section sums (the estimator's gate, MODEL.md §18).
REJECTED = ("rejected_roll", "rejected_yaw", "rejected_roll_rate", "rejected_yaw_rate")


def _span(values: List[float], percent: bool) -> str:
    """Factors ``2–2.3×`` or changes ``by −15 % to +9 %`` (one if they round alike; ±0.5 % or less: ±0.2 %)."""

    def form(v: float) -> str:
        return f"{v:.2g}" if not percent else f"{v:+.{int(0 < abs(v) <= 0.5)}f} %"

    lo, hi = (form(v).replace("-", "−") for v in (min(values), max(values)))
    if percent:
        return f"by {lo}" if lo == hi else f"by {lo} to {hi}"
    return f"{lo}×" if lo == hi else f"{lo}–{hi}×"


def _estimator_lines(rz: Dict[str, Any], u_max: float) -> List[str]:
    """The section's "what the estimator changed" paragraph and table: the realistic plant
    without (``rz["no_estimator"]``) and with the estimator, from their runs."""
    raw = rz.get(NO_ESTIMATOR)
    if not raw:
        return []
    L = [
        "**What the estimator changed.** The same runs without the estimator (the sensors "
        "straight to the controllers, `estimator=None`) → with it:",
        "",
    ]
    L.append(
        "| case | controller | "
        + " | ".join(title for _, title in ESTIMATOR_COLUMNS)
        + " | rejected samples |"
    )
    L.append("|---|---|" + "---|" * (len(ESTIMATOR_COLUMNS) + 1))
    for case in CASES:
        for ctl in CONTROLLERS:
            a, b = raw["metrics"][case.key][ctl], rz["metrics"][case.key][ctl]
            cells = [f"{fmt(a[k])} → {fmt(b[k])}" for k, _ in ESTIMATOR_COLUMNS]
            rejected = fmt(sum(b[k] for k in REJECTED))
            L.append(f"| {case.key} | {ctl} | " + " | ".join(cells) + f" | {rejected} |")
    L += [
        "",
        "(without → with the estimator; rejected samples: the slow samples its gate left "
        "out, all four channels, with no sensor fault injected: false alarms)",
        "",
    ]
    for ctl in CONTROLLERS:
        runs = [(raw["metrics"][c.key][ctl], rz["metrics"][c.key][ctl]) for c in CASES]
        rate = [
            _span([_ratio(a[k], b[k]) for a, b in runs], False)
            for k in ("rms_delta_rate_r_deg_s", "rms_delta_rate_a_deg_s")
        ]
        change = [
            _span([100.0 * (b[k] / a[k] - 1.0) for a, b in runs], True)
            for k in ("rms_heading_error_deg", "rms_roll_deg")
        ]
        L.append(
            f"- {ctl}: the estimator lowers the rms rudder rate {rate[0]} and the rms aileron "
            f"rate {rate[1]} over the {len(CASES)} cases; rms heading error changes "
            f"{change[0]}, rms roll {change[1]}."
        )
    changed = [
        f"{claim.text}: {raw['overall'][claim.key]} without the estimator, "
        f"{rz['overall'][claim.key]} with it"
        for claim in CLAIMS
        if raw["overall"][claim.key] != rz["overall"][claim.key]
    ]
    if changed:
        L.extend(f"- {line}." for line in changed)
    else:
        L.append("- The estimator changes no claim's overall verdict.")
    before, after = _at_clamp(raw["metrics"], u_max), _at_clamp(rz["metrics"], u_max)
    L.append(
        f"- u_c reaches the clamp u_max = {u_max:g} in {len(before)} of "
        f"{len(CASES) * len(CONTROLLERS)} runs without the estimator, {len(after)} with it."
    )
    L.append("")
    return L


def comparison_table(
    metrics: Dict[str, Dict[str, Dict[str, float]]],
    plants: Sequence[str] = PLANTS,
    keys: Sequence[str] = DEMO_METRICS,
) -> str:
    """:func:`realistic_comparison`'s numbers as ``fshv demo --realistic`` prints them: a
    row per metric, a column per controller and plant (``controller/plant``).

    Parameters
    ----------
    metrics : dict
        What :func:`realistic_comparison` returned.
    plants : sequence of str, optional
        The plants' columns (default :data:`PLANTS`).
    keys : sequence of str, optional
        The metrics' rows (default :data:`DEMO_METRICS`).

    Returns
    -------
    str
        The table (4 significant digits).
    """
    cols = [(ctl, plant) for ctl in CONTROLLERS for plant in plants]
    w = max(len(k) for k in keys) + 2
    cw = max(26, max(len(f"{c}/{p}") for c, p in cols) + 2)
    lines = [" " * w + "".join(f"{f'{c}/{p}':>{cw}}" for c, p in cols)]
    for k in keys:
        lines.append(f"{k:<{w}}" + "".join(f"{metrics[p][c][k]:>{cw}.4g}" for c, p in cols))
    return "\n".join(lines)


def demo_realistic(
    out: str = "fshv_demo.png",
    course: float = 60.0,
    duration: float = 60.0,
    hs: float = 1.5,
    seed: int = 1,
) -> int:
    """``fshv demo --realistic``: :func:`realistic_comparison` printed as a table of both
    plants, what changes against the ideal plant, a table of the realistic plant without
    and with the estimator, what the estimator changes, and the realistic runs' plot.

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
        "ideal plant: as `fshv demo`; realistic plant: FlapLimits.typical(), Sensors.typical() "
        "through Estimator.typical(), cos2 spreading, TYPICAL_TURN_LIMITS, controllers' "
        f"delta_max = stops, u_max = {s['u_max']:g}\n"
    )
    print(comparison_table(metrics))
    print("\nwhat changes against the ideal plant:")
    for line in what_changes(metrics):
        print(f"  {line}")
    print(
        f"\nthe estimator: the realistic plant with the sensors straight to the controllers "
        f"({NO_ESTIMATOR}) and through Estimator.typical() (realistic)\n"
    )
    print(comparison_table(metrics, (NO_ESTIMATOR, "realistic"), ESTIMATOR_METRICS))
    print("\nwhat the estimator changes:")
    for line in _what_the_estimator_changes(metrics):
        print(f"  {line}")
    runs[("realistic", "rise_dob")].plot(
        out,
        others=[runs[("realistic", "state_feedback")]],
        title=f"{course:g}° course change in Hs = {hs:g} m, realistic plant",
    )
    print(f"plot written to {out}")
    return 0
