"""Statistics over batches: paired comparisons and operability.

- :func:`compare` runs two simulators on the same draws and gives a paired verdict per
  metric with bootstrap confidence intervals (:class:`Comparison`;
  :func:`compare_results` for batches already run), built from :func:`paired`;
- :func:`operability` maps where a controller keeps its criteria over Hs and the
  relative wave heading (:class:`Operability`, a polar plot).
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
]
