"""Type stubs of the compiled module ``fshv._core`` (private: use the ``fshv`` package)."""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "BIAS_FIELDS",
    "BYTES_PER_SAMPLE",
    "CONFIG_KEYS",
    "FAST_LOG_COLUMNS",
    "LOG_COLUMNS",
    "MAX_COURSE_STEPS",
    "PlantServer",
    "N_SLOW_SENSORS",
    "SENSOR_CHANNELS",
    "SERVO_FIELDS",
    "SETTLING_BAND_DEG",
    "STEADY_WINDOW",
    "Simulator",
    "Stepper",
    "__version__",
    "batch_draw",
    "check_batch",
    "check_components",
    "check_flap_limits",
    "check_gains",
    "check_sea_distribution",
    "check_sensors",
    "check_estimator",
    "check_servo",
    "check_uncertainty",
    "check_vessel",
    "check_wave_geometry",
    "defaults",
    "hil_client",
    "hs_from_amplitudes",
    "run_batch",
    "sea_components",
    "sea_elevation",
    "slow_jacobian",
    "spectrum_density",
    "ticks",
]

_F = npt.NDArray[np.float64]
_Components = Tuple[_F, _F, _F, _F]

def defaults() -> Dict[str, Any]: ...
def check_vessel(params: Mapping[str, float], prefix: str = "vessel") -> None: ...
def check_servo(params: Mapping[str, Any], prefix: str = "servo") -> None: ...
def check_gains(params: Mapping[str, Any]) -> None: ...
def check_wave_geometry(params: Mapping[str, float]) -> None: ...
def check_components(components: Tuple[Any, Any, Any, Any]) -> _Components: ...
def sea_components(
    hs: float,
    direction: float,
    n_components: int,
    seed: int,
    spectrum: Optional[str] = None,
    tp: Optional[float] = None,
    gamma: Optional[float] = None,
    scale_to_hs: bool = ...,  # defaults()["sea"]["scale_to_hs"]
    spreading: Union[None, str, Tuple[str, float]] = None,
) -> _Components: ...
def sea_elevation(
    components: _Components, t: npt.ArrayLike, north: float = 0.0, east: float = 0.0
) -> _F: ...
def spectrum_density(
    hs: float,
    omega: npt.ArrayLike,
    spectrum: Optional[str] = None,
    tp: Optional[float] = None,
    gamma: Optional[float] = None,
    scale_to_hs: bool = ...,  # defaults()["sea"]["scale_to_hs"]
) -> _F: ...

SERVO_FIELDS: Tuple[str, ...]
BIAS_FIELDS: Tuple[str, ...]

def check_batch(spec: Mapping[str, Any]) -> None: ...
def check_sea_distribution(sea: Mapping[str, Any]) -> None: ...
def check_uncertainty(uncertainty: Mapping[str, Any]) -> None: ...
def run_batch(
    spec: Mapping[str, Any], start: int, stop: int, workers: Optional[int] = None
) -> Dict[str, Any]: ...
def batch_draw(spec: Mapping[str, Any], index: int) -> Dict[str, Any]: ...

@final
class Simulator:
    def __new__(cls, config: Mapping[str, Any]) -> "Simulator": ...
    @property
    def controller(self) -> str: ...
    def run(
        self,
        course: float,
        duration: float,
        components: Optional[_Components] = None,
        servo_disturbance: Union[None, float, Sequence[float], Mapping[str, Any]] = None,
        initial: Optional[Mapping[str, float]] = None,
        decimate: Optional[int] = None,
        fast_log: bool = False,
        seed: Optional[int] = None,
        course_steps: Optional[Sequence[Tuple[float, float]]] = None,
    ) -> Dict[str, Any]: ...
    def estimator_design(self) -> Optional[Dict[str, Any]]: ...

def slow_jacobian(
    vessel: Mapping[str, float], roll: float = 0.0, x2: Tuple[float, float] = ...
) -> Dict[str, _F]: ...

#: The slow log's columns in order: (name, width), width 1 for shape (n,), 2 for (n, 2).
LOG_COLUMNS: Tuple[Tuple[str, int], ...]
#: The fast log's columns, as LOG_COLUMNS.
FAST_LOG_COLUMNS: Tuple[Tuple[str, int], ...]
#: The Simulator configuration's keys, in the constructor's order (also error scopes).
CONFIG_KEYS: Tuple[str, ...]
#: Bytes one slow-log sample holds (8 per width unit of LOG_COLUMNS).
BYTES_PER_SAMPLE: int
#: Start of the steady-state window as a fraction of the run (the last quarter).
STEADY_WINDOW: float
SETTLING_BAND_DEG: float
#: Most course steps one run may have (``course_steps``).
MAX_COURSE_STEPS: int

def ticks(duration: float, slow_dt: float) -> int: ...
def check_flap_limits(params: Mapping[str, Any]) -> None: ...
def check_sensors(params: Mapping[str, Any]) -> None: ...
def check_estimator(params: Mapping[str, Any]) -> None: ...

#: The sensor channels of MODEL.md §13, slow ones first.
SENSOR_CHANNELS: Tuple[str, ...]
#: How many of SENSOR_CHANNELS are slow (sampled every slow tick).
N_SLOW_SENSORS: int

def hs_from_amplitudes(amplitude: npt.ArrayLike) -> float: ...

@final
class PlantServer:
    def __new__(
        cls,
        config: Mapping[str, Any],
        duration: float,
        host: str = "127.0.0.1",
        port: int = 0,
        components: Optional[_Components] = None,
        servo_disturbance: Union[None, float, Sequence[float], Mapping[str, Any]] = None,
        initial: Optional[Mapping[str, float]] = None,
        rate: str = "fast",
        pace: str = "lockstep",
        hello_timeout: Optional[float] = None,
        command_timeout: float = 1.0,
        record: bool = True,
        seed: Optional[int] = None,
    ) -> "PlantServer": ...
    @property
    def address(self) -> Tuple[str, int]: ...
    @property
    def running(self) -> bool: ...
    def start(self) -> None: ...
    def wait(self, timeout: Optional[float] = None) -> Optional[Dict[str, Any]]: ...
    def stop(self) -> Dict[str, Any]: ...

def hil_client(
    host: str,
    port: int,
    config: Mapping[str, Any],
    course: float,
    rate: str = "fast",
    timeout: float = 10.0,
) -> Dict[str, Any]: ...

@final
class Stepper:
    def __new__(
        cls,
        config: Mapping[str, Any],
        duration: float,
        components: Optional[_Components] = None,
        servo_disturbance: Union[None, float, Sequence[float], Mapping[str, Any]] = None,
        initial: Optional[Mapping[str, float]] = None,
        rate: str = "slow",
        seed: Optional[int] = None,
    ) -> "Stepper": ...
    def sensors(self) -> List[float]: ...
    @property
    def done(self) -> bool: ...
    def step(self, command: Tuple[float, float]) -> List[float]: ...
