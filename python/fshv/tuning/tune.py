"""Robust gain tuning over Monte Carlo draws, with optuna.

:func:`tune` searches a controller's gains (:data:`GAIN_BOUNDS`, log-uniform) to minimise
a statistic of a Monte Carlo metric (:func:`objective_of`) subject to constraints. Every
trial runs the same ``n_runs`` draws (common random numbers, one ``seed``) through
:func:`~fshv.monte_carlo`, so trials differ by their gains alone; the best gains are then
run again on fresh draws (``fresh_seed``) so that overfitting to the tuning draws shows.

- Samplers: ``"cmaes"`` (optuna's CMA-ES, one objective, started from the simulator's
  gains), ``"nsga2"`` (NSGA-II; one or more objectives, e.g. heading error, roll and flap
  activity, giving a Pareto front), ``"tpe"``, ``"random"``. All are seeded by ``seed``.
- Feasibility: a trial is infeasible when any run diverged, or a constraint is violated
  (:func:`tune`'s ``constraints``). Violations are recorded per trial (optuna's
  ``constraints_func`` for NSGA-II/TPE); the value a trial reports to the sampler is its
  objective when feasible, else :data:`INFEASIBLE_VALUE` plus the total violation, which
  ranks it below every feasible trial for the rank-based CMA-ES.
- Determinism: the Monte Carlo is bitwise identical for any ``workers``/``executor``,
  the sampler is seeded and trials run one after the other, so the same arguments give
  the same trials. ``resume=path`` checkpoints the study (its completed trials and the
  pickled sampler, whose random state a resumed run needs) after every trial and
  continues from that file: an interrupted run resumed equals an uninterrupted one.

optuna is an optional extra: ``pip install fshv[tune]``.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .._util.checks import finite, positive_int, real, short_repr
from .._util.progress import Progress
from ..batch.montecarlo import SeaDistribution, Uncertainty
from ..manoeuvres import Suite
from ..model.params import Gains
from ..simulator import Simulator
from .objectives import (
    INFEASIBLE_VALUE,
    SEPARATION_KEYS,
    STATISTICS,
    Statistic,
    _optuna,
    apply_gains,
    evaluate_gains,
    objective_of,
)
from .result import TuneResult, _load_state, _save_state

#: Log-uniform search bounds (low, high) of every tunable gain. ``_r``/``_a``: one surface
#: of a per-surface gain (rudder/aileron); ``c1``, ``c2``, ``l`` without a suffix set both
#: surfaces to one value. β ≥ 0 and k1(0) ≥ 0 in MODEL.md §10; log-uniform bounds exclude
#: 0, so their lows are small. The bounds span about two decades around the defaults.
GAIN_BOUNDS: Dict[str, Tuple[float, float]] = {
    "alpha1": (0.1, 10.0),  # eq. (43), 1/s
    "alpha2": (0.1, 10.0),  # eq. (43), 1/s
    "beta": (1e-3, 1.0),  # eq. (43), sign-term gain
    "k1_0": (0.1, 50.0),  # eq. (44), k1(0) (kept below the default k1_max = 100)
    "alpha3": (0.5, 100.0),  # eq. (44), adaptation rate of k1
    "c1": (1.0, 50.0),  # eq. (23), both surfaces
    "c1_r": (1.0, 50.0),
    "c1_a": (1.0, 50.0),
    "c2": (1.0, 50.0),  # eq. (23), both surfaces
    "c2_r": (1.0, 50.0),
    "c2_a": (1.0, 50.0),
    "eps": (0.002, 0.1),  # eq. (23), s
    "l": (50.0, 5000.0),  # eq. (24), 1/s, both surfaces
    "l_r": (50.0, 5000.0),
    "l_a": (50.0, 5000.0),
    "kp_sf": (0.1, 20.0),  # MODEL.md §6, 1/s²
    "kd_sf": (0.1, 20.0),  # MODEL.md §6, 1/s
}
#: Gains searched by default, per controller (issue 11): RISE's slow loop; the
#: baseline's PD and its fast loop.
DEFAULT_GAINS: Dict[str, Tuple[str, ...]] = {
    "rise_dob": ("alpha1", "alpha2", "beta", "k1_0", "alpha3"),
    "state_feedback": ("kp_sf", "kd_sf", "c1_r", "c1_a", "c2_r", "c2_a", "eps"),
}
#: The fast loop's gains, to add to a RISE search (``gains=DEFAULT_GAINS["rise_dob"] +
#: FAST_GAINS``).
FAST_GAINS: Tuple[str, ...] = ("c1_r", "c1_a", "c2_r", "c2_a", "eps", "l_r", "l_a")
#: Gains each controller uses (the baseline has no observer, MODEL.md §6).
USES: Dict[str, frozenset] = {
    "rise_dob": frozenset(GAIN_BOUNDS) - {"kp_sf", "kd_sf"},
    "state_feedback": frozenset(
        {"kp_sf", "kd_sf", "c1", "c1_r", "c1_a", "c2", "c2_r", "c2_a", "eps"}
    ),
}


def search_space(
    controller: str, gains: Union[None, Sequence[str], Mapping[str, Tuple[float, float]]] = None
) -> Dict[str, Tuple[float, float]]:
    """The gains :func:`tune` searches and their log-uniform bounds.

    Parameters
    ----------
    controller : {"rise_dob", "state_feedback"}
        Whose gains.
    gains : sequence of str or dict, optional
        Names (bounds from :data:`GAIN_BOUNDS`), or names and their ``(low, high)``; None:
        :data:`DEFAULT_GAINS` of the controller.

    Returns
    -------
    dict
        ``{name: (low, high)}``.

    Raises
    ------
    ValueError
        An unknown gain, one the controller does not use, a surface gain given both as
        ``c1`` and ``c1_r``, or bounds that are not 0 < low < high, finite.

    Examples
    --------
    >>> search_space("state_feedback", {"kd_sf": (1.0, 10.0)})
    {'kd_sf': (1.0, 10.0)}
    """
    if controller not in DEFAULT_GAINS:
        raise ValueError(f"invalid controller = {controller!r}: one of {', '.join(DEFAULT_GAINS)}")
    if gains is None:
        gains = DEFAULT_GAINS[controller]
    if isinstance(gains, str):
        gains = [gains]
    items = dict(gains) if isinstance(gains, Mapping) else {g: GAIN_BOUNDS.get(g) for g in gains}
    if not items:
        raise ValueError("no gains to tune")
    out: Dict[str, Tuple[float, float]] = {}
    for name, bounds in items.items():
        if name not in GAIN_BOUNDS:
            raise ValueError(f"unknown gain {name!r}; tunable: {', '.join(GAIN_BOUNDS)}")
        if name not in USES[controller]:
            raise ValueError(f"gain {name!r} is not used by controller {controller!r}")
        try:
            lo, hi = (float(x) for x in bounds)  # type: ignore[union-attr]
        except (TypeError, ValueError):
            raise ValueError(f"bounds of {name!r} must be (low, high), got {bounds!r}") from None
        except OverflowError:
            raise ValueError(
                f"invalid bounds of {name!r} = {short_repr(bounds)}: beyond the range of a float"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
            raise ValueError(
                f"invalid bounds of {name!r} = ({lo:g}, {hi:g}): need 0 < low < high, finite (log-uniform)"
            )
        out[name] = (lo, hi)
    for base in ("c1", "c2", "l"):
        if base in out and ({f"{base}_r", f"{base}_a"} & set(out)):
            raise ValueError(f"tune {base!r} (both surfaces) or {base}_r/{base}_a, not both")
    return out


def _start(gains: Gains, space: Mapping[str, Tuple[float, float]]) -> Dict[str, float]:
    """The simulator's own gains as a point of the space (clipped into the bounds)."""
    out = {}
    for name, (lo, hi) in space.items():
        base, _, surface = name.partition("_")
        if name in ("k1_0", "kp_sf", "kd_sf") or surface not in ("r", "a"):
            v = getattr(gains, name)
            v = v[0] if isinstance(v, tuple) else v
        else:
            v = getattr(gains, base)[0 if surface == "r" else 1]
        out[name] = float(min(max(v, lo), hi))
    return out


def _constraints_func(trial: Any) -> Sequence[float]:
    return trial.user_attrs["constraints"]


def _new_constraints() -> bool:
    """Whether this optuna's trials take constraints themselves (asked when a tuning
    runs, not at import: ``import fshv`` must not load optuna)."""
    try:
        from optuna.trial import Trial
    except ImportError:
        return False
    return hasattr(Trial, "set_constraint")


def tune(
    simulator: Simulator,
    n_runs: int,
    course_deg: Union[float, Suite],
    duration: Optional[float] = None,
    *,
    sea: Optional[SeaDistribution] = None,
    uncertainty: Optional[Uncertainty] = None,
    objective: Any = None,
    constraints: Optional[Mapping[str, float]] = None,
    trials: int = 100,
    sampler: str = "cmaes",
    seed: int = 0,
    fresh_seed: Optional[int] = None,
    workers: Optional[int] = None,
    executor: Any = None,
    gains: Union[None, Sequence[str], Mapping[str, Tuple[float, float]]] = None,
    resume: Optional[str] = None,
    progress: bool = False,
    servo_disturbance: Any = None,
    population_size: Optional[int] = None,
) -> TuneResult:
    """Tunes ``simulator``'s gains for robust performance over Monte Carlo draws.

    Parameters
    ----------
    simulator : Simulator
        The closed loop whose controller's gains are searched (its other gains stay).
    n_runs, course_deg, duration
        Each trial's batch, as in :func:`~fshv.monte_carlo`: a course and a duration, or
        a manoeuvre suite (:mod:`fshv.manoeuvres`) and None, every draw running every
        item and the objectives and constraints taken of the suite's weighted means.
    sea, uncertainty : SeaDistribution, Uncertainty, optional
        The drawn seas and plants (the same draws in every trial).
    objective : str, callable or a list of them, optional
        What to minimise (:func:`objective_of`): default ``"p95:koyama_cost"`` when that
        metric exists (as before, whatever the sampler); two or more objectives need
        ``sampler="nsga2"`` (or ``"tpe"``, ``"random"``) and give a Pareto front, e.g.
        :data:`fshv.tuning.PARETO_OBJECTIVES`, the fair study's.
    constraints : dict, optional
        ``{"STAT:METRIC": upper bound}`` (e.g. ``{"p95:max_delta_r_deg": 25.0}``) and
        ``{"separation": lower bound}`` / ``"separation_k1_max"`` (min |fast| / max |slow|
        of :func:`fshv.analysis.time_scales`, checked before the batch). A diverged run
        always makes a trial infeasible.
    trials : int, optional
        Number of trials (in total, counting those of a resumed state file).
    sampler : {"cmaes", "nsga2", "tpe", "random"}, optional
        optuna's sampler, seeded by ``seed``.
    seed : int, optional
        Seeds the draws and the sampler.
    fresh_seed : int, optional
        Seeds the fresh draws the best gains are checked on (default ``seed + 1``).
    workers : int, optional
        Threads per chunk (as in :func:`~fshv.monte_carlo`).
    executor : concurrent.futures.Executor, optional
        Spreads each trial's batch (e.g. a Dask client's executor).
    gains : sequence of str or dict, optional
        The gains searched and their bounds (:func:`search_space`).
    resume : str, optional
        A state file: continued from if it exists (it must be of this same tuning), and
        written after every trial.
    progress : bool, optional
        A progress bar over the trials.
    servo_disturbance : pair of float or dict, optional
        As in :func:`~fshv.monte_carlo`.
    population_size : int, optional
        NSGA-II's population (default ``trials // 5`` within 4..50); ``trials`` a
        multiple of it runs whole generations.

    Returns
    -------
    TuneResult
        ``gains`` (best: the front member lowest in the first objective), ``history``,
        ``pareto`` (two or more objectives: the feasible non-dominated trials), the best
        gains' statistics on the tuning and the fresh draws.

    Raises
    ------
    ImportError
        Without optuna (``pip install fshv[tune]``).
    ValueError
        Bad bounds, an unknown gain, statistic or metric, an objective or constraint
        that comes out NaN, a state file of another tuning, or bad draw arguments.
    TypeError
        ``simulator`` not a Simulator.
    """
    optuna = _optuna()
    if not isinstance(simulator, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(simulator).__name__}")
    space = search_space(simulator.controller, gains)
    objectives = objective_of(objective)
    cons = _constraint_specs(constraints)
    if isinstance(trials, bool) or not isinstance(trials, (int, np.integer)) or trials < 1:
        raise ValueError(f"invalid trials = {trials!r}: must be an integer >= 1")
    # a statistic of no runs is no objective (np.percentile of nothing raised IndexError)
    if isinstance(n_runs, bool) or not isinstance(n_runs, (int, np.integer)) or n_runs < 1:
        raise ValueError(f"invalid n_runs = {n_runs!r}: must be an integer >= 1")
    if sampler == "cmaes" and len(objectives) >= 2:
        raise ValueError(f"{len(objectives)} objectives need sampler='nsga2' (CMA-ES takes one)")
    if population_size is not None:
        if sampler != "nsga2":
            raise ValueError(
                f"population_size = {population_size!r} is NSGA-II's: use sampler='nsga2'"
            )
        population_size = positive_int("population_size", population_size, minimum=2)
    suite = isinstance(course_deg, Suite)
    if not suite:
        # checked before the fingerprint is taken of them (the batches check them again)
        if duration is None:
            raise TypeError("tune needs a duration (s) with a course")
        course_deg = finite("course_deg", course_deg, "deg")
        duration = real("duration", duration)
    fresh_seed = seed + 1 if fresh_seed is None else fresh_seed
    draws = dict(
        n_runs=n_runs,
        course_deg=course_deg,
        duration=duration,
        sea=sea,
        uncertainty=uncertainty,
        workers=workers,
        executor=executor,
        servo_disturbance=servo_disturbance,
    )
    fingerprint = {
        "simulator": simulator.config(),
        "n_runs": n_runs,
        "course_deg": course_deg.to_dict() if suite else course_deg,
        "duration": None if suite else duration,
        "sea": None if sea is None else sea.to_dict(),
        "uncertainty": None if uncertainty is None else uncertainty.to_dict(),
        "servo_disturbance": servo_disturbance,
        "objective": [o.name for o in objectives],
        "constraints": cons,
        "sampler": sampler,
        "population_size": population_size,
        "seed": seed,
        "space": space,
    }
    start = _start(simulator.gains, space)
    state = _load_state(resume, fingerprint) if resume and os.path.exists(resume) else None
    samp = (
        state["sampler"] if state else _make_sampler(optuna, sampler, seed, trials, population_size)
    )
    directions = ["minimize"] * len(objectives)
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.create_study(directions=directions, sampler=samp)
        if state:
            study.add_trials(state["trials"])
        else:
            study.enqueue_trial(start)  # trial 0: the gains the simulator came with

        def run(trial: Any) -> Any:
            values = {n: trial.suggest_float(n, lo, hi, log=True) for n, (lo, hi) in space.items()}
            ev = evaluate_gains(
                simulator.replace(gains=apply_gains(simulator.gains, values)),
                objectives,
                cons,
                seed=seed,
                **draws,
            )
            for k, v in ev.attrs().items():
                trial.set_user_attr(k, v)
            if _new_constraints() and sampler in ("nsga2", "tpe"):  # CMA-ES cannot use them
                for key, v in ev.violations.items():
                    trial.set_constraint(key, float(v))
            out = ev.reported(len(objectives))
            return out[0] if len(out) == 1 else out

        bar = Progress(trials, progress, unit="trial", desc=f"tune {simulator.controller}")
        try:
            bar.step(n=len(state["trials"]) if state else 0)

            def checkpoint(study: Any, trial: Any) -> None:
                if resume:
                    _save_state(resume, fingerprint, study)
                bar.step(f"trial {trial.number}")

            done = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
            left = trials - done
            if left > 0:
                study.optimize(run, n_trials=left, callbacks=[checkpoint], catch=())
        finally:
            bar.close()
    finally:
        optuna.logging.set_verbosity(verbosity)
    return TuneResult._build(
        study, simulator, space, objectives, cons, fingerprint, draws, seed, fresh_seed
    )


def _constraint_specs(constraints: Optional[Mapping[str, float]]) -> Dict[str, float]:
    out: Dict[str, float] = {}
    for key, bound in dict(constraints or {}).items():
        if isinstance(bound, bool) or not isinstance(bound, (int, float, np.integer, np.floating)):
            raise TypeError(f"the bound of constraint {key!r} must be a number, got {bound!r}")
        value = real(f"constraints[{key!r}]", bound)
        if not math.isfinite(value):
            raise ValueError(f"invalid bound of constraint {key!r} = {bound}: must be finite")
        if key not in SEPARATION_KEYS:
            Statistic(key)  # names a known statistic and metric
        out[key] = value
    return out


def _make_sampler(
    optuna: Any, name: str, seed: int, trials: int, population: Optional[int] = None
) -> Any:
    s = optuna.samplers
    if name == "cmaes":
        # starts at the centre of the log bounds (trial 0 is the simulator's gains); a
        # one-gain space is not CMA-ES's: optuna then samples independently (TPE here)
        return s.CmaEsSampler(
            seed=seed,
            independent_sampler=s.TPESampler(seed=seed),
            warn_independent_sampling=False,
        )
    # optuna >= 5 takes the constraints from Trial.set_constraint (tune's objective)
    cons = {} if _new_constraints() else {"constraints_func": _constraints_func}
    if name == "nsga2":
        pop = population if population is not None else max(4, min(50, trials // 5))
        return s.NSGAIISampler(population_size=pop, seed=seed, **cons)
    if name == "tpe":
        return s.TPESampler(seed=seed, **cons)
    if name == "random":
        return s.RandomSampler(seed=seed)
    raise ValueError(f"invalid sampler = {name!r}: one of cmaes, nsga2, tpe, random")


__all__ = [
    "tune",
    "TuneResult",
    "Statistic",
    "search_space",
    "apply_gains",
    "objective_of",
    "evaluate_gains",
    "GAIN_BOUNDS",
    "DEFAULT_GAINS",
    "FAST_GAINS",
    "INFEASIBLE_VALUE",
    "STATISTICS",
]
