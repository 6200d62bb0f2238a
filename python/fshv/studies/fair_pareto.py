"""The fair verdict on Pareto fronts (issue 22): both controllers tuned alike over a
manoeuvre suite by NSGA-II on several objectives, every front member re-evaluated on the
same fresh draws, and the fronts compared by their hypervolumes, coverage and knees.

1. Each controller is tuned by :func:`fshv.tune` (``sampler="nsga2"``) with the same
   budget (population × generations trials, each on the same ``draws`` draws of the whole
   suite), the same objectives (default :data:`~fshv.tuning.PARETO_OBJECTIVES`: the p95
   over the draws of the suite's weighted rms heading error, rms roll and flap activity),
   the same constraints (:data:`~fshv.tuning.PARETO_CONSTRAINTS`; a diverged run makes a
   trial infeasible) and its default search space (the same bounds table for both).
2. Its front is the feasible trials no other feasible trial dominates. Every member, and
   every member of the front after half the trials, is run again on ``fresh`` draws the
   tuning never saw (seed ``fresh_seed``), the same draws for every member of both
   controllers; a member leaves the front (counted, by reason) when it diverges there,
   breaks a constraint there, or is dominated there.
3. On the fresh values: the reference point is 1.1 × the worst value of each objective
   over both fronts; each front's hypervolume against it (exact,
   :func:`fshv.stats.hypervolume`), the bootstrap 95 % CI of the difference
   (rise_dob − state_feedback) over the fresh draws (paired: the same resampled draws for
   both fronts), the coverage C(A, B) both ways, each front's knee (nearest the utopia
   point once each objective is scaled to [0, 1] over both fronts), and a read-out at each
   knee's flap activity.
4. The half-budget fronts, on the same fresh draws and against the same reference point:
   a hypervolume more than 5 % below the full budget's says the fronts may not have
   converged.
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ..batch.montecarlo import SeaDistribution, Uncertainty
from ..manoeuvres import STANDARD, Suite
from ..simulator import Simulator
from ..stats.pareto import (
    N_BOOT,
    coverage,
    hypervolume,
    hypervolume_difference_ci,
    knee,
    nondominated,
    reference_point,
)
from ..tuning import (
    PARETO_CONSTRAINTS,
    PARETO_OBJECTIVES,
    Statistic,
    apply_gains,
    evaluate_gains,
    search_space,
    tune,
)
from .fair import NoFeasibleGains, default_draws
from .fronts import BUDGETS, CONTROLLERS, CONVERGED_WITHIN, Budget, FairPareto, Front


def _members(rows: List[Dict[str, Any]], space: Sequence[str]) -> List[Dict[str, float]]:
    return [{k: float(r[k]) for k in space} for r in rows]


def _front_rows(rows: List[Dict[str, Any]], k: int) -> List[Dict[str, Any]]:
    ok = [r for r in rows if r["feasible"]]
    if not ok:
        return []
    v = np.array([[r[f"value_{i}"] for i in range(k)] for r in ok])
    return [r for r, keep in zip(ok, nondominated(v)) if keep]


def _on_fresh_draws(rows: List[Dict[str, Any]], of: Dict[str, Any], draws: Dict[str, Any]) -> Front:
    """The front of tuning rows ``rows`` run again on the fresh draws ``draws`` (``of``:
    the controller's simulator, searched gains, statistics, constraints, suite, number of
    fresh draws, and the cache of members already run, by their gains). A member leaves
    it when it diverged on a fresh draw (its metrics would be of a truncated run, which
    could flatter it), when it breaks a constraint on the fresh draws, and when another
    member dominates it there: the front is the fresh draws' own."""
    sim, space, stats, cache = of["sim"], of["space"], of["stats"], of["cache"]
    k = len(stats)
    members, per, tuning_v = [], [], []
    dropped = {"diverged": 0, "constraint": 0, "dominated": 0}
    for row, g in zip(rows, _members(rows, space)):
        key = tuple(g[n] for n in space)
        if key not in cache:
            # the tuner's own evaluation (constraints, separation bounds included)
            ev = evaluate_gains(
                sim.replace(gains=apply_gains(sim.gains, g)),
                stats,
                of["constraints"],
                n_runs=of["fresh"],
                course_deg=of["suite"],
                **draws,
            )
            v = (
                np.stack([np.asarray(ev.result.metrics[s.metric], float) for s in stats], axis=1)
                if ev.result is not None
                else None
            )
            if ev.n_diverged or (v is not None and not np.all(np.isfinite(v))):
                why = "diverged"
            else:
                why = "" if ev.feasible else "constraint"
            cache[key] = (v, why)
        v, why = cache[key]
        if why:
            dropped[why] += 1
            continue
        members.append(g)
        per.append(v)
        tuning_v.append([row[f"value_{i}"] for i in range(k)])
    per_draw = np.array(per).reshape(len(per), of["fresh"], k)
    objs = (
        np.stack([s.reduce(per_draw[:, :, i], axis=1) for i, s in enumerate(stats)], axis=1)
        if per
        else np.empty((0, k))
    )
    keep = nondominated(objs)
    dropped["dominated"] = int(np.sum(~keep))
    return Front(
        sim.controller,
        [g for g, kept in zip(members, keep) if kept],
        objs[keep],
        per_draw[keep],
        np.array(tuning_v).reshape(-1, k)[keep],
        dropped,
    )


def fair_pareto(
    simulator: Optional[Simulator] = None,
    *,
    suite: Suite = STANDARD,
    budget: Union[str, Budget] = "default",
    sea: Optional[SeaDistribution] = None,
    uncertainty: Optional[Uncertainty] = None,
    servo_disturbance: Any = None,
    objectives: Sequence[str] = PARETO_OBJECTIVES,
    constraints: Mapping[str, float] = PARETO_CONSTRAINTS,
    gains: Optional[Mapping[str, Any]] = None,
    seed: int = 0,
    fresh_seed: Optional[int] = None,
    n_boot: int = N_BOOT,
    workers: Optional[int] = None,
    executor: Any = None,
    progress: bool = False,
    setup: Optional[str] = None,
) -> FairPareto:
    """Both controllers tuned alike on a suite, their Pareto fronts compared on fresh draws
    (the module docs say how).

    Parameters
    ----------
    simulator : Simulator, optional
        The closed loop both controllers share (e.g. a :class:`~fshv.Scenario`'s
        ``simulator()``); each is ``simulator.replace(controller=...)``. Default
        ``Simulator()``.
    suite : fshv.manoeuvres.Suite, optional
        The manoeuvres every draw runs (default the standard suite).
    budget : {"default", "quick"} or Budget, optional
        :data:`BUDGETS`.
    sea, uncertainty, servo_disturbance
        The draws, as in :func:`fshv.monte_carlo` (default :func:`default_draws`).
    objectives : sequence of str, optional
        Two or more ``"STAT:METRIC"`` statistics (percentiles or mean, median, max, min,
        std), minimised; the third (or last) is read as the flap activity of the read-out.
    constraints : dict, optional
        As in :func:`fshv.tune`.
    gains : dict, optional
        ``{controller: gains searched}`` (default each controller's default space).
    seed, fresh_seed : int, optional
        The tuning draws and samplers; the fresh draws (default ``seed + 1``).
    n_boot : int, optional
        Bootstrap resamples of the hypervolume difference.
    workers, executor, progress
        As in :func:`fshv.tune`.
    setup : str, optional
        What the study runs in (a scenario's name), recorded in the result.

    Returns
    -------
    FairPareto
        Fronts, hypervolumes, CI, coverage, knees, read-out and verdict; ``save(dir)``
        writes fair.json, report.md and the figure.

    Raises
    ------
    ValueError
        An unknown budget, fewer than two objectives, a controller without two feasible
        front members, or what :func:`fshv.tune` refuses.
    ImportError
        Without optuna (``pip install fshv[tune]``).
    """
    t_start = time.perf_counter()
    if isinstance(budget, str):
        if budget not in BUDGETS:
            raise ValueError(f"invalid budget = {budget!r}: one of {', '.join(BUDGETS)}")
        budget = BUDGETS[budget]
    if not isinstance(budget, Budget):
        raise TypeError(f"budget must be a name or a Budget, got {budget!r}")
    stats = [Statistic(o) for o in objectives]
    if len(stats) < 2:
        raise ValueError(f"a Pareto study needs two or more objectives, got {list(objectives)}")
    if not isinstance(suite, Suite):
        raise TypeError(f"suite must be a fshv.manoeuvres.Suite, got {type(suite).__name__}")
    fresh_seed = seed + 1 if fresh_seed is None else fresh_seed
    default = default_draws()
    sea = default["sea"] if sea is None else sea
    uncertainty = default["uncertainty"] if uncertainty is None else uncertainty
    base = Simulator() if simulator is None else simulator
    if not isinstance(base, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(base).__name__}")
    draws = dict(
        sea=sea,
        uncertainty=uncertainty,
        servo_disturbance=servo_disturbance,
        workers=workers,
        executor=executor,
    )
    k = len(stats)
    names = [s.name for s in stats]
    fronts: Dict[str, Front] = {}
    half: Dict[str, Front] = {}
    timings: Dict[str, float] = {}
    for ctl in CONTROLLERS:
        t0 = time.perf_counter()
        sim = base.replace(controller=ctl)
        tr = tune(
            sim,
            budget.draws,
            suite,
            None,
            objective=names,
            constraints=dict(constraints),
            trials=budget.trials,
            sampler="nsga2",
            population_size=budget.population,
            seed=seed,
            fresh_seed=fresh_seed,
            gains=None if gains is None else gains.get(ctl),
            progress=progress,
            **draws,
        )
        timings[f"tune_{ctl}"] = time.perf_counter() - t0
        space = list(search_space(ctl, None if gains is None else gains.get(ctl)))
        full_rows = _front_rows(tr.history.rows, k)
        half_rows = _front_rows([r for r in tr.history.rows if r["trial"] < budget.trials // 2], k)
        if len(full_rows) < 2:
            raise NoFeasibleGains(
                f"{ctl}: {len(full_rows)} feasible front member(s) after {budget.trials} trials; "
                "a front needs two: a larger budget, or relax the constraints"
            )
        t0 = time.perf_counter()
        cache: Dict[Tuple[float, ...], Tuple[np.ndarray, str]] = {}
        again = dict(
            sim=sim,
            space=space,
            stats=stats,
            constraints=dict(constraints),
            suite=suite,
            fresh=budget.fresh,
            cache=cache,
        )
        fresh = dict(seed=fresh_seed, **draws)
        fronts[ctl] = _on_fresh_draws(full_rows, again, fresh)
        half[ctl] = _on_fresh_draws(half_rows, again, fresh)
        timings[f"fresh_{ctl}"] = time.perf_counter() - t0
        if len(fronts[ctl].gains) < 2:
            raise NoFeasibleGains(
                f"{ctl}: {len(fronts[ctl].gains)} front member(s) left on the fresh draws "
                f"(left out: {fronts[ctl].dropped}); a front needs two"
            )
    fr, fb = fronts["rise_dob"], fronts["state_feedback"]
    ref = np.asarray(reference_point(fr.objectives, fb.objectives))
    for f in (*fronts.values(), *half.values()):
        if len(f.gains):
            f.knee = int(knee(f.objectives, scale_with=(fr.objectives, fb.objectives)))
            f.hypervolume = float(hypervolume(f.objectives, ref))
        else:
            f.hypervolume = 0.0
    diff = hypervolume_difference_ci(
        fr.per_draw,
        fb.per_draw,
        ref,
        statistic=lambda v, axis: np.stack(
            [s.reduce(np.take(v, i, axis=-1), axis=axis) for i, s in enumerate(stats)],
            axis=-1,
        ),
        n_boot=n_boot,
        seed=seed,
    )
    cov = {
        "rise_over_baseline": float(coverage(fr.objectives, fb.objectives)),
        "baseline_over_rise": float(coverage(fb.objectives, fr.objectives)),
    }
    readout = _readout(fronts, names)
    converged = all(
        half[c].hypervolume >= (1.0 - CONVERGED_WITHIN) * fronts[c].hypervolume for c in CONTROLLERS
    )
    verdict = _verdict(fronts, diff, cov, readout, converged, names)
    return FairPareto(
        names,
        dict(constraints),
        suite,
        budget,
        fronts,
        half,
        ref,
        diff,
        cov,
        readout,
        converged,
        verdict,
        seed,
        fresh_seed,
        time.perf_counter() - t_start,
        timings,
        setup,
    )


def _readout(fronts: Dict[str, Front], names: Sequence[str]) -> Dict[str, Dict[str, Any]]:
    """At each knee's activity (the last objective), the other controller's members with
    no more of it: for each other objective, the member best in it (its index and its
    whole objective vector, so that a best heading and a best roll are read as the two
    gain sets they are), beside the knee's vector."""
    out: Dict[str, Dict[str, Any]] = {}
    for mine, other in (("state_feedback", "rise_dob"), ("rise_dob", "state_feedback")):
        f, g = fronts[mine], fronts[other]
        limit = float(f.objectives[f.knee, -1])
        within = np.flatnonzero(g.objectives[:, -1] <= limit)
        best = {}
        for i, n in enumerate(names[:-1]):
            if len(within):
                j = int(within[np.argmin(g.objectives[within, i])])
                best[n] = {"member": j, "objectives": g.objectives[j].tolist()}
            else:
                best[n] = None
        out[f"{other}_at_{mine}_knee"] = {
            "activity_limit": limit,
            "knee_objectives": f.objectives[f.knee].tolist(),
            "members_within": int(len(within)),
            "best": best,
        }
    return out


def _compare(a: float, b: float) -> str:
    return "lower than" if a < b else "higher than" if a > b else "equal to"


def _verdict(fronts, diff, cov, readout, converged, names) -> str:
    """The study's answer in words, from its numbers: which front covers more of the
    objective space (with the CI), how much of each the other dominates, and at each
    knee's activity what the other controller reaches in each objective."""
    # no percentage of a baseline hypervolume of 0 (relative_to_b is then NaN)
    rel = (
        ""
        if math.isnan(diff.relative_to_b)
        else f" ({100 * diff.relative_to_b:+.1f} % of the baseline's)"
    )
    ci = f"95 % CI [{diff.ci_low:.3g}, {diff.ci_high:.3g}] over the fresh draws"
    if diff.ci_low > 0:
        hv = f"the rise_dob front covers more of the objective space: hypervolume difference {diff.estimate:.3g}{rel}, {ci}"
    elif diff.ci_high < 0:
        hv = f"the baseline (state_feedback) front covers more of the objective space: hypervolume difference {diff.estimate:.3g}{rel}, {ci}"
    else:
        hv = f"the fronts' hypervolumes do not differ beyond the draws' noise: difference {diff.estimate:.3g}{rel}, {ci}"
    parts = [
        hv[0].upper()
        + hv[1:]
        + f". The rise_dob members dominate {100 * cov['rise_over_baseline']:.0f} % "
        f"of the baseline's, the baseline's {100 * cov['baseline_over_rise']:.0f} % of rise_dob's."
    ]
    lo = {k: float(f.objectives[:, -1].min()) for k, f in fronts.items()}
    low = min(lo, key=lo.get)
    other = {"rise_dob": "state_feedback", "state_feedback": "rise_dob"}[low]
    if lo[low] < lo[other]:
        parts.append(
            f"Only {low}'s front reaches {names[-1]} below {lo[other]:.3g} (down to {lo[low]:.3g})."
        )
    for key, who, knee_of in (
        ("rise_dob_at_state_feedback_knee", "rise_dob", "the baseline"),
        ("state_feedback_at_rise_dob_knee", "the baseline", "rise_dob"),
    ):
        r = readout[key]
        if r["members_within"] == 0:
            parts.append(
                f"At {knee_of}'s knee ({names[-1]} {r['activity_limit']:.3g}), {who} has no "
                "front member with as little."
            )
            continue
        said = []
        for i, n in enumerate(names[:-1]):
            v = r["best"][n]["objectives"]
            said.append(
                f"its best {n} is {v[i]:.3g}, {_compare(v[i], r['knee_objectives'][i])} "
                f"the knee's {r['knee_objectives'][i]:.3g}"
            )
        parts.append(
            f"At {knee_of}'s knee ({names[-1]} ≤ {r['activity_limit']:.3g}), {who} has "
            f"{r['members_within']} member(s) with no more; " + "; ".join(said) + "."
        )
    parts.append(
        "The CI is over the fresh draws for these tuned fronts; another tuning seed would "
        "give other fronts, which it does not cover."
    )
    if not converged:
        parts.append(
            f"The half-budget fronts reach a hypervolume more than {100 * CONVERGED_WITHIN:.0f} % "
            "below the full budget's: the fronts may not have converged, and a larger budget "
            "may change this verdict."
        )
    return " ".join(parts)


__all__ = ["fair_pareto", "FairPareto", "Front", "Budget", "BUDGETS", "CONVERGED_WITHIN"]
