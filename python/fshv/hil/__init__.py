"""The simulated plant in the loop with real firmware (docs/hil.md).

- :class:`PlantServer` serves a :class:`~fshv.Simulator`'s plant over UDP, lock-stepped,
  in real time or as fast as possible; :func:`run_client` runs the simulator's own
  controllers as firmware against it; :func:`encode` and :func:`decode` are the wire
  format in Python;
- :func:`build_fmu` packs the plant as an FMI 2.0 co-simulation FMU
  (``pip install fshv[fmu]``).
"""

from .fmu import build_fmu
from .server import (
    DELTA_CMD,
    END,
    HELLO,
    MAGIC,
    PAYLOAD_LEN,
    SENSOR_FIELDS,
    SENSORS,
    U_C,
    VERSION,
    Address,  # noqa: F401  (a type alias of 0.1's fshv.hil)
    PlantServer,
    decode,
    encode,
    run_client,
)

__all__ = [
    "PlantServer",
    "run_client",
    "encode",
    "decode",
    "build_fmu",
    "SENSOR_FIELDS",
    "MAGIC",
    "VERSION",
    "PAYLOAD_LEN",
    "HELLO",
    "SENSORS",
    "END",
    "DELTA_CMD",
    "U_C",
]
