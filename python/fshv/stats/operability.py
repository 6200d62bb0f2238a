"""Operability: the fraction of runs meeting every criterion, per sea state and heading.

Relative wave heading β (the seakeeping convention): 0° = following seas, 90° = beam seas
from starboard, 180° = head seas, 270° = beam seas from port. MODEL.md §8's μ is the
direction the waves travel *towards* (from north towards east), and a vessel on heading ψ
has starboard at ψ + 90°. Waves from starboard travel towards ψ − 90°, following seas
towards ψ, head seas towards ψ + 180°, so

    μ = ψ − β  (mod 360°),

with ψ the commanded course ``course_deg`` (the heading the run ends on; runs start at
ψ = 0, so ``course_deg = 0`` is pure course keeping). In MODEL.md §8 a long-crested sea
enters through s_j = sin(μ − ψ) = −sin β: beam seas excite the most, head and following
seas none (tests/test_stats.py checks beam seas roll more than head seas).
"""

from __future__ import annotations

import math
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .._util.checks import finite, real
from .._util.progress import Progress
from ..batch.montecarlo import MonteCarloResult, SeaDistribution, Uncertainty, monte_carlo
from ..manoeuvres import Suite
from ..simulator import METRIC_NAMES, Simulator


def wave_direction_deg(course_deg: float, wave_heading_deg: float) -> float:
    """The direction the waves travel towards (MODEL.md §8's μ), deg in [0, 360).

    Parameters
    ----------
    course_deg : float
        The vessel's heading ψ, deg.
    wave_heading_deg : float
        Relative heading β: 0 following, 90 beam from starboard, 180 head seas.

    Returns
    -------
    float
        μ = ψ − β mod 360.

    Examples
    --------
    >>> wave_direction_deg(0, 0), wave_direction_deg(0, 90), wave_direction_deg(0, 180)
    (0.0, 270.0, 180.0)
    """
    return float((course_deg - wave_heading_deg) % 360.0)


class Operability:
    """:func:`operability`'s result: ``fraction`` (len(hs), len(wave_heading_deg)), the
    fraction of runs meeting every criterion; ``fraction_by_criterion[metric]`` the same
    per criterion; ``results[(i, j)]`` each cell's :class:`~fshv.MonteCarloResult`."""

    def __init__(self, hs, headings, criteria, fraction, by_criterion, results, course_deg):
        self.hs, self.wave_heading_deg, self.criteria = hs, headings, criteria
        self.fraction, self.fraction_by_criterion = fraction, by_criterion
        self.results: Dict[Tuple[int, int], MonteCarloResult] = results
        self.course_deg = course_deg

    def table(self):
        """``fraction`` as a DataFrame: rows Hs (m), columns relative heading (deg)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("Operability.table() needs pandas: pip install pandas") from None
        return pd.DataFrame(
            self.fraction,
            index=pd.Index(self.hs, name="hs_m"),
            columns=pd.Index(self.wave_heading_deg, name="wave_heading_deg"),
        )

    def plot(self, path: Optional[str] = None):
        """Polar operability plot: angle = relative heading (head seas up, starboard beam
        seas right), radius = Hs, colour = fraction operable. Saved to ``path`` if given.

        Parameters
        ----------
        path : str, optional
            Where to save the figure (PNG).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from .._util.plotting import pyplot

        plt = pyplot()
        fig = plt.figure(figsize=(5.6, 5.2))
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("S")  # following seas (0°) down, head seas (180°) up
        ax.set_theta_direction(1)  # counter-clockwise from below: 90° (starboard) on the right
        edges = _edges(np.asarray(self.wave_heading_deg, float), wrap=True)
        k = 12  # each sector drawn as 12 thin ones, so that its edges follow the circle
        fine = [np.linspace(a, b, k, endpoint=False) for a, b in zip(edges[:-1], edges[1:])]
        th = np.radians(np.concatenate([*fine, edges[-1:]]))
        r = _edges(np.asarray(self.hs, float), wrap=False)
        values = np.repeat(self.fraction, k, axis=1)
        mesh = ax.pcolormesh(th, r, values, vmin=0.0, vmax=1.0, cmap="RdYlGn", shading="flat")
        fig.colorbar(mesh, ax=ax, pad=0.1, label="fraction of runs meeting every criterion")
        crit = ", ".join(f"{k} ≤ {v:g}" for k, v in self.criteria.items())
        task = "suite" if math.isnan(self.course_deg) else f"course {self.course_deg:g}°"
        ax.set_title(f"operability, {task}\n{crit}", fontsize=9)
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=110)
        return fig

    def __repr__(self) -> str:
        return f"Operability(hs={list(self.hs)}, wave_heading_deg={list(self.wave_heading_deg)})"


def _edges(c: np.ndarray, wrap: bool) -> np.ndarray:
    """Cell edges around centres ``c`` (angles: sectors split halfway, a lone one ±15°)."""
    if len(c) == 1:
        w = 15.0 if wrap else max(0.25 * abs(c[0]), 0.1)
        return np.array([c[0] - w, c[0] + w])
    mid = 0.5 * (c[1:] + c[:-1])
    lo, hi = c[0] - (mid[0] - c[0]), c[-1] + (c[-1] - mid[-1])
    if wrap and hi - lo > 360.0:
        # the end sectors would overlap round the circle: split the gap between the
        # last heading and the first one (360° on) halfway instead
        gap = c[0] + 360.0 - c[-1]
        lo, hi = c[0] - 0.5 * gap, c[-1] + 0.5 * gap
    return np.concatenate([[lo if wrap else max(lo, 0.0)], mid, [hi]])


def _values(name: str, values: Any, positive: bool) -> Tuple[float, ...]:
    if not isinstance(values, Iterable) or isinstance(values, (str, bytes)):
        raise TypeError(f"{name} must be a sequence of numbers, got {values!r}")
    out = tuple(real(f"{name}[{i}]", v) for i, v in enumerate(values))
    if not out:
        raise ValueError(f"{name} must not be empty")
    for v in out:
        if not math.isfinite(v) or (positive and v < 0.0):
            raise ValueError(
                f"invalid {name} entry {v}: must be finite{' and >= 0' if positive else ''}"
            )
    # the map's rings and sectors are drawn between neighbours: in order, each once
    for a, b in zip(out, out[1:]):
        if not b > a:
            raise ValueError(f"invalid {name} = {list(out)}: must be strictly increasing")
    if not positive and out[-1] - out[0] >= 360.0:
        raise ValueError(f"invalid {name} = {list(out)}: must span less than 360 deg")
    return out


def _cell_sea(
    sea: Optional[SeaDistribution], spectrum: Optional[str], n_components: Optional[int]
) -> SeaDistribution:
    """The sea every cell takes, its Hs and direction aside."""
    given = {
        k: v for k, v in (("spectrum", spectrum), ("n_components", n_components)) if v is not None
    }
    if sea is None:
        return SeaDistribution(**given)
    if not isinstance(sea, SeaDistribution):
        raise TypeError(f"sea must be a fshv.SeaDistribution or None, got {type(sea).__name__}")
    if given:
        raise ValueError(
            f"operability takes {' and '.join(given)} from sea when it is given: "
            "set them there (sea.replace(...))"
        )
    return sea


def operability(
    simulator: Simulator,
    hs: Sequence[float],
    wave_heading_deg: Sequence[float],
    criteria: Mapping[str, float],
    *,
    n_runs: int = 32,
    course_deg: Union[float, Suite] = 0.0,
    duration: Optional[float] = 60.0,
    seed: int = 0,
    workers: Optional[int] = None,
    executor: Any = None,
    uncertainty: Optional[Uncertainty] = None,
    spectrum: Optional[str] = None,
    n_components: Optional[int] = None,
    progress: bool = False,
    sea: Optional[SeaDistribution] = None,
    servo_disturbance: Any = None,
) -> Operability:
    """The fraction of runs meeting every criterion in seas of each Hs at each heading.

    Parameters
    ----------
    simulator : Simulator
        The closed loop.
    hs : sequence of float
        Significant wave heights, m.
    wave_heading_deg : sequence of float
        Relative wave headings β, deg (module docstring: 0 following, 90 beam seas from
        starboard, 180 head seas).
    criteria : dict
        ``{metric: maximum}``: a run is operable when every metric is at most its maximum
        (a NaN value or a diverged run fails).
    n_runs : int, optional
        Runs per cell (the same seed in every cell: the same phases and plants).
    course_deg : float or fshv.manoeuvres.Suite, optional
        The course command, deg (0: course keeping); β is relative to it. Or a
        manoeuvre suite: every item of a cell runs with the cell's β relative to the
        course it ends on, and the criteria apply to the suite's weighted means.
    duration : float, optional
        Simulated time per run, s (ignored with a suite: its items have theirs).
    seed : int, optional
        Seeds the draws.
    workers, executor
        As in :func:`~fshv.monte_carlo`.
    uncertainty : Uncertainty, optional
        Drawn plants.
    spectrum : {"ittc", "jonswap"}, optional
        The sea spectrum (default ``SeaDistribution()``'s, ITTC).
    n_components : int, optional
        Wave components per run (default ``SeaDistribution()``'s, 50).
    progress : bool, optional
        A progress bar over the cells.
    sea : SeaDistribution, optional
        The cells' sea but for its Hs and direction, which each cell sets: its spectrum,
        components, spreading and swell (e.g. a :class:`~fshv.Scenario`'s ``sea``); not
        with ``spectrum`` or ``n_components``, which it holds.
    servo_disturbance : pair of float or dict, optional
        The servo disturbance d2 of every run, as in :func:`~fshv.monte_carlo`.

    Returns
    -------
    Operability
        ``fraction`` of shape (len(hs), len(wave_heading_deg)), ``table()``, ``plot()``.

    Raises
    ------
    ValueError
        Empty or non-finite ``hs``/``wave_heading_deg``, negative Hs, no criteria, a
        criterion naming an unknown metric, or ``sea`` with ``spectrum`` or
        ``n_components``.
    """
    if not isinstance(simulator, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(simulator).__name__}")
    template = _cell_sea(sea, spectrum, n_components)
    hs_v = _values("hs", hs, positive=True)
    head_v = _values("wave_heading_deg", wave_heading_deg, positive=False)
    if not isinstance(criteria, Mapping):
        raise TypeError(f"criteria must be a dict {{metric: maximum}}, got {criteria!r}")
    crit = {str(k): real(f"criteria[{k!r}]", v) for k, v in criteria.items()}
    if not crit:
        raise ValueError("criteria must name at least one metric and its maximum")
    for k, top in crit.items():
        if not math.isfinite(top):
            # x <= NaN is never true: every run would be inoperable
            raise ValueError(f"invalid criterion {k} = {top}: the maximum must be finite")
    unknown = [k for k in crit if k not in METRIC_NAMES]
    if unknown:
        raise ValueError(
            f"unknown criterion metric(s) {', '.join(map(repr, unknown))}; known: {', '.join(METRIC_NAMES)}"
        )
    suite = course_deg if isinstance(course_deg, Suite) else None
    if suite is None:
        # checked here: the cells' wave directions are computed from it before any batch
        course_deg = finite("course_deg", course_deg, "deg")
    shape = (len(hs_v), len(head_v))
    frac = np.zeros(shape)
    by = {k: np.zeros(shape) for k in crit}
    results: Dict[Tuple[int, int], MonteCarloResult] = {}
    bar = Progress(
        shape[0] * shape[1], progress, unit="cell", desc=f"operability {simulator.controller}"
    )
    try:
        for i, h in enumerate(hs_v):
            for j, beta in enumerate(head_v):
                if suite is not None:
                    # each item fixes its own direction (β relative to its course)
                    task, length, direction = suite.with_wave_heading(beta), None, 0.0
                else:
                    task, length = course_deg, duration
                    direction = wave_direction_deg(course_deg, beta)
                r = monte_carlo(
                    n_runs,
                    task,
                    length,
                    sea=template.replace(hs=h, direction_deg=direction),
                    uncertainty=uncertainty,
                    servo_disturbance=servo_disturbance,
                    simulator=simulator,
                    seed=seed,
                    workers=workers,
                    executor=executor,
                    progress=False,
                )
                alive = r.metrics["diverged"] == 0
                ok = alive.copy()
                for k, top in crit.items():
                    meets = alive & (np.nan_to_num(r.metrics[k], nan=np.inf) <= top)
                    by[k][i, j] = float(np.mean(meets)) if len(r) else math.nan
                    ok &= meets
                frac[i, j] = float(np.mean(ok)) if len(r) else math.nan
                results[(i, j)] = r
                bar.step(f"Hs {h:g} m, {beta:g}°")
    finally:
        bar.close()
    # a suite has no one course: NaN, and the plot says "suite"
    course = math.nan if suite is not None else float(course_deg)
    return Operability(hs_v, head_v, crit, frac, by, results, course)


__all__ = ["operability", "Operability", "wave_direction_deg"]
