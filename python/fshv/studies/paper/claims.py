"""The paper's §4 claims judged over many sea seeds: :func:`paper_claims` compares the two
controllers per case (same Hs, course, plants and servo disturbance as the study) over
``seeds`` draws of the sea's phases, each claim by the verdict of its metrics
(:meth:`fshv.Comparison.verdict`); a claim whose metric the Monte Carlo does not compute
is ``"not measured"``."""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence

from ...model.distributions import SeaDistribution
from ...model.presets import PAPER_HS, PAPER_WAVE_DIRECTION_DEG
from ...simulator import METRIC_NAMES
from ...stats.comparison import Comparison, compare
from .cases import CASES, CLAIMS

#: The verdict of a claim whose metric a Monte Carlo batch does not compute.
NOT_MEASURED = "not measured"


def judge_claims(comparison: Comparison, claims: Sequence[Any]) -> Dict[str, str]:
    """Each claim's verdict (``a`` better on every metric of the claim).

    Parameters
    ----------
    comparison : Comparison
        ``a`` the proposed controller, ``b`` the standard one.
    claims : sequence
        Objects with ``key`` and ``metrics`` (e.g. :data:`fshv.studies.paper.CLAIMS`).

    Returns
    -------
    dict
        ``{claim key: "holds" | "does not hold" | "undecided" | "not measured"}``.
    """
    out = {}
    for c in claims:
        ok = all(m in comparison.paired for m in c.metrics)
        out[c.key] = comparison.verdict(list(c.metrics)) if ok else NOT_MEASURED
    return out


def paper_claims(
    seeds: int,
    *,
    duration: float = 60.0,
    n_components: int = 50,
    seed: int = 0,
    n_boot: int = 9999,
    workers: Optional[int] = None,
    executor: Any = None,
    claims: Optional[Sequence[Any]] = None,
    simulator_args: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Dict[str, Any]]:
    """The paper's claims per §4 case over ``seeds`` sea-phase draws.

    Parameters
    ----------
    seeds : int
        Draws of the wave phases per case (Hs and direction fixed at the paper's).
    duration : float, optional
        Simulated time per run, s.
    n_components : int, optional
        Wave components.
    seed : int, optional
        Seeds the draws.
    n_boot : int, optional
        Bootstrap resamples.
    workers, executor
        As in :func:`~fshv.monte_carlo`.
    claims : sequence, optional
        The claims judged (default :data:`fshv.studies.paper.CLAIMS`); only their metrics are
        compared.
    simulator_args : dict, optional
        Changes to both controllers' :class:`~fshv.Simulator` of every case
        (:meth:`~fshv.Simulator.replace`, e.g. ``slow_dt``, ``fast_substeps``,
        ``command_hold``).

    Returns
    -------
    dict
        ``{case key: {"comparison": Comparison, "verdicts": {claim: verdict}}}``.
    """
    sea = SeaDistribution(
        hs=PAPER_HS, direction_deg=PAPER_WAVE_DIRECTION_DEG, n_components=n_components
    )
    judged = CLAIMS if claims is None else claims
    metrics = sorted({m for c in judged for m in c.metrics if m in METRIC_NAMES})
    changes = dict(simulator_args or {})
    out: Dict[str, Dict[str, Any]] = {}
    for case in CASES:
        c = compare(
            case.simulator("rise_dob").replace(**changes),
            case.simulator("state_feedback").replace(**changes),
            seeds,
            case.course_deg,
            duration,
            sea=sea,
            seed=seed,
            workers=workers,
            executor=executor,
            metrics=metrics,
            n_boot=n_boot,
            servo_disturbance=case.servo_disturbance,
        )
        out[case.key] = {"comparison": c, "verdicts": judge_claims(c, judged)}
    return out


__all__ = ["paper_claims", "judge_claims", "NOT_MEASURED"]
