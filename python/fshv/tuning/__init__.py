"""Robust gain tuning: :func:`tune` searches a controller's gains with optuna over a
Monte Carlo objective (a statistic of a metric over drawn seas and plants), under metric
constraints; :class:`TuneResult` holds the best gains, the history and the front.

optuna is an optional extra (``pip install fshv[tune]``), imported only when a tuning
runs.
"""

from .objectives import (
    INFEASIBLE_VALUE,
    PARETO_CONSTRAINTS,
    PARETO_OBJECTIVES,
    STATISTICS,
    Evaluation,
    Statistic,
    apply_gains,
    evaluate_gains,
    objective_of,
)
from .result import History, TuneResult
from .tune import DEFAULT_GAINS, FAST_GAINS, GAIN_BOUNDS, search_space, tune

__all__ = [
    "tune",
    "TuneResult",
    "History",
    "Evaluation",
    "Statistic",
    "search_space",
    "apply_gains",
    "objective_of",
    "evaluate_gains",
    "GAIN_BOUNDS",
    "DEFAULT_GAINS",
    "FAST_GAINS",
    "INFEASIBLE_VALUE",
    "STATISTICS",
    "PARETO_OBJECTIVES",
    "PARETO_CONSTRAINTS",
]
