"""The result of a Monte Carlo batch over a manoeuvre suite (:class:`SuiteResult`): one
:class:`MonteCarloResult` per item on the same draws, and the suite's weighted means.

It has the interface the statistics and the tuner read of a batch (``metrics``,
``n_diverged``, ``spec``, ``params``, ``run_index``, ``controller``, ``len``), so
:func:`fshv.compare` pairs two of them and :class:`fshv.tuning.Statistic` scores one, on
the weighted means.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ..manoeuvres import Suite
from ..simulator import METRIC_NAMES, Trajectory
from .result import MAIN_METRICS, MonteCarloResult, summarise


class SuiteResult:
    """Every draw of a batch run on every item of a suite.

    ``items[name]`` is the item's :class:`MonteCarloResult` (run ``i`` of each item has
    draw ``i``'s Hs, phases, plant and noise); ``weights[name]`` are the suite's
    normalised weights. ``metrics[m]`` is metric ``m`` of the whole suite, per draw
    (:func:`suite_metric` says how each is combined): a peak (``max_*``) and a share of
    the substeps at a stop or a rate limit (``*_fraction_*``) are the worst item's, so
    that a bound on them bounds every item; counts and ``duration_s`` add up; the
    settling time is the weighted mean over the items that turn (NaN for a suite
    without one, NaN where one never settled); every other metric (the rms values,
    ``koyama_cost``, …) is the weighted mean. ``metrics["diverged"]`` is 1 for a draw on
    which some item diverged.

    Examples
    --------
    >>> import fshv
    >>> from fshv.manoeuvres import Manoeuvre, Suite
    >>> s = Suite([Manoeuvre("keep", 5.0, wave_heading_deg=90.0), Manoeuvre("turn", 5.0, course_deg=20.0)])
    >>> r = fshv.monte_carlo(4, s, sea=fshv.SeaDistribution(hs=1.0), progress=False)
    >>> len(r), r.names
    (4, ('keep', 'turn'))
    """

    def __init__(
        self,
        suite: Suite,
        items: Dict[str, MonteCarloResult],
        sea: Optional[Dict[str, Any]] = None,
    ) -> None:
        self.suite = suite
        self.items = dict(items)
        self.names = suite.names
        self.weights = dict(zip(suite.names, suite.weights))
        first = self.items[self.names[0]]
        for name, r in self.items.items():
            if not np.array_equal(r.run_index, first.run_index):
                raise ValueError(f"item {name!r} holds other runs than {self.names[0]!r}")
        self.run_index = first.run_index
        self.simulator = first.simulator
        self.metrics = self._weighted()
        # the draw's own parameters: an item that takes the draw's wave direction
        # (course keeping fixes its own), else the first
        own = [m.name for m in suite if m.wave_heading_deg is None]
        self.params = self.items[own[0] if own else self.names[0]].params
        spec = first.spec
        self.spec = {
            "course": suite.to_dict(),
            "duration": suite.simulated_s,
            # the caller's sea (a course-keeping item's spec has its own, fixed direction)
            "sea": sea,
            **{k: spec.get(k) for k in ("seed", "uncertainty", "servo_disturbance")},
            "items": {n: r.spec for n, r in self.items.items()},
        }

    def _weighted(self) -> Dict[str, np.ndarray]:
        out: Dict[str, np.ndarray] = {}
        turning = [m.name for m in self.suite if m.kind != "course_keeping"]
        for m in METRIC_NAMES:
            values = {n: np.asarray(r.metrics[m], dtype=float) for n, r in self.items.items()}
            out[m] = suite_metric(m, values, self.weights, turning)
        div = np.zeros(len(self.run_index), dtype=bool)
        for r in self.items.values():
            div |= np.asarray(r.metrics["diverged"]) > 0
        out["diverged"] = div.astype(float)
        return out

    def __len__(self) -> int:
        return len(self.run_index)

    @property
    def n_diverged(self) -> int:
        """Draws on which at least one item diverged."""
        return int(np.sum(self.metrics["diverged"] > 0))

    @property
    def controller(self) -> str:
        return self.simulator.controller

    def item(self, name: str) -> MonteCarloResult:
        """Item ``name``'s batch (KeyError naming the items otherwise)."""
        if name not in self.items:
            raise KeyError(f"no item {name!r}; the suite has {', '.join(self.names)}")
        return self.items[name]

    def replay(self, i: int, item: Optional[str] = None, **run_options: Any) -> Trajectory:
        """Draw ``i`` of item ``item`` again with full logging (its metrics equal the
        batch row exactly, as :meth:`MonteCarloResult.replay`).

        Raises
        ------
        ValueError
            Without ``item`` (a suite's draw is one run per item).
        """
        if item is None:
            raise ValueError(f"replay of a suite needs item=, one of {', '.join(self.names)}")
        return self.item(item).replay(i, **run_options)

    def row(self, i: int, item: Optional[str] = None) -> Dict[str, float]:
        """Draw ``i``'s weighted means (or item ``item``'s metrics) as a dict."""
        if item is not None:
            return self.item(item).row(i)
        pos = int(np.searchsorted(self.run_index, i))
        if pos >= len(self) or self.run_index[pos] != i:
            raise IndexError(f"run {i} is not in this batch of {len(self)} runs")
        return {k: float(v[pos]) for k, v in self.metrics.items()}

    def summary(self, metrics: Optional[Sequence[str]] = None) -> Dict[str, Dict[str, float]]:
        """The suite's metrics over the draws, as :meth:`MonteCarloResult.summary` gives a
        batch's (default :data:`MAIN_METRICS`)."""
        return summarise(self.metrics, metrics or MAIN_METRICS)

    def to_pandas(self):
        """One row per draw; columns ``(item, metric)`` for each item and ``("suite",
        metric)`` for the weighted means (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - pandas is in the test extra
            raise ImportError("to_pandas needs pandas: pip install pandas") from e
        frames: List[Any] = []
        keys = []
        for name in self.names:
            frames.append(pd.DataFrame(self.items[name].metrics, index=self.run_index))
            keys.append(name)
        frames.append(pd.DataFrame(self.metrics, index=self.run_index))
        keys.append("suite")
        df = pd.concat(frames, axis=1, keys=keys)
        df.index.name = "run"
        return df

    def __repr__(self) -> str:
        return (
            f"SuiteResult(controller={self.controller!r}, runs={len(self)}, "
            f"items={len(self.names)}, diverged={self.n_diverged})"
        )


def suite_metric(
    name: str,
    values: Dict[str, np.ndarray],
    weights: Dict[str, float],
    turning: Sequence[str],
) -> np.ndarray:
    """Metric ``name`` of a suite per draw from each item's ``values`` (see
    :class:`SuiteResult`): the worst item's for a peak or a limit fraction, the sum for a
    count or the duration, the weighted mean over the ``turning`` items for the settling
    time, else the weighted mean (``weights`` normalised)."""
    stack = np.stack([values[n] for n in weights])
    if name.startswith("max_") or "_fraction_" in name:
        return stack.max(axis=0)
    if name == "duration_s" or name == "held_ticks_slow" or name.startswith("rejected_"):
        return stack.sum(axis=0)
    if name == "settling_time_s":
        if not turning:
            return np.full(stack.shape[1], np.nan)
        total = sum(weights[n] for n in turning)
        return sum(weights[n] / total * values[n] for n in turning)
    return sum(w * values[n] for n, w in weights.items())


__all__ = ["SuiteResult", "suite_metric"]
