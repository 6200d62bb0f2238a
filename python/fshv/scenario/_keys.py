"""The keys of a scenario file: their units, the conversion of angles, and reading a
table key by key with errors that name the key and the file.

Every key with a unit ends in it (``hs_m``, ``tau_b_s``, ``k_p_n_m_s_rad``); a
dimensionless one has none (``zeta``, ``gate``). Angles the package holds in radians (flap
stops and rates, turn limits, sensor noise, bias and quanta of the angle channels, spike
offsets) are written in degrees (``delta_max_deg``) when a decimal number of degrees gives
the radians back exactly, else in radians (``delta_max_rad``); either key reads, so a
saved scenario loads back equal, bit for bit. A key left out of a table takes the
default of its parameter object; a table left out of the optional parts (flap limits,
sensors, estimator, turn limits, servo disturbance, sea, uncertainty) means none.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

from .._util.checks import is_real, short_repr
from ..model.params import Estimator, FlapLimits, Servo, Vessel, WaveGeometry

#: The version of the file layout, ``[scenario] format``.
FORMAT = 1


class ScenarioError(ValueError):
    """A scenario file (or its data) that cannot be read: a key unknown, of the wrong type
    or out of its range, or a file that is no TOML. The message names the file and the
    key (``my.toml: plant.flap_limits.delta_max_deg: ...``)."""


#: Units that the package holds in radians and files in degrees (or radians): the suffix
#: in degrees → the suffix in radians.
_ANGLES = {"deg": "rad", "deg_s": "rad_s", "deg_s2": "rad_s2"}

#: Each parameter object's fields and their units (the suffix of their keys).
VESSEL_UNITS: Dict[str, str] = {
    "u0": "m_s",
    "m": "kg",
    "ix": "kg_m2",
    "iz": "kg_m2",
    "gm_t": "m",
    "k_p": "n_m_s_rad",
    "k_r": "n_m_s_rad",
    "k_rphiphi": "n_m_s_rad3",
    "n_p": "n_m_s_rad",
    "n_r": "n_m_s_rad",
    "n_rrphi": "n_m_s2_rad3",
    "k_pdot": "kg_m2",
    "k_rdot": "kg_m2",
    "n_pdot": "kg_m2",
    "n_rdot": "kg_m2",
    "x_g": "m",
    "k_delta_r": "n_m_rad",
    "k_delta_a": "n_m_rad",
    "n_delta_r": "n_m_rad",
    "n_delta_a": "n_m_rad",
}
SERVO_UNITS: Dict[str, str] = {"a2": "per_s", "b2": "rad_s2"}
GEOMETRY_UNITS: Dict[str, str] = {"d_s": "m", "d_f": "m", "y_f": "m", "kappa_r": "", "kappa_a": ""}
LIMITS_UNITS: Dict[str, str] = {"delta_max": "deg", "rate_max": "deg_s"}
ESTIMATOR_UNITS: Dict[str, str] = {"tau_b": "s", "sigma_b": "rad_s2", "gate": ""}
#: The parameter objects of the file, with their units.
PARAMETER_UNITS: Dict[type, Dict[str, str]] = {
    Vessel: VESSEL_UNITS,
    Servo: SERVO_UNITS,
    WaveGeometry: GEOMETRY_UNITS,
    FlapLimits: LIMITS_UNITS,
    Estimator: ESTIMATOR_UNITS,
}


def exact_degrees(x: float) -> Optional[float]:
    """The shortest number of degrees whose ``math.radians`` is ``x`` exactly, or None
    (about one float in ten has none)."""
    d = math.degrees(x)
    if not math.isfinite(d):
        return d if math.radians(d) == x else None
    for digits in range(1, 18):
        c = float(f"{d:.{digits}g}")
        if math.radians(c) == x:
            return c
    for towards in (math.inf, -math.inf):
        c = d
        for _ in range(4):
            c = math.nextafter(c, towards)
            if math.radians(c) == x:
                return c
    return None


def _key(name: str, unit: str) -> str:
    return f"{name}_{unit}" if unit else name


def plain(value: Any) -> Any:
    """A value as TOML holds it: tuples as lists."""
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    return value


def put(out: Dict[str, Any], name: str, unit: str, value: Any) -> None:
    """Writes ``value`` (None: nothing) under ``name`` with its unit; an angle in degrees
    when every number of it has an exact one, else in radians."""
    if value is None:
        return
    if unit in _ANGLES:
        items = list(value) if isinstance(value, (tuple, list)) else [value]
        degrees = [exact_degrees(v) for v in items]
        if all(d is not None for d in degrees):
            out[_key(name, unit)] = degrees if isinstance(value, (tuple, list)) else degrees[0]
            return
        unit = _ANGLES[unit]
    out[_key(name, unit)] = plain(value)


def kind_of(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"


class Table:
    """One table of the file being read: its keys taken one by one, converted and checked,
    each error naming the file and the key; :meth:`done` refuses the keys left over."""

    def __init__(self, data: Any, where: str, source: str) -> None:
        if not isinstance(data, Mapping):
            raise ScenarioError(f"{source}: {where} must be a table, got {kind_of(data)}")
        self.data, self.where, self.source = data, where, source
        self.known: List[str] = []
        self.taken: set = set()
        #: name → the key it was read from (``delta_max`` → ``delta_max_deg``)
        self.keys: Dict[str, str] = {}

    def error(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {self.at(key)}: {message}")

    def at(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def _find(self, name: str, unit: str) -> Tuple[Optional[str], Callable[[float], float]]:
        keys = [(_key(name, unit), (math.radians if unit in _ANGLES else float))]
        if unit in _ANGLES:
            keys.append((_key(name, _ANGLES[unit]), float))
        self.known += [k for k, _ in keys]
        found = [(k, f) for k, f in keys if k in self.data]
        if len(found) > 1:
            raise self.error(found[1][0], f"the same value as {found[0][0]}: give one of them")
        self.taken |= {k for k, _ in found}
        if found:
            self.keys[name] = found[0][0]
        return found[0] if found else (None, float)

    def number(self, name: str, unit: str = "", *, pair: bool = False) -> Any:
        """A number (or with ``pair``, a number or a pair, as given), converted to the
        package's unit; None when the key is absent."""
        key, convert = self._find(name, unit)
        if key is None:
            return None
        v = self.data[key]

        def converted(x: Any) -> float:
            try:
                return convert(float(x))
            except OverflowError:
                # an int past a float's range: tomllib reads integers of any size
                raise self.error(key, f"{short_repr(x)} is beyond the range of a float") from None

        if is_real(v):
            return converted(v)
        if pair and isinstance(v, list):
            if len(v) != 2 or not all(is_real(x) for x in v):
                raise self.error(key, f"must be a number or a pair of numbers, got {v!r}")
            return (converted(v[0]), converted(v[1]))
        what = "a number or a pair of numbers" if pair else "a number"
        raise self.error(key, f"must be {what}, got {kind_of(v)}")

    def value(self, name: str, kind: type) -> Any:
        """A string, integer or boolean under ``name`` (no unit); None when absent."""
        key, _ = self._find(name, "")
        if key is None:
            return None
        v = self.data[key]
        ok = isinstance(v, kind) and not (kind is int and isinstance(v, bool))
        if not ok:
            raise self.error(key, f"must be a {kind.__name__}, got {kind_of(v)}")
        return v

    def raw(self, name: str) -> Any:
        """The value under ``name`` as the file has it (None when absent)."""
        self.known.append(name)
        if name not in self.data:
            return None
        self.taken.add(name)
        return self.data[name]

    def table(self, name: str) -> Optional["Table"]:
        """The sub-table ``name``, or None when absent."""
        self.known.append(name)
        if name not in self.data:
            return None
        self.taken.add(name)
        return Table(self.data[name], self.at(name), self.source)

    def done(self) -> None:
        """Refuses the keys nothing took, naming each and the known ones."""
        unknown = [k for k in self.data if k not in self.taken]
        if unknown:
            known = ", ".join(self.known) or "none"
            raise self.error(unknown[0], f"unknown key (known here: {known})")


def checked(source: str, where: str, build: Callable[[], Any]) -> Any:
    """``build()``, its ValueError or TypeError as a :class:`ScenarioError` naming the
    file and the table."""
    try:
        return build()
    except ScenarioError:
        raise
    except (ValueError, TypeError) as e:
        raise ScenarioError(f"{source}: {where}: {e}") from None


__all__ = [
    "ScenarioError",
    "FORMAT",
    "PARAMETER_UNITS",
    "VESSEL_UNITS",
    "Table",
    "checked",
    "exact_degrees",
    "kind_of",
    "plain",
    "put",
]
