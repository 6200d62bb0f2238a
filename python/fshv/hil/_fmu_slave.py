"""The FMI 2.0 co-simulation slave of the plant (built into an FMU by
:func:`fshv.hil.build_fmu`; pythonfmu copies this file into the FMU as ``fshv_plant.py``).

Inputs δ_cmd (rad, rudder/aileron), held over each communication step; outputs the
sensors of MODEL.md (φ, ψ, p, r, δ, δ̇). One step of T_s runs the configured fast loop
(Dob or ServoFeedback) at T_f inside, as ``sim::Engine`` does; a communication step
must be a whole number of T_s. The configuration is the JSON resource the builder wrote.
"""

import json
import os
from xml.etree.ElementTree import SubElement

from pythonfmu import Fmi2Causality, Fmi2Slave, Real

from fshv.hil import SENSOR_FIELDS

#: The sensor frame's values but its time.
OUTPUTS = SENSOR_FIELDS[1:]


class FshvPlant(Fmi2Slave):
    author = "fshv"
    description = "Fully submerged hydrofoil vessel plant (vessel, servo, waves; fshv MODEL.md)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.delta_cmd_r = 0.0
        self.delta_cmd_a = 0.0
        for name in OUTPUTS:
            setattr(self, name, 0.0)
        self.register_variable(Real("delta_cmd_r", causality=Fmi2Causality.input))
        self.register_variable(Real("delta_cmd_a", causality=Fmi2Causality.input))
        for name in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self._plant = None
        self._slow_dt = 0.0

    def to_xml(self, model_options=None):
        """pythonfmu's model description, with the ``InitialUnknowns`` that FMI 2.0
        requires (§2.2.8: every output whose ``initial`` is ``calculated``, the outputs'
        default, in index order). pythonfmu 0.7 writes ``Outputs`` only, which FMPy's
        validator and stricter importers refuse."""
        root = super().to_xml({} if model_options is None else model_options)
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None and structure.find("InitialUnknowns") is None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs.findall("Unknown"):
                SubElement(initial, "Unknown", attrib={"index": unknown.get("index")})
        return root

    def _outputs(self, sensors):
        for name, v in zip(OUTPUTS, sensors[1:]):
            setattr(self, name, v)

    def exit_initialization_mode(self):
        from fshv import _core

        with open(os.path.join(self.resources, "fshv_fmu_config.json")) as f:
            cfg = json.load(f)
        sea = cfg["components"]
        self._slow_dt = cfg["config"]["slow_dt"]
        self._plant = _core.Stepper(
            cfg["config"],
            cfg["duration"],
            None if sea is None else tuple(sea),
            cfg["servo_disturbance"],
            cfg["initial"],
            "slow",
            cfg.get("seed"),
        )
        self._outputs(self._plant.sensors())

    def do_step(self, current_time, step_size):
        n = round(step_size / self._slow_dt)
        if n < 1 or abs(n * self._slow_dt - step_size) > 1e-9 * step_size:
            return False  # only whole slow ticks
        for _ in range(n):
            if self._plant.done:
                return False
            s = self._plant.step((self.delta_cmd_r, self.delta_cmd_a))
        self._outputs(s)
        return True
