"""One complete, reproducible set-up: :class:`Scenario`, with its TOML files."""

from __future__ import annotations

import dataclasses
import os
import re
import sys
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple, Union

from .. import _core
from .._util.checks import draw_spec, is_real, real
from ..model.distributions import SeaDistribution, SwellDistribution, Uncertainty
from ..model.params import DEFAULTS, Estimator, FlapLimits, Gains, Servo, Vessel, WaveGeometry
from ..model.sea import Sea
from ..model.sensors import Sensors
from ..simulator import Simulator
from . import _toml
from ._keys import ScenarioError

_SIM = DEFAULTS["simulator"]
PathLike = Union[str, "os.PathLike[str]"]
#: The builtin scenarios' folder, package data.
_BUILTIN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "builtin")
#: The first lines of a saved file.
_HEADER = (
    "# An fshv scenario (fshv.Scenario.load; docs/scenarios.md). Keys carry their units;\n"
    "# an optional table left out (flap limits, sensors, estimator, sea...) means none.\n"
)
#: The arguments of :class:`~fshv.Simulator` a scenario holds (all but the controller
#: and its gains).
SIMULATOR_FIELDS = tuple(k for k in _core.CONFIG_KEYS if k not in ("controller", "gains"))


def _limit(name: str, value: Any) -> Any:
    """A controller limit as the Simulator takes it: None, a number or a pair."""
    if value is None:
        return None
    if is_real(value):
        return real(name, value)
    if isinstance(value, (tuple, list)) and len(value) == 2 and all(map(is_real, value)):
        return (real(f"{name}[0]", value[0]), real(f"{name}[1]", value[1]))
    raise TypeError(f"{name} must be None, a number or a pair (rudder, aileron), got {value!r}")


def _disturbance(value: Any) -> Any:
    """A servo disturbance d2: None, a bias (number or pair), or a dict of its parts; a
    dict of the bias alone is that bias (the two run alike and write alike)."""
    if isinstance(value, dict):
        parts = {k: _limit(f"servo_disturbance.{k}", v) for k, v in value.items()}
        return parts["bias"] if set(parts) == {"bias"} else parts
    return _limit("servo_disturbance", value)


def _spreading(value: Any) -> Any:
    """A spreading in its canonical form: ``"cos2"``, ``("cos2s", s)`` or
    ``("cos2s", (lo, hi))``, numbers as floats."""
    if value is None or isinstance(value, str):
        return value
    name, s = value
    return (name, _limit("spreading.s", s))


def _canonical_sea(sea: Optional[SeaDistribution]) -> Optional[SeaDistribution]:
    if sea is None:
        return None
    if not isinstance(sea, SeaDistribution):
        raise TypeError(f"sea must be a fshv.SeaDistribution or None, got {type(sea).__name__}")
    w = sea.swell
    if w is not None and _spreading(w.spreading) != w.spreading:
        w = SwellDistribution(
            w.hs,
            w.tp,
            w.direction_deg,
            gamma=w.gamma,
            relative=w.relative,
            n_components=w.n_components,
            spreading=_spreading(w.spreading),
        )
    if w is not sea.swell or _spreading(sea.spreading) != sea.spreading:
        return sea.replace(spreading=_spreading(sea.spreading), swell=w)
    return sea


def _middle(r: Tuple[float, float]) -> float:
    return r[0] if r[0] == r[1] else 0.5 * (r[0] + r[1])


@dataclass(frozen=True)
class Scenario:
    """One complete, reproducible set-up of a study (docs/scenarios.md).

    - The true plant: ``plant_vessel``, ``plant_servo`` (None: the controllers' model),
      ``wave_geometry``, the flaps' physical limits ``plant_limits``, the ``sensors`` with
      their faults, and the servo disturbance d2 ``servo_disturbance`` (rad/s²: a bias
      per surface, or a dict of ``bias``, ``amplitude``, ``frequency``).
    - The controllers: their nominal model ``vessel``, ``servo``, their limits
      ``delta_max`` (rad) and ``u_max``, the slow ``estimator``, and the reference's
      ``reference_wn`` (rad/s), ``reference_zeta`` and turn limits ``reference_r_max``
      (rad/s), ``reference_a_max`` (rad/s²).
    - The sampling: ``slow_dt`` (s), ``fast_substeps``, ``command_hold``.
    - What a Monte Carlo batch draws: the ``sea`` (:class:`~fshv.SeaDistribution`, with
      its spreading and swell; None: calm water) and the plant ``uncertainty``
      (:class:`~fshv.Uncertainty`; None: the plant as given).

    The arguments are :class:`~fshv.Simulator`'s, as it takes them (SI units, every
    default the Rust core's: ``Scenario().simulator() == Simulator()``), and the batches'.
    A scenario is immutable and checked on construction (the simulator it builds, its
    draws); ``replace`` makes another. ``save``/``load`` write and read TOML whose keys
    carry their units (``delta_max_deg``, ``hs_m``, ``tau_b_s``), and a saved scenario
    loads back equal. :meth:`builtin` gives the shipped ones: ``paper`` (the paper's §4
    study) and ``realistic`` (the same on the realistic plant).

    Examples
    --------
    >>> import fshv
    >>> sc = fshv.Scenario.builtin("realistic")
    >>> sim = sc.simulator(controller="state_feedback")
    >>> sim.plant_limits == fshv.FlapLimits.typical(), sim.estimator == fshv.Estimator.typical()
    (True, True)
    >>> sorted(sc.draws())
    ['sea', 'servo_disturbance', 'uncertainty']
    >>> r = fshv.monte_carlo(4, 60.0, 5.0, simulator=sim, **sc.draws(), progress=False)
    >>> len(r)
    4
    >>> fshv.Scenario.from_toml(sc.to_toml()) == sc
    True
    """

    name: str = ""
    description: str = ""
    # the true plant
    plant_vessel: Optional[Vessel] = None
    plant_servo: Optional[Servo] = None
    wave_geometry: WaveGeometry = dataclasses.field(default_factory=WaveGeometry)
    plant_limits: Optional[FlapLimits] = None
    sensors: Optional[Sensors] = None
    servo_disturbance: Any = None
    # the controllers
    vessel: Vessel = dataclasses.field(default_factory=Vessel)
    servo: Servo = dataclasses.field(default_factory=Servo)
    delta_max: Union[None, float, Tuple[float, float]] = None
    u_max: Union[None, float, Tuple[float, float]] = None
    estimator: Optional[Estimator] = None
    reference_wn: float = _SIM["reference_wn"]
    reference_zeta: float = _SIM["reference_zeta"]
    reference_r_max: Optional[float] = None
    reference_a_max: Optional[float] = None
    # the sampling
    slow_dt: float = _SIM["slow_dt"]
    fast_substeps: int = _SIM["fast_substeps"]
    command_hold: str = _SIM["command_hold"]
    # what a batch draws
    sea: Optional[SeaDistribution] = None
    uncertainty: Optional[Uncertainty] = None

    __hash__ = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        for name in ("name", "description"):
            if not isinstance(getattr(self, name), str):
                raise TypeError(f"{name} must be a str, got {getattr(self, name)!r}")
        if self.uncertainty is not None and not isinstance(self.uncertainty, Uncertainty):
            what = type(self.uncertainty).__name__
            raise TypeError(f"uncertainty must be a fshv.Uncertainty or None, got {what}")
        fix = object.__setattr__
        for name in ("delta_max", "u_max"):
            fix(self, name, _limit(name, getattr(self, name)))
        fix(self, "servo_disturbance", _disturbance(self.servo_disturbance))
        fix(self, "sea", _canonical_sea(self.sea))
        sim = self.simulator()  # the Simulator checks its arguments, types and values
        for name in SIMULATOR_FIELDS:  # as the Simulator holds them (objects, floats, ints)
            fix(self, name, getattr(sim, name))
        # the plant equal to the model is the model's (as the Simulator's None)
        if self.plant_vessel is not None and self.plant_vessel == self.vessel:
            fix(self, "plant_vessel", None)
        if self.plant_servo is not None and self.plant_servo == self.servo:
            fix(self, "plant_servo", None)
        _core.check_batch(
            {
                "config": sim.config(),
                "course": 0.0,
                "duration": 1.0,
                "seed": 0,
                "decimate": 0,
                **draw_spec(self.sea, self.uncertainty, self.servo_disturbance),
            }
        )

    # --- what it builds -----------------------------------------------------------

    def simulator(
        self, controller: str = _SIM["controller"], gains: Optional[Gains] = None
    ) -> Simulator:
        """The closed loop of this scenario with ``controller`` and its ``gains``.

        Parameters
        ----------
        controller : {"rise_dob", "state_feedback"}, optional
            The controller.
        gains : Gains, optional
            Its gains (default ``Gains()``).

        Returns
        -------
        Simulator
            The plant, controllers' model and limits, estimator, reference and sampling
            of the scenario.

        Raises
        ------
        ValueError, TypeError
            An unknown controller or gains that are no :class:`~fshv.Gains`.
        """
        return Simulator(
            controller=controller,
            gains=gains,
            **{k: getattr(self, k) for k in SIMULATOR_FIELDS},
        )

    def draws(self) -> Dict[str, Any]:
        """What each run of a batch draws, as :func:`~fshv.monte_carlo` (and
        :func:`~fshv.compare`, :func:`~fshv.tune`) take it.

        Returns
        -------
        dict
            ``sea`` (SeaDistribution or None), ``uncertainty`` (Uncertainty or None) and
            ``servo_disturbance`` (the plant's d2, fixed; None: none).
        """
        return {
            "sea": self.sea,
            "uncertainty": self.uncertainty,
            "servo_disturbance": self.servo_disturbance,
        }

    def single_sea(
        self,
        seed: int = DEFAULTS["sea"]["seed"],
        swell_seed: Optional[int] = None,
        *,
        hs: Optional[float] = None,
        direction_deg: Optional[float] = None,
    ) -> Optional[Sea]:
        """The one sea of a single run (``fshv demo``, ``fshv hil``): the scenario's sea
        with each drawn value (Hs, direction, spreading s, the swell's Hs, Tp and
        direction) at the middle of its range, its phases of ``seed``.

        Parameters
        ----------
        seed : int, optional
            The wind sea's phases.
        swell_seed : int, optional
            The swell's phases (default ``seed + 1``).
        hs : float, optional
            The wind sea's Hs, m, instead of the scenario's.
        direction_deg : float, optional
            The direction it travels towards, deg, instead of the scenario's.

        Returns
        -------
        Sea or None
            The wind sea, combined with the swell when there is one
            (:meth:`~fshv.Sea.combine`); None when the scenario is in calm water (``sea``
            None) and no ``hs`` is given.

        Raises
        ------
        ValueError
            When a seed, ``hs`` or ``direction_deg`` is out of range (as :class:`Sea`
            says).

        Examples
        --------
        >>> sea = Scenario.builtin("paper").single_sea(seed=1)
        >>> sea.hs, sea.direction_deg, len(sea)
        (1.5, 30.0, 50)
        """
        s = self.sea
        if s is None:
            if hs is None:
                return None
            s = SeaDistribution(hs=0.0)
        spreading = s.spreading
        if isinstance(spreading, tuple) and isinstance(spreading[1], tuple):
            spreading = (spreading[0], _middle(spreading[1]))
        direction = _middle(s.direction_deg) if direction_deg is None else direction_deg
        wind = Sea(
            _middle(s.hs) if hs is None else hs,
            direction,
            s.n_components,
            seed,
            s.spectrum,
            tp=s.tp,
            gamma=s.gamma,
            scale_to_hs=s.scale_to_hs,
            spreading=spreading,
        )
        w = s.swell
        if w is None or _middle(w.hs) == 0:
            return wind
        swell = Sea(
            _middle(w.hs),
            _middle(w.direction_deg) + (direction if w.relative else 0.0),
            w.n_components,
            seed + 1 if swell_seed is None else swell_seed,
            "jonswap",
            tp=_middle(w.tp),
            gamma=w.gamma,
            spreading=w.spreading,
        )
        return Sea.combine(wind, swell)

    @classmethod
    def from_simulator(
        cls,
        simulator: Simulator,
        *,
        sea: Optional[SeaDistribution] = None,
        uncertainty: Optional[Uncertainty] = None,
        servo_disturbance: Any = None,
        name: str = "",
        description: str = "",
    ) -> "Scenario":
        """The scenario of a Simulator (all but its controller and gains) and draws.

        Parameters
        ----------
        simulator : Simulator
            Its plant, controllers' model and limits, estimator, reference, sampling.
        sea, uncertainty, servo_disturbance : optional
            What the batches draw, as :func:`~fshv.monte_carlo` takes them.
        name, description : str, optional
            What the scenario is called and is.

        Returns
        -------
        Scenario
            With ``scenario.simulator(simulator.controller, simulator.gains) == simulator``
            (when its plant is not given equal to the model, which the scenario holds as
            None).
        """
        if not isinstance(simulator, Simulator):
            raise TypeError(f"simulator must be a fshv.Simulator, got {type(simulator).__name__}")
        return cls(
            name=name,
            description=description,
            sea=sea,
            uncertainty=uncertainty,
            servo_disturbance=servo_disturbance,
            **{k: getattr(simulator, k) for k in SIMULATOR_FIELDS},
        )

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some fields changed (checked again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        Scenario
            The new scenario.

        Raises
        ------
        ValueError, TypeError
            A value the simulator or the batches refuse, or an unknown name.
        """
        return dataclasses.replace(self, **changes)

    # --- files ----------------------------------------------------------------------

    def to_toml(self) -> str:
        """The scenario as TOML text (what :meth:`save` writes).

        Returns
        -------
        str
            The text, with a comment header.
        """
        import tomli_w

        data = _toml.to_data(self)
        text = tomli_w.dumps(data)
        short = _one_line_arrays(text)
        return _HEADER + "\n" + (short if _loads(short, "") == data else text)

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> "Scenario":
        """A scenario from TOML text.

        Parameters
        ----------
        text : str
            The TOML.
        source : str, optional
            What the text is, for the errors (a file name).

        Returns
        -------
        Scenario
            The scenario, checked.

        Raises
        ------
        ScenarioError
            Not TOML, an unknown key, a value of the wrong type or out of its range: the
            message names ``source`` and the key.
        """
        kw = _toml.from_data(_loads(text, source), source)
        return _toml.build(source, lambda: cls(**kw))

    def save(self, path: PathLike) -> None:
        """Writes the scenario to ``path`` as TOML (:meth:`to_toml`).

        Parameters
        ----------
        path : path-like
            The file, overwritten.

        Raises
        ------
        OSError
            When it cannot be written.
        """
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.to_toml())

    @classmethod
    def load(cls, path: PathLike) -> "Scenario":
        """A scenario from a TOML file of :meth:`save` (or written by hand: a key left
        out takes its default, an optional table left out means none).

        Parameters
        ----------
        path : path-like
            The file.

        Returns
        -------
        Scenario
            The scenario, checked.

        Raises
        ------
        FileNotFoundError
            When there is no such file (the message names it).
        ScenarioError
            As :meth:`from_toml`, the file named.
        """
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except FileNotFoundError:
            raise FileNotFoundError(2, f"no scenario file {path!r}", path) from None
        return cls.from_toml(text, path)

    @staticmethod
    def builtin_names() -> List[str]:
        """The names of the shipped scenarios (``"paper"``, ``"realistic"``)."""
        return sorted(f[: -len(".toml")] for f in os.listdir(_BUILTIN) if f.endswith(".toml"))

    @classmethod
    def builtin(cls, name: str) -> "Scenario":
        """A shipped scenario (package data, ``fshv/scenario/builtin/NAME.toml``).

        - ``paper``: the paper's §4 study as :mod:`fshv.studies.paper` runs it: the
          perturbed plant of :func:`fshv.model.presets.perturbed_plant` with the servo
          bias d2 = (10, −5) rad/s², the controllers on Table 1, an Hs 1.5 m ITTC sea
          towards 30° of 50 components, no flap limits, exact sensors.
        - ``realistic``: the same on the realistic plant of
          ``fshv.studies.paper.realistic.realistic_settings()``: typical flap limits and
          sensors, the typical estimator, the typical turn limits, the controllers'
          limits at the stops; a cos² short-crested sea with a swell.

        Parameters
        ----------
        name : str
            One of :meth:`builtin_names`.

        Returns
        -------
        Scenario
            The scenario.

        Raises
        ------
        ScenarioError
            An unknown name (the message lists the known ones).
        """
        names = cls.builtin_names()
        if name not in names:
            raise ScenarioError(f"unknown builtin scenario {name!r}: one of {', '.join(names)}")
        return cls.load(os.path.join(_BUILTIN, f"{name}.toml"))

    # --- in words -------------------------------------------------------------------

    def summary(self) -> str:
        """The scenario in a few lines (what the ``fshv`` commands print).

        Returns
        -------
        str
            One line per part: plant, controllers, sampling, sea, uncertainty.
        """
        from ._summary import summary_lines

        return "\n".join(summary_lines(self))

    def __repr__(self) -> str:
        default = Scenario()
        changed = [
            f.name
            for f in dataclasses.fields(self)
            if f.name not in ("name", "description")
            and getattr(self, f.name) != getattr(default, f.name)
        ]
        more = "".join(f", {k}=…" for k in changed)
        return f"Scenario(name={self.name!r}{more})"


def _loads(text: str, source: str) -> Dict[str, Any]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python < 3.11
        import tomli as tomllib
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{source}: not TOML: {e}") from None


#: A multi-line array of plain numbers, booleans or short strings, as tomli-w writes them.
_ARRAY = re.compile(r"\[\n((?:    [-+\w.\"]+,\n)+)\]")


def _one_line_arrays(text: str) -> str:
    """tomli-w's arrays of scalars on one line each (``[25.0, 15.0]``)."""
    return _ARRAY.sub(
        lambda m: "[" + ", ".join(x.strip().rstrip(",") for x in m.group(1).splitlines()) + "]",
        text,
    )


__all__ = ["Scenario", "ScenarioError", "SIMULATOR_FIELDS"]
