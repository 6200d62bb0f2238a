"""Irregular seas by equivalent energy division (MODEL.md §8), synthesised in Rust."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from .. import _core
from .._util.checks import real, real_array, short_repr
from .params import DEFAULTS

_SD = DEFAULTS["sea"]

#: A directional spreading as :class:`Sea` takes it: None (long-crested), ``"cos2"`` or
#: ``("cos2s", s)``.
Spreading = Union[None, str, Tuple[str, float]]


def _spreading(value: Any) -> Spreading:
    """A spreading the core accepted, in its canonical form (for repr and pickles)."""
    if value is None or isinstance(value, str):
        return value
    name, s = value
    return (name, float(s))


class Sea:
    """A sea state: wave components of a spectrum divided into equal-energy bands.

    ``Sea(hs, direction_deg=45, n_components=50, seed=0, spectrum="ittc")``: significant
    height hs (m), waves travelling towards ``direction_deg`` (from north towards east),
    phases uniform on [0, 2π) decided by ``seed`` alone. ``spectrum`` is ``"ittc"``
    (closed-form division) or ``"jonswap"`` (numerical; ``tp`` peak period in s,
    ``gamma`` peakedness, default ``_core.defaults()["sea"]["jonswap_gamma"]``; either
    given with ``"ittc"`` is refused). Amplitudes satisfy 4·√(Σa²/2) = hs exactly
    (``scale_to_hs=False`` keeps the ITTC constants' m0 = A/(4B), 0.26 % more energy).
    ``hs = 0`` is calm water. Use :meth:`from_components` for given components.

    ``spreading`` makes the sea short-crested (MODEL.md §14; see docs/seas.md): ``None``
    keeps every component travelling towards ``direction_deg`` (long-crested, the
    default); ``"cos2"`` (ITTC, D ∝ cos²(μ − μ0) within ±90°) or ``("cos2s", s)``
    (Longuet-Higgins, D ∝ cos^{2s}((μ − μ0)/2), s > 0: larger s, narrower) give each
    component one of the N equal-energy direction medians of D about ``direction_deg``,
    assigned by a permutation drawn after the phases from the same seed: frequencies,
    amplitudes, phases and Hs are those of the long-crested sea of the same seed.
    :meth:`combine` adds seas (a wind sea and a swell).

    Raises
    ------
    ValueError, TypeError
        When an argument is out of range or of the wrong type, naming it and its value.

    Examples
    --------
    >>> import math
    >>> sea = Sea(1.5, direction_deg=30.0, n_components=50, seed=1)
    >>> len(sea)
    50
    >>> a = sea.components()["amplitude"]
    >>> round(4 * math.sqrt(float(np.sum(a * a)) / 2), 12)  # Hs of the components
    1.5
    >>> float(sea.elevation(0.0)) == float(Sea(1.5, 30.0, 50, seed=1).elevation(0.0))
    True
    >>> short = Sea(1.5, direction_deg=30.0, seed=1, spreading=("cos2s", 10))
    >>> bool(np.array_equal(short.components()["phase"], sea.components()["phase"]))
    True
    """

    __slots__ = (
        "_c",
        "hs",
        "direction_deg",
        "n_components",
        "seed",
        "spectrum",
        "_extra",
        "spreading",
    )

    def __init__(
        self,
        hs: float,
        direction_deg: float = _SD["direction_deg"],
        n_components: int = _SD["n_components"],
        seed: int = _SD["seed"],
        spectrum: str = _SD["spectrum"],
        *,
        tp: Optional[float] = None,
        gamma: Optional[float] = None,
        scale_to_hs: bool = _SD["scale_to_hs"],
        spreading: Spreading = None,
    ) -> None:
        if not isinstance(spectrum, str):
            raise TypeError(f"spectrum must be a str, got {spectrum!r}")
        if not isinstance(scale_to_hs, (bool, np.bool_)):
            # bool() would make any object, "no" included, a yes
            raise TypeError(f"scale_to_hs must be a bool, got {short_repr(scale_to_hs)}")
        # degrees, which the binding (taking rad) cannot name
        if not math.isfinite(real("direction_deg", direction_deg)):
            raise ValueError(f"invalid direction_deg = {direction_deg}: must be finite (deg)")
        direction = math.radians(float(direction_deg))
        self._c = _core.sea_components(
            hs, direction, n_components, seed, spectrum, tp, gamma, bool(scale_to_hs), spreading
        )
        self.hs = float(hs)
        self.direction_deg = float(direction_deg)
        self.n_components = int(n_components)
        self.seed = int(seed)
        self.spectrum = spectrum
        self._extra = {"tp": tp, "gamma": gamma, "scale_to_hs": bool(scale_to_hs)}
        self.spreading = _spreading(spreading)

    @classmethod
    def from_components(cls, omega: Any, amplitude: Any, phase: Any, direction: Any) -> "Sea":
        """A sea of given components: ω (rad/s), a (m), ε (rad), μ (rad, earth frame, the
        direction of travel). Arrays of equal length; validated."""
        self = cls.__new__(cls)
        self._c = _core.check_components((omega, amplitude, phase, direction))
        a = self._c[1]
        self.hs = _core.hs_from_amplitudes(a)
        mu = self._c[3]
        self.direction_deg = float(np.degrees(mu[0])) if len(mu) else 0.0
        self.n_components = len(a)
        self.seed = None  # type: ignore[assignment]
        self.spectrum = "given"
        self._extra = {}
        self.spreading = None
        return self

    @classmethod
    def combine(cls, *seas: "Sea") -> "Sea":
        """The union of seas, e.g. a wind sea and a swell (MODEL.md §14): their
        components appended in order, each keeping its own direction, spectrum and seed.

        Parameters
        ----------
        *seas : Sea
            One or more seas.

        Returns
        -------
        Sea
            The combined sea: ``hs`` = 4·√(Σa²/2) over all components (the root sum of
            squares of the parts' Hs), ``direction_deg`` the first sea's,
            ``spectrum == "combined"``; :meth:`spectrum_density` is the sum of the parts'.

        Raises
        ------
        TypeError
            When an argument is not a :class:`Sea`.
        ValueError
            When no sea is given, or the union holds more components than the core takes.

        Examples
        --------
        >>> wind = Sea(2.0, direction_deg=30.0, seed=1, spreading="cos2")
        >>> swell = Sea(1.0, direction_deg=80.0, n_components=20, seed=2, spectrum="jonswap", tp=12.0)
        >>> both = Sea.combine(wind, swell)
        >>> len(both), round(both.hs, 12) == round(5**0.5, 12)
        (70, True)
        """
        if not seas:
            raise ValueError("Sea.combine needs at least one sea")
        for i, s in enumerate(seas):
            if not isinstance(s, Sea):
                raise TypeError(f"seas[{i}] must be a fshv.Sea, got {type(s).__name__}")
        union = tuple(np.concatenate([s._c[k] for s in seas]) for k in range(4))
        self = cls.__new__(cls)
        self._c = _core.check_components(union)
        self.hs = _core.hs_from_amplitudes(self._c[1])
        self.direction_deg = seas[0].direction_deg
        self.n_components = len(self._c[0])
        self.seed = None  # type: ignore[assignment]
        self.spectrum = "combined"
        self._extra = {"parts": tuple(seas)}
        self.spreading = None
        return self

    @classmethod
    def calm(cls) -> "Sea":
        """Calm water (no components)."""
        return cls(0.0)

    def components(self) -> Dict[str, np.ndarray]:
        """``{"omega", "amplitude", "phase", "direction"}`` as float64 arrays (copies)."""
        keys = ("omega", "amplitude", "phase", "direction")
        return {k: v.copy() for k, v in zip(keys, self._c)}

    def elevation(self, t: Any, north: float = 0.0, east: float = 0.0) -> np.ndarray:
        """Wave elevation ζ = Σ a_j cos θ_j at the times ``t`` and a fixed point.

        Parameters
        ----------
        t : float or array_like
            Times, s.
        north, east : float, optional
            The point, m (earth frame).

        Returns
        -------
        float or numpy.ndarray
            ζ, m, of the shape of ``t``.

        Raises
        ------
        ValueError, TypeError
            When ``t`` or the point is not finite real numbers.
        """
        scalar = np.ndim(t) == 0
        out = _core.sea_elevation(
            self._c,
            np.atleast_1d(real_array("t", t)),
            real("north", north),
            real("east", east),
        )
        return out[0] if scalar else out

    def spectrum_density(self, omega: Any) -> np.ndarray:
        """The target spectrum S(ω) (m²·s) of this sea, for plots (ITTC or JONSWAP; a
        combined sea's is the sum of its parts'; the frequency spectrum, whatever the
        spreading)."""
        if self.spectrum == "given":
            raise ValueError("a sea of given components has no target spectrum")
        e = self._extra
        if self.spectrum == "combined":
            parts = [p.spectrum_density(omega) for p in e["parts"]]
            return np.sum(parts, axis=0)
        return _core.spectrum_density(
            self.hs, omega, self.spectrum, e["tp"], e["gamma"], e["scale_to_hs"]
        )

    def _as_core(self):
        return self._c

    def __len__(self) -> int:
        return len(self._c[0])

    def __repr__(self) -> str:
        if self.spectrum == "given":
            return f"Sea.from_components(n={len(self)}, hs={self.hs:.4g})"
        if self.spectrum == "combined":
            return f"Sea.combine({', '.join(map(repr, self._extra['parts']))})"
        more = "".join(
            f", {k}={v!r}"
            for k, v in self._extra.items()
            if v is not None and not (k == "scale_to_hs" and v == _SD["scale_to_hs"])
        )
        more += "" if self.spreading is None else f", spreading={self.spreading!r}"
        return (
            f"Sea(hs={self.hs!r}, direction_deg={self.direction_deg!r}, n_components={self.n_components!r}, "
            f"seed={self.seed!r}, spectrum={self.spectrum!r}{more})"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sea):
            return NotImplemented
        return all(np.array_equal(a, b) for a, b in zip(self._c, other._c))

    __hash__ = None  # type: ignore[assignment]

    def __getstate__(self):
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)


__all__ = ["Sea", "Spreading"]
