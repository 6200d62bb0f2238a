"""Figures (matplotlib, imported lazily; the Agg backend when no display)."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np


def pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _has_display():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or os.name == "nt"


def plot_trajectory(
    traj: Any, path: Optional[str] = None, others: Sequence[Any] = (), title: str = ""
):
    """Heading (with reference and command), roll, deflections and u_c against time.

    Parameters
    ----------
    traj : Trajectory
        The run to draw.
    path : str, optional
        Write the figure there (PNG, PDF, …) and close it.
    others : sequence of Trajectory, optional
        More runs drawn on the same axes (e.g. the baseline), dashed.
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    plt = pyplot()
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for i, tr in enumerate([traj, *others]):
        ls = "-" if i == 0 else "--"
        lab = tr.controller
        ax[0].plot(tr.t, np.degrees(tr.yaw), ls, label=f"ψ {lab}")
        ax[1].plot(tr.t, np.degrees(tr.roll), ls, label=f"φ {lab}")
        ax[2].plot(tr.t, np.degrees(tr.delta[:, 0]), ls, label=f"δ_R {lab}")
        ax[2].plot(tr.t, np.degrees(tr.delta[:, 1]), ls, label=f"δ_A {lab}")
        # u_c of every substep when the run kept its fast log; else each tick's first
        # (under the zero-order hold the peak of its spike), and the label says so
        t_u, u, what = (
            (tr.fast.t, tr.fast.u_c, "")
            if tr.fast is not None
            else (tr.t, tr.u_c, ", first substep of each tick")
        )
        ax[3].plot(t_u, u[:, 0], ls, label=f"u_c,R {lab}{what}")
        ax[3].plot(t_u, u[:, 1], ls, label=f"u_c,A {lab}{what}")
    ax[0].plot(traj.t, np.degrees(traj.yaw_ref), ":", color="k", label="ψ_d (reference)")
    ax[0].axhline(traj.course_deg, color="grey", lw=0.8, label="ψ_c (command)")
    ax[0].set_ylabel("heading (deg)")
    ax[1].set_ylabel("roll (deg)")
    ax[2].set_ylabel("deflection (deg)")
    ax[3].set_ylabel("servo command u_c")
    ax[3].set_xlabel("time (s)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


__all__ = ["plot_trajectory"]
