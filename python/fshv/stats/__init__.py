"""Statistics over batches: paired comparisons and operability.

- :func:`compare` runs two simulators on the same draws and gives a paired verdict per
  metric with bootstrap confidence intervals (:class:`Comparison`;
  :func:`compare_results` for batches already run), built from :func:`paired`;
- :func:`operability` maps where a controller keeps its criteria over Hs and the
  relative wave heading (:class:`Operability`, a polar plot);
- Pareto-front indicators (module ``fshv.stats.pareto``, objectives minimised) to compare
  two tuned fronts: :func:`nondominated`, the exact :func:`hypervolume` with a shared
  :func:`reference_point`, the set :func:`coverage`, the :func:`knee`, and
  :func:`hypervolume_difference_ci`, the paired bootstrap interval of the hypervolume
  difference over common draws (:class:`HypervolumeDifference`).
"""

from .comparison import (
    BETTER_RULES,
    DOES_NOT_HOLD,
    HOLDS,
    UNDECIDED,
    WILCOXON_MIN,
    Comparison,
    Paired,
    better,
    combine,
    compare,
    compare_results,
    paired,
    verdict,
)
from .operability import Operability, operability, wave_direction_deg
from .pareto import (
    HypervolumeDifference,
    coverage,
    hypervolume,
    hypervolume_difference_ci,
    knee,
    nondominated,
    reference_point,
)

__all__ = [
    "compare",
    "compare_results",
    "Comparison",
    "paired",
    "Paired",
    "verdict",
    "combine",
    "better",
    "BETTER_RULES",
    "WILCOXON_MIN",
    "HOLDS",
    "DOES_NOT_HOLD",
    "UNDECIDED",
    "operability",
    "Operability",
    "wave_direction_deg",
    "nondominated",
    "hypervolume",
    "reference_point",
    "coverage",
    "knee",
    "hypervolume_difference_ci",
    "HypervolumeDifference",
]
