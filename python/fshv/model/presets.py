"""The study's standard cases: the paper's model uncertainties and disturbances.

The paper names "model uncertainties" without values; the project's perturbed plant
changes the hydrodynamic derivatives, the control derivatives and the servo speed by
the relative amounts of :data:`VESSEL_PERTURBATION` and :data:`SERVO_A2_PERTURBATION`,
with the controllers keeping Table 1 (the nominal model). Reports describe it with
:func:`describe_perturbation`, so the prose cannot drift from the numbers:

>>> describe_perturbation()
'roll damping +20 %, yaw damping −20 %, yaw inertia +10 %, rudder yaw moment −15 %, aileron roll moment −15 %, servo a2 +10 % (rudder) / −10 % (aileron)'
"""

from __future__ import annotations

from typing import Dict, Tuple

from .params import DEFAULTS, Servo, Vessel
from .sea import Sea

#: Servo disturbance d2 bias of the study, rad/s² (rudder, aileron), as in the shared test vector.
SERVO_DISTURBANCE: Tuple[float, float] = (10.0, -5.0)
#: Significant wave height of the paper's §4, m.
PAPER_HS = 1.5
#: Direction the study's waves travel towards, deg from north.
PAPER_WAVE_DIRECTION_DEG = 30.0
#: Relative change of each perturbed :class:`~fshv.Vessel` field in the "true" plant.
VESSEL_PERTURBATION: Dict[str, float] = {
    "k_p": 0.2,  # roll damping
    "n_r": -0.2,  # yaw damping
    "iz": 0.1,  # yaw inertia
    "n_delta_r": -0.15,  # rudder yaw moment
    "k_delta_a": -0.15,  # aileron roll moment
}
#: Relative change of the servo speed factor a2 per surface (rudder, aileron).
SERVO_A2_PERTURBATION: Tuple[float, float] = (0.1, -0.1)
#: MODEL.md §16's [assumed] typical turn limits of the reference (Rust's
#: ``TurnLimits::TYPICAL``): r_max = 5°/s and a_max = 2°/s², in rad/s and rad/s², as
#: keyword arguments of :class:`~fshv.Simulator` (``Simulator(**TYPICAL_TURN_LIMITS)``).
TYPICAL_TURN_LIMITS: Dict[str, float] = dict(DEFAULTS["turn_limits_typical"])
#: What each vessel field of :data:`VESSEL_PERTURBATION` is, in words.
FIELD_MEANING: Dict[str, str] = {
    "k_p": "roll damping",
    "n_r": "yaw damping",
    "iz": "yaw inertia",
    "n_delta_r": "rudder yaw moment",
    "k_delta_a": "aileron roll moment",
}


def perturbed_plant(scale: float = 1.0) -> Tuple[Vessel, Servo]:
    """The "true" vessel and servo of the robustness cases.

    Parameters
    ----------
    scale : float, optional
        Multiplies every relative change of :data:`VESSEL_PERTURBATION` and
        :data:`SERVO_A2_PERTURBATION` (0: the nominal plant).

    Returns
    -------
    tuple of (Vessel, Servo)
        The perturbed vessel and servo, for ``Simulator(plant_vessel=..., plant_servo=...)``.

    Raises
    ------
    ValueError
        When ``scale`` makes a field invalid (e.g. a negative inertia).
    """
    v = Vessel()
    pv = v.replace(
        **{name: getattr(v, name) * (1 + rel * scale) for name, rel in VESSEL_PERTURBATION.items()}
    )
    s = Servo()
    ps = s.replace(a2=tuple(a * (1 + rel * scale) for a, rel in zip(s.a2, SERVO_A2_PERTURBATION)))
    return pv, ps


def _percent(rel: float) -> str:
    return f"{rel * 100:+.3g} %".replace("-", "−")


def describe_perturbation() -> str:
    """The perturbed plant in words, from :data:`VESSEL_PERTURBATION` and
    :data:`SERVO_A2_PERTURBATION`.

    Returns
    -------
    str
        E.g. ``"roll damping +20 %, …, servo a2 +10 % (rudder) / −10 % (aileron)"``.
    """
    parts = [
        f"{FIELD_MEANING.get(name, name)} {_percent(rel)}"
        for name, rel in VESSEL_PERTURBATION.items()
    ]
    r, a = SERVO_A2_PERTURBATION
    parts.append(f"servo a2 {_percent(r)} (rudder) / {_percent(a)} (aileron)")
    return ", ".join(parts)


def paper_sea(seed: int = 1, n_components: int = 50) -> Sea:
    """The paper's sea: Hs = :data:`PAPER_HS` ITTC by equivalent energy division,
    travelling towards :data:`PAPER_WAVE_DIRECTION_DEG`.

    Parameters
    ----------
    seed : int, optional
        Decides the wave phases.
    n_components : int, optional
        Number of equal-energy wave components.

    Returns
    -------
    Sea
        The sea state.

    Raises
    ------
    ValueError
        When ``seed`` or ``n_components`` is out of range.
    """
    return Sea(
        PAPER_HS, direction_deg=PAPER_WAVE_DIRECTION_DEG, n_components=n_components, seed=seed
    )


__all__ = [
    "perturbed_plant",
    "describe_perturbation",
    "paper_sea",
    "SERVO_DISTURBANCE",
    "PAPER_HS",
    "PAPER_WAVE_DIRECTION_DEG",
    "VESSEL_PERTURBATION",
    "SERVO_A2_PERTURBATION",
    "FIELD_MEANING",
    "TYPICAL_TURN_LIMITS",
]
