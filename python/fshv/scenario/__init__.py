"""Scenarios: one complete, reproducible set-up of a study, in a TOML file.

:class:`Scenario` holds the true plant (vessel, servo, flap limits, sensors and their
faults, the servo disturbance), the controllers' nominal model and limits, the estimator
and the reference's turn limits, the command hold and the sampling, and what a Monte
Carlo batch draws (the sea with its spreading and swell, the plant uncertainty). It
builds the :class:`~fshv.Simulator` (:meth:`Scenario.simulator`) and the batches' draw
arguments (:meth:`Scenario.draws`); :meth:`Scenario.save` and :meth:`Scenario.load`
write and read it as TOML, and :meth:`Scenario.builtin` gives the shipped ones
(``paper``, ``realistic``). Every ``fshv`` command takes ``--scenario NAME|FILE``
(docs/scenarios.md).

This layer sits above the simulator and the batches (it builds both) and below the
statistics and the tuning. (``fshv.scenarios``, plural, is the 0.1 name of the study
presets :mod:`fshv.model.presets`.)
"""

from .scenario import SIMULATOR_FIELDS, Scenario, ScenarioError

__all__ = ["Scenario", "ScenarioError", "SIMULATOR_FIELDS"]
