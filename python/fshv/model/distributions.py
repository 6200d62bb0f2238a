"""Distributions a Monte Carlo batch draws each run from: the sea state
(:class:`SeaDistribution`, with an optional :class:`SwellDistribution`) and the plant
(:class:`Uncertainty`), each a picklable value that becomes a part of the batch spec.
Re-exported by :mod:`fshv.batch`, where they are documented for users.
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

from .. import _core
from .._util.checks import is_real, real, short_repr
from .params import DEFAULTS, Vessel

Range = Union[float, Tuple[float, float]]
_BD = DEFAULTS["batch"]

#: Servo entries an :class:`Uncertainty` can perturb (per surface, r = rudder, a = aileron).
SERVO_FIELDS: Tuple[str, ...] = tuple(_core.SERVO_FIELDS)


def _range(name: str, value: Any) -> Tuple[float, float]:
    """A (low, high) pair from a number (fixed) or a pair, as floats."""
    if is_real(value):
        v = real(name, value)
        return (v, v)
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number or a (low, high) pair, got {value!r}") from None
    if not (is_real(lo) and is_real(hi)):
        raise TypeError(f"{name} must hold real numbers, got {value!r}")
    return (real(f"{name}[0]", lo), real(f"{name}[1]", hi))


_SW = DEFAULTS["swell"]
#: The constructor arguments of :class:`SeaDistribution` and :class:`Uncertainty`, as
#: their instances hold them (what ``replace`` copies).
_SEA_ARGUMENTS = (
    "hs",
    "direction_deg",
    "spectrum",
    "n_components",
    "tp",
    "gamma",
    "scale_to_hs",
    "spreading",
    "swell",
)
_UNCERTAINTY_ARGUMENTS = ("vessel", "servo", "servo_disturbance", "distribution", "fields")


def _changed(obj: Any, names: Tuple[str, ...], changes: Mapping[str, Any], what: str) -> Dict:
    """``obj``'s constructor arguments with ``changes`` applied (an unknown name refused)."""
    unknown = sorted(set(changes) - set(names))
    if unknown:
        raise TypeError(f"unknown {what} argument(s): {', '.join(unknown)}")
    return {**{k: getattr(obj, k) for k in names}, **changes}


class SwellDistribution:
    """A swell added to every run's wind sea (MODEL.md §14's combined sea), drawn per run.

    A JONSWAP sea of its own: ``hs`` (m), ``tp`` (peak period, s) and ``direction_deg``
    (deg) each a fixed value or a ``(low, high)`` range drawn uniformly per run, with its
    own phase seed drawn from the run's stream. As a seakeeping engineer states it, the
    direction is by default the angle between swell and wind sea: ``direction_deg`` is
    added to each run's wind-sea direction (so "swell 30°–90° off the wind sea" holds
    while the wind sea's direction is drawn); ``relative=False`` makes it absolute (the
    direction the swell travels towards, from north towards east).

    Parameters
    ----------
    hs : float or (float, float)
        Significant height of the swell, m (0: no swell that run).
    tp : float or (float, float)
        JONSWAP peak period, s (0.001–10000).
    direction_deg : float or (float, float), optional
        Direction, deg, relative to the wind sea (default
        ``_core.defaults()["swell"]["direction_deg"]``, 0: along it) or absolute.
    gamma : float, optional
        JONSWAP peakedness ≥ 1 (default ``_core.defaults()["swell"]["gamma"]``).
    relative : bool, optional
        Whether ``direction_deg`` is relative to the wind sea (default True).
    n_components : int, optional
        Components of the swell (default ``_core.defaults()["swell"]["n_components"]``).
    spreading : None, "cos2" or ("cos2s", s), optional
        The swell's directional spreading, fixed (default None: long-crested, the usual
        swell).

    Raises
    ------
    ValueError, TypeError
        When a value is out of range or of the wrong type, naming it as
        ``sea.swell.<field>`` and its value.

    Examples
    --------
    >>> swell = SwellDistribution(hs=(0.5, 1.5), tp=(10.0, 14.0), direction_deg=(30.0, 90.0))
    >>> swell.to_dict()["relative"]
    True
    """

    def __init__(
        self,
        hs: Range,
        tp: Range,
        direction_deg: Range = _SW["direction_deg"],
        *,
        gamma: float = _SW["gamma"],
        relative: bool = _SW["relative"],
        n_components: int = _SW["n_components"],
        spreading: Any = None,
    ) -> None:
        self.hs = _range("sea.swell.hs", hs)
        self.tp = _range("sea.swell.tp", tp)
        self.direction_deg = _range("sea.swell.direction_deg", direction_deg)
        self.gamma = gamma
        self.relative = relative
        self.n_components = n_components
        self.spreading = spreading
        _core.check_sea_distribution({"hs": 0.0, "direction_deg": 0.0, "swell": self.to_dict()})

    def to_dict(self) -> Dict[str, Any]:
        """The plain dict the Rust core takes (a sea distribution's ``swell``)."""
        return {
            "hs": self.hs,
            "tp": self.tp,
            "gamma": self.gamma,
            "direction_deg": self.direction_deg,
            "relative": self.relative,
            "n_components": self.n_components,
            "spreading": self.spreading,
        }

    def __repr__(self) -> str:
        return (
            f"SwellDistribution(hs={self.hs}, tp={self.tp}, direction_deg={self.direction_deg}, "
            f"gamma={self.gamma!r}, relative={self.relative!r}, n_components={self.n_components!r}, "
            f"spreading={self.spreading!r})"
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SwellDistribution) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]


class SeaDistribution:
    """Sea states of a batch: ``hs`` (m) and ``direction_deg`` (direction the waves travel
    towards, from north towards east) each a fixed value or a ``(low, high)`` range drawn
    uniformly per run; ``spectrum`` ``"ittc"`` or ``"jonswap"`` (``tp``: peak period, s,
    default the ITTC peak period of each run's Hs; ``gamma``), ``n_components`` per run.
    Every run gets its own random phases.

    ``spreading`` makes the wind sea short-crested (MODEL.md §14, as :class:`Sea` takes
    it): None (long-crested, the default), ``"cos2"``, ``("cos2s", s)`` with s fixed, or
    ``("cos2s", (s_lo, s_hi))`` with s drawn uniformly per run (recorded in the result's
    ``params["spreading_s"]``). ``swell``: a :class:`SwellDistribution` (or its dict)
    added to every run (its draws recorded as ``params["swell_hs"]``, ``"swell_tp"``,
    ``"swell_direction_deg"`` (absolute), ``"swell_phase_seed"``). Both are drawn after
    every other draw of the run, so a batch without them is exactly as before.

    Raises
    ------
    ValueError, TypeError
        When a value is out of range or of the wrong type, naming it (``sea.hs (high)``,
        ``sea.spreading.s (low)``, ``sea.swell.tp``) and its value.

    Examples
    --------
    >>> sea = SeaDistribution(hs=(1.0, 3.0), spreading=("cos2s", (2.0, 20.0)),
    ...                       swell=SwellDistribution(hs=0.8, tp=(10.0, 14.0)))
    >>> list(sea.to_dict())[-2:]
    ['spreading', 'swell']
    """

    def __init__(
        self,
        hs: Range = 1.5,
        direction_deg: Range = (0.0, 360.0),
        spectrum: str = DEFAULTS["sea"]["spectrum"],
        n_components: int = DEFAULTS["sea"]["n_components"],
        *,
        tp: Optional[float] = None,
        gamma: Optional[float] = None,
        scale_to_hs: bool = DEFAULTS["sea"]["scale_to_hs"],
        spreading: Any = None,
        swell: Union[None, "SwellDistribution", Mapping[str, Any]] = None,
    ) -> None:
        self.hs = _range("hs", hs)
        self.direction_deg = _range("direction_deg", direction_deg)
        self.spectrum = spectrum
        self.n_components = n_components
        self.tp = tp
        self.gamma = gamma
        self.scale_to_hs = scale_to_hs
        self.spreading = spreading
        if isinstance(swell, Mapping):
            swell = SwellDistribution(**swell)
        if swell is not None and not isinstance(swell, SwellDistribution):
            raise TypeError(
                f"swell must be a fshv.SwellDistribution, a dict or None, got {type(swell).__name__}"
            )
        self.swell = swell
        _core.check_sea_distribution(self.to_dict())

    def to_dict(self) -> Dict[str, Any]:
        """The plain dict the Rust core takes (``spreading`` and ``swell`` only when set,
        so a batch spec without them is the one it always was)."""
        d = {
            "hs": self.hs,
            "direction_deg": self.direction_deg,
            "spectrum": self.spectrum,
            "n_components": self.n_components,
            "tp": self.tp,
            "gamma": self.gamma,
            "scale_to_hs": self.scale_to_hs,
        }
        if self.spreading is not None:
            d["spreading"] = self.spreading
        if self.swell is not None:
            d["swell"] = self.swell.to_dict()
        return d

    def replace(self, **changes: Any) -> "SeaDistribution":
        """A copy with some arguments changed (validated again).

        Parameters
        ----------
        **changes
            Constructor arguments (``hs``, ``direction_deg``, ``spectrum``,
            ``n_components``, ``tp``, ``gamma``, ``scale_to_hs``, ``spreading``, ``swell``)
            and their new values.

        Returns
        -------
        SeaDistribution
            The new distribution.

        Raises
        ------
        ValueError, TypeError
            When a value is invalid (named), or a name unknown.

        Examples
        --------
        >>> SeaDistribution(hs=(0.5, 2.5)).replace(hs=1.0).hs
        (1.0, 1.0)
        """
        return SeaDistribution(**_changed(self, _SEA_ARGUMENTS, changes, "SeaDistribution"))

    def __repr__(self) -> str:
        more = "" if self.spreading is None else f", spreading={self.spreading!r}"
        more += "" if self.swell is None else f", swell={self.swell!r}"
        return f"SeaDistribution(hs={self.hs}, direction_deg={self.direction_deg}, spectrum={self.spectrum!r}, n_components={self.n_components}{more})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SeaDistribution) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]


class Uncertainty:
    """Relative uncertainty of the plant around its nominal parameters; the controllers keep
    the nominal values.

    ``vessel``: relative half-width (``distribution="uniform"``: factor 1 + U(−rel, rel)) or
    standard deviation (``"normal"``, clamped at 3σ) of every vessel field; ``servo`` the
    same for the servo's a2 and b2 per surface; ``fields`` overrides single fields, e.g.
    ``{"n_delta_r": 0.3, "u0": 0.0, "a2_r": 0.2}`` (vessel names, or ``a2_r``, ``a2_a``,
    ``b2_r``, ``b2_a``; ``a2``/``b2`` for both surfaces, a surface's own key winning over
    them in any order). ``servo_disturbance``: an extra
    random d2 bias per surface, rad/s², of that half-width (or σ): a number or a pair.
    Fields whose nominal value is 0 stay 0. Widths are numbers: 0 is no uncertainty, and
    None (for ``vessel``, ``servo`` or a field) is refused with a TypeError, not read as
    0."""

    def __init__(
        self,
        vessel: float = 0.2,
        servo: float = 0.1,
        servo_disturbance: Union[None, float, Sequence[float]] = None,
        distribution: str = _BD["distribution"],
        *,
        fields: Optional[Mapping[str, float]] = None,
    ) -> None:
        self.vessel = vessel
        self.servo = servo
        self.servo_disturbance = servo_disturbance
        self.distribution = distribution
        if fields is not None and not isinstance(fields, Mapping):
            raise TypeError(f"fields must be a dict {{field: range}}, got {short_repr(fields)}")
        self.fields = dict(fields or {})
        known = set(Vessel.__dataclass_fields__) | set(SERVO_FIELDS) | {"a2", "b2"}
        unknown = sorted(set(self.fields) - known)
        if unknown:
            raise ValueError(
                f"unknown uncertainty field(s) {', '.join(map(repr, unknown))}; known: {', '.join(sorted(known))}"
            )
        _core.check_uncertainty(self.to_dict())

    def to_dict(self) -> Dict[str, Any]:
        """The plain dict the Rust core takes: every field's width."""
        vessel = {name: self.vessel for name in Vessel.__dataclass_fields__}
        servo = {name: self.servo for name in SERVO_FIELDS}
        # "a2"/"b2" (both surfaces) first: a surface's own key ("a2_r") wins whatever the
        # order the fields were given in
        both = ("a2", "b2")
        ordered = sorted(self.fields.items(), key=lambda kv: kv[0] not in both)
        for name, rel in ordered:
            if name in both:
                servo[f"{name}_r"] = servo[f"{name}_a"] = rel
            elif name in servo:
                servo[name] = rel
            else:
                vessel[name] = rel
        return {
            "vessel": vessel,
            "servo": servo,
            "servo_disturbance": self.servo_disturbance,
            "distribution": self.distribution,
        }

    def replace(self, **changes: Any) -> "Uncertainty":
        """A copy with some arguments changed (validated again).

        Parameters
        ----------
        **changes
            Constructor arguments (``vessel``, ``servo``, ``servo_disturbance``,
            ``distribution``, ``fields``) and their new values.

        Returns
        -------
        Uncertainty
            The new uncertainty.

        Raises
        ------
        ValueError, TypeError
            When a value is invalid (named), or a name unknown.

        Examples
        --------
        >>> Uncertainty().replace(servo=0.0).servo
        0.0
        """
        return Uncertainty(**_changed(self, _UNCERTAINTY_ARGUMENTS, changes, "Uncertainty"))

    def __repr__(self) -> str:
        more = f", fields={self.fields!r}" if self.fields else ""
        return (
            f"Uncertainty(vessel={self.vessel!r}, servo={self.servo!r}, servo_disturbance={self.servo_disturbance!r}, "
            f"distribution={self.distribution!r}{more})"
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Uncertainty) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]


__all__ = ["SeaDistribution", "SwellDistribution", "Uncertainty", "SERVO_FIELDS", "Range"]
