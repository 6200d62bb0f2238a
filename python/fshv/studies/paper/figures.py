"""The study's figures: Figs. 3–12 as in the paper, a track, the sea, the paper gains, the poles."""

from __future__ import annotations

import math
import os
from typing import Any, Callable, List, Sequence, Tuple

import numpy as np

from ... import _core
from ..._util.plotting import pyplot
from ...model.presets import (
    PAPER_WAVE_DIRECTION_DEG,
)
from ...simulator import Trajectory
from .cases import CASES, CONTROLLERS, FAST_WINDOW_S, LABELS, PLANTS, SHORT, STYLE, SURFACES, Case
from .measures import sea_check
from .result import Study


def _save(fig: Any, study: Study, name: str) -> str:
    path = os.path.join(study.out_dir, name)
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return name


#: The paper's figure number of the roll/yaw angle figure of each course (+4: its time scales).
FIG_NUMBER = {(-30.0, "roll"): 3, (-30.0, "yaw"): 4, (60.0, "roll"): 5, (60.0, "yaw"): 6}


def _finish(fig: Any, axes: Sequence[Any], study: Study, title: str, name: str) -> str:
    """Grid and legend on every axis, the title, and the PNG written."""
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, study, name)


def _pair(study: Study, case: Case) -> List[Tuple[str, Trajectory]]:
    return [(ctl, study.runs[(case.key, ctl)]) for ctl in CONTROLLERS]


def _angle_figures(study: Study) -> List[str]:
    """Figs. 3–6: roll (3, 5) and yaw (4, 6) angle and rate, proposed vs standard."""
    plt = pyplot()
    out = []
    for case in CASES:
        for what in ("roll", "yaw"):
            fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
            for ctl, tr in _pair(study, case):
                angle, rate = (tr.roll, tr.roll_rate) if what == "roll" else (tr.yaw, tr.yaw_rate)
                ax[0].plot(tr.t, np.degrees(angle), label=LABELS[ctl], **STYLE[ctl])
                ax[1].plot(tr.t, np.degrees(rate), label=LABELS[ctl], **STYLE[ctl])
            sym = "φ" if what == "roll" else "ψ"
            rsym = "p" if what == "roll" else "r"
            if what == "yaw":
                tr = study.runs[(case.key, "rise_dob")]
                ax[0].plot(
                    tr.t, np.degrees(tr.yaw_ref), ":", color="k", lw=1, label="ψ_d (reference)"
                )
                ax[0].axhline(case.course_deg, color="grey", lw=0.7, label="ψ_c (command)")
            ax[0].set_ylabel(f"{what} angle {sym} (deg)")
            ax[1].set_ylabel(f"{what} rate {rsym} (deg/s)")
            ax[1].set_xlabel("time (s)")
            n = FIG_NUMBER[(case.course_deg, what)]
            out.append(
                _finish(
                    fig, ax, study, f"Fig. {n}: {what} dynamics, {case.title}", _fig(what, case)
                )
            )
    return out


def _time_scale_figures(study: Study) -> List[str]:
    """Figs. 7–10: the slow (vessel, s) and fast (servo, ms, fast-rate log) time scales."""
    plt = pyplot()
    out = []
    for case in CASES:
        for what, surface in (("roll", 1), ("yaw", 0)):
            fig, (ax_s, ax_f) = plt.subplots(2, 1, figsize=(8, 6.5))
            for ctl, tr in _pair(study, case):
                angle = tr.roll if what == "roll" else tr.yaw
                ax_s.plot(tr.t, np.degrees(angle), label=LABELS[ctl], **STYLE[ctl])
                f = tr.fast
                m = study.simulators[(case.key, ctl)].fast_substeps
                # the window, or the whole run when it is shorter
                k = min(int(round(FAST_WINDOW_S / float(f.t[1] - f.t[0]))) + 1, len(f.t))
                cmd = np.repeat(tr.delta_cmd[:, surface], m)[:k]
                k = min(k, len(cmd))
                ax_f.plot(
                    f.t[:k] * 1e3,
                    np.degrees(f.delta[:k, surface]),
                    label=f"δ {SHORT[ctl]}",
                    **STYLE[ctl],
                )
                ax_f.plot(
                    f.t[:k] * 1e3,
                    np.degrees(cmd),
                    color=STYLE[ctl]["color"],
                    ls=":",
                    lw=1,
                    label=f"δ_cmd {SHORT[ctl]}",
                )
            tr = study.runs[(case.key, "rise_dob")]
            ts = study.metrics[case.key]["rise_dob"]["settling_time_s"]
            if math.isfinite(ts):
                y = float(
                    np.degrees((tr.roll if what == "roll" else tr.yaw)[np.searchsorted(tr.t, ts)])
                )
                ax_s.annotate(
                    f"proposed settled (|ψ_c − ψ| < {_core.SETTLING_BAND_DEG:g}°): {ts:.1f} s",
                    xy=(ts, y),
                    xytext=(0.4, 0.06 if what == "roll" else 0.45),
                    textcoords="axes fraction",
                    arrowprops=dict(arrowstyle="->"),
                    fontsize=8,
                    bbox=dict(boxstyle="round", fc="white", alpha=0.8),
                )
            lag = study.servo_lag_s[case.key][SURFACES[surface]]
            f = tr.fast
            t_mark = 0.6 * FAST_WINDOW_S
            j = min(int(round(t_mark / float(f.t[1] - f.t[0]))), len(f.t) - 1)
            yv = float(np.degrees(f.delta[j, surface]))
            ax_f.annotate(
                "",
                xy=(t_mark * 1e3, yv),
                xytext=((t_mark - lag) * 1e3, yv),
                arrowprops=dict(arrowstyle="<->", color="k"),
            )
            ax_f.text(
                (t_mark - lag) * 1e3,
                yv,
                f" servo lag {lag * 1e3:.1f} ms  ",
                ha="right",
                va="center",
                fontsize=8,
            )
            name = "roll φ" if what == "roll" else "heading ψ"
            ax_s.set_ylabel(f"{name} (deg)")
            ax_s.set_xlabel("slow time scale: time (s)")
            ax_f.set_ylabel(f"{SURFACES[surface]} deflection (deg)")
            ax_f.set_xlabel(
                f"fast time scale: time (ms), fast-rate log (T_f = {float(f.t[1] - f.t[0]) * 1e3:g} ms)"
            )
            n = FIG_NUMBER[(case.course_deg, what)] + 4
            title = f"Fig. {n}: {what} response on two time scales, {case.title}"
            out.append(
                _finish(
                    fig, (ax_s, ax_f), study, title, f"fig{n:02d}_timescales_{what}_{case.key}.png"
                )
            )
    return out


def _control_figures(study: Study) -> List[str]:
    """Figs. 11, 12: the composite control input u_c per surface (fast-rate log)."""
    plt = pyplot()
    out = []
    for case in CASES:
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for ctl, tr in _pair(study, case):
            f = tr.fast
            step = max(1, len(f.t) // 20000)
            for i in range(2):
                ax[i].plot(f.t[::step], f.u_c[::step, i], label=LABELS[ctl], **STYLE[ctl])
        for i, s in enumerate(SURFACES):
            ax[i].set_ylabel(f"u_c, {s} (servo command)")
        ax[1].set_xlabel("time (s)")
        n = 11 if case.course_deg < 0 else 12
        out.append(
            _finish(
                fig,
                ax,
                study,
                f"Fig. {n}: composite control input u_c, {case.title}",
                f"fig{n:02d}_control_{case.key}.png",
            )
        )
    return out


def _track_figure(study: Study) -> List[str]:
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 5))
    for a, plant in zip(ax, PLANTS):
        for case in CASES:
            if case.plant != plant:
                continue
            for ctl, tr in _pair(study, case):
                a.plot(tr.east, tr.north, label=f"{case.course_deg:g}°, {SHORT[ctl]}", **STYLE[ctl])
        a.set_xlabel("east Y (m)")
        a.set_ylabel("north X (m)")
        a.set_aspect("equal", adjustable="datalim")
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
        a.set_title(f"{plant} plant", fontsize=10)
    fig.suptitle(
        f"Tracks (waves travel towards {PAPER_WAVE_DIRECTION_DEG:g}° from north)", fontsize=10
    )
    fig.tight_layout()
    return [_save(fig, study, "track.png")]


def _wave_figure(study: Study) -> List[str]:
    plt = pyplot()
    sc = sea_check(study.sea)
    t = np.linspace(0.0, study.duration, 3001)
    zeta = study.sea.elevation(t)
    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    ax[0].plot(t, zeta, lw=0.8)
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("elevation ζ at the origin (m)")
    ax[0].set_title(
        f"Hs = {study.sea.hs:g} m ITTC sea, {len(study.sea)} components (seed {study.seed})",
        fontsize=10,
    )
    ax[1].plot(sc["grid"], sc["s_grid"], "k-", lw=1, label="target S(ω), ITTC")
    ax[1].plot(sc["omega"], sc["density"], "o", ms=3, label="components a_j²/(2Δω_j)")
    ax[1].set_xlim(0, min(4.0, float(sc["omega"][-1]) * 1.2))
    ax[1].set_xlabel("wave frequency ω (rad/s)")
    ax[1].set_ylabel("spectral density (m²·s)")
    cum_s = np.concatenate(
        [[0.0], np.cumsum(0.5 * (sc["s_grid"][1:] + sc["s_grid"][:-1]) * np.diff(sc["grid"]))]
    )
    ax[2].plot(sc["grid"], cum_s, "k-", lw=1, label="∫₀^ω S")
    ax[2].step(sc["omega"], np.cumsum(sc["energy"]), where="post", label="Σ a_j²/2, ω_j ≤ ω")
    ax[2].set_xlim(ax[1].get_xlim())
    ax[2].set_xlabel("wave frequency ω (rad/s)")
    ax[2].set_ylabel("cumulative energy (m²)")
    ax[2].set_title(
        f"equal energy per band: Hs(components) = {sc['hs_components']:.4f} m, Hs(spectrum) = {sc['hs_spectrum']:.4f} m",
        fontsize=9,
    )
    for a in ax:
        a.grid(alpha=0.3)
    ax[1].legend(fontsize=8)
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    return [_save(fig, study, "waves.png")]


def _paper_gains_figure(study: Study) -> List[str]:
    """Eq. (79)'s gains diverge: roll, heading and deflections until they do."""
    plt = pyplot()
    tr = study.paper_gains["course+60_sea"]
    ref = study.default_gains_ref["course+60_sea"]
    t_end = (tr.diverged_at or study.duration) * 1.5
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for lab, x, sty in (
        ("paper gains, eq. (79)", tr, dict(color="C1", lw=1.3)),
        ("default gains", ref, dict(color="C0", lw=1, ls="--")),
    ):
        k = x.t <= t_end
        ax[0].plot(x.t[k], np.degrees(x.roll[k]), label=lab, **sty)
        ax[1].plot(x.t[k], np.degrees(x.yaw[k]), label=lab, **sty)
        ax[2].plot(x.t[k], np.degrees(x.delta[k, 0]), label=f"δ_R, {lab}", **sty)
        ax[2].plot(x.t[k], np.degrees(x.delta[k, 1]), label=f"δ_A, {lab}", **{**sty, "ls": ":"})
    for a in ax:
        if tr.diverged:
            a.axvline(
                tr.diverged_at, color="r", lw=0.8, label=f"diverged at {tr.diverged_at:.2f} s"
            )
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
    ax[0].set_ylabel("roll φ (deg)")
    ax[1].set_ylabel("heading ψ (deg)")
    ax[2].set_ylabel("deflection (deg)")
    ax[2].set_xlabel("time (s)")
    why = f": {tr.diverged_reason}" if tr.diverged else ": did not diverge"
    fig.suptitle(f"Paper gains (79), proposed controller, 60° in waves{why}", fontsize=10)
    fig.tight_layout()
    return [_save(fig, study, "paper_gains.png")]


def _poles_figure(study: Study) -> List[str]:
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for a, name in zip(ax, ("default", "paper")):
        ts = study.time_scales[name]
        for key, lab, mk in (
            ("slow_poles", "slow loop, k1 = k1(0)", "o"),
            ("slow_poles_k1_max", "slow loop, k1 = k1_max", "x"),
            ("fast_poles", "fast loop (servo)", "s"),
            ("observer_poles", "observer −l", "^"),
        ):
            p = ts[key]
            a.scatter(np.maximum(np.abs(p.real), 1e-3), p.imag, marker=mk, label=lab, s=25)
        a.set_xscale("log")
        a.set_ylabel("Im s (rad/s)")
        stable = "stable" if ts["slow_stable"] else "UNSTABLE"
        a.set_title(
            f"{name} gains: separation {ts['separation']:.3g} (k1(0)), slow loop {stable}",
            fontsize=9,
        )
        a.axvline(0, color="k", lw=0.5)
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax[1].set_xlabel("|Re s| (rad/s), log scale (red circle: Re s > 0, unstable)")
    for a, name in zip(ax, ("default", "paper")):
        p = study.time_scales[name]["slow_poles"]
        bad = p.real > 0
        if np.any(bad):
            a.scatter(
                np.abs(p.real[bad]),
                p.imag[bad],
                s=90,
                facecolors="none",
                edgecolors="r",
                label="Re s > 0",
            )
            a.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(
        "Closed-loop poles linearised about straight running (fshv.analysis.time_scales)",
        fontsize=10,
    )
    fig.tight_layout()
    return [_save(fig, study, "time_scales.png")]


FIGURE_MAKERS: Tuple[Tuple[str, Callable[[Study], List[str]]], ...] = (
    ("3-6 angles", _angle_figures),
    ("7-10 time scales", _time_scale_figures),
    ("11-12 control", _control_figures),
    ("track", _track_figure),
    ("waves", _wave_figure),
    ("paper gains", _paper_gains_figure),
    ("poles", _poles_figure),
)


def _fig(what: str, case: Case) -> str:
    """File name of Fig. 3–6 for a case."""
    return f"fig{FIG_NUMBER[(case.course_deg, what)]:02d}_{what}_{case.key}.png"
