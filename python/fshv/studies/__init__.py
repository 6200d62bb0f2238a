"""Studies built from the layers below: the paper's §4 study (:mod:`fshv.studies.paper`,
``fshv paper``); the fair study on Pareto fronts (:func:`fair_pareto`, ``fshv study
fair``), which tunes both controllers alike over a manoeuvre suite on several objectives
and compares their fronts on fresh draws; and the one-cost fair study of release 0.2
(:func:`fair_study`, ``fshv study koyama``).
"""

from . import paper
from .fair import EVEN_GAINS, FairStudy, NoFeasibleGains, default_draws, fair_study
from .fair_pareto import BUDGETS, Budget, FairPareto, Front, fair_pareto

__all__ = [
    "paper",
    "fair_pareto",
    "FairPareto",
    "Front",
    "Budget",
    "BUDGETS",
    "fair_study",
    "FairStudy",
    "NoFeasibleGains",
    "EVEN_GAINS",
    "default_draws",
]
