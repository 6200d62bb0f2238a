"""Model inputs: what a run is made of, before anything is simulated.

- the parameter objects of MODEL.md §2–3 (:class:`Vessel`, :class:`Servo`), the wave
  geometry of §8 (:class:`WaveGeometry`), the gains of §4–6 and §10 (:class:`Gains`), the
  plant's flap limits of §12 (:class:`FlapLimits`), sensors of §13 with the faults of
  §18 (:class:`Sensors`) and the slow estimator of §17 (:class:`Estimator`), with the Rust
  core's defaults (:data:`DEFAULTS`);
- the seas of §8 and §14 (:class:`Sea`);
- the draw distributions of a Monte Carlo batch (:class:`SeaDistribution`,
  :class:`SwellDistribution`, :class:`Uncertainty`);
- the study presets (:mod:`fshv.model.presets`: the paper's perturbed plant and sea).

This layer imports nothing else of fshv but the compiled core.
"""

from . import presets
from .distributions import SERVO_FIELDS, SeaDistribution, SwellDistribution, Uncertainty
from .params import DEFAULTS, Estimator, FlapLimits, Gains, Servo, Vessel, WaveGeometry
from .sea import Sea
from .sensors import SENSOR_CHANNELS, Sensors

__all__ = [
    "Vessel",
    "Servo",
    "WaveGeometry",
    "Gains",
    "FlapLimits",
    "Sensors",
    "Estimator",
    "SENSOR_CHANNELS",
    "DEFAULTS",
    "Sea",
    "SeaDistribution",
    "SwellDistribution",
    "Uncertainty",
    "SERVO_FIELDS",
    "presets",
]
