"""Figures of the linear analysis: Bode and Nyquist of the broken loops, and the linear
step next to the simulator's (matplotlib, the Agg backend without a display)."""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from ._linear import SURFACES, _control, linearize
from ._scales import CONTROLLERS


def _path(path: Any) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    return os.fspath(path)


def _omega(omega: Optional[Sequence[float]]) -> np.ndarray:
    w = np.logspace(-2, 4.5, 600) if omega is None else np.asarray(omega, dtype=float)
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"invalid omega: must be >= 2 finite frequencies > 0, got {omega!r}")
    return w


def _loops(simulator: Any, w: np.ndarray) -> Dict[Tuple[str, str], np.ndarray]:
    """L(jω) of each broken single loop, by (surface, controller)."""
    out = {}
    for c in CONTROLLERS:
        models = linearize(simulator, controller=c)
        for surf in SURFACES:
            out[(surf, c)] = np.asarray(models[f"loop_{surf}"](1j * w)).reshape(-1)
    return out


def _save(plt: Any, fig: Any, path: str) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def bode_figure(
    path: Any,
    simulator: Any = None,
    *,
    measured: Sequence[Any] = (),
    omega: Optional[Sequence[float]] = None,
) -> str:
    """Bode diagram of ``loop_rudder`` and ``loop_aileron`` for both controllers, with
    measured responses (:func:`fshv.analysis.frequency_response` results) as markers.

    Parameters
    ----------
    path : str or os.PathLike
        Image file to write (format from its extension, e.g. ``.png``).
    simulator : Simulator, optional
        Default ``Simulator()``; its controller is replaced by each of both.
    measured : sequence of MeasuredResponse, optional
        Drawn on the same axes as the simulator's controller.
    omega : sequence of float, optional
        Frequencies, rad/s (default 1e−2 … 10^4.5).

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    ImportError
        Without python-control. TypeError, ValueError: a bad argument, naming it.
    """
    from .._util.plotting import pyplot

    _control()
    p, w = _path(path), _omega(omega)
    plt = pyplot()
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    loops = _loops(simulator, w)
    for i, surf in enumerate(SURFACES):
        for c in CONTROLLERS:
            h = loops[(surf, c)]
            ax[0, i].loglog(w, np.abs(h), label=c)
            ax[1, i].semilogx(w, np.degrees(np.unwrap(np.angle(h))), label=c)
        for m in measured:
            if m.surface == surf:
                ax[0, i].loglog(m.omega, m.gain, "o", label=f"simulator, d0 = {m.amplitude:g}")
                ax[1, i].semilogx(m.omega, m.phase_deg, "o")
        ax[0, i].axhline(1.0, color="k", lw=0.5)
        ax[0, i].set_title(f"loop broken at the {surf} servo input, L = −(u_p → u_ctrl)")
        ax[0, i].set_ylabel("|L|")
        ax[1, i].set_ylabel("∠L (deg)")
        ax[1, i].set_xlabel("ω (rad/s)")
        ax[0, i].legend(fontsize=8)
        for a in ax[:, i]:
            a.grid(True, which="both", alpha=0.3)
    return _save(plt, fig, p)


def nyquist_figure(
    path: Any, simulator: Any = None, *, omega: Optional[Sequence[float]] = None
) -> str:
    """Nyquist plot (ω > 0 and its mirror) of the loops broken at each servo input, both
    controllers, around the critical point −1 (near field: |L| ≤ 4).

    Parameters
    ----------
    path : str or os.PathLike
        Image file to write.
    simulator : Simulator, optional
        Default ``Simulator()``.
    omega : sequence of float, optional
        Frequencies, rad/s.

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    ImportError
        Without python-control. TypeError, ValueError: a bad argument, naming it.
    """
    from .._util.plotting import pyplot

    _control()
    p, w = _path(path), _omega(omega)
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 5))
    t = np.linspace(0, 2 * np.pi, 200)
    loops = _loops(simulator, w)
    for i, surf in enumerate(SURFACES):
        for c in CONTROLLERS:
            h = loops[(surf, c)]
            near = np.abs(h) <= 4.0
            (line,) = ax[i].plot(h.real[near], h.imag[near], ".", ms=2, label=c)
            ax[i].plot(h.real[near], -h.imag[near], ".", ms=1, color=line.get_color(), alpha=0.4)
        ax[i].plot(-1, 0, "r+", ms=12)
        ax[i].plot(-1 + np.cos(t), np.sin(t), "k:", lw=0.5)  # |1 + L| = 1
        ax[i].set_xlim(-4, 4)
        ax[i].set_ylim(-4, 4)
        ax[i].set_aspect("equal")
        ax[i].set_title(f"Nyquist, loop broken at the {surf} servo input")
        ax[i].set_xlabel("Re L")
        ax[i].set_ylabel("Im L")
        ax[i].legend(fontsize=8)
        ax[i].grid(True, alpha=0.3)
    return _save(plt, fig, p)


def step_figure(
    path: Any, simulator: Any = None, course_deg: float = 1.0, duration: float = 30.0
) -> str:
    """Heading and roll of the linear slow loop (ideal servo, behind the reference model)
    next to the nonlinear simulator's, for a course change of ``course_deg``.

    Parameters
    ----------
    path : str or os.PathLike
        Image file to write.
    simulator : Simulator, optional
        Default ``Simulator()``.
    course_deg, duration : float, optional
        The course change (deg, default 1) and simulated time (s, default 30).

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    ImportError
        Without python-control. TypeError, ValueError: a bad argument, naming it.
    """
    from .._util.plotting import pyplot
    from ._response import step_comparison

    p = _path(path)
    cmp = step_comparison(simulator, course_deg, duration)
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    t = cmp["t"]
    ax[0].plot(t, np.degrees(cmp["yaw_sim"]), label="simulator")
    ax[0].plot(t, np.degrees(cmp["yaw_lin"]), "--", label="linear slow loop")
    ax[1].plot(t, np.degrees(cmp["roll_sim"]), label="simulator")
    ax[1].plot(t, np.degrees(cmp["roll_lin"]), "--", label="linear slow loop")
    ax[0].set_ylabel("ψ (deg)")
    ax[1].set_ylabel("φ (deg)")
    ax[1].set_xlabel("t (s)")
    ax[0].set_title(
        f"{course_deg:g}° course change: max |Δψ| = {cmp['max_yaw_error_deg']:.3g}° "
        f"({100 * cmp['yaw_error_rel']:.2g} % of the change)"
    )
    for a in ax:
        a.legend()
        a.grid(True, alpha=0.3)
    return _save(plt, fig, p)


__all__ = ["bode_figure", "nyquist_figure", "step_figure"]
