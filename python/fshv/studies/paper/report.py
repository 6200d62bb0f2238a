"""``report.md`` and ``results.json``: every number and verdict from the study's runs."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, List, Tuple

import numpy as np

from ... import _core
from ...analysis import SEPARATION_WARN
from ...model.params import Gains
from ...model.presets import SERVO_DISTURBANCE, describe_perturbation
from ._format import esc, fmt, verdict_cell
from .cases import CASES, CLAIMS, CONTROLLERS, TURN_BAND_DEG
from .figures import _fig
from .measures import sea_check
from .realistic import realistic_section
from .result import Study
from .sampling import sampling_dict, sampling_section
from .statistics import statistics_dict, statistics_section

#: Rows of the per-case metrics table: (metric, label, unit).
TABLE_ROWS: Tuple[Tuple[str, str], ...] = (
    ("rms_heading_error_deg", "rms heading error ψ_d − ψ (deg)"),
    ("max_heading_error_deg", "max heading error ψ_d − ψ (deg)"),
    ("rms_roll_deg", "rms roll (deg)"),
    ("max_roll_deg", "max roll, whole run (deg)"),
    ("max_roll_turn_deg", "max roll during the turn (deg)"),
    ("max_delta_r_deg", "max rudder deflection (deg)"),
    ("max_delta_a_deg", "max aileron deflection (deg)"),
    ("rms_u_c_r", "rms u_c rudder, each tick's first substep"),
    ("rms_u_c_a", "rms u_c aileron, each tick's first substep"),
    ("rms_u_c_fast_r", "rms u_c rudder, every substep"),
    ("rms_u_c_fast_a", "rms u_c aileron, every substep"),
    ("max_u_c_r", "max u_c rudder, every substep"),
    ("max_u_c_a", "max u_c aileron, every substep"),
    ("settling_time_s", "settling time (s)"),
    ("steady_rms_heading_error_deg", "steady-state rms ψ_c − ψ (deg)"),
    ("final_heading_error_deg", "final ψ_c − ψ (deg)"),
    ("k1_final", "final k1"),
)


def _turn_end(t: float) -> str:
    return f"{fmt(t)} s" if math.isfinite(t) else "not within the run"


def _poles(p: np.ndarray) -> str:
    parts = []
    for z in p:
        if abs(z.imag) < 1e-9:
            parts.append(f"{z.real:.3g}")
        elif z.imag > 0:
            parts.append(f"{z.real:.3g} ± {z.imag:.3g}j")
    return ", ".join(parts)


def _slow_gains(g: Gains) -> str:
    """The slow-loop gains of eqs. (38)–(44) as the report quotes them."""
    return f"α1 = {g.alpha1:g}, α2 = {g.alpha2:g}, β = {g.beta:g}, k1(0) = {g.k1_0:g}"


def _time_scale_section(study: Study) -> List[str]:
    L = ["## Time scales (`fshv.analysis.time_scales`)", ""]
    L.append(
        "Linearised about straight running (no waves), ideal servo for the slow loop, k1 held; "
        "poles in rad/s. The derivation and every assumption are in `fshv/analysis/_scales.py` (the `fshv.analysis` package)."
    )
    L.append("")
    ts_d, ts_p = study.time_scales["default"], study.time_scales["paper"]
    L.append("| | default gains | paper gains (79) |")
    L.append("|---|---|---|")
    rows = [
        (
            "fast poles eig([[0,1],[−c1,−c2]])/ε",
            lambda t: (
                f"rudder {_poles(t['fast_poles'][:2])}; aileron {_poles(t['fast_poles'][2:])}"
            ),
        ),
        ("observer poles −l", lambda t: _poles(t["observer_poles"])),
        ("slow poles, k1 = k1(0)", lambda t: f"k1 = {fmt(t['k1'])}: {_poles(t['slow_poles'])}"),
        ("slow loop Hurwitz", lambda t: str(t["slow_stable"])),
        ("separation min\\|fast\\| / max\\|slow\\|", lambda t: fmt(t["separation"])),
        ("slow poles, k1 = k1_max", lambda t: _poles(t["slow_poles_k1_max"])),
        ("separation at k1_max", lambda t: fmt(t["separation_k1_max"])),
        (
            "coupled linear loop stable at ε",
            lambda t: f"{t['coupled_stable']} (ε = {fmt(t['eps'])} s)",
        ),
        ("ε_critical (coupled loop stable below), s", lambda t: fmt(t["eps_critical"])),
        (
            "ε* of Theorem 5, linearised, s",
            lambda t: (
                fmt(t["eps_star"]) if t["eps_star"] is not None else f"none: {t['eps_star_reason']}"
            ),
        ),
        (
            "  its ω1, ω2, β1, β2, γ",
            lambda t: (
                ", ".join(
                    fmt(t["eps_star_constants"][k])
                    for k in ("omega1", "omega2", "beta1", "beta2", "gamma")
                )
                if t["eps_star_constants"]
                else "—"
            ),
        ),
        ("ε* with the paper's β1 = β2 = 1, γ = 0, s", lambda t: fmt(t["eps_star_paper"])),
    ]
    for label, f in rows:
        L.append(f"| {label} | {f(ts_d)} | {f(ts_p)} |")
    L.append("")
    for name, ts in (("default", ts_d), ("paper", ts_p)):
        for w in ts["warnings"]:
            L.append(f"> **Warning ({name} gains):** {w}")
            L.append(">")
    if L[-1] == ">":
        L.pop()
    L.append("")
    tp = study.time_scales["default_perturbed"]
    L.append(
        f"With the perturbed plant the default gains' coupled linear loop is "
        f"{'stable' if tp['coupled_stable'] else 'unstable'} at ε = {fmt(tp['eps'])} s "
        f"(ε_critical = {fmt(tp['eps_critical'])} s). "
        f"Separation below {SEPARATION_WARN:g} means the two loops are not well apart; the "
        "singular-perturbation argument (ε → 0) then says little, and ε* (a sufficient, "
        "conservative Lyapunov bound) is to be read against ε_critical, the exact limit of "
        "the linearisation."
    )
    L.append("")
    g = study.nominal_simulator.gains
    L.append(
        "Measured servo lag of the proposed runs (δ behind the held δ_cmd, fast log) against the fast loop's "
        "low-frequency delay c2 ε / c1:"
    )
    L.append("")
    L.append("| case | rudder lag (ms) | aileron lag (ms) |")
    L.append("|---|---|---|")
    for case in CASES:
        lag = study.servo_lag_s[case.key]
        L.append(f"| {case.key} | {fmt(lag['rudder'] * 1e3)} | {fmt(lag['aileron'] * 1e3)} |")
    L.append(
        f"| theory c2 ε / c1 | {fmt(g.c2[0] * g.eps / g.c1[0] * 1e3)} | {fmt(g.c2[1] * g.eps / g.c1[1] * 1e3)} |"
    )
    L.append("")
    return L


def write_report(study: Study) -> str:
    """Writes ``report.md`` and ``results.json`` into ``study.out_dir``. Every number comes
    from the study's runs, every stated fact from the object that defines it
    (:mod:`fshv.model.presets`, :meth:`Gains.paper`, the study's :class:`Simulator`).

    Parameters
    ----------
    study : Study
        What :func:`reproduce` computed.

    Returns
    -------
    str
        The path of ``report.md``.

    Raises
    ------
    OSError
        When the files cannot be written.
    """
    d = study.duration
    sc = sea_check(study.sea)
    sim = study.nominal_simulator
    L: List[str] = ["# The paper's §4 study, reproduced", ""]
    L.append(
        f"Liu, Xu & Zhang (2017), §4, with MODEL.md's model and defaults. Sea: Hs = {study.sea.hs:g} m "
        f"{study.sea.spectrum.upper()}, {len(study.sea)} components by equivalent energy division "
        f"(seed {study.seed}), waves travelling towards {study.sea.direction_deg:g}°; components give "
        f"Hs = {sc['hs_components']:.4f} m. Runs of {d:g} s, T_s = {sim.slow_dt:g} s, "
        f"T_f = {sim.fast_dt * 1e3:g} ms (m = {sim.fast_substeps}). "
        "Proposed = `rise_dob` (RISE + DOB, default gains), standard = `state_feedback` (MODEL.md §6). "
        "Nominal plant = the controllers' model, no servo disturbance; perturbed plant = "
        f"`fshv.model.presets.perturbed_plant()` ({describe_perturbation()}) with the servo bias "
        f"d2 = {SERVO_DISTURBANCE} rad/s²."
    )
    L.append("")
    L.append("## Verdicts on the paper's claims")
    L.append("")
    L.append(
        "Per case the claim holds when the proposed controller is strictly better (lower) on its measure."
    )
    L.append("")
    L.append("| claim | measure | " + " | ".join(c.key for c in CASES) + " | overall |")
    L.append("|---|---|" + "---|" * len(CASES) + "---|")
    for claim in CLAIMS:
        cells = []
        for case in CASES:
            cells.append(
                verdict_cell(study.verdicts[claim.key][case.key], study.metrics[case.key], claim)
            )
        L.append(
            f"| {claim.text} | {esc(claim.measure)} | "
            + " | ".join(cells)
            + f" | **{study.overall[claim.key]}** |"
        )
    L.append("")
    L.append("(cells: verdict (proposed vs standard))")
    L.append("")
    for claim in CLAIMS:
        o = study.overall[claim.key]
        if o != "holds":
            bad = [c.key for c in CASES if study.verdicts[claim.key][c.key] is not True]
            L.append(f"- **{claim.text}: {o}.** Not here in: {', '.join(bad)}.")
    ref = ", ".join(
        f"{c.course_deg:g}°: {_turn_end(study.metrics[c.key]['rise_dob']['turn_end_s'])}"
        for c in CASES
        if c.plant == "nominal"
    )
    L.append(
        "- Both controllers follow the same smooth reference ψ_d (MODEL.md §7, not in the paper), which itself comes "
        f"within {TURN_BAND_DEG:g}° of the command at {ref}: settling times cannot be much shorter than that, so "
        "the convergence claim is about who follows ψ_d more closely."
    )
    unsettled = [
        f"{case.key}/{ctl}"
        for case in CASES
        for ctl in CONTROLLERS
        if not (study.metrics[case.key][ctl]["settling_time_s"] <= _core.STEADY_WINDOW * d)
    ]
    if unsettled:
        L.append(
            f"- Not settled before the steady-state window (the last {1 - _core.STEADY_WINDOW:.0%} "
            f"of the run): {', '.join(unsettled)}."
        )
    L.append("")
    L.extend(statistics_section(study))
    L.extend(sampling_section(study))
    L.append("## Metrics per case")
    for case in CASES:
        m = study.metrics[case.key]
        L.append("")
        L.append(f"### {case.key}: {case.title}")
        L.append("")
        end = m["rise_dob"]["turn_end_s"]
        L.append(
            f"Turn window for the transient roll: 0–{fmt(end)} s."
            if math.isfinite(end)
            else "Turn window for the transient roll: the whole run (ψ_d does not reach the "
            f"command within {TURN_BAND_DEG:g}° in it)."
        )
        L.append("")
        L.append("| metric | proposed | standard |")
        L.append("|---|---|---|")
        for key, label in TABLE_ROWS:
            L.append(
                f"| {label} `{key}` | {fmt(m['rise_dob'][key])} | {fmt(m['state_feedback'][key])} |"
            )
        L.append("")
        L.append(f"![Fig. roll]({_fig('roll', case)}) ![Fig. yaw]({_fig('yaw', case)})")
    L.append("")
    L.append("## The paper's gains (79)")
    L.append("")
    L.append(
        f"MODEL.md §10: eq. (79)'s slow gains ({_slow_gains(Gains.paper())}) make the slow loop as fast "
        "as the servo. The proposed controller with `Gains.paper()`, nominal plant:"
    )
    L.append("")
    L.append("| run | diverged | at (s) | reason |")
    L.append("|---|---|---|---|")
    for key, tr in study.paper_gains.items():
        L.append(
            f"| {key} | {tr.diverged} | {fmt(tr.diverged_at) if tr.diverged else '—'} | {tr.diverged_reason or '—'} |"
        )
    L.append("")
    if "paper_gains.png" in study.figures:
        L.append("![paper gains](paper_gains.png)")
        L.append("")
    L.extend(_time_scale_section(study))
    L.extend(study.margins)
    L.extend(realistic_section(study))
    if study.figures:
        L.append("## Figures")
        L.append("")
        for name in study.figures:
            L.append(f"- [{name}]({name})")
        L.append("")
    t = study.timings
    L.append("## Timing")
    L.append("")
    L.append(
        f"{len(study.runs) + len(study.paper_gains)} runs in {t.get('runs_s', math.nan):.2f} s, analysis "
        f"{t.get('analysis_s', math.nan):.2f} s, {len(study.figures)} figures in {t.get('figures_s', math.nan):.1f} s; "
        f"total {t.get('total_s', math.nan):.1f} s."
    )
    L.append("")
    path = study.report_path
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(L))
    with open(os.path.join(study.out_dir, "results.json"), "w", encoding="utf-8") as fh:
        json.dump(results_dict(study), fh, indent=1, default=_json_default)
    return path


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        if np.iscomplexobj(o):
            return [[float(z.real), float(z.imag)] for z in o]
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o).__name__)


def _clean(x: Any) -> Any:
    """NaN/inf as strings so that results.json is strict JSON."""
    if isinstance(x, float) and not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def results_dict(study: Study) -> Dict[str, Any]:
    """The study's numbers, machine-readable (what ``results.json`` holds).

    Parameters
    ----------
    study : Study
        What :func:`reproduce` computed.

    Returns
    -------
    dict
        Plain JSON types; NaN and infinities as the strings ``"nan"``, ``"inf"``, ``"-inf"``.
    """
    return _clean(
        {
            "duration_s": study.duration,
            "seed": study.seed,
            "metrics": study.metrics,
            "verdicts": study.verdicts,
            "overall": study.overall,
            "paper_gains": {
                k: {
                    "diverged": tr.diverged,
                    "diverged_at": tr.diverged_at,
                    "reason": tr.diverged_reason,
                }
                for k, tr in study.paper_gains.items()
            },
            "time_scales": {
                k: {
                    kk: (_json_default(vv) if isinstance(vv, np.ndarray) else vv)
                    for kk, vv in v.items()
                }
                for k, v in study.time_scales.items()
            },
            "servo_lag_s": study.servo_lag_s,
            "beyond_the_paper_realistic": study.realistic,
            "figures": study.figures,
            "timings": study.timings,
            "statistics": statistics_dict(study),
            "sampling": sampling_dict(study),
        }
    )
