"""Argument checks shared by every layer: each error names the field and its value.

Private to the package (``fshv._util``): the subpackages import these helpers, users
call the public functions that use them.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Dict, Iterable, Mapping, Sequence, Tuple

import numpy as np


def is_real(v: Any) -> bool:
    """A real number (Python's or numpy's), not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def short_repr(value: Any) -> str:
    """``repr(value)`` cut to 60 characters, as the core's errors cut it (an int of
    thousands of digits stays readable in a message)."""
    r = repr(value)
    return r if len(r) <= 60 else r[:60] + "..."


def real(name: str, value: Any) -> float:
    """``value`` as a float, or an error naming ``name``: a TypeError when not a real
    number, a ValueError for an int beyond a float's range (``float`` itself raises an
    OverflowError naming nothing)."""
    if not is_real(value):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(
            f"invalid {name} = {short_repr(value)}: beyond the range of a float"
        ) from None


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array, or a ValueError naming ``name`` when an entry is an
    int beyond a float's range (NumPy raises an OverflowError naming nothing)."""
    try:
        return np.asarray(value, dtype=float)
    except OverflowError:
        raise ValueError(
            f"invalid {name} = {short_repr(value)}: an entry is beyond the range of a float"
        ) from None


def positive_int(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int of at least ``minimum``, or an error naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {short_repr(value)}")
    if value < minimum:
        raise ValueError(f"invalid {name} = {short_repr(value)}: must be an integer >= {minimum}")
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


def draw_spec(sea: Any, uncertainty: Any, servo_disturbance: Any) -> Dict[str, Any]:
    """A batch spec's draw fields: the sea and plant-uncertainty distributions as their
    dicts (None: the batch's default) and the servo disturbance as plain values."""
    return {
        "sea": None if sea is None else sea.to_dict(),
        "uncertainty": None if uncertainty is None else uncertainty.to_dict(),
        "servo_disturbance": plain_values(servo_disturbance),
    }


def finite(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float, or an error naming ``name`` and the value (a
    TypeError when not a real number, a ValueError when not finite)."""
    v = real(name, value)
    if not math.isfinite(v):
        raise ValueError(f"invalid {name} = {v}: must be finite{f' ({unit})' if unit else ''}")
    return v


def course_rad(value: Any, name: str = "course_deg") -> float:
    """A course command in degrees, checked as the user gave it, in radians (the
    binding's unit): an error names ``course_deg`` and the value in degrees."""
    return math.radians(finite(name, value, "deg"))


def course_steps_deg(value: Any, name: str = "course_steps") -> Tuple[Tuple[float, float], ...]:
    """Course steps as the user gave them, ``(t_s, course_deg)`` pairs, checked for type
    and for finite courses, as a tuple of float pairs (degrees: :func:`course_steps_rad`
    gives the binding's radians). None is no step. The times' values (> 0, increasing,
    before the end of the run) and the count (at most ``_core.MAX_COURSE_STEPS``) are
    the core's to check, with errors naming ``course_steps[i].t_s``."""
    if value is None:
        return ()

    def sequence(x: Any) -> bool:
        return isinstance(x, Iterable) and not isinstance(x, (str, bytes, Mapping))

    if not sequence(value):
        raise TypeError(
            f"{name} must be a sequence of (t_s, course_deg) pairs, got {type(value).__name__}"
        )
    steps = []
    for i, step in enumerate(value):
        pair = tuple(step) if sequence(step) else ()
        if len(pair) != 2:
            raise TypeError(f"{name}[{i}] must be a (t_s, course_deg) pair, got {step!r}")
        t_s = real(f"{name}[{i}].t_s", pair[0])
        steps.append((t_s, finite(f"{name}[{i}].course_deg", pair[1], "deg")))
    return tuple(steps)


def course_steps_rad(steps_deg: Sequence[Tuple[float, float]]) -> Tuple[Tuple[float, float], ...]:
    """Checked steps of :func:`course_steps_deg` with their courses in radians, converted
    as :func:`course_rad` converts ``course_deg`` (so that a replay from the degrees is
    the same run)."""
    return tuple((t_s, math.radians(course)) for t_s, course in steps_deg)
