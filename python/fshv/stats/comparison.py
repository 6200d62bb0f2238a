"""Verdicts with confidence (``fshv.stats``; its :func:`compare` is ``fshv.compare``):
two controllers on the same draws, paired statistics.

:func:`compare` runs two :class:`~fshv.Simulator` s through :func:`~fshv.monte_carlo`
with the same ``seed``, sea and uncertainty: run ``i`` of both draws the same sea state,
wave phases, relative plant perturbation and servo disturbance (common random numbers),
so the per-run differences ``a − b`` carry no sea-to-sea scatter. :func:`paired` gives,
for one metric, the mean and median of those differences with bootstrap 95 % confidence
intervals, a p-value and the fraction of draws in which ``a`` is better;
:func:`verdict` turns a confidence interval into ``"holds"``, ``"does not hold"`` or
``"undecided"`` for a claimed direction.

Statistics (all of one pair set, ``d = a − b``):

- pairs in which either value is NaN or either run diverged are left out of ``d`` and
  counted in ``n_excluded`` (a diverged run's metrics are those of its truncated log, not
  comparable); ``n`` is the pairs used. A run that never settled is not NaN here: it
  counts as settling at the end of its run (:func:`compare_results`, a lower bound);
- ``ci_low``/``ci_high``: ``scipy.stats.bootstrap`` of the mean of ``d`` (resampling the
  pairs, BCa, ``n_boot`` resamples, seeded); ``median_ci_low``/``median_ci_high`` the same
  for the median with the percentile method (BCa's jackknife is unreliable for the
  median of tied data). All ``d`` equal (e.g. a controller against itself): the interval
  is that value exactly;
- ``p_value`` (two-sided, H0: the differences are symmetric about 0): Wilcoxon's
  signed-rank test (``scipy.stats.wilcoxon``, zeros dropped) when at least
  :data:`WILCOXON_MIN` differences are non-zero, else the exact sign test
  (``scipy.stats.binomtest`` on the signs of the non-zero ones); 1 when every difference
  is 0;
- ``frac_a_better``: over every pair whose outcome is known, the fraction in which ``a``
  is better by :func:`better` of the metric; a pair where only one run diverged counts
  for the other controller, both diverged is a tie, ties count for neither
  (``frac_tied``). ``n_diverged_a``, ``n_diverged_b``: diverged runs of each.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from .._util.checks import plain_values
from ..batch.montecarlo import MonteCarloResult, SeaDistribution, Uncertainty, monte_carlo
from ..manoeuvres import Suite
from ..simulator import METRIC_NAMES, Simulator
from .paired import (  # noqa: F401  (the statistics' names stay importable from here)
    BETTER_RULES,
    DOES_NOT_HOLD,
    HOLDS,
    N_BOOT,
    UNDECIDED,
    WILCOXON_MIN,
    Paired,
    _bootstrap_ci,
    _direction,
    _p_value,
    _scipy_stats,
    better,
    combine,
    paired,
    verdict,
)

TABLE_COLUMNS = ("mean_diff", "ci_low", "ci_high", "median_diff", "p_value", "frac_a_better")


class Comparison:
    """Two controllers on the same draws: ``a``, ``b`` (their
    :class:`~fshv.MonteCarloResult`), ``paired[metric]`` (:class:`Paired`)."""

    def __init__(
        self,
        a: MonteCarloResult,
        b: MonteCarloResult,
        paired_: Dict[str, Paired],
        divergence: Paired,
    ):
        self.a, self.b, self.paired = a, b, paired_
        #: The diverged flags (0/1) paired over every draw: a − b > 0 when a diverges more.
        self.divergence = divergence

    def verdict(self, metrics: Any, claim: str = "a_better") -> str:
        """The verdict of a claim about one metric, or about several (:func:`combine`).

        Diverged runs are left out of the metrics' differences, so a claim that ``a`` is
        better also does not hold when ``a`` diverges significantly more often than ``b``
        (the interval of the paired diverged flags lies above 0).

        Parameters
        ----------
        metrics : str or sequence of str
            Compared metric(s).
        claim : {"a_better", "a_lower", "a_higher"}, optional
            The claimed direction of a against b.

        Returns
        -------
        str
            ``"holds"``, ``"does not hold"`` or ``"undecided"``.

        Raises
        ------
        KeyError
            A metric that was not compared.
        """
        names = [metrics] if isinstance(metrics, str) else list(metrics)
        missing = [m for m in names if m not in self.paired]
        if missing:
            raise KeyError(
                f"not compared: {', '.join(missing)}; compared: {', '.join(self.paired)}"
            )
        v = combine([self.paired[m].verdict(claim) for m in names])
        if claim == "a_better" and self.divergence.verdict("a_lower") == DOES_NOT_HOLD:
            return DOES_NOT_HOLD  # a diverges significantly more often than b
        return v

    def rows(self) -> List[Dict[str, Any]]:
        """One dict per metric: every :class:`Paired` field and its verdict (a better)."""
        out = []
        for m, p in self.paired.items():
            row = asdict(p)
            row["verdict"] = self.verdict(m) if p.better is not None else ""
            out.append(row)
        return out

    def to_pandas(self):
        """:meth:`rows` as a DataFrame indexed by metric (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("Comparison.to_pandas() needs pandas: pip install pandas") from None
        return pd.DataFrame(self.rows()).set_index("metric")

    def table(self) -> str:
        """A text table: the ``TABLE_COLUMNS``, pairs used, diverged runs, verdict."""
        w = max([len(m) for m in self.paired] + [6]) + 2
        head = f"{'metric':<{w}}" + "".join(f"{c:>14}" for c in TABLE_COLUMNS)
        lines = [
            f"a = {self.a.controller}, b = {self.b.controller}: differences a - b on {len(self.a)} "
            f"common draws; diverged runs {self.a.n_diverged} / {self.b.n_diverged}"
        ]
        lines.append(head + f"{'n':>6}{'excl':>6}{'div a/b':>9}  verdict (a better)")
        for r in self.rows():
            cells = "".join(f"{r[c]:>14.4g}" for c in TABLE_COLUMNS)
            div = f"{r['n_diverged_a']}/{r['n_diverged_b']}"
            lines.append(
                f"{r['metric']:<{w}}{cells}{r['n']:>6}{r['n_excluded']:>6}{div:>9}  {r['verdict']}"
            )
        return "\n".join(lines)

    def plot(self, path: Optional[str] = None):
        """Forest plot: each metric's mean difference with its 95 % interval, as a
        percentage of b's mean over the same pairs. Saved to ``path`` if given.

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
        rows = [r for r in self.rows() if r["n"] > 0 and r["mean_b"] != 0]
        fig, ax = plt.subplots(figsize=(7, 0.45 * len(rows) + 1.5))
        for i, r in enumerate(rows):
            s = 100.0 / abs(r["mean_b"])
            ax.errorbar(
                r["mean_diff"] * s,
                i,
                xerr=[[(r["mean_diff"] - r["ci_low"]) * s], [(r["ci_high"] - r["mean_diff"]) * s]],
                fmt="o",
                color={"holds": "C2", "does not hold": "C3"}.get(r["verdict"], "C7"),
                capsize=3,
            )
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(range(len(rows)), [r["metric"] for r in rows], fontsize=8)
        ax.set_xlabel(f"mean of {self.a.controller} − {self.b.controller}, % of the latter's mean")
        ax.set_title(f"paired differences on {len(self.a)} common draws, 95 % bootstrap CI")
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=110)
        return fig

    def __repr__(self) -> str:
        return f"Comparison(a={self.a.controller!r}, b={self.b.controller!r}, runs={len(self.a)}, metrics={len(self.paired)})"


def _metric_list(metrics: Optional[Sequence[str]]) -> List[str]:
    if metrics is None:
        return [m for m in METRIC_NAMES if better(m) is not None]
    names = [metrics] if isinstance(metrics, str) else list(metrics)
    unknown = [m for m in names if m not in METRIC_NAMES and m != "diverged"]
    if unknown:
        raise ValueError(
            f"unknown metric(s) {', '.join(map(repr, unknown))}; known: {', '.join(METRIC_NAMES)}"
        )
    return names


#: Metrics that are a time until something happens, NaN when it did not within the run.
_UNTIL = ("settling_time_s",)


def _censored(metric: str, r: MonteCarloResult, diverged: np.ndarray) -> np.ndarray:
    """``metric``'s values, a run that never settled (NaN, not diverged) counted as
    settling at its end: a lower bound of its settling time, so the comparison can only
    understate that controller's disadvantage, where leaving the pair out hid it."""
    v = np.asarray(r.metrics[metric], dtype=float)
    if metric not in _UNTIL:
        return v
    return np.where(np.isnan(v) & ~diverged, np.asarray(r.metrics["duration_s"], float), v)


# what makes two batches' runs pairs: the same draws (seed, sea, uncertainty, servo
# disturbance) of the same manoeuvre; the controllers' configuration and the log's
# decimation may differ
_PAIRED_SPEC = ("course", "duration", "seed", "sea", "uncertainty", "servo_disturbance")


def _check_paired(a: MonteCarloResult, b: MonteCarloResult) -> None:
    """Refuses batches whose runs are not pairs, naming what differs."""
    for k in _PAIRED_SPEC:
        # as plain values: a store's spec comes back from JSON with lists for tuples
        va, vb = plain_values(a.spec.get(k)), plain_values(b.spec.get(k))
        if va != vb:
            raise ValueError(
                f"a and b were not run on the same draws: {k} = {va!r} in a, {vb!r} in b"
            )
    if not np.array_equal(a.run_index, b.run_index):
        raise ValueError(
            f"a and b hold different runs ({len(a)} and {len(b)}; a partial store?): "
            "compare batches of the same runs"
        )
    for k in ("hs", "direction_deg", "phase_seed"):
        if k in a.params and not np.array_equal(a.params[k], b.params[k], equal_nan=True):
            raise ValueError(f"a and b were not run on the same draws: their {k} differ")


def compare_results(
    a: MonteCarloResult,
    b: MonteCarloResult,
    metrics: Optional[Sequence[str]] = None,
    *,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> Comparison:
    """:class:`Comparison` of two batches already run on the same draws.

    Parameters
    ----------
    a, b : MonteCarloResult
        The batches: the same runs of the same manoeuvre on the same draws (course,
        duration, seed, sea, uncertainty and servo disturbance alike; the controllers
        and the log's decimation may differ).
    metrics : sequence of str, optional
        Default: every metric of ``fshv.METRIC_NAMES`` with a direction (:func:`better`).
        A run that never settled (``settling_time_s`` NaN, not diverged) counts as
        settling at its end (a lower bound); pairs with a diverged run are left out of
        every metric but ``diverged`` and count against the controller that diverged.
    n_boot : int, optional
        Bootstrap resamples.
    seed : int, optional
        Seeds the bootstrap.

    Returns
    -------
    Comparison
        The paired statistics.

    Raises
    ------
    ValueError
        The runs are not pairs (naming what differs), or an unknown metric.
    """
    names = _metric_list(metrics)
    _check_paired(a, b)
    da, db = a.metrics["diverged"] > 0, b.metrics["diverged"] > 0
    # divergence itself is compared on every pair (the other metrics leave out the pairs
    # where a run diverged, which would leave this one without any)
    div = paired("diverged", da, db, n_boot=n_boot, seed=seed)
    out = {
        m: div
        if m == "diverged"
        else paired(
            m,
            _censored(m, a, da),
            _censored(m, b, db),
            diverged_a=da,
            diverged_b=db,
            n_boot=n_boot,
            seed=seed,
        )
        for m in names
    }
    return Comparison(a, b, out, div)


def compare(
    a: Simulator,
    b: Simulator,
    n_runs: int,
    course_deg: Union[float, Suite],
    duration: Optional[float] = None,
    *,
    sea: Optional[SeaDistribution] = None,
    uncertainty: Optional[Uncertainty] = None,
    seed: int = 0,
    workers: Optional[int] = None,
    executor: Any = None,
    metrics: Optional[Sequence[str]] = None,
    n_boot: int = N_BOOT,
    progress: bool = False,
    servo_disturbance: Any = None,
) -> Comparison:
    """Runs ``a`` and ``b`` on the same ``n_runs`` draws and compares them pair by pair.

    Parameters
    ----------
    a, b : Simulator
        The two closed loops (e.g. both controllers, or two gain sets).
    n_runs, course_deg, duration
        As in :func:`~fshv.monte_carlo`: a course and a duration, or a manoeuvre suite
        and None (the pairs are then of the suite's weighted means per draw).
    sea : SeaDistribution, optional
        Drawn seas (None: calm water).
    uncertainty : Uncertainty, optional
        Drawn plants, the same relative perturbation for both.
    seed : int, optional
        Seeds the draws (both batches) and the bootstrap.
    workers : int, optional
        Threads per chunk (as in :func:`~fshv.monte_carlo`).
    executor : concurrent.futures.Executor, optional
        Where the chunks run.
    metrics : sequence of str, optional
        Default: every metric with a direction (:func:`better`).
    n_boot : int, optional
        Bootstrap resamples.
    progress : bool, optional
        Progress bars of the two batches.
    servo_disturbance : pair of float or dict, optional
        As in :func:`~fshv.monte_carlo`.

    Returns
    -------
    Comparison
        ``paired[metric]`` with ``mean_diff`` (a − b), ``ci_low``, ``ci_high``,
        ``median_diff``, ``p_value``, ``frac_a_better``, ``n``, ``n_excluded``, …

    Raises
    ------
    TypeError
        ``a`` or ``b`` not a Simulator.
    ValueError
        An unknown metric, or a draw argument out of range.

    Examples
    --------
    >>> import fshv
    >>> c = fshv.compare(fshv.Simulator(), fshv.Simulator(), 8, 30.0, 2.0, n_boot=200)
    >>> c.paired["rms_roll_deg"].mean_diff, c.verdict("rms_roll_deg")
    (0.0, 'undecided')
    """
    for name, sim in (("a", a), ("b", b)):
        if not isinstance(sim, Simulator):
            raise TypeError(f"{name} must be a fshv.Simulator, got {type(sim).__name__}")
    names = _metric_list(metrics)
    kw = dict(
        sea=sea,
        uncertainty=uncertainty,
        seed=seed,
        workers=workers,
        executor=executor,
        progress=progress,
        servo_disturbance=servo_disturbance,
    )
    ra = monte_carlo(n_runs, course_deg, duration, simulator=a, **kw)
    rb = monte_carlo(n_runs, course_deg, duration, simulator=b, **kw)
    return compare_results(ra, rb, names, n_boot=n_boot, seed=seed)


__all__ = [
    "compare",
    "compare_results",
    "paired",
    "verdict",
    "combine",
    "better",
    "Comparison",
    "Paired",
    "BETTER_RULES",
    "WILCOXON_MIN",
    "HOLDS",
    "DOES_NOT_HOLD",
    "UNDECIDED",
]
