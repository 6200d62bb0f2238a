"""Studies built from the layers below: the paper's §4 study (:mod:`fshv.studies.paper`,
``fshv paper``) and the fair study (:func:`fair_study`, ``fshv study fair``), which
tunes both controllers with the same budget and compares them on fresh draws.
"""

from . import paper
from .fair import EVEN_GAINS, FairStudy, NoFeasibleGains, default_draws, fair_study

__all__ = ["paper", "fair_study", "FairStudy", "NoFeasibleGains", "EVEN_GAINS", "default_draws"]
