"""Linear analysis of the closed loop about straight running.

- :func:`time_scales`: fast and slow poles, the coupled poles and Theorem 5's ε*
  (numpy only; the derivation is in ``fshv/analysis/_scales.py``).
- :func:`linearize`: the loops as python-control ``StateSpace`` models with named signals.
- :func:`margins`: gain, phase, delay and disk margins of the loops broken at the servos
  (:func:`loop_margins` for any loop transfer).
- :func:`frequency_response`: the broken-loop response measured in the nonlinear
  simulator; :func:`step_comparison`: a course change, linear against simulated.
- :func:`bode_figure`, :func:`nyquist_figure`, :func:`step_figure`, and
  :func:`margins_report` (the markdown section of the ``fshv paper`` report).

python-control is an optional extra (``pip install fshv[analysis]``); ``time_scales`` and
``frequency_response`` work without it. The conventions (signs, where the loop is broken,
what becomes of the RISE sign term) are in ``docs/analysis.md``.
"""

from ._figures import bode_figure, nyquist_figure, step_figure
from ._linear import linearize
from ._margins import TITLE as MARGINS_TITLE
from ._margins import MarginsTable, loop_margins, margins, margins_report
from ._response import MeasuredResponse, frequency_response, step_comparison
from ._scales import CONTROLLERS, SEPARATION_WARN, _lyap, time_scales  # noqa: F401  (_lyap: tests)

__all__ = [
    "time_scales",
    "linearize",
    "margins",
    "margins_report",
    "loop_margins",
    "MarginsTable",
    "frequency_response",
    "MeasuredResponse",
    "step_comparison",
    "bode_figure",
    "nyquist_figure",
    "step_figure",
    "SEPARATION_WARN",
    "CONTROLLERS",
    "MARGINS_TITLE",
]
