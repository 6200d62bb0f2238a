"""The closed loop from Python: :class:`Simulator` runs in Rust (GIL released) and returns a
:class:`Trajectory` of numpy arrays built in Rust."""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._util.checks import course_rad, course_steps_deg, course_steps_rad
from .model.params import (
    DEFAULTS,
    Estimator,
    FlapLimits,
    Gains,
    Sensors,
    Servo,
    Vessel,
    WaveGeometry,
)
from .model.sea import Sea

_SIM = DEFAULTS["simulator"]
#: The names of :meth:`Trajectory.metrics` (and of a batch's metrics), from the Rust core.
METRIC_NAMES = tuple(DEFAULTS["metric_names"])

#: The slow log's columns, from the one Rust list (``_core.LOG_COLUMNS``: name, width).
_SLOW = tuple(name for name, _ in _core.LOG_COLUMNS)
#: The measured ones (``measured_roll`` …), grouped as ``Trajectory.measured``.
_MEASURED = tuple(name for name in _SLOW if name.startswith("measured_"))


class Measured:
    """What the slow controller saw at each slow tick (MODEL.md §13): ``roll``, ``yaw``
    (rad), ``roll_rate``, ``yaw_rate`` (rad/s), each of the shape of ``Trajectory.roll``.
    Without a sensor model they equal the true states exactly."""

    __slots__ = tuple(name[len("measured_") :] for name in _MEASURED)

    def __init__(self, d: Mapping[str, np.ndarray]) -> None:
        for k in self.__slots__:
            setattr(self, k, d["measured_" + k])

    def __repr__(self) -> str:
        return f"Measured(n={len(self.roll)})"


class FastLog:
    """Every fast substep (t_k + j T_f): ``t`` (s), and ``delta`` (rad), ``delta_rate``
    (rad/s), ``u_c`` of shape (N, 2), columns rudder/aileron; ``measured_delta``,
    ``measured_delta_rate`` (N, 2): what the fast controller saw (MODEL.md §13; the true
    δ, δ̇ without a sensor model)."""

    __slots__ = tuple(name for name, _ in _core.FAST_LOG_COLUMNS)

    def __init__(self, d: Mapping[str, np.ndarray]) -> None:
        for k in self.__slots__:
            setattr(self, k, d[k])

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return f"FastLog(n={len(self)})"


class Estimated:
    """What the slow estimator handed the slow controller at each logged tick (MODEL.md
    §17–18): ``roll``, ``yaw`` (rad), ``roll_rate``, ``yaw_rate`` (rad/s), ``b_p``, ``b_r``
    (the wave accelerations, rad/s²), shape (n+1,); ``rejected`` (n+1, 4) bool, the
    samples of [roll, yaw, roll_rate, yaw_rate] the correction left out (non-finite, or
    beyond the gate)."""

    __slots__ = ("roll", "yaw", "roll_rate", "yaw_rate", "b_p", "b_r", "rejected")

    def __init__(self, d: Mapping[str, np.ndarray]) -> None:
        for k in self.__slots__:
            setattr(self, k, d[k])

    def __len__(self) -> int:
        return len(self.roll)

    def __repr__(self) -> str:
        return f"Estimated(n={len(self)}, rejected={int(self.rejected.sum())})"


class Trajectory:
    """One run, one sample per slow tick k = 0..n (MODEL.md §9's logging rule).

    Shape (n+1,): ``t`` (s), ``roll``, ``yaw``, ``yaw_ref`` (rad), ``roll_rate``,
    ``yaw_rate`` (rad/s), ``north``, ``east`` (m), ``k1``. Shape (n+1, 2), columns
    rudder/aileron: ``delta``, ``delta_cmd`` (rad), ``delta_rate`` (rad/s), ``u_c``,
    ``f2_hat`` (rad/s²); ``wave_moment`` columns roll/yaw (N·m). ``measured`` holds what
    the slow controller saw (:class:`Measured`: ``roll``, ``yaw``, ``roll_rate``,
    ``yaw_rate``; the true states exactly without sensors). ``estimated`` is what the
    slow estimator handed the slow controller (:class:`Estimated`), None without one.
    ``fast`` is the fast-rate :class:`FastLog` when asked for. A run whose state went non-finite or rolled
    past 90° stops there: ``diverged`` is True, ``diverged_at`` its time (s), and the
    arrays hold the finite samples before it. ``course_deg`` is the run's course command
    and ``course_steps_deg`` its later commands, ``(t_s, course_deg)`` pairs (empty
    without steps).
    """

    #: The run's course steps, ``(t_s, course_deg)`` (a class default: trajectories
    #: pickled before steps existed have none).
    course_steps_deg: Tuple[Tuple[float, float], ...] = ()

    def __init__(
        self,
        d: Dict[str, Any],
        course_deg: float,
        controller: str,
        course_steps_deg: Tuple[Tuple[float, float], ...] = (),
    ) -> None:
        for k in _SLOW:
            if k not in _MEASURED:
                setattr(self, k, d[k])
        self.measured = Measured(d)
        self.fast: Optional[FastLog] = FastLog(d["fast"]) if d["fast"] is not None else None
        est = d.get("estimated")
        self.estimated: Optional[Estimated] = Estimated(est) if est is not None else None
        self.diverged_at: Optional[float] = d["diverged_at"]
        self.diverged_reason: Optional[str] = d["diverged_reason"]
        self.course_deg = float(course_deg)
        if course_steps_deg:
            self.course_steps_deg = tuple(course_steps_deg)
        self.controller = controller
        self._metrics: Dict[str, float] = dict(d["metrics"])

    t: np.ndarray
    roll: np.ndarray
    yaw: np.ndarray
    roll_rate: np.ndarray
    yaw_rate: np.ndarray
    north: np.ndarray
    east: np.ndarray
    k1: np.ndarray
    yaw_ref: np.ndarray
    delta: np.ndarray
    delta_rate: np.ndarray
    delta_cmd: np.ndarray
    u_c: np.ndarray
    f2_hat: np.ndarray
    wave_moment: np.ndarray
    measured: Measured

    @property
    def diverged(self) -> bool:
        """True when the run stopped early (non-finite, capsized or singular)."""
        return self.diverged_at is not None

    def metrics(self) -> Dict[str, float]:
        """Run metrics, computed in Rust over every slow tick (also when the log is decimated):
        ``rms_heading_error_deg``/``max_heading_error_deg`` (ψ_d − ψ, wrapped),
        ``rms_roll_deg``/``max_roll_deg``, ``max_delta_r_deg``/``max_delta_a_deg``,
        ``rms_u_c_r``/``rms_u_c_a``, ``settling_time_s`` (to within 1° of the command; NaN if
        not settled), ``final_heading_error_deg`` and ``steady_rms_heading_error_deg``
        (ψ_c − ψ, last quarter), ``duration_s``; with ``course_steps`` ψ_c is the command in
        force at each sample, and the settling time (still from t = 0) is taken after the
        last step; the flap-limit metrics of MODEL.md §12
        over the servo substeps, ``stop_fraction_r``/``_a`` (share at the deflection stop),
        ``rate_limit_fraction_r``/``_a`` (share in which the rate limit acted), both 0
        without :class:`~fshv.FlapLimits`, and ``max_delta_rate_r_deg_s``/``_a_deg_s``;
        the seakeeping and autopilot measures, ``rms_roll_rate_deg_s``/``max_roll_rate_deg_s``
        (φ̇), ``rms_delta_rate_r_deg_s``/``_a_deg_s`` (δ̇ at the slow ticks),
        ``rms_delta_r_deg``/``_a_deg`` (δ), ``max_u_c_r``/``max_u_c_a`` (max |u_c| over every
        fast substep, not only the logged first of each tick: the control amplitude, MODEL.md
        §15), ``max_roll_turn_deg`` (max |φ| while the reference turns, |ψ_d − ψ_c| > 1°; 0 if
        it never does) and ``koyama_cost``, a Koyama-type autopilot cost: the mean over the
        ticks of e_ψ² + λ δ_R² (deg², e_ψ = ψ_d − ψ wrapped, λ = 0.1 [assumed], the weight
        usually quoted with Koyama's (1967) criterion; no roll term, weight 0 in Rust's
        ``KOYAMA_ROLL_WEIGHT``); ``rms_u_c_fast_r``/``_a`` (rms u_c over every fast
        substep: the control energy; ``rms_u_c_r`` samples each tick's first u_c, which
        under the zero-order hold is the peak of its spike, MODEL.md §15); the faults' counts
        ``held_ticks_slow`` and ``rejected_roll``/``_yaw``/``_roll_rate``/``_yaw_rate``
        (MODEL.md §18); ``rms_delta_rate_deg_s``, the flap activity of both surfaces,
        √((``rms_delta_rate_r_deg_s``² + ``rms_delta_rate_a_deg_s``²)/2);
        ``rms_delta_rate_fast_deg_s``, the same over every fast substep (a fast loop can
        move its flaps inside each tick and have them at rest at the ticks, which the slow
        samples miss); plus ``diverged`` (0/1)."""
        m = dict(self._metrics)
        m["diverged"] = float(self.diverged)
        return m

    def __len__(self) -> int:
        return len(self.t)

    def to_dict(self) -> Dict[str, np.ndarray]:
        """All slow-rate arrays by name (the measured ones as ``measured_roll`` …)."""
        out = {k: getattr(self, k) for k in _SLOW if k not in _MEASURED}
        out.update({k: getattr(self.measured, k[len("measured_") :]) for k in _MEASURED})
        return out

    def plot(self, path: Optional[str] = None, **kwargs: Any):
        """Overview figure (heading, roll, deflections, u_c); saved to ``path`` if given."""
        from ._util.plotting import plot_trajectory

        return plot_trajectory(self, path=path, **kwargs)

    def __repr__(self) -> str:
        end = f"{self.t[-1]:.2f}" if len(self.t) else "-"
        state = f", diverged_at={self.diverged_at:.2f}" if self.diverged else ""
        return f"Trajectory(controller={self.controller!r}, course_deg={self.course_deg:g}, n={len(self)}, t_end={end}{state})"


#: The constructor's arguments, in its order (``config()`` and ``replace()`` derive from it).
_ARGUMENTS = tuple(_core.CONFIG_KEYS)


def _coerce(obj: Any, cls: type, name: str, default: bool = False) -> Any:
    """A parameter object from an instance, a dict of its fields, or None (defaults, or
    None for the plant: the controllers' model)."""
    if obj is None:
        return cls() if default else None
    if isinstance(obj, cls):
        return obj
    if isinstance(obj, Mapping):
        return cls._of(obj, name)
    raise TypeError(
        f"{name} must be a fshv.{cls.__name__} (or a dict of its fields), got {type(obj).__name__}"
    )


_PARAMETER_TYPES = (Vessel, Servo, WaveGeometry, Gains, FlapLimits, Sensors, Estimator)


def _plain(v: Any) -> Any:
    """A constructor argument as the Rust core takes it (parameter objects as dicts)."""
    return v.to_dict() if isinstance(v, _PARAMETER_TYPES) else v


class Simulator:
    """The closed loop of MODEL.md: plant, controllers and the multi-rate scheme.

    ``controller`` is ``"rise_dob"`` (the paper's RISE + DOB) or ``"state_feedback"`` (its
    baseline, MODEL.md §6). The controllers use ``vessel``/``servo``; the simulated plant
    uses ``plant_vessel``/``plant_servo`` (default: the same), which is how model
    uncertainty is simulated. ``slow_dt`` = T_s (s), ``fast_substeps`` = m (even ≥ 2,
    T_f = T_s/m). ``reference_wn`` (rad/s) and ``reference_zeta`` shape the course
    reference (MODEL.md §7); optional ``reference_r_max`` (rad/s) and ``reference_a_max``
    (rad/s²) limit the turn rate and acceleration it asks for (MODEL.md §16;
    :data:`fshv.model.presets.TYPICAL_TURN_LIMITS`). Optional ``delta_max``/``u_max`` (per
    surface) clamp the commanded deflection (with anti-windup) and the servo command: the
    controllers' own limits; MODEL.md has none. ``plant_limits`` (:class:`~fshv.FlapLimits`)
    are the simulated flaps' physical stops and rate limits (MODEL.md §12), which the
    controllers are not told of; ``sensors`` (:class:`~fshv.Sensors`) what the controllers
    measure instead of the states (MODEL.md §13). docs/realistic.md tells how the two
    kinds of limits interplay. ``estimator`` (:class:`~fshv.Estimator`) puts MODEL.md §17's
    Kalman filter between the slow sensors and the slow controller, with §18's gating of
    faulty samples. ``command_hold`` is how δ_cmd reaches the fast loop within a
    tick (MODEL.md §15): ``"zoh"`` (held, §9; the default) or ``"ramp"`` (from the previous
    tick's command to this tick's at the last substep, which removes most of the u_c
    spikes the hold causes); the logged ``delta_cmd`` and ``u_c`` are unchanged by it.

    A Simulator is immutable, picklable and thread-safe; runs release the GIL.
    """

    def __init__(
        self,
        vessel: Optional[Vessel] = None,
        servo: Optional[Servo] = None,
        gains: Optional[Gains] = None,
        controller: str = _SIM["controller"],
        slow_dt: float = _SIM["slow_dt"],
        fast_substeps: int = _SIM["fast_substeps"],
        plant_vessel: Optional[Vessel] = None,
        plant_servo: Optional[Servo] = None,
        wave_geometry: Optional[WaveGeometry] = None,
        reference_wn: float = _SIM["reference_wn"],
        reference_zeta: float = _SIM["reference_zeta"],
        *,
        delta_max: Union[None, float, Sequence[float]] = None,
        u_max: Union[None, float, Sequence[float]] = None,
        reference_r_max: Optional[float] = None,
        reference_a_max: Optional[float] = None,
        plant_limits: Optional[FlapLimits] = None,
        sensors: Optional[Sensors] = None,
        command_hold: str = _SIM["command_hold"],
        estimator: Optional[Estimator] = None,
    ) -> None:
        fields = {
            "vessel": _coerce(vessel, Vessel, "vessel", default=True),
            "servo": _coerce(servo, Servo, "servo", default=True),
            "gains": _coerce(gains, Gains, "gains", default=True),
            "plant_vessel": _coerce(plant_vessel, Vessel, "plant_vessel"),
            "plant_servo": _coerce(plant_servo, Servo, "plant_servo"),
            "wave_geometry": _coerce(wave_geometry, WaveGeometry, "wave_geometry", default=True),
            "controller": controller,
            "slow_dt": slow_dt,
            "fast_substeps": fast_substeps,
            "reference_wn": reference_wn,
            "reference_zeta": reference_zeta,
            "delta_max": delta_max,
            "u_max": u_max,
            "reference_r_max": reference_r_max,
            "reference_a_max": reference_a_max,
            "plant_limits": _coerce(plant_limits, FlapLimits, "plant_limits"),
            "sensors": _coerce(sensors, Sensors, "sensors"),
            "command_hold": command_hold,
            "estimator": _coerce(estimator, Estimator, "estimator"),
        }
        # the binding checks the types and values, once
        core = _core.Simulator({k: _plain(v) for k, v in fields.items()})
        fields.update(
            slow_dt=float(slow_dt),
            fast_substeps=int(fast_substeps),
            reference_wn=float(reference_wn),
            reference_zeta=float(reference_zeta),
            reference_r_max=None if reference_r_max is None else float(reference_r_max),
            reference_a_max=None if reference_a_max is None else float(reference_a_max),
        )
        for k, v in fields.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "_core", core)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(
            f"a Simulator is immutable: use sim.replace({name}=...) for one with another {name}"
        )

    def __delattr__(self, name: str) -> None:
        raise AttributeError("a Simulator is immutable")

    def arguments(self) -> Dict[str, Any]:
        """The constructor's arguments, as this Simulator holds them."""
        return {k: getattr(self, k) for k in _ARGUMENTS}

    def config(self) -> Dict[str, Any]:
        """The plain-dict configuration the Rust core takes (picklable)."""
        return {k: _plain(v) for k, v in self.arguments().items()}

    @property
    def fast_dt(self) -> float:
        """T_f = T_s / m, s."""
        return self.slow_dt / self.fast_substeps

    def replace(self, **changes: Any) -> "Simulator":
        """A new Simulator with some arguments changed."""
        unknown = set(changes) - set(_ARGUMENTS)
        if unknown:
            raise TypeError(f"unknown Simulator argument(s): {', '.join(sorted(unknown))}")
        return Simulator(**{**self.arguments(), **changes})

    def run(
        self,
        course_deg: float,
        duration: float,
        sea: Optional[Sea] = None,
        servo_disturbance: Union[Sequence[float], Mapping[str, Any], None] = (0.0, 0.0),
        initial: Optional[Mapping[str, float]] = None,
        *,
        fast_log: bool = False,
        decimate: int = _SIM["decimate"],
        seed: int = 0,
        course_steps: Optional[Sequence[Tuple[float, float]]] = None,
    ) -> Trajectory:
        """Simulate a course change to ``course_deg`` (deg, not wrapped: 350 turns 350°
        to starboard) for ``duration`` s, in ``sea`` (None: calm water); with
        ``course_steps``, later course changes: ``[(20, 90), (50, 30)]`` commands 90° from
        t = 20 s and 30° from t = 50 s.

        ``servo_disturbance``: the d2 bias per surface (rad/s²), or a dict with ``bias``,
        ``amplitude`` (rad/s²) and ``frequency`` (rad/s): d2 = bias + amplitude·sin(ω t).
        ``initial``: any of ``roll``, ``yaw`` (rad), ``roll_rate``, ``yaw_rate`` (rad/s).
        ``fast_log`` also keeps every fast substep; ``decimate`` keeps every k-th slow
        sample (metrics still use all).

        Parameters
        ----------
        course_deg : float
            The course command ψ_c, deg.
        duration : float
            Simulated time, s.
        sea : Sea, optional
            The waves; None: calm water.
        servo_disturbance : pair of float or dict, optional
            d2 per surface (rudder, aileron), rad/s², or ``{"bias", "amplitude",
            "frequency"}``.
        initial : dict, optional
            Initial ``roll``, ``yaw`` (rad), ``roll_rate``, ``yaw_rate`` (rad/s).
        fast_log : bool, optional
            Also log every fast substep (``Trajectory.fast``).
        decimate : int, optional
            Keep every ``decimate``-th slow sample.
        seed : int, optional
            Keys the sensor noise of this run (MODEL.md §13; unused without ``sensors``):
            the same seed gives the same run. The sea's phases have their own seed.
        course_steps : sequence of (float, float), optional
            ``(t_s, course_deg)`` pairs: from the slow tick at t_s (s; one within 1e-9 of a
            tick is that tick) the command is ``course_deg`` (deg, not wrapped), until the
            next step. Times > 0, increasing and before ``duration``; at most
            ``_core.MAX_COURSE_STEPS`` (16) steps. None: ``course_deg`` throughout. The
            metrics compare with the command in force at each sample.

        Returns
        -------
        Trajectory
            The run; ``diverged`` says whether it stopped early.

        Raises
        ------
        ValueError
            When a value is out of range (a course step's error names it:
            ``course_steps[1].t_s``), or the log would not fit in memory.
        TypeError
            When an argument has the wrong type.
        KeyboardInterrupt
            On Ctrl-C: the run stops within tens of ms.
        """
        if sea is not None and not isinstance(sea, Sea):
            raise TypeError(f"sea must be a fshv.Sea or None, got {type(sea).__name__}")
        course = course_rad(course_deg)  # degrees: the binding sees rad
        steps = course_steps_deg(course_steps)
        if not isinstance(fast_log, (bool, np.bool_)):
            raise TypeError(f"fast_log must be a bool, got {fast_log!r}")
        if initial is not None and not isinstance(initial, Mapping):
            raise TypeError(f"initial must be a dict, got {type(initial).__name__}")
        if (
            isinstance(decimate, (int, np.integer))
            and not isinstance(decimate, bool)
            and decimate < 1
        ):
            raise ValueError(f"invalid decimate = {decimate}: must be an integer >= 1")
        d = self._core.run(
            course,
            duration,
            None if sea is None else sea._as_core(),
            servo_disturbance,
            None if initial is None else dict(initial),
            decimate,
            bool(fast_log),
            seed,
            course_steps_rad(steps),
        )
        return Trajectory(d, float(course_deg), self.controller, steps)

    def __repr__(self) -> str:
        extra = []
        if self.plant_vessel is not None and self.plant_vessel != self.vessel:
            extra.append("plant_vessel=…")
        if self.plant_servo is not None and self.plant_servo != self.servo:
            extra.append("plant_servo=…")
        for name in ("reference_r_max", "reference_a_max", "plant_limits", "sensors", "estimator"):
            if getattr(self, name) is not None:
                extra.append(f"{name}=…")
        if self.command_hold != _SIM["command_hold"]:
            extra.append(f"command_hold={self.command_hold!r}")
        more = (", " + ", ".join(extra)) if extra else ""
        return (
            f"Simulator(controller={self.controller!r}, slow_dt={self.slow_dt!r}, "
            f"fast_substeps={self.fast_substeps!r}{more})"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Simulator):
            return NotImplemented
        return self.config() == other.config()

    __hash__ = None  # type: ignore[assignment]

    def __getstate__(self) -> Dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_core"}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        state.setdefault("estimator", None)  # pickled before the estimator existed
        self.__dict__.update(state)
        object.__setattr__(self, "_core", _core.Simulator(self.config()))


__all__ = ["Simulator", "Trajectory", "FastLog", "Measured", "Estimated", "METRIC_NAMES"]
