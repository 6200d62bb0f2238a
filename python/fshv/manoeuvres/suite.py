"""The items of a manoeuvre suite and the standard suite of issue 22.

What a Monte Carlo draw fixes and what an item fixes:

- a draw (run index ``i`` of the batch seed) fixes Hs, the sea's phase seed, the plant
  uncertainty and the sensor-noise seed, whatever the item: the Rust batch draws them from
  ``(seed, i)`` alone, and draws the wave direction's uniform whether or not the
  direction is fixed, so the other draws do not move;
- a course-keeping item fixes the relative wave heading ``wave_heading_deg`` = β, in the
  seakeeping convention of :func:`fshv.operability`: 0° following seas (from
  astern), 45° from the starboard quarter, 90° beam seas from starboard, 135° from the
  starboard bow, 180° head seas; the waves then travel towards μ = ψ_c − β (MODEL.md §8's
  direction of travel, ψ_c the course). A swell drawn relative to the wind sea turns
  with it;
- a course-change or step item takes the draw's wave direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Dict, Iterator, Optional, Tuple

from .._util.checks import course_steps_deg, finite

_KINDS = ("course_keeping", "course_change", "steps")


@dataclass(frozen=True)
class Manoeuvre:
    """One closed-loop task of a suite.

    Parameters
    ----------
    name : str
        Its name in results (``replay(i, item=name)``), unique within a suite.
    duration_s : float
        Simulated time, s (> 0).
    course_deg : float, optional
        The course command, deg from the initial heading 0 (course keeping: 0).
    wave_heading_deg : float, optional
        The relative wave heading β, deg (0 following seas, 90 beam seas from
        starboard, 180 head seas: the module's convention). None: the draw's wave
        direction.
    course_steps : sequence of (float, float), optional
        ``(t_s, course_deg)``: after ``t_s`` s the command becomes ``course_deg`` (as
        :meth:`fshv.Simulator.run` takes them).
    weight : float, optional
        Its weight in the suite's weighted means (> 0; normalised over the suite).

    Raises
    ------
    ValueError, TypeError
        A value out of range or of the wrong type, named with its value.

    Examples
    --------
    >>> Manoeuvre("turn_60", 60.0, course_deg=60.0).kind
    'course_change'
    >>> Manoeuvre("keep_beam", 60.0, wave_heading_deg=90.0).wave_direction_deg()
    270.0
    """

    name: str
    duration_s: float
    course_deg: float = 0.0
    wave_heading_deg: Optional[float] = None
    course_steps: Tuple[Tuple[float, float], ...] = ()
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(
                f"invalid manoeuvre name = {self.name!r}: must be an identifier "
                "(letters, digits, underscores)"
            )
        where = f"manoeuvre {self.name!r}"
        duration = finite(f"{where}: duration_s", self.duration_s)
        if duration <= 0.0:
            raise ValueError(f"invalid {where}: duration_s = {duration}: must be > 0")
        weight = finite(f"{where}: weight", self.weight)
        if weight <= 0.0:
            raise ValueError(f"invalid {where}: weight = {weight}: must be > 0")
        object.__setattr__(self, "duration_s", duration)
        object.__setattr__(self, "weight", weight)
        object.__setattr__(self, "course_deg", finite(f"{where}: course_deg", self.course_deg))
        if self.wave_heading_deg is not None:
            object.__setattr__(
                self,
                "wave_heading_deg",
                finite(f"{where}: wave_heading_deg", self.wave_heading_deg),
            )
        steps = course_steps_deg(self.course_steps, f"{where}: course_steps")
        # the step times the run would refuse, refused here with the item's name (their
        # count is the run's to check)
        last = 0.0
        for k, (t, _) in enumerate(steps):
            if not last < t < duration:
                raise ValueError(
                    f"invalid {where}: course_steps[{k}].t_s = {t}: must be after "
                    f"{last:g} s (the previous step or the start) and before duration_s = {duration:g}"
                )
            last = t
        object.__setattr__(self, "course_steps", steps)

    @property
    def kind(self) -> str:
        """``"steps"`` (a schedule of course steps), ``"course_change"`` (a course other
        than the initial heading) or ``"course_keeping"``."""
        if self.course_steps:
            return "steps"
        return "course_change" if self.course_deg != 0.0 else "course_keeping"

    def wave_direction_deg(self) -> Optional[float]:
        """μ = ψ_c − β mod 360, the direction the waves travel towards (deg, the course
        ψ_c the one the item ends on) when the item fixes β; None when it takes the
        draw's direction."""
        if self.wave_heading_deg is None:
            return None
        final = self.course_steps[-1][1] if self.course_steps else self.course_deg
        return float((final - self.wave_heading_deg) % 360.0)

    def with_wave_heading(self, wave_heading_deg: Optional[float]) -> "Manoeuvre":
        """The same item with the relative wave heading β fixed (None: the draw's)."""
        return replace(self, wave_heading_deg=wave_heading_deg)

    def to_dict(self) -> Dict[str, Any]:
        """The item as plain data (what :meth:`Suite.to_dict` lists)."""
        out: Dict[str, Any] = {
            "name": self.name,
            "duration_s": self.duration_s,
            "course_deg": self.course_deg,
            "weight": self.weight,
        }
        if self.wave_heading_deg is not None:
            out["wave_heading_deg"] = self.wave_heading_deg
        if self.course_steps:
            out["course_steps"] = [list(s) for s in self.course_steps]
        return out


@dataclass(frozen=True)
class Suite:
    """Named, weighted manoeuvres; every draw of a batch runs every item.

    Parameters
    ----------
    items : sequence of Manoeuvre
        At least one, names unique.

    Raises
    ------
    ValueError
        No item, or a name twice.

    Examples
    --------
    >>> s = Suite([Manoeuvre("keep", 60.0, wave_heading_deg=90.0), Manoeuvre("turn", 60.0, course_deg=60.0)])
    >>> s.names, s.weights
    (('keep', 'turn'), (0.5, 0.5))
    """

    items: Tuple[Manoeuvre, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        items = tuple(self.items)
        for m in items:
            if not isinstance(m, Manoeuvre):
                raise TypeError(f"a suite's items are fshv.manoeuvres.Manoeuvre, got {m!r}")
        if not items:
            raise ValueError("a suite needs at least one manoeuvre")
        seen = set()
        for m in items:
            if m.name in seen:
                raise ValueError(f"manoeuvre name {m.name!r} appears twice in the suite")
            seen.add(m.name)
        object.__setattr__(self, "items", items)

    def __iter__(self) -> Iterator[Manoeuvre]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, name: str) -> Manoeuvre:
        for m in self.items:
            if m.name == name:
                return m
        raise KeyError(f"no manoeuvre {name!r} in the suite; it has {', '.join(self.names)}")

    @property
    def names(self) -> Tuple[str, ...]:
        """The items' names, in order."""
        return tuple(m.name for m in self.items)

    @property
    def weights(self) -> Tuple[float, ...]:
        """The items' weights normalised to sum to 1, in order."""
        total = sum(m.weight for m in self.items)
        return tuple(m.weight / total for m in self.items)

    @property
    def simulated_s(self) -> float:
        """Simulated time of one draw over the whole suite, s."""
        return sum(m.duration_s for m in self.items)

    def with_wave_heading(self, wave_heading_deg: Optional[float]) -> "Suite":
        """Every item with the relative wave heading β fixed (operability's cells)."""
        return Suite(tuple(m.with_wave_heading(wave_heading_deg) for m in self.items))

    def to_dict(self) -> Dict[str, Any]:
        """``{"items": [...]}``, plain data (:meth:`from_dict` reads it back)."""
        return {"items": [m.to_dict() for m in self.items]}

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Suite":
        """The suite of :meth:`to_dict`'s dict.

        Raises
        ------
        ValueError, TypeError
            An unknown key or a bad value, named.
        """
        known = {"name", "duration_s", "course_deg", "wave_heading_deg", "course_steps", "weight"}
        items = []
        for k, item in enumerate(d.get("items", ())):
            extra = set(item) - known
            if extra:
                raise ValueError(
                    f"unknown key(s) {sorted(extra)} in manoeuvre {k}; known: {sorted(known)}"
                )
            for key in ("name", "duration_s"):
                if key not in item:
                    raise ValueError(f"manoeuvre {k} has no {key!r}: {item!r}")
            items.append(Manoeuvre(**item))  # its checks normalise the steps
        return cls(tuple(items))


#: Relative wave headings of the standard suite's course keeping, deg (direction of
#: travel minus course).
WAVE_HEADINGS: Dict[str, float] = {
    "astern": 0.0,
    "quarter": 45.0,
    "beam": 90.0,
    "bow": 135.0,
    "ahead": 180.0,
}

#: The standard suite (issue 22): course keeping at 0° with the waves from astern, the
#: quarter, the beam, the bow and ahead (60 s each); course changes of 10° and 60°
#: (60 s each) and 150° (90 s); a ±20° step sequence (120 s: +20° at 0 s, then −20°, +20°
#: and −20° every 30 s). Weights \[assumed\]: the five course-keeping items share half
#: the weight (a vessel keeps its course most of the time), the four turning items the
#: other half.
STANDARD = Suite(
    tuple(
        Manoeuvre(f"keep_{where}", 60.0, wave_heading_deg=h, weight=0.1)
        for where, h in WAVE_HEADINGS.items()
    )
    + (
        Manoeuvre("turn_10", 60.0, course_deg=10.0, weight=0.125),
        Manoeuvre("turn_60", 60.0, course_deg=60.0, weight=0.125),
        Manoeuvre("turn_150", 90.0, course_deg=150.0, weight=0.125),
        Manoeuvre(
            "steps_20",
            120.0,
            course_deg=20.0,
            course_steps=((30.0, -20.0), (60.0, 20.0), (90.0, -20.0)),
            weight=0.125,
        ),
    )
)
