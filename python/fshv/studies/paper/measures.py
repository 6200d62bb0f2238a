"""What the study measures on a run, and how a claim is judged from the measures."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Sequence

import numpy as np

from ... import _core
from ...model.sea import Sea
from ...simulator import Trajectory
from .cases import TURN_BAND_DEG, Claim


def turn_end_time(traj: Trajectory) -> float:
    """First time the reference heading ψ_d is within ``TURN_BAND_DEG`` (1°) of the command.

    Parameters
    ----------
    traj : Trajectory
        A run of the study.

    Returns
    -------
    float
        The time, s; NaN when ψ_d never gets there within the run.
    """
    err = np.abs(np.degrees(traj.yaw_ref) - traj.course_deg)
    inside = np.nonzero(err <= TURN_BAND_DEG)[0]
    return float(traj.t[inside[0]]) if len(inside) else math.nan


def case_metrics(traj: Trajectory) -> Dict[str, float]:
    """The Rust metrics of a run plus the study's own: max |u_c| per surface over every fast
    substep (``max_u_c_r``/``max_u_c_a``; the slow log when no fast log), max |φ| during
    the turn (``max_roll_turn_deg``, until :func:`turn_end_time`, or the whole run when the
    turn does not end in it), the turn's end time (``turn_end_s``, NaN then)
    and the final adaptive gain ``k1_final``.

    Parameters
    ----------
    traj : Trajectory
        A run of the study.

    Returns
    -------
    dict of str to float
        :meth:`Trajectory.metrics` and ``max_u_c_r``, ``max_u_c_a``, ``turn_end_s``,
        ``max_roll_turn_deg``, ``k1_final``.
    """
    m = traj.metrics()
    u = traj.fast.u_c if traj.fast is not None else traj.u_c
    peak = np.max(np.abs(u), axis=0) if len(u) else np.array([math.nan, math.nan])
    m["max_u_c_r"], m["max_u_c_a"] = float(peak[0]), float(peak[1])
    t_turn = turn_end_time(traj)
    m["turn_end_s"] = t_turn  # NaN: the turn did not end within the run
    window = traj.t <= (t_turn if math.isfinite(t_turn) else traj.t[-1]) + 1e-9
    m["max_roll_turn_deg"] = float(np.max(np.abs(np.degrees(traj.roll[window]))))
    m["k1_final"] = float(traj.k1[-1])
    return m


def _lower(a: float, b: float) -> bool:
    """a strictly better (lower) than b; NaN (e.g. not settled) is worst."""
    a = math.inf if math.isnan(a) else a
    b = math.inf if math.isnan(b) else b
    return a < b


def judge(claim: Claim, proposed: Dict[str, float], standard: Dict[str, float]) -> Optional[bool]:
    """Whether the proposed run is strictly better (lower) on every metric of the claim.

    Parameters
    ----------
    claim : Claim
        The claim and its metrics.
    proposed, standard : dict of str to float
        :func:`case_metrics` of the two runs.

    Returns
    -------
    bool or None
        True when better on every metric (NaN counts as worst), False when not, None when
        no value is finite (e.g. neither run settled).

    Raises
    ------
    KeyError
        When a metric of the claim is missing.
    """
    vals = [(proposed[k], standard[k]) for k in claim.metrics]
    if all(not math.isfinite(a) and not math.isfinite(b) for a, b in vals):
        return None
    return all(_lower(a, b) for a, b in vals)


def overall(verdicts: Sequence[Optional[bool]]) -> str:
    """The claim's verdict over the cases.

    Parameters
    ----------
    verdicts : sequence of bool or None
        :func:`judge` per case.

    Returns
    -------
    str
        ``"holds"`` (every case), ``"undecided"`` (no case decided: e.g. no run settled),
        ``"does not hold"`` (no case holds) or ``"holds in k of n cases"``.
    """
    n, k = len(verdicts), sum(1 for v in verdicts if v)
    if k == n:
        return "holds"
    if all(v is None for v in verdicts):
        return "undecided"
    if k == 0:
        return "does not hold"
    return f"holds in {k} of {n} cases"


def servo_lag(
    traj: Trajectory, surface: int, *, fast_substeps: int, max_lag_s: float = 0.1
) -> float:
    """Measured delay τ of δ behind the held command: argmin over τ of
    Σ (δ(t) − δ_cmd(t − τ))² on the fast log (δ_cmd held over each slow tick).

    Parameters
    ----------
    traj : Trajectory
        A run with its fast log (``Simulator.run(..., fast_log=True)``).
    surface : int
        0 (rudder) or 1 (aileron), as in :data:`~fshv.studies.paper.SURFACES`.
    fast_substeps : int
        The m of the simulator that made ``traj`` (``Simulator.fast_substeps``): the fast
        samples per slow tick.
    max_lag_s : float, optional
        Longest delay tried, s.

    Returns
    -------
    float
        The delay, s; NaN without a fast log or with fewer than 3 slow samples.

    Raises
    ------
    ValueError
        When ``fast_substeps`` is not the m of the run (its fast samples per tick).
    """
    f = traj.fast
    if f is None or len(traj.t) < 3:
        return math.nan
    if not traj.diverged and len(f.t) - 1 != fast_substeps * (len(traj.t) - 1):
        m = (len(f.t) - 1) / (len(traj.t) - 1)
        raise ValueError(
            f"invalid fast_substeps = {fast_substeps}: the run has {m:g} fast samples per tick"
        )
    cmd = np.repeat(traj.delta_cmd[:-1, surface], fast_substeps)
    d = f.delta[: len(cmd), surface]
    tf = float(f.t[1] - f.t[0])
    lags = np.arange(0, int(round(max_lag_s / tf)) + 1)
    cost = [np.mean((d[k:] - cmd[: len(cmd) - k]) ** 2) for k in lags]
    return float(lags[int(np.argmin(cost))] * tf)


def sea_check(sea: Sea) -> Dict[str, Any]:
    """The synthesised components against the target spectrum: ω_j, a_j, each component's
    energy a_j²/2 and a density estimate a_j²/(2Δω_j) (Δω_j between the midpoints of
    neighbouring components), S(ω_j), and the Hs of the components and of the spectrum.

    Parameters
    ----------
    sea : Sea
        A sea of a spectrum (not :meth:`Sea.from_components`), ≥ 2 components.

    Returns
    -------
    dict
        ``omega``, ``amplitude``, ``energy``, ``density``, ``s_at_omega``, ``grid``,
        ``s_grid`` (arrays, sorted by ω) and ``hs_components``, ``hs_spectrum`` (m).

    Raises
    ------
    ValueError
        For a sea of given components (no target spectrum).
    """
    c = sea.components()
    w, a = c["omega"], c["amplitude"]
    order = np.argsort(w)
    w, a = w[order], a[order]
    edges = np.concatenate(
        [[w[0] - 0.5 * (w[1] - w[0])], 0.5 * (w[1:] + w[:-1]), [w[-1] + 0.5 * (w[-1] - w[-2])]]
    )
    energy = 0.5 * a * a
    grid = np.linspace(1e-3, 4.0 * w[-1], 20000)
    s = sea.spectrum_density(grid)
    return {
        "omega": w,
        "amplitude": a,
        "energy": energy,
        "density": energy / np.diff(edges),
        "s_at_omega": sea.spectrum_density(w),
        "grid": grid,
        "s_grid": s,
        "hs_components": _core.hs_from_amplitudes(a),
        "hs_spectrum": float(4.0 * math.sqrt(np.trapezoid(s, grid))),
    }
