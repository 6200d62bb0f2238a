"""Stability margins of the loops broken at the servo inputs (``fshv.analysis.margins``)."""

from __future__ import annotations

import math
import warnings
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from .._util.checks import real_array
from ._linear import SURFACES, _control, linearize
from ._scales import CONTROLLERS

#: The heading of :func:`margins_report`'s section.
TITLE = "## Stability margins (`fshv.analysis.margins`)"

#: Columns of :class:`MarginsTable`, in order.
COLUMNS = (
    "controller",
    "loop",
    "closed_loop_stable",
    "gain_margin",
    "gain_margin_db",
    "phase_crossover_rad_s",
    "phase_margin_deg",
    "gain_crossover_rad_s",
    "delay_margin_s",
    "disk_margin",
    "disk_gain_margin_db",
    "disk_phase_margin_deg",
    "note",
)


class MarginsTable:
    """Rows of margins (dicts with the ``COLUMNS`` keys); ``str()`` is a text table."""

    def __init__(self, rows: List[Dict[str, Any]]) -> None:
        self.rows = rows

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, i: int) -> Dict[str, Any]:
        return self.rows[i]

    def row(self, controller: str, loop: str) -> Dict[str, Any]:
        """The row of one controller and loop ("rudder", "aileron" or "mimo")."""
        for r in self.rows:
            if r["controller"] == controller and r["loop"] == loop:
                return r
        raise KeyError(f"no row for controller={controller!r}, loop={loop!r}")

    def to_pandas(self):
        """As a ``pandas.DataFrame`` (pandas imported here)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=list(COLUMNS))

    def to_markdown(self) -> List[str]:
        """Markdown table lines (the note column left out; see :meth:`notes`)."""
        head = [
            "controller",
            "loop",
            "CL stable",
            "GM",
            "GM dB",
            "ω_pc rad/s",
            "PM °",
            "ω_gc rad/s",
            "delay margin ms",
            "disk margin α",
            "disk GM dB",
            "disk PM °",
        ]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in self.rows:
            cells = [
                r["controller"],
                r["loop"],
                "yes" if r["closed_loop_stable"] else "**no**",
                _fmt(r["gain_margin"], "{:.3g}"),
                _fmt(r["gain_margin_db"], "{:+.1f}"),
                _fmt(r["phase_crossover_rad_s"], "{:.4g}"),
                _fmt(r["phase_margin_deg"], "{:.1f}"),
                _fmt(r["gain_crossover_rad_s"], "{:.4g}"),
                _fmt(r["delay_margin_s"] * 1e3, "{:.3g}"),
                _fmt(r["disk_margin"], "{:.3f}"),
                _fmt(r["disk_gain_margin_db"], "{:.1f}"),
                _fmt(r["disk_phase_margin_deg"], "{:.1f}"),
            ]
            lines.append("| " + " | ".join(cells) + " |")
        return lines

    def notes(self) -> List[str]:
        """The distinct notes of the rows."""
        out: List[str] = []
        for r in self.rows:
            if r["note"] and r["note"] not in out:
                out.append(r["note"])
        return out

    def __str__(self) -> str:
        return "\n".join(self.to_markdown())

    def __repr__(self) -> str:
        return f"MarginsTable({len(self.rows)} rows)"


def _fmt(v: Any, spec: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    return spec.format(v)


def _on_negative_real_axis(L: Any, w: float) -> bool:
    """Whether L(jω) is finite and on the negative real axis (to 0.06°)."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        v = complex(np.asarray(L(1j * w)).ravel()[0])
    return bool(np.isfinite(v) and v.real < 0 and abs(v.imag) <= 1e-3 * abs(v))


def loop_margins(L: Any, omega: Optional[Sequence[float]] = None) -> Dict[str, Any]:
    """Margins of one loop transfer L (negative feedback, 1 + L = 0).

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        SISO: classical and disk margins; MIMO: the disk margin only (classical NaN).
    omega : sequence of float, optional
        Frequencies of the disk margin, rad/s (default 1e−3 … 1e5, 801 points).

    Returns
    -------
    dict
        ``gain_margin`` (and ``_db``) at ``phase_crossover_rad_s``, ``phase_margin_deg``
        at ``gain_crossover_rad_s`` (python-control ``stability_margins``, the smallest),
        ``delay_margin_s`` (the least PM/ω over every gain crossover), ``disk_margin``
        α, ``disk_gain_margin_db`` and ``disk_phase_margin_deg`` (balanced, skew 0,
        worst over ``omega``), and ``note`` (why a value is missing, or "").

    Raises
    ------
    ImportError
        Without python-control (``pip install fshv[analysis]``).
    ValueError
        A bad ``omega``.
    """
    ct = _control()
    w = np.logspace(-3, 5, 801) if omega is None else real_array("omega", omega)
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"invalid omega: must be >= 2 finite frequencies >= 0, got {omega!r}")
    nan = float("nan")
    out: Dict[str, Any] = {
        "gain_margin": nan,
        "gain_margin_db": nan,
        "phase_crossover_rad_s": nan,
        "phase_margin_deg": nan,
        "gain_crossover_rad_s": nan,
        "delay_margin_s": nan,
    }
    if L.ninputs == 1 and L.noutputs == 1:
        gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(L)
        gms, pms, _, w180s, wgcs, _ = ct.stability_margins(L, returnall=True)
        # python-control finds the −180° crossings on L's transfer-function polynomials;
        # for 20-odd states (the estimator's, or a perturbed plant) their rounding can put
        # one at ω = 0 although L has a pole there (the servo's integrator: L(0) infinite,
        # its phase −90°). Each is checked on L itself, and python-control's choice (the
        # GM nearest 1) made among the rest.
        poles = np.abs(np.atleast_1d(L.poles()))
        origin = bool(poles.size) and poles.min() <= 1e-9 * max(1.0, poles.max())
        ok = [
            i
            for i, w in enumerate(w180s)
            if not (origin and w == 0) and _on_negative_real_axis(L, w)
        ]
        if len(ok) < len(w180s):
            gms, w180s = gms[ok], w180s[ok]
            finite = np.isfinite(gms)
            if finite.any():
                j = int(np.argmin(np.where(finite, np.abs(np.log(gms)), np.inf)))
                gm, wpc = gms[j], w180s[j]
            else:
                gm, wpc = math.inf, nan
        delays = [
            math.radians(p) / x
            for p, x in zip(np.atleast_1d(pms), np.atleast_1d(wgcs))
            if x > 0 and np.isfinite(p)
        ]
        gm = float(gm)
        out.update(
            gain_margin=gm,
            gain_margin_db=20 * math.log10(gm) if gm > 0 and np.isfinite(gm) else gm,
            phase_crossover_rad_s=float(wpc),
            phase_margin_deg=float(pm),
            gain_crossover_rad_s=float(wgc),
            delay_margin_s=float(min(delays)) if delays else math.inf,
        )
    try:
        dm, dgm, dpm = ct.disk_margins(L, w, skew=0.0)
        note = ""
    except (ImportError, NotImplementedError) as e:
        # slycot missing (ct.ControlSlycot, or python-control >= 0.10.2's
        # ControlMIMONotImplemented): say so, not an error
        dm = dgm = dpm = nan
        note = f"disk margin unavailable: {e} (pip install slycot)"
    out.update(
        disk_margin=float(dm),
        disk_gain_margin_db=float(dgm),
        disk_phase_margin_deg=float(dpm),
        note=note,
    )
    return out


def margins(
    simulator: Any = None,
    k1: Optional[float] = None,
    *,
    controllers: Sequence[str] = CONTROLLERS,
    omega: Optional[Sequence[float]] = None,
) -> MarginsTable:
    """Gain, phase, delay and disk margins of the loops broken at the servo inputs.

    Per controller three rows: ``"rudder"`` and ``"aileron"`` (loop-at-a-time, the other
    loop closed: python-control ``stability_margins`` and the SISO disk margin) and
    ``"mimo"`` (both broken: the balanced MIMO disk margin, ``disk_margins`` with skew 0,
    which needs slycot; without it the row says so in ``note``). The loop is
    L = −(u_p → u_ctrl), negative feedback (``fshv/analysis/_linear.py``). With the
    simulator's ``estimator`` the loops include its filter (:func:`linearize`): a Kalman
    filter in the loop guarantees no margins (LQG, Doyle 1978), so these are the ones to
    check (``docs/analysis.md``).

    Parameters
    ----------
    simulator : Simulator, optional
        Gains, vessel, servo and plant (default ``Simulator()``); its ``controller`` is
        replaced by each of ``controllers``.
    k1 : float, optional
        k1 held for RISE (default ``gains.k1_0``).
    controllers : sequence of str, optional
        Default both, ``("rise_dob", "state_feedback")``.
    omega : sequence of float, optional
        Frequencies for the disk margins, rad/s (default 1e−3 … 1e5, 801 points).

    Returns
    -------
    MarginsTable
        ``closed_loop_stable`` False means the loop is unstable at these gains and its
        margins say nothing; a gain margin below 1 is a lower gain margin (the loop is
        conditionally stable: it goes unstable if the gain falls by that factor).

    Raises
    ------
    ImportError
        Without python-control (``pip install fshv[analysis]``).
    TypeError, ValueError
        A bad argument, naming it.
    """
    from ..simulator import Simulator

    _control()
    sim = Simulator() if simulator is None else simulator
    if isinstance(controllers, str):
        raise TypeError(f"controllers must be a sequence of names, got {controllers!r}")
    rows: List[Dict[str, Any]] = []
    for c in controllers:
        models = linearize(sim, k1, controller=c)
        stable = bool(np.all(models["coupled"].poles().real < 0))
        for surf in (*SURFACES, "mimo"):
            row: Dict[str, Any] = {"controller": c, "loop": surf, "closed_loop_stable": stable}
            row.update(loop_margins(models[f"loop_{surf}"], omega))
            if not stable:
                row["note"] = "; ".join(
                    n for n in (row["note"], "closed loop unstable: margins not meaningful") if n
                )
            rows.append(row)
    return MarginsTable(rows)


def margins_report(omega: Optional[Sequence[float]] = None) -> List[str]:
    """The ``fshv paper`` report's margins section: markdown lines, both controllers, for
    the default gains and the paper's (eq. 79), nominal plant.

    Parameters
    ----------
    omega : sequence of float, optional
        Frequencies of the disk margins (see :func:`margins`).

    Returns
    -------
    list of str

    Raises
    ------
    ImportError
        Without python-control (``pip install fshv[analysis]``).
    """
    from ..model.params import Gains
    from ..simulator import Simulator

    lines = [
        TITLE,
        "",
        "Linearised about straight running, continuous time, the loop broken at each servo "
        "input (L = −(u_p → u_ctrl), the other loop closed) and at both (balanced disk "
        "margin). RISE with k1 = k1(0) and the sign term β·sgn(e2) dropped. A gain margin "
        "below 1 is a lower one (conditionally stable loop). Conventions and the check "
        "against the simulator: `docs/analysis.md`.",
        "",
    ]
    for title, gains in (("Default gains", Gains()), ("Paper gains (eq. 79)", Gains.paper())):
        table = margins(Simulator(gains=gains), omega=omega)
        lines += [f"### {title}", "", *table.to_markdown(), ""]
        lines += [f"- {n}" for n in table.notes()]
        if table.notes():
            lines.append("")
    return lines


__all__ = ["margins", "loop_margins", "MarginsTable", "margins_report", "COLUMNS"]
