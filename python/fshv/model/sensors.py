"""What the controllers measure instead of the states: the sensor model of MODEL.md §13
(noise, bias, quantisation, delay per channel) and the faults of its slow channels (§18:
dropouts, stuck sensors, spikes)."""

from __future__ import annotations

import dataclasses
import numbers
import types
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Tuple

import numpy as np

from .. import _core
from .._util.checks import real

#: The sensor channels (MODEL.md §13), slow ones first: the keys of :class:`Sensors`' dicts.
SENSOR_CHANNELS: Tuple[str, ...] = tuple(_core.SENSOR_CHANNELS)
_SENSOR_KINDS = ("noise", "bias", "quantum", "delay")
#: The slow channels, the ones faults may hit (MODEL.md §18).
_SLOW = SENSOR_CHANNELS[: _core.N_SLOW_SENSORS]
_TYPICAL = {k: v for k, v in _core.defaults()["sensors_typical"].items() if v}
#: What a fault window takes after its kind: (t0, t1), and a spike its offset.
_FAULT_ARITY = {"dropout": 3, "stuck": 3, "spike": 4}


def _faults_dict(value: Any) -> "types.MappingProxyType[str, Tuple[tuple, ...]]":
    """A read-only ``{channel: ((kind, t0, t1[, offset]), ...)}`` of plain floats; the
    Rust core checks the windows' times (its errors name the channel and the bound,
    ``sensors.faults.yaw_rate.t0``)."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise TypeError(
            f"sensors.faults must be a dict {{channel: [fault, ...]}}, got {type(value).__name__}"
        )
    out: Dict[str, Tuple[tuple, ...]] = {}
    for ch, items in value.items():
        if ch not in _SLOW:
            raise ValueError(
                f"unknown sensors.faults channel {ch!r}: faults are on the slow channels "
                f"{', '.join(_SLOW)}"
            )
        if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
            raise TypeError(f"sensors.faults.{ch} must be a list of fault tuples, got {items!r}")
        windows: List[tuple] = []
        for i, f in enumerate(items):
            at = f"sensors.faults.{ch}[{i}]"
            if not isinstance(f, (tuple, list)) or len(f) == 0:
                raise TypeError(
                    f"{at} must be a tuple (kind, t0, t1) or ('spike', t0, t1, offset), got {f!r}"
                )
            kind = f[0]
            if not isinstance(kind, str) or kind not in _FAULT_ARITY:
                raise ValueError(
                    f"unknown fault kind {kind!r} in {at}: one of {', '.join(_FAULT_ARITY)}"
                )
            if len(f) != _FAULT_ARITY[kind]:
                form = (
                    "('spike', t0, t1, offset), the offset in SI units"
                    if kind == "spike"
                    else f"({kind!r}, t0, t1)"
                )
                raise ValueError(f"{at}: a {kind} is {form}, got {tuple(f)!r}")
            names = ("t0", "t1", "offset")
            windows.append((kind, *(real(f"{at}.{n}", v) for n, v in zip(names, f[1:]))))
        if windows:
            # in time order: the same windows given in another order are the same sensors
            out[ch] = tuple(sorted(windows, key=lambda w: (w[1], w[2])))
    return types.MappingProxyType(out)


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

    ``faults`` (MODEL.md §18) hit the slow channels after that chain:
    ``{"yaw_rate": [("dropout", t0, t1), ("stuck", t0, t1), ("spike", t0, t1, offset)]}``
    over windows [t0, t1) s with 0 < t0 < t1, not overlapping on one channel. A dropout
    makes the sample NaN, a stuck sensor repeats its last sample before the window that no
    fault touched, a spike adds ``offset`` (SI units). Without an :class:`~fshv.Estimator`
    the slow controller refuses a NaN sample and the loop holds its last command
    (``held_ticks_slow`` counts those ticks); with one, it leaves the sample out.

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
    >>> Sensors(faults={"yaw_rate": [("dropout", 10.0, 20.0)]})
    Sensors(faults={'yaw_rate': (('dropout', 10.0, 20.0),)})
    """

    noise: Mapping[str, float] = dataclasses.field(default_factory=dict)
    bias: Mapping[str, float] = dataclasses.field(default_factory=dict)
    quantum: Mapping[str, float] = dataclasses.field(default_factory=dict)
    delay: Mapping[str, int] = dataclasses.field(default_factory=dict)
    faults: Mapping[str, Tuple[tuple, ...]] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for kind in _SENSOR_KINDS:
            object.__setattr__(self, kind, _channel_dict(kind, getattr(self, kind)))
        object.__setattr__(self, "faults", _faults_dict(self.faults))
        _core.check_sensors(self.to_dict())

    @classmethod
    def _of(cls, fields: Mapping[str, Any], scope: str = "sensors") -> "Sensors":
        unknown = sorted(set(fields) - {*_SENSOR_KINDS, "faults"})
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
        return cls(**_TYPICAL)

    def replace(self, **changes: Any) -> "Sensors":
        """A copy with some of ``noise``, ``bias``, ``quantum``, ``delay``, ``faults`` replaced.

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
        """The dicts as plain dicts (what the Rust core takes); ``faults`` only when there
        are some, so that a configuration without faults reads as it did before them."""
        out: Dict[str, Dict[str, Any]] = {k: dict(getattr(self, k)) for k in _SENSOR_KINDS}
        if self.faults:
            out["faults"] = {ch: [tuple(f) for f in fs] for ch, fs in self.faults.items()}
        return out

    def __repr__(self) -> str:
        kinds = (*_SENSOR_KINDS, "faults")
        parts = [f"{k}={dict(getattr(self, k))!r}" for k in kinds if getattr(self, k)]
        return f"Sensors({', '.join(parts)})"

    def __hash__(self) -> int:
        kinds = (*_SENSOR_KINDS, "faults")
        return hash(tuple(tuple(sorted(getattr(self, k).items())) for k in kinds))

    def __reduce__(self) -> Any:
        return (_sensors_from_dict, (self.to_dict(),))


def _sensors_from_dict(d: Mapping[str, Any]) -> Sensors:
    """Unpickles :class:`Sensors` (a read-only mapping does not pickle; its dict does)."""
    return Sensors(**d)


__all__ = ["Sensors", "SENSOR_CHANNELS"]
