"""An FMI 2.0 co-simulation FMU of the plant, for Simulink, OpenModelica, Dymola (docs/hil.md).

Built with pythonfmu (``pip install fshv[fmu]``): its FMU carries a small Python slave
(``fshv/hil/_fmu_slave.py``) that steps the in-process Rust plant (``_core.Stepper``), so the
FMU is the same plant as :meth:`Simulator.run`'s, on a machine where Python and fshv are
installed. Inputs ``delta_cmd_r``, ``delta_cmd_a`` (rad); outputs ``roll``, ``yaw``
(rad), ``roll_rate``, ``yaw_rate`` (rad/s), ``delta_r``, ``delta_a`` (rad),
``delta_rate_r``, ``delta_rate_a`` (rad/s); the configured fast loop runs inside at T_f;
a communication step is a whole number of T_s.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from .._util.checks import plain_values
from ..model.sea import Sea
from ..simulator import Simulator


def build_fmu(
    dest: Union[str, Path],
    simulator: Optional[Simulator] = None,
    duration: float = 3600.0,
    sea: Optional[Sea] = None,
    servo_disturbance: Union[Sequence[float], Mapping[str, Any], None] = None,
    initial: Optional[Mapping[str, float]] = None,
    seed: int = 0,
) -> Path:
    """Writes ``FshvPlant.fmu`` (FMI 2.0 co-simulation) into the directory ``dest``.

    Parameters
    ----------
    dest : str or Path
        Output directory (created).
    simulator : Simulator, optional
        The plant and its fast loop; default ``Simulator()``. Its ``estimator``
        (MODEL.md §17) is ignored, with a ``UserWarning`` the first time in a process:
        the FMU is the plant, and on the rig the estimator runs in the firmware.
    duration : float, optional
        Longest simulated time the FMU runs, s.
    sea : Sea, optional
        The waves; None: calm water.
    servo_disturbance : pair of float or dict, optional
        d2, as in :meth:`Simulator.run`.
    initial : dict, optional
        Initial state, as in :meth:`Simulator.run`.
    seed : int, optional
        Keys the sensor noise when the simulator has a sensor model (MODEL.md §13), as
        :meth:`Simulator.run`'s ``seed``: the FMU's outputs are then what the instruments
        measure, those of that run.

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    ImportError
        Without pythonfmu: ``pip install fshv[fmu]``.
    ValueError
        When a value is out of range (checked now, as the FMU would at start).
    """
    try:
        from pythonfmu.builder import FmuBuilder
    except ImportError as e:  # pragma: no cover - the [fmu] extra is in [test]
        raise ImportError("building an FMU needs pythonfmu: pip install fshv[fmu]") from e
    from .. import _core
    from .server import _plant_config, _sea_arg

    sim = Simulator() if simulator is None else simulator
    core_sea = _sea_arg(sea)
    components = None if core_sea is None else [list(map(float, a)) for a in core_sea]
    cfg = {
        # the FMU is the plant: the estimator (MODEL.md §17) runs in the firmware
        "config": _plant_config(sim, "FMU"),
        "duration": float(duration),
        "components": components,
        "servo_disturbance": plain_values(servo_disturbance),  # JSON: no NumPy arrays
        "initial": None if initial is None else dict(initial),
        "seed": seed,
    }
    # refuse a bad configuration here, not inside a co-simulation tool
    _core.Stepper(
        cfg["config"],
        cfg["duration"],
        None if components is None else tuple(components),
        servo_disturbance,
        cfg["initial"],
        "slow",
        seed,
    )
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "fshv_plant.py"
        shutil.copyfile(Path(__file__).with_name("_fmu_slave.py"), script)
        config = Path(tmp) / "fshv_fmu_config.json"
        config.write_text(json.dumps(cfg))
        return Path(FmuBuilder.build_FMU(script, dest=dest, project_files=[config]))


__all__ = ["build_fmu"]
