"""Parameter objects: keyword-constructible, frozen, with repr, equality and ``replace``.

Every default comes from the Rust core (``fshv._core.defaults()``), and every check is the
core's: a bad value raises ``ValueError`` (or ``TypeError``) naming the field and value.
SI units throughout (m, s, kg, rad, N·m).
"""

from __future__ import annotations

import dataclasses
import numbers
import types
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np

from .. import _core
from .._util.checks import is_real, real

#: Every default of the Rust core, by group (``simulator``, ``gains``, ``vessel``, ``servo``,
#: the typical presets...): the single source Python reads its defaults from.
DEFAULTS: Dict[str, Any] = _core.defaults()
_V = DEFAULTS["vessel"]
_S = DEFAULTS["servo"]
_W = DEFAULTS["wave_geometry"]
_G = DEFAULTS["gains"]

Pair = Tuple[float, float]


def _pair(name: str, value: Any) -> Pair:
    """A per-surface value as a (rudder, aileron) tuple of floats (a number means both)."""
    if is_real(value):
        return (float(value), float(value))
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a number or a pair (rudder, aileron), got {value!r}")
    try:
        items = list(value)
    except TypeError:
        raise TypeError(
            f"{name} must be a number or a pair (rudder, aileron), got {value!r}"
        ) from None
    if len(items) != 2:
        raise ValueError(
            f"{name} must have 2 entries (rudder, aileron), got {len(items)}: {value!r}"
        )
    out = []
    for i, v in enumerate(items):
        if not is_real(v):
            raise TypeError(f"{name}[{i}] must be a real number, got {v!r}")
        out.append(float(v))
    return (out[0], out[1])


class _Params:
    """Shared behaviour: ``replace(**changes)``, ``to_dict()``."""

    _prefix = ""
    _pairs: Tuple[str, ...] = ()
    #: Fields that may be None (not set).
    _optional: Tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self._validate(self._prefix)

    def _validate(self, scope: str) -> None:
        """Converts and checks the fields, errors naming them ``scope.field``."""
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            name = f"{scope}.{f.name}"
            if v is None and f.name in self._optional:
                continue
            object.__setattr__(
                self, f.name, _pair(name, v) if f.name in self._pairs else real(name, v)
            )
        self._check(scope)

    @classmethod
    def _of(cls, fields: Mapping[str, Any], scope: str) -> Any:
        """An instance from a dict of its fields, errors naming them ``scope.field`` (e.g.
        ``plant_vessel.u0``); missing fields take their defaults."""
        known = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(fields) - set(known))
        if unknown:
            raise TypeError(f"unknown {scope} field(s) {', '.join(map(repr, unknown))}")
        self = object.__new__(cls)
        for name, f in known.items():
            object.__setattr__(self, name, fields.get(name, f.default))
        self._validate(scope)
        return self

    def _check(self, scope: str) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def replace(self, **changes: Any):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        The same type, with the changes.

        Raises
        ------
        ValueError, TypeError
            When a value is invalid (naming the field and the value), or a name unknown.
        """
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> Dict[str, Any]:
        """The fields as a plain dict (what the Rust core takes)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


@dataclass(frozen=True)
class Vessel(_Params):
    """Roll/yaw vessel, Table 1 of the paper with MODEL.md §2's assumed values.

    u0 m/s; m kg; ix, iz, k_pdot, k_rdot, n_pdot, n_rdot kg·m²; gm_t, x_g m; damping
    coefficients N·m·s/rad; control derivatives k_delta_*, n_delta_* N·m/rad.
    """

    u0: float = _V["u0"]
    m: float = _V["m"]
    ix: float = _V["ix"]
    iz: float = _V["iz"]
    gm_t: float = _V["gm_t"]
    k_p: float = _V["k_p"]
    k_r: float = _V["k_r"]
    k_rphiphi: float = _V["k_rphiphi"]
    n_p: float = _V["n_p"]
    n_r: float = _V["n_r"]
    n_rrphi: float = _V["n_rrphi"]
    k_pdot: float = _V["k_pdot"]
    k_rdot: float = _V["k_rdot"]
    n_pdot: float = _V["n_pdot"]
    n_rdot: float = _V["n_rdot"]
    x_g: float = _V["x_g"]
    k_delta_r: float = _V["k_delta_r"]
    k_delta_a: float = _V["k_delta_a"]
    n_delta_r: float = _V["n_delta_r"]
    n_delta_a: float = _V["n_delta_a"]

    _prefix = "vessel"

    def _check(self, scope: str) -> None:
        _core.check_vessel(self.to_dict(), scope)


@dataclass(frozen=True)
class Servo(_Params):
    """Hydrofoil-flap servo δ̈ = −a2 δ̇ + b2 u_c + d2, per surface (rudder, aileron).

    a2 in 1/s (> 0: MODEL.md §3's sign fix), b2 in rad/s² per unit command.
    """

    a2: Pair = tuple(_S["a2"])  # type: ignore[assignment]
    b2: Pair = tuple(_S["b2"])  # type: ignore[assignment]

    _prefix = "servo"
    _pairs = ("a2", "b2")

    def _check(self, scope: str) -> None:
        _core.check_servo(self.to_dict(), scope)


@dataclass(frozen=True)
class WaveGeometry(_Params):
    """Where the struts and foils meet the orbital flow (MODEL.md §8): depths d_s, d_f (m),
    aileron lever y_f (m), lift-slope ratios kappa_r, kappa_a."""

    d_s: float = _W["d_s"]
    d_f: float = _W["d_f"]
    y_f: float = _W["y_f"]
    kappa_r: float = _W["kappa_r"]
    kappa_a: float = _W["kappa_a"]

    _prefix = "wave_geometry"

    def _check(self, scope: str) -> None:
        _core.check_wave_geometry(self.to_dict())


@dataclass(frozen=True)
class Gains(_Params):
    """Controller gains (MODEL.md §10). Slow loop: alpha1, alpha2, alpha3, beta, k1_0,
    k1_max (eqs. 38–44); fast loop: c1, c2, eps (s), l (1/s) per surface (eqs. 23–24);
    baseline: kp_sf (1/s²), kd_sf (1/s). ``Gains()`` are the project's defaults,
    ``Gains.paper()`` is eq. (79) as printed.

    Examples
    --------
    >>> g = Gains.paper()
    >>> g.alpha1, g.alpha2, g.beta
    (40.0, 28.0, 12.81)
    >>> Gains(c1=6.0).c1  # a number sets both surfaces (rudder, aileron)
    (6.0, 6.0)
    >>> Gains().replace(beta=-1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ...beta = -1...
    """

    alpha1: float = _G["alpha1"]
    alpha2: float = _G["alpha2"]
    alpha3: float = _G["alpha3"]
    beta: float = _G["beta"]
    k1_0: float = _G["k1_0"]
    k1_max: float = _G["k1_max"]
    c1: Pair = tuple(_G["c1"])  # type: ignore[assignment]
    c2: Pair = tuple(_G["c2"])  # type: ignore[assignment]
    eps: float = _G["eps"]
    l: Pair = tuple(_G["l"])  # type: ignore[assignment]
    kp_sf: float = _G["kp_sf"]
    kd_sf: float = _G["kd_sf"]

    _prefix = "gains"
    _pairs = ("c1", "c2", "l")

    def _check(self, scope: str) -> None:
        _core.check_gains(self.to_dict())

    @classmethod
    def paper(cls) -> "Gains":
        """Eq. (79) as printed, k1(0) = 0 and k1_max = 100 (MODEL.md §10). Its slow gains
        diverge with this servo: kept for study.

        Returns
        -------
        Gains
            The paper's gains.
        """
        return cls(**DEFAULTS["gains_paper"])

    def save(self, path: str) -> None:
        """Writes the gains to ``path`` as JSON (``{"fshv": "Gains", "gains": {...}}``).

        Parameters
        ----------
        path : str
            The file, overwritten.

        Examples
        --------
        >>> import os, tempfile
        >>> p = os.path.join(tempfile.mkdtemp(), "g.json")
        >>> Gains(alpha1=2.0).save(p)
        >>> Gains.load(p) == Gains(alpha1=2.0)
        True
        """
        import json

        with open(path, "w", encoding="utf-8") as f:
            json.dump({"fshv": "Gains", "gains": self.to_dict()}, f, indent=2)
            f.write("\n")

    @classmethod
    def load(cls, path: str) -> "Gains":
        """Gains from a JSON file of :meth:`save` (or a plain object of gain fields; missing
        fields take their defaults).

        Parameters
        ----------
        path : str
            The file.

        Returns
        -------
        Gains
            The gains, validated.

        Raises
        ------
        ValueError
            Not a JSON object of gains, or a gain out of its domain (named).
        TypeError
            An unknown field.
        """
        import json

        with open(path, encoding="utf-8") as f:
            try:
                data = json.load(f)
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}: not JSON ({e})") from None
        if isinstance(data, dict) and data.get("fshv") == "Gains":
            data = data.get("gains")
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a JSON object of gains")
        return cls._of(data, "gains")


@dataclass(frozen=True)
class FlapLimits(_Params):
    """The plant servo's physical limits (MODEL.md §12), per surface (rudder, aileron):
    the deflection stop ``delta_max`` (rad) and the rate limit ``rate_max`` (rad/s), each
    None (no limit), a number (both surfaces) or a pair. After every servo substep the
    simulated flap is projected onto them (an inelastic stop); the controllers are not told
    (their own ``delta_max``/``u_max`` of :class:`~fshv.Simulator` are separate).

    Examples
    --------
    >>> import math
    >>> t = FlapLimits.typical()
    >>> [round(math.degrees(x), 6) for x in t.delta_max], round(math.degrees(t.rate_max[0]), 6)
    ([25.0, 15.0], 30.0)
    >>> FlapLimits(rate_max=0.5)
    FlapLimits(delta_max=None, rate_max=(0.5, 0.5))
    >>> FlapLimits(delta_max=(0.0, 0.3))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: invalid plant_limits.delta_max[0] (rudder) = 0: must be finite and > 0 (rad)
    """

    delta_max: Optional[Pair] = None
    rate_max: Optional[Pair] = None

    _prefix = "plant_limits"
    _pairs = ("delta_max", "rate_max")
    _optional = ("delta_max", "rate_max")

    def _check(self, scope: str) -> None:
        _core.check_flap_limits(self.to_dict())

    @classmethod
    def typical(cls) -> "FlapLimits":
        """MODEL.md §12's [assumed] typical flaps: stops at 25° (rudder) and 15° (aileron),
        30°/s on both (from the Rust core's ``FlapLimits::TYPICAL``).

        Returns
        -------
        FlapLimits
            The typical limits.
        """
        return cls(**DEFAULTS["flap_limits_typical"])


#: The sensor channels (MODEL.md §13), slow ones first: the keys of :class:`Sensors`' dicts.
SENSOR_CHANNELS: Tuple[str, ...] = tuple(_core.SENSOR_CHANNELS)
_SENSOR_KINDS = ("noise", "bias", "quantum", "delay")


def _channel_dict(kind: str, value: Any) -> "types.MappingProxyType[str, Any]":
    """A read-only ``{channel: value}`` from a mapping (None: empty), values converted."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise TypeError(
            f"sensors.{kind} must be a dict {{channel: value}}, got {type(value).__name__}"
        )
    out: Dict[str, Any] = {}
    for ch, v in value.items():
        if ch not in SENSOR_CHANNELS:
            raise ValueError(
                f"unknown sensors.{kind} channel {ch!r}; known: {', '.join(SENSOR_CHANNELS)}"
            )
        name = f"sensors.{kind}.{ch}"
        if kind == "delay":
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
                raise TypeError(f"{name} must be an integer number of samples, got {v!r}")
            if v < 0:
                raise ValueError(f"invalid {name} = {v}: must be an integer >= 0 (samples)")
            out[ch] = int(v)
        else:
            out[ch] = real(name, v)
    return types.MappingProxyType(out)


@dataclass(frozen=True, eq=True)
class Sensors:
    """What the controllers measure instead of the states (MODEL.md §13): per channel —
    slow ``roll``, ``yaw`` (rad), ``roll_rate``, ``yaw_rate`` (rad/s), sampled every slow
    tick; fast ``delta_r``, ``delta_a`` (rad), ``delta_rate_r``, ``delta_rate_a`` (rad/s),
    sampled every servo substep — a white Gaussian ``noise`` σ, a constant ``bias``, a
    quantisation step ``quantum`` and an integer ``delay`` in that channel's own samples.
    Each is a dict ``{channel: value}``; a channel not given is exact. The measurement is
    true value → delay → + bias + noise → quantise. The noise of a run is keyed by the
    ``seed`` of :meth:`Simulator.run` (in a batch: a per-run noise seed); it never changes
    the sea. The sensor model is the simulator's: the controllers are unchanged.

    Examples
    --------
    >>> s = Sensors(noise={"roll": 1e-3}, delay={"yaw": 2})
    >>> s
    Sensors(noise={'roll': 0.001}, delay={'yaw': 2})
    >>> s.replace(delay={}) == Sensors(noise={"roll": 1e-3})
    True
    >>> Sensors(noise={"roll": -1.0})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: invalid sensors.noise.roll = -1: must be finite and >= 0 (SI units)
    """

    noise: Mapping[str, float] = dataclasses.field(default_factory=dict)
    bias: Mapping[str, float] = dataclasses.field(default_factory=dict)
    quantum: Mapping[str, float] = dataclasses.field(default_factory=dict)
    delay: Mapping[str, int] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for kind in _SENSOR_KINDS:
            object.__setattr__(self, kind, _channel_dict(kind, getattr(self, kind)))
        _core.check_sensors(self.to_dict())

    @classmethod
    def _of(cls, fields: Mapping[str, Any], scope: str = "sensors") -> "Sensors":
        unknown = sorted(set(fields) - set(_SENSOR_KINDS))
        if unknown:
            raise TypeError(f"unknown {scope} field(s) {', '.join(map(repr, unknown))}")
        return cls(**fields)

    @classmethod
    def typical(cls) -> "Sensors":
        """MODEL.md §13's [assumed] typical sensors (from the Rust core's
        ``SensorSpec::TYPICAL``): σ = 0.05° on roll and yaw, 0.1°/s on the rates, 0.5°/s
        on the flap rates, 0.05° flap encoders, no bias, a delay of one tick on every slow
        channel.

        Returns
        -------
        Sensors
            The typical sensors.
        """
        return cls(**DEFAULTS["sensors_typical"])

    def replace(self, **changes: Any) -> "Sensors":
        """A copy with some of ``noise``, ``bias``, ``quantum``, ``delay`` replaced.

        Parameters
        ----------
        **changes
            The dicts to replace, whole.

        Returns
        -------
        Sensors
            The new sensors (validated again).

        Raises
        ------
        ValueError, TypeError
            When a value is invalid (naming the field and the value), or a name unknown.
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> Dict[str, Dict[str, Any]]:
        """The four dicts as plain dicts (what the Rust core takes)."""
        return {kind: dict(getattr(self, kind)) for kind in _SENSOR_KINDS}

    def __repr__(self) -> str:
        parts = [f"{k}={dict(getattr(self, k))!r}" for k in _SENSOR_KINDS if getattr(self, k)]
        return f"Sensors({', '.join(parts)})"

    def __hash__(self) -> int:
        return hash(tuple(tuple(sorted(getattr(self, k).items())) for k in _SENSOR_KINDS))

    def __reduce__(self) -> Any:
        return (_sensors_from_dict, (self.to_dict(),))


def _sensors_from_dict(d: Mapping[str, Any]) -> Sensors:
    """Unpickles :class:`Sensors` (a read-only mapping does not pickle; its dict does)."""
    return Sensors(**d)


__all__ = [
    "Vessel",
    "Servo",
    "WaveGeometry",
    "Gains",
    "FlapLimits",
    "Sensors",
    "SENSOR_CHANNELS",
    "DEFAULTS",
]
