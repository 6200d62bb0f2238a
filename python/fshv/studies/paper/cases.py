"""The study's cases (course × plant), controllers, surfaces and the paper's claims."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

from ... import _core
from ...model.params import Gains
from ...model.presets import (
    SERVO_DISTURBANCE,
    perturbed_plant,
)
from ...simulator import Simulator

#: The course commands of §4, deg.
COURSES: Tuple[float, float] = (-30.0, 60.0)
#: The plants: the nominal one and :func:`~fshv.model.presets.perturbed_plant`.
PLANTS: Tuple[str, str] = ("nominal", "perturbed")
#: The proposed controller and the standard one.
CONTROLLERS: Tuple[str, str] = ("rise_dob", "state_feedback")
LABELS = {"rise_dob": "proposed (RISE + DOB)", "state_feedback": "standard SP (state feedback)"}
SHORT = {"rise_dob": "proposed", "state_feedback": "standard"}
STYLE = {
    "rise_dob": dict(color="C0", ls="-", lw=1.1),
    "state_feedback": dict(color="C3", ls="--", lw=1.1),
}
#: The two flap surfaces, in the column order of every (n, 2) array.
SURFACES = ("rudder", "aileron")
#: Fast time-scale window of Figs. 7–10, s.
FAST_WINDOW_S = 0.5
#: Band of |ψ_d − ψ_c| that ends the turn window of claim 2, deg.
TURN_BAND_DEG = 1.0


@dataclass(frozen=True)
class Case:
    """One study case: a course command and a plant ("nominal" or "perturbed")."""

    course_deg: float
    plant: str

    @property
    def key(self) -> str:
        return f"course{self.course_deg:+g}_{self.plant}"

    @property
    def title(self) -> str:
        extra = "" if self.plant == "nominal" else f", servo bias d2 = {SERVO_DISTURBANCE} rad/s²"
        return f"{self.course_deg:g}° course change, {self.plant} plant{extra}"

    def simulator(self, controller: str, gains: Optional[Gains] = None) -> Simulator:
        """The case's closed loop.

        Parameters
        ----------
        controller : {"rise_dob", "state_feedback"}
            The controller.
        gains : Gains, optional
            Default: ``Gains()``.

        Returns
        -------
        Simulator
            With the perturbed plant of :func:`~fshv.model.presets.perturbed_plant` when the
            case's plant is ``"perturbed"``.
        """
        if self.plant == "nominal":
            return Simulator(controller=controller, gains=gains)
        pv, ps = perturbed_plant()
        return Simulator(controller=controller, gains=gains, plant_vessel=pv, plant_servo=ps)

    @property
    def servo_disturbance(self) -> Tuple[float, float]:
        return (0.0, 0.0) if self.plant == "nominal" else SERVO_DISTURBANCE


#: Every course × plant of the study.
CASES: Tuple[Case, ...] = tuple(Case(c, p) for c in COURSES for p in PLANTS)


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims and how it is measured (lower is better)."""

    key: str
    text: str
    measure: str
    metrics: Tuple[str, ...]


#: The paper's §4 claims and how each is judged.
CLAIMS: Tuple[Claim, ...] = (
    Claim(
        "convergence",
        "faster convergence",
        f"settling time (|ψ_c − ψ| < {_core.SETTLING_BAND_DEG:g}° for good), s",
        ("settling_time_s",),
    ),
    Claim(
        "transient_roll",
        "smaller transient roll",
        "max |φ| during the turn, deg",
        ("max_roll_turn_deg",),
    ),
    Claim(
        "precision",
        "higher steady-state precision",
        "rms of ψ_c − ψ over the last quarter, deg",
        ("steady_rms_heading_error_deg",),
    ),
    Claim(
        "amplitude",
        "lower control amplitude",
        "max |u_c| on both surfaces",
        ("max_u_c_r", "max_u_c_a"),
    ),
    Claim(
        "energy",
        "less control energy (4b)",
        "rms u_c over every substep, both surfaces",
        ("rms_u_c_fast_r", "rms_u_c_fast_a"),
    ),
)
