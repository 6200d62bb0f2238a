"""What :func:`~fshv.studies.paper.reproduce` computed, as one object the figures, the report and
its sections read (kept apart from the study's driver, so that they import it, not the
driver)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from ...model.sea import Sea
from ...simulator import Simulator, Trajectory
from .cases import COURSES, Case


@dataclass
class Study:
    """Everything :func:`reproduce` computed: runs, metrics, verdicts, analysis, files."""

    out_dir: str
    duration: float
    seed: int
    sea: Sea
    runs: Dict[Tuple[str, str], Trajectory] = field(default_factory=dict)
    simulators: Dict[Tuple[str, str], Simulator] = field(default_factory=dict)
    metrics: Dict[str, Dict[str, Dict[str, float]]] = field(default_factory=dict)
    verdicts: Dict[str, Dict[str, Optional[bool]]] = field(default_factory=dict)
    overall: Dict[str, str] = field(default_factory=dict)
    paper_gains: Dict[str, Trajectory] = field(default_factory=dict)
    default_gains_ref: Dict[str, Trajectory] = field(default_factory=dict)
    time_scales: Dict[str, Dict[str, Any]] = field(default_factory=dict)
    margins: List[str] = field(default_factory=list)
    servo_lag_s: Dict[str, Dict[str, float]] = field(default_factory=dict)
    figures: List[str] = field(default_factory=list)
    timings: Dict[str, float] = field(default_factory=dict)
    #: Beyond the paper: ``run_realistic``'s metrics and verdicts.
    realistic: Dict[str, Any] = field(default_factory=dict)
    #: ``claims_over_seeds`` (None when ``seeds=0``).
    statistics: Optional[Dict[str, Any]] = None
    #: ``sampling_over_seeds`` (None when ``sampling_seeds=0``).
    sampling: Optional[Dict[str, Any]] = None

    @property
    def report_path(self) -> str:
        """Where :func:`~fshv.studies.paper.write_report` writes ``report.md``."""
        return os.path.join(self.out_dir, "report.md")

    @property
    def nominal_simulator(self) -> Simulator:
        """The proposed controller on the nominal plant: the study's configuration (T_s,
        m, gains) that the report quotes."""
        return self.simulators[(Case(COURSES[0], "nominal").key, "rise_dob")]


__all__ = ["Study"]
