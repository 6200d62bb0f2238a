"""Monte Carlo batches: many runs over drawn seas and plant uncertainty, in Rust.

- :func:`monte_carlo` draws each run's sea state, phases, plant and noise from
  ``(seed, run index)`` and runs the batch on a local thread pool, or in chunks on any
  ``concurrent.futures`` executor (a Dask cluster's);
- :class:`MonteCarloResult` holds the drawn parameters and metrics as NumPy arrays
  (``to_pandas()``, plots, :meth:`~MonteCarloResult.replay` of one run);
- the durable store (``monte_carlo(store=DIR)``): Parquet part files that survive a
  crash and resume (:func:`stored_runs`, :class:`StoreError`, :class:`StoreMismatchError`);
- a batch over a manoeuvre suite (``monte_carlo(n, suite)``): :class:`SuiteResult`, one
  batch per item on the same draws and the suite's weighted means.
"""

from .montecarlo import MAX_BATCH_RUNS, monte_carlo
from .result import MAIN_METRICS, MonteCarloResult
from .store import StoreError, StoreMismatchError, stored_runs
from .suite import SuiteResult, suite_metric

__all__ = [
    "monte_carlo",
    "MonteCarloResult",
    "SuiteResult",
    "suite_metric",
    "MAIN_METRICS",
    "MAX_BATCH_RUNS",
    "stored_runs",
    "StoreError",
    "StoreMismatchError",
]
