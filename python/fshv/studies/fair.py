"""The fair verdict, end to end, and the paper's claims judged over many sea seeds.

- :func:`fair_study` tunes *both* controllers with the same budget, objective,
  constraints and draws (:func:`fshv.tune`), then compares the tuned pair on fresh draws
  (:func:`fshv.compare`): the project's answer to "is RISE + DOB better than the standard
  controller, and by how much".
- :func:`paper_claims` (defined in :mod:`fshv.studies.paper`, importable here too) judges the paper's §4 claims per case (same Hs, course, plants and
  servo disturbance as :mod:`fshv.studies.paper`) over ``seeds`` draws of the sea's phases, each
  claim by the verdict of its metrics (:meth:`fshv.Comparison.verdict`); a claim whose
  metric the Monte Carlo does not compute is ``"not measured"``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional

from .._util.checks import positive_int
from ..batch.montecarlo import SeaDistribution, Uncertainty
from ..simulator import Simulator
from ..stats.comparison import Comparison, compare
from ..tuning.tune import DEFAULT_GAINS, FAST_GAINS, TuneResult, tune
from .paper.claims import NOT_MEASURED, judge_claims, paper_claims

#: Search spaces that give both controllers the same fast-loop freedom: the baseline's
#: default (k_p, k_d and its fast gains c1, c2, ε) and RISE's five slow gains plus those
#: same fast gains (its DOB's l stays at the default). ``fshv study koyama --even-search``.
EVEN_GAINS: Dict[str, tuple] = {
    "rise_dob": DEFAULT_GAINS["rise_dob"]
    + tuple(g for g in DEFAULT_GAINS["state_feedback"] if g in FAST_GAINS),
    "state_feedback": DEFAULT_GAINS["state_feedback"],
}


def default_draws() -> Dict[str, Any]:
    """What :func:`fair_study` draws when it is not told: Hs uniform on 0.5–2.5 m from
    every direction (the default :class:`~fshv.SeaDistribution` otherwise), and the
    default :class:`~fshv.Uncertainty`.

    Returns
    -------
    dict
        ``{"sea": SeaDistribution, "uncertainty": Uncertainty}``.
    """
    return {"sea": SeaDistribution(hs=(0.5, 2.5)), "uncertainty": Uncertainty()}


class NoFeasibleGains(ValueError):
    """A controller's tuning found no gains that meet the constraints (a ValueError, as
    before it had a type of its own)."""


@dataclass
class FairStudy:
    """:func:`fair_study`'s result: ``tuned[controller]`` (:class:`~fshv.TuneResult`),
    ``comparison`` (rise_dob − state_feedback, tuned gains, fresh draws), ``timings`` (s)."""

    tuned: Dict[str, TuneResult]
    comparison: Comparison
    timings: Dict[str, float] = field(default_factory=dict)

    def report(self) -> str:
        """A plain-text account: each controller's tuning, then the paired comparison."""
        parts = []
        for ctl, r in self.tuned.items():
            parts.append(
                f"## {ctl} tuned ({self.timings.get(ctl, float('nan')):.1f} s)\n{r.summary()}"
            )
        parts.append(
            f"## tuned rise_dob against tuned state_feedback, fresh draws\n{self.comparison.table()}"
        )
        return "\n\n".join(parts)


def fair_study(
    n_runs: int = 64,
    trials: int = 100,
    course_deg: float = 60.0,
    duration: float = 60.0,
    *,
    sea: Optional[SeaDistribution] = None,
    uncertainty: Optional[Uncertainty] = None,
    objective: Any = None,
    constraints: Optional[Mapping[str, float]] = None,
    gains: Optional[Mapping[str, Any]] = None,
    compare_runs: int = 200,
    seed: int = 0,
    fresh_seed: Optional[int] = None,
    workers: Optional[int] = None,
    executor: Any = None,
    progress: bool = False,
    simulator: Optional[Simulator] = None,
    servo_disturbance: Any = None,
) -> FairStudy:
    """Tunes both controllers alike, then compares the tuned pair on fresh draws.

    Parameters
    ----------
    n_runs, trials : int, optional
        Each tuning's runs per trial and trials (the same budget for both).
    course_deg, duration : float, optional
        The manoeuvre, deg and s.
    sea, uncertainty : SeaDistribution, Uncertainty, optional
        Default: :func:`default_draws`, Hs uniform on 0.5–2.5 m from every direction and
        the default :class:`~fshv.Uncertainty`.
    objective, constraints
        As in :func:`fshv.tune` (the same for both).
    gains : dict, optional
        ``{controller: gains searched}`` (default: ``DEFAULT_GAINS`` of the module ``fshv.tune``).
    compare_runs : int, optional
        Fresh draws of the comparison.
    seed : int, optional
        The tuning draws and samplers.
    fresh_seed : int, optional
        The comparison's draws (default ``seed + 1``), never the tuning's.
    workers, executor, progress
        As in :func:`fshv.tune`.
    simulator : Simulator, optional
        The closed loop both controllers share (plant, sensors, estimator, limits,
        sampling; e.g. a :class:`~fshv.Scenario`'s): each controller's is
        ``simulator.replace(controller=...)``, with its tuned gains for the comparison
        (default ``Simulator()``).
    servo_disturbance : pair of float or dict, optional
        The servo disturbance d2 of every run, as in :func:`fshv.tune`.

    Returns
    -------
    FairStudy
        Both tunings and the comparison.

    Raises
    ------
    ValueError
        As :func:`fshv.tune`; also when a controller has no feasible trial.
    """
    # refused before any tuning, which takes minutes at the defaults
    for name, v, low in (("n_runs", n_runs, 1), ("trials", trials, 1)):
        positive_int(name, v, minimum=low)
    positive_int("compare_runs", compare_runs, minimum=2)
    fresh_seed = seed + 1 if fresh_seed is None else fresh_seed
    for name, v in (("seed", seed), ("fresh_seed", fresh_seed)):
        # optuna seeds its sampler with the tuning's seed (0 ... 2**32 - 1)
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**32:
            raise ValueError(f"invalid {name} = {v!r}: must be an integer in 0 ... 2**32 - 1")
    default = default_draws()
    sea = default["sea"] if sea is None else sea
    uncertainty = default["uncertainty"] if uncertainty is None else uncertainty
    base = Simulator() if simulator is None else simulator
    if not isinstance(base, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(base).__name__}")
    tuned: Dict[str, TuneResult] = {}
    timings: Dict[str, float] = {}
    for ctl in ("rise_dob", "state_feedback"):
        t0 = time.perf_counter()
        tuned[ctl] = tune(
            base.replace(controller=ctl),
            n_runs,
            course_deg,
            duration,
            sea=sea,
            uncertainty=uncertainty,
            objective=objective,
            constraints=constraints,
            trials=trials,
            seed=seed,
            fresh_seed=fresh_seed,
            workers=workers,
            executor=executor,
            gains=None if gains is None else gains.get(ctl),
            progress=progress,
            servo_disturbance=servo_disturbance,
        )
        timings[ctl] = time.perf_counter() - t0
        if tuned[ctl].gains is None:
            raise NoFeasibleGains(
                f"no feasible gains for {ctl}: relax the constraints or widen the bounds"
            )
    t0 = time.perf_counter()
    sims = [
        base.replace(controller=c, gains=tuned[c].gains) for c in ("rise_dob", "state_feedback")
    ]
    comparison = compare(
        *sims,
        compare_runs,
        course_deg,
        duration,
        sea=sea,
        uncertainty=uncertainty,
        seed=fresh_seed,
        workers=workers,
        executor=executor,
        progress=progress,
        servo_disturbance=servo_disturbance,
    )
    timings["compare"] = time.perf_counter() - t0
    return FairStudy(tuned, comparison, timings)


__all__ = [
    "fair_study",
    "FairStudy",
    "NoFeasibleGains",
    "default_draws",
    "paper_claims",
    "judge_claims",
    "NOT_MEASURED",
]
