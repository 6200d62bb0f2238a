"""How the report writes numbers, verdicts and table cells (shared by its sections)."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional


def fmt(x: float) -> str:
    """A number as the report writes it.

    Parameters
    ----------
    x : float or None
        The number.

    Returns
    -------
    str
        4 significant digits; ``"nan"``, ``"inf"``, ``"none"`` for those.

    Examples
    --------
    >>> fmt(3.14159), fmt(float("nan")), fmt(None)
    ('3.142', 'nan', 'none')
    """
    if x is None:
        return "none"
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.4g}"


def fmt_pair(a: float, b: float) -> str:
    """Two numbers compared, ``"a vs b"``: 4 significant digits, more where those would
    print two different numbers alike (up to 17, which tell any two floats apart).

    Examples
    --------
    >>> fmt_pair(4.7712, 4.7708), fmt_pair(2.0, 2.0), fmt_pair(1.5, 3.25)
    ('4.7712 vs 4.7708', '2 vs 2', '1.5 vs 3.25')
    """
    if not all(isinstance(x, float) and math.isfinite(x) for x in (a, b)) or a == b:
        return f"{fmt(a)} vs {fmt(b)}"
    digits = 4
    while digits < 17 and f"{a:.{digits}g}" == f"{b:.{digits}g}":
        digits += 1
    return f"{a:.{digits}g} vs {b:.{digits}g}"


def esc(text: str) -> str:
    """Text for a markdown table cell (a literal | would end the cell)."""
    return text.replace("|", "\\|")


def verdict_word(v: Optional[bool]) -> str:
    return {True: "holds", False: "does not hold", None: "undecided"}[v]


def verdict_cell(v: Optional[bool], m: Dict[str, Dict[str, float]], claim: Any) -> str:
    """A case's cell: the verdict and its numbers (proposed vs standard); a claim of a
    strictly lower value does not hold on a tie, which the cell says."""
    pairs = [(m["rise_dob"][k], m["state_feedback"][k]) for k in claim.metrics]
    nums = "; ".join(fmt_pair(a, b) for a, b in pairs)
    tie = all(a == b for a, b in pairs)
    return f"{verdict_word(v)}{': a tie' if tie else ''} ({nums})"
