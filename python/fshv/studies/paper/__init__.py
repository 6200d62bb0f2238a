"""The paper's §4 study, reproduced: ``fshv paper --out DIR`` or :func:`reproduce`.

``cases`` (what is run: course × plant × controller, and the claims),
``measures`` (what is measured on a run and how a claim is judged), ``claims``
(the claims judged over many sea seeds), ``result`` (:class:`Study`), ``study``
(:func:`reproduce`: the runs, the analysis), ``figures`` (the PNGs) and
``report`` (``report.md`` and ``results.json``).
"""

from ._format import fmt
from .cases import CASES, CLAIMS, CONTROLLERS, COURSES, PLANTS, SURFACES, Case, Claim
from .claims import NOT_MEASURED, judge_claims, paper_claims
from .measures import case_metrics, judge, overall, sea_check, servo_lag, turn_end_time
from .report import TABLE_ROWS, results_dict, write_report
from .result import Study
from .study import reproduce

__all__ = [
    "reproduce",
    "Study",
    "Case",
    "CASES",
    "CLAIMS",
    "Claim",
    "COURSES",
    "PLANTS",
    "CONTROLLERS",
    "SURFACES",
    "TABLE_ROWS",
    "case_metrics",
    "judge",
    "overall",
    "turn_end_time",
    "servo_lag",
    "sea_check",
    "write_report",
    "results_dict",
    "fmt",
    "paper_claims",
    "judge_claims",
    "NOT_MEASURED",
]
