"""fshv: course keeping of a fully submerged hydrofoil vessel in irregular waves.

Implements Liu, Xu & Zhang (2017) as corrected by the project's MODEL.md: the roll/yaw
vessel, the second-order flap servo, the RISE slow loop, the disturbance-observer fast
loop, the standard singular-perturbation baseline, and equal-energy irregular seas. The
engine is Rust (``fshv._core``); this package adds parameter objects, batches,
statistics, tuning, studies, plots and a CLI, in subpackages by domain:
:mod:`fshv.model`, :mod:`fshv.simulator`, :mod:`fshv.batch`, :mod:`fshv.scenario`,
:mod:`fshv.stats`, :mod:`fshv.tuning`, :mod:`fshv.analysis`, :mod:`fshv.studies`, :mod:`fshv.hil` and
:mod:`fshv.cli`. The names below are the everyday ones; the subpackages hold the rest.

>>> import fshv
>>> traj = fshv.Simulator().run(course_deg=60, duration=40)
>>> round(float(traj.yaw[-1]) * 180 / 3.141592653589793, 1)
60.0
"""

import importlib as _importlib
from typing import Any as _Any

from . import _compat, _core
from .batch import MonteCarloResult, monte_carlo
from .model import (
    DEFAULTS,
    Estimator,
    FlapLimits,
    Gains,
    Sea,
    SeaDistribution,
    Sensors,
    Servo,
    SwellDistribution,
    Uncertainty,
    Vessel,
    WaveGeometry,
)
from .scenario import Scenario
from .simulator import METRIC_NAMES, Estimated, FastLog, Measured, Simulator, Trajectory
from .stats import Comparison, Operability, compare, operability
from .tuning import TuneResult, tune

__version__ = _core.__version__

_compat.install()

#: Subpackages loaded on first use (``fshv.analysis``, ``fshv.paper``...), so that
#: ``import fshv`` stays light; ``paper`` and ``scenarios`` are the 0.1 names of
#: :mod:`fshv.studies.paper` and :mod:`fshv.model.presets`.
_LAZY = {
    "analysis": "fshv.analysis",
    "paper": "fshv.studies.paper",
    "scenarios": "fshv.model.presets",
    "studies": "fshv.studies",
    "hil": "fshv.hil",
    "cli": "fshv.cli",
}


def __getattr__(name: str) -> _Any:
    if name in _LAZY:
        module = _importlib.import_module(_LAZY[name])
        globals()[name] = module
        return module
    raise AttributeError(f"module 'fshv' has no attribute {name!r}")


def __dir__() -> list:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "analysis",
    "paper",
    "scenarios",
    "Vessel",
    "Servo",
    "WaveGeometry",
    "Gains",
    "FlapLimits",
    "Sensors",
    "Estimator",
    "Sea",
    "Simulator",
    "Trajectory",
    "FastLog",
    "Measured",
    "Estimated",
    "METRIC_NAMES",
    "monte_carlo",
    "MonteCarloResult",
    "SeaDistribution",
    "SwellDistribution",
    "Uncertainty",
    "Scenario",
    "DEFAULTS",
    "__version__",
    "compare",
    "Comparison",
    "tune",
    "TuneResult",
    "operability",
    "Operability",
]
