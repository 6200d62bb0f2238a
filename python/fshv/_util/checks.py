"""Argument checks shared by every layer: each error names the field and its value.

Private to the package (``fshv._util``): the subpackages import these helpers, users
call the public functions that use them.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Mapping

import numpy as np


def is_real(v: Any) -> bool:
    """A real number (Python's or numpy's), not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def real(name: str, value: Any) -> float:
    """``value`` as a float, or a TypeError naming ``name``."""
    if not is_real(value):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


def positive_int(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int of at least ``minimum``, or an error naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"invalid {name} = {value}: must be an integer >= {minimum}")
    return int(value)


def plain_values(x: Any) -> Any:
    """``x`` with its sequences (NumPy arrays included) as tuples and NumPy scalars as
    Python numbers, so that equal batch specs compare equal however they were given."""
    if isinstance(x, Mapping):
        return {k: plain_values(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return tuple(plain_values(v) for v in x)
    if isinstance(x, np.generic):
        return x.item()
    return x


def course_rad(value: Any, name: str = "course_deg") -> float:
    """A course command in degrees, checked as the user gave it, in radians (the
    binding's unit): an error names ``course_deg`` and the value in degrees."""
    deg = real(name, value)
    if not math.isfinite(deg):
        raise ValueError(f"invalid {name} = {deg}: must be finite (deg)")
    return math.radians(deg)
