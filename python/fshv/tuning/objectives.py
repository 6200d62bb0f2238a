"""Objectives, constraints and the evaluation of one gain set for :func:`fshv.tune`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

import numpy as np

from .._util.checks import real
from ..batch.montecarlo import MonteCarloResult, monte_carlo
from ..manoeuvres import Suite
from ..model.params import Gains
from ..simulator import METRIC_NAMES, Simulator

#: Statistics an objective or a constraint may take of a metric (``"p95"``: any
#: percentile ``pNN``).
STATISTICS = ("mean", "median", "max", "min", "std", "pNN")
#: What an infeasible trial reports to the sampler (plus its total violation).
INFEASIBLE_VALUE = 1e12
#: Time-scale constraints (lower bounds) from :func:`fshv.analysis.time_scales`.
SEPARATION_KEYS = ("separation", "separation_k1_max")


def _optuna():
    try:
        import optuna
    except ImportError:
        raise ImportError("fshv.tune needs optuna: pip install fshv[tune]") from None
    return optuna


def apply_gains(gains: Gains, values: Mapping[str, float]) -> Gains:
    """``gains`` with the searched values set (``c1_r`` sets the rudder's c1, ``c1`` both).

    Parameters
    ----------
    gains : Gains
        The starting gains.
    values : dict
        ``{name: value}`` of :data:`GAIN_BOUNDS` names.

    Returns
    -------
    Gains
        The new gains (validated).
    """
    changes: Dict[str, Any] = {}
    for name, v in values.items():
        base, _, surface = name.partition("_")
        if name in ("k1_0", "kp_sf", "kd_sf") or surface not in ("r", "a"):
            changes[name] = real(name, v)
        else:
            pair = list(changes.get(base, getattr(gains, base)))
            pair[0 if surface == "r" else 1] = real(name, v)
            changes[base] = tuple(pair)
    return gains.replace(**changes)


def _statistic(stat: str) -> Callable[..., Any]:
    """``stat`` as ``f(values, axis=None)`` (a float over all values, an array along an
    axis)."""
    fixed = {"mean": np.mean, "median": np.median, "max": np.max, "min": np.min, "std": np.std}
    if stat in fixed:
        return fixed[stat]
    if stat.startswith("p"):
        try:
            q = float(stat[1:])
        except ValueError:
            q = math.nan
        if 0.0 <= q <= 100.0:
            return lambda v, axis=None: np.percentile(v, q, axis=axis)
    raise ValueError(
        f"unknown statistic {stat!r}: use one of mean, median, max, min, std or a percentile pNN"
    )


class Statistic:
    """A statistic of a Monte Carlo metric over the runs, ``"STAT:METRIC"`` (e.g.
    ``"p95:rms_heading_error_deg"``; a bare metric name means ``p95``).

    Parameters
    ----------
    spec : str
        The statistic (:data:`STATISTICS`) and a metric of ``fshv.METRIC_NAMES``.

    Raises
    ------
    ValueError
        An unknown statistic or metric.
    """

    def __init__(self, spec: str) -> None:
        if not isinstance(spec, str):
            raise TypeError(f"a statistic must be a 'STAT:METRIC' string, got {spec!r}")
        stat, _, metric = spec.rpartition(":")
        stat = stat or "p95"
        if metric not in METRIC_NAMES:
            raise ValueError(
                f"unknown metric {metric!r} in {spec!r}; known: {', '.join(METRIC_NAMES)}"
            )
        self.stat, self.metric, self._fn = stat, metric, _statistic(stat)
        self.name = f"{stat}:{metric}"

    def __call__(self, result: MonteCarloResult) -> float:
        v = np.asarray(result.metrics[self.metric], dtype=float)
        nan = int(np.sum(~np.isfinite(v)))
        if nan:
            raise ValueError(
                f"{self.name}: the metric is NaN in {nan} of {len(v)} runs (e.g. never settled); "
                "choose a metric every run defines, or pass a callable objective"
            )
        return float(self._fn(v))

    def reduce(self, values: np.ndarray, axis: int) -> np.ndarray:
        """The statistic of ``values`` along ``axis`` (per member of a front, say), as
        calling the statistic takes it of one batch's runs."""
        return self._fn(values, axis=axis)

    def __repr__(self) -> str:
        return f"Statistic({self.name!r})"


def objective_of(objective: Any) -> List[Any]:
    """The objective(s) of :func:`tune` as callables of a :class:`~fshv.MonteCarloResult`
    (or a :class:`~fshv.batch.SuiteResult`: then of the suite's weighted means).

    Parameters
    ----------
    objective : str, callable, sequence of them, or None
        ``"STAT:METRIC"`` (:class:`Statistic`), a callable returning a float, or two or
        more of them for a Pareto front. None: ``"p95:koyama_cost"`` when ``koyama_cost``
        is a metric of this build.

    Returns
    -------
    list
        One or more callables, each with a ``name``.

    Raises
    ------
    ValueError
        None without ``koyama_cost`` in ``fshv.METRIC_NAMES``, no objective, the same
        objective twice, or an unknown statistic or metric.
    """
    if objective is None:
        if "koyama_cost" not in METRIC_NAMES:
            raise ValueError(
                "the default objective p95:koyama_cost needs the koyama_cost metric, which this "
                "build lacks: name one, e.g. objective='p95:rms_heading_error_deg'"
            )
        objective = "p95:koyama_cost"
    items = [objective] if isinstance(objective, str) or callable(objective) else list(objective)
    if not items:
        raise ValueError("objective = []: name at least one")
    out: List[Any] = []
    for o in items:
        if isinstance(o, str):
            out.append(Statistic(o))
        elif callable(o):
            out.append(_Named(o))
        else:
            raise TypeError(f"an objective is a 'STAT:METRIC' string or a callable, got {o!r}")
    names = [o.name for o in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"objective {twice[0]!r} is given twice")
    return out


#: The Pareto objectives of the fair study (issue 22; ``tune(objective=list(...),
#: sampler="nsga2")``): heading, roll and flap activity, each the p95 over the draws (of
#: the suite's weighted mean). The flap activity is taken over every fast substep: at the
#: ticks only, a stiff fast loop's flaps look at rest while they move (docs/fair.md).
PARETO_OBJECTIVES = (
    "p95:rms_heading_error_deg",
    "p95:rms_roll_deg",
    "p95:rms_delta_rate_fast_deg_s",
)

#: The fair study's constraints: no run diverged (always), at most 1 % of the substeps at
#: a stop and 5 % at a rate limit, p95 over the draws, each surface (of a suite: in its
#: worst item, :class:`fshv.batch.SuiteResult`).
PARETO_CONSTRAINTS = {
    "p95:stop_fraction_r": 0.01,
    "p95:stop_fraction_a": 0.01,
    "p95:rate_limit_fraction_r": 0.05,
    "p95:rate_limit_fraction_a": 0.05,
}


class _Named:
    def __init__(self, fn: Callable[[MonteCarloResult], float]) -> None:
        self.fn, self.name = fn, getattr(fn, "__name__", repr(fn))

    def __call__(self, result: MonteCarloResult) -> float:
        return float(self.fn(result))


@dataclass
class Evaluation:
    """One gain set on the tuning (or fresh) draws.

    ``violations``: per constraint, > 0 when violated (``diverged``: the fraction of runs
    that diverged; ``STAT:METRIC``: (value − bound)/|bound|; ``separation``: (bound −
    value)/bound); ``values``: each constraint's statistic; ``objectives``: None when
    infeasible (a diverged run, a violated time-scale bound: no batch is run)."""

    gains: Gains
    violations: Dict[str, float]
    values: Dict[str, float]
    objectives: Optional[List[float]]
    n_diverged: int
    result: Optional[MonteCarloResult] = field(default=None, repr=False)

    @property
    def feasible(self) -> bool:
        return all(v <= 0.0 for v in self.violations.values())

    def reported(self, k: int) -> List[float]:
        """What the sampler is told: the objectives, or :data:`INFEASIBLE_VALUE` plus the
        total violation (ranks below every feasible trial)."""
        if self.feasible and self.objectives is not None:
            return list(self.objectives)
        total = sum(max(v, 0.0) for v in self.violations.values())
        return [INFEASIBLE_VALUE + total] * k

    def attrs(self) -> Dict[str, Any]:
        """The trial's record (plain JSON values)."""
        return {
            "constraints": [float(v) for v in self.violations.values()],
            "violations": {k: float(v) for k, v in self.violations.items()},
            "values": {k: float(v) for k, v in self.values.items()},
            "objectives": self.objectives,
            "feasible": self.feasible,
            "n_diverged": self.n_diverged,
        }


def _relative(excess: float, bound: float) -> float:
    return excess / abs(bound) if bound != 0.0 else excess


def evaluate_gains(
    simulator: Simulator,
    objectives: List[Any],
    constraints: Dict[str, float],
    *,
    seed: int,
    n_runs: int,
    course_deg: Union[float, Suite],
    duration: Optional[float] = None,
    sea: Any = None,
    uncertainty: Any = None,
    workers: Optional[int] = None,
    executor: Any = None,
    servo_disturbance: Any = None,
) -> Evaluation:
    """Runs ``simulator`` on the draws of ``seed`` and evaluates objectives and constraints.

    Parameters
    ----------
    simulator : Simulator
        The closed loop with the gains to evaluate.
    objectives : list
        From :func:`objective_of`.
    constraints : dict
        ``{"STAT:METRIC": upper bound, "separation": lower bound, ...}``.
    seed, n_runs, course_deg, duration, sea, uncertainty, workers, executor, servo_disturbance
        As in :func:`~fshv.monte_carlo`.

    Returns
    -------
    Evaluation
        Violations, constraint values, objectives (None when infeasible).

    Raises
    ------
    ValueError
        An objective or constraint statistic that is NaN on a run set without divergence.
    """
    violations: Dict[str, float] = {"diverged": 0.0}
    values: Dict[str, float] = {}
    sep = {k: v for k, v in constraints.items() if k in SEPARATION_KEYS}
    if sep:
        from ..analysis import time_scales

        ts = time_scales(simulator=simulator)
        for key, bound in sep.items():
            values[key] = float(ts[key])
            violations[key] = _relative(bound - float(ts[key]), bound)
    if any(v > 0.0 for v in violations.values()):
        for key in constraints:
            violations.setdefault(key, 0.0)
        return Evaluation(simulator.gains, violations, values, None, 0)
    r = monte_carlo(
        n_runs,
        course_deg,
        duration,
        sea=sea,
        uncertainty=uncertainty,
        simulator=simulator,
        seed=seed,
        workers=workers,
        executor=executor,
        progress=False,
        servo_disturbance=servo_disturbance,
    )
    violations["diverged"] = r.n_diverged / max(len(r), 1)
    metric_keys = [k for k in constraints if k not in SEPARATION_KEYS]
    if r.n_diverged:
        for key in metric_keys:  # a diverged run's metrics are of its truncated log
            violations[key] = 0.0
        return Evaluation(simulator.gains, violations, values, None, r.n_diverged, r)
    for key in metric_keys:
        v = Statistic(key)(r)
        values[key] = v
        violations[key] = _relative(v - constraints[key], constraints[key])
    objs = []
    for o in objectives:
        v = o(r)
        if not math.isfinite(v):
            raise ValueError(
                f"objective {o.name} returned {v} for gains {simulator.gains} (no run diverged): "
                "an objective must be finite"
            )
        objs.append(float(v))
    return Evaluation(simulator.gains, violations, values, objs, 0, r)
