"""Parameter objects: keyword-constructible, frozen, with repr, equality and ``replace``.

Every default comes from the Rust core (``fshv._core.defaults()``), and every check is the
core's: a bad value raises ``ValueError`` (or ``TypeError``) naming the field and value.
SI units throughout (m, s, kg, rad, N·m).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Tuple

from .. import _core
from .._util.checks import is_real, real

#: Every default of the Rust core, by group (``simulator``, ``gains``, ``vessel``, ``servo``,
#: the typical presets...): the single source Python reads its defaults from.
DEFAULTS: Dict[str, Any] = _core.defaults()
_EST = DEFAULTS["estimator_typical"]
_V = DEFAULTS["vessel"]
_S = DEFAULTS["servo"]
_W = DEFAULTS["wave_geometry"]
_G = DEFAULTS["gains"]

Pair = Tuple[float, float]


def _pair(name: str, value: Any) -> Pair:
    """A per-surface value as a (rudder, aileron) tuple of floats (a number means both;
    the estimator's ``sigma_b`` is a (roll, yaw) pair)."""
    what = "(roll, yaw)" if name.endswith("sigma_b") else "(rudder, aileron)"
    if is_real(value):
        v = real(name, value)
        return (v, v)
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a number or a pair {what}, got {value!r}")
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{name} must be a number or a pair {what}, got {value!r}") from None
    if len(items) != 2:
        raise ValueError(f"{name} must have 2 entries {what}, got {len(items)}: {value!r}")
    return (real(f"{name}[0]", items[0]), real(f"{name}[1]", items[1]))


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


@dataclass(frozen=True)
class Estimator(_Params):
    """The slow estimator between the sensors and the slow controller (MODEL.md §17–18):
    a six-state Kalman filter of [φ, ψ, p, r, b_p, b_r] at T_s, b the wave accelerations
    the nominal model lacks (first-order Gauss–Markov with time constant ``tau_b``, s, and
    standard deviations ``sigma_b`` = (σ_bp, σ_br), rad/s²); a sample whose normalised
    innovation ν²/(P⁻ + R) exceeds ``gate`` is left out (χ²₁ at 99.9 % by default;
    ``math.inf`` turns gating off). Its R and delay come from the simulator's
    :class:`Sensors` (the four slow delays must be equal, at most 16 ticks), its model
    from the controllers' nominal vessel. Use it as ``Simulator(estimator=...)``.

    Examples
    --------
    >>> Estimator.typical()
    Estimator(tau_b=1.0, sigma_b=(0.085, 0.011), gate=10.83)
    >>> Estimator(tau_b=0.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: invalid estimator.tau_b = 0: ...
    """

    tau_b: float = _EST["tau_b"]
    sigma_b: Pair = tuple(_EST["sigma_b"])  # type: ignore[assignment]
    gate: float = _EST["gate"]

    _prefix = "estimator"
    _pairs = ("sigma_b",)

    def _check(self, scope: str) -> None:
        _core.check_estimator(self.to_dict())

    @classmethod
    def typical(cls) -> "Estimator":
        """MODEL.md §17–18's [assumed] estimator: τ_b = 1 s, σ_b = (0.085, 0.011) rad/s²
        (the std of M⁻¹τ_w in the paper's Hs 1.5 m sea), gate 10.83 (from the Rust core's
        ``EstimatorConfig::TYPICAL``).

        Returns
        -------
        Estimator
            The typical estimator.
        """
        return cls(**_EST)


# Sensors lived here up to 0.1 (pickles name its loader fshv.params._sensors_from_dict)
from .sensors import SENSOR_CHANNELS, Sensors, _sensors_from_dict  # noqa: E402, F401

__all__ = [
    "Vessel",
    "Servo",
    "WaveGeometry",
    "Gains",
    "FlapLimits",
    "Estimator",
    "DEFAULTS",
]
