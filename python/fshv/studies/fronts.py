"""The fair study's results (:func:`fshv.studies.fair_pareto`): its budget, each
controller's :class:`Front` on the fresh draws, and :class:`FairPareto` with what
``fair.json``, ``report.md`` and the figure show."""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from .._util.checks import positive_int
from ..manoeuvres import Suite

CONTROLLERS = ("rise_dob", "state_feedback")
#: A half-budget hypervolume this far below the full budget's says "may not have converged".
CONVERGED_WITHIN = 0.05


@dataclass(frozen=True)
class Budget:
    """What each controller's tuning gets: ``population`` × ``generations`` NSGA-II
    trials, each on ``draws`` draws of the whole suite; the fronts are then re-evaluated
    on ``fresh`` draws.

    Raises
    ------
    ValueError
        A count below its minimum (population 2, generations 2 so that there is a half
        budget, draws 1, fresh 4), named.
    """

    population: int = 24
    generations: int = 12
    draws: int = 16
    fresh: int = 100

    def __post_init__(self) -> None:
        for name, low in (("population", 2), ("generations", 2), ("draws", 1), ("fresh", 4)):
            positive_int(f"budget.{name}", getattr(self, name), minimum=low)

    @property
    def trials(self) -> int:
        """Trials per controller."""
        return self.population * self.generations

    def to_dict(self) -> Dict[str, int]:
        return {**asdict(self), "trials": self.trials}


#: The named budgets: ``default`` (issue 22's: 24 × 12 trials of 16 draws, 100 fresh
#: draws) and ``quick`` (a check that the whole study runs, for the tests: under 2 min).
BUDGETS: Dict[str, Budget] = {
    "default": Budget(),
    "quick": Budget(population=8, generations=2, draws=2, fresh=8),
}


@dataclass
class Front:
    """One controller's front on the fresh draws: ``gains[j]`` (the searched gains of
    member j), ``objectives`` (members × objectives: the statistic of each objective over
    the fresh draws), ``per_draw`` (members × draws × objectives: each draw's weighted
    suite means), the tuning-draw objectives ``tuning``, how many tuning-front members
    left it on the fresh draws (``dropped``: ``diverged``, broke a ``constraint``,
    ``dominated`` by another member there), and the ``knee`` index."""

    controller: str
    gains: List[Dict[str, float]]
    objectives: np.ndarray
    per_draw: np.ndarray
    tuning: np.ndarray
    dropped: Dict[str, int]
    knee: int = -1
    hypervolume: float = math.nan

    def table(self, names: Sequence[str]) -> str:
        """The members as a markdown table, the knee marked, sorted by the first objective
        (then the next; each row keeps its member's index)."""
        keys = sorted({k for g in self.gains for k in g})
        head = "| | " + " | ".join(f"`{n}`" for n in names) + " | " + " | ".join(keys) + " |"
        rule = "|---" * (1 + len(names) + len(keys)) + "|"
        rows = [head, rule]
        order = np.lexsort(np.asarray(self.objectives).T[::-1]) if len(self.gains) else []
        for j in order:
            g, v = self.gains[j], self.objectives[j]
            mark = "knee" if j == self.knee else str(j)
            rows.append(
                f"| {mark} | "
                + " | ".join(f"{x:.4g}" for x in v)
                + " | "
                + " | ".join(f"{g[k]:.4g}" for k in keys)
                + " |"
            )
        return "\n".join(rows)


@dataclass
class FairPareto:
    """:func:`fair_pareto`'s result (see the module docs): ``fronts`` and
    ``half_fronts`` by controller, ``reference_point``, ``hv_difference`` (bootstrap CI,
    rise_dob − state_feedback), ``coverage``, ``readout``, ``verdict`` (words),
    ``converged``, ``budget``, ``elapsed_s`` and what the study was run with."""

    objectives: List[str]
    constraints: Dict[str, float]
    suite: Suite
    budget: Budget
    fronts: Dict[str, Front]
    half_fronts: Dict[str, Front]
    reference_point: np.ndarray
    hv_difference: Any
    coverage: Dict[str, float]
    readout: Dict[str, Dict[str, float]]
    converged: bool
    verdict: str
    seed: int
    fresh_seed: int
    elapsed_s: float
    timings: Dict[str, float] = field(default_factory=dict)
    #: What the study ran in (a scenario's name, a file), for the record.
    setup: Optional[str] = None

    def to_dict(self) -> Dict[str, Any]:
        """What ``fair.json`` holds (plain JSON values; None where a value is NaN)."""

        def front(f: Front) -> Dict[str, Any]:
            return {
                "front": f.objectives.tolist(),
                "gains": f.gains,
                "tuning_objectives": f.tuning.tolist(),
                "left_out": dict(f.dropped),
                "knee": {
                    "index": f.knee,
                    "objectives": f.objectives[f.knee].tolist(),
                    "gains": f.gains[f.knee],
                },
                "hypervolume": {"value": f.hypervolume},
            }

        half: Dict[str, Any] = {}
        for c, f in self.half_fronts.items():
            full = self.fronts[c].hypervolume
            half[c] = {"value": f.hypervolume, "ratio_to_full": f.hypervolume / full}
        d = self.hv_difference
        return _plain(
            {
                "setup": self.setup,
                "reference_point": self.reference_point.tolist(),
                "objectives": self.objectives,
                "constraints": self.constraints,
                **{c: front(f) for c, f in self.fronts.items()},
                "hypervolume_difference": {
                    "a": "rise_dob",
                    "b": "state_feedback",
                    # the difference on all fresh draws; the replicates' mean beside it
                    "mean": d.estimate,
                    "bootstrap_mean": d.mean,
                    "ci_low": d.ci_low,
                    "ci_high": d.ci_high,
                    "relative_to_b": d.relative_to_b,
                    "level": d.level,
                    "n_boot": d.n_boot,
                    "n_draws": d.n_draws,
                },
                "coverage": dict(self.coverage),
                "readout": self.readout,
                "verdict": self.verdict,
                "budget": self.budget.to_dict(),
                "hypervolume_at_half_budget": half,
                "converged": {"value": self.converged, "within": CONVERGED_WITHIN},
                "suite": self.suite.to_dict(),
                "seed": self.seed,
                "fresh_seed": self.fresh_seed,
                "elapsed_s": self.elapsed_s,
                "timings_s": self.timings,
            }
        )

    def save(self, out: Union[str, "os.PathLike[str]"], command: str = "") -> Dict[str, str]:
        """Writes ``out/fair.json``, ``out/report.md`` and ``out/fronts.png``.

        Returns
        -------
        dict
            The paths written, by kind.
        """
        os.makedirs(out, exist_ok=True)
        paths = {
            "json": os.path.join(out, "fair.json"),
            "report": os.path.join(out, "report.md"),
            "figure": os.path.join(out, "fronts.png"),
        }
        with open(paths["json"], "w") as f:
            json.dump(self.to_dict(), f, indent=1, allow_nan=False)
            f.write("\n")
        self.plot(paths["figure"])
        with open(paths["report"], "w") as f:
            f.write(self.report(command, figure="fronts.png"))
        return paths

    def plot(self, path: Optional[str] = None):
        """Pairwise projections of both fronts (fresh draws), knees starred."""
        from .._util.plotting import pyplot

        plt = pyplot()
        pairs = [
            (i, j) for i in range(len(self.objectives)) for j in range(i + 1, len(self.objectives))
        ]
        fig, axes = plt.subplots(1, len(pairs), figsize=(4.2 * len(pairs), 3.8), squeeze=False)
        for ax, (i, j) in zip(axes[0], pairs):
            for k, (c, f) in enumerate(self.fronts.items()):
                ax.plot(
                    f.objectives[:, i],
                    f.objectives[:, j],
                    "o",
                    ms=4,
                    alpha=0.7,
                    color=f"C{k}",
                    label=c,
                )
                ax.plot(
                    *f.objectives[f.knee, [i, j]],
                    "*",
                    ms=14,
                    color=f"C{k}",
                    mec="k",
                    label=f"{c} knee",
                )
            ax.set_xlabel(self.objectives[i])
            ax.set_ylabel(self.objectives[j])
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(
            f"Pareto fronts on {self.budget.fresh} fresh draws (lower is better)", fontsize=10
        )
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=100)
        return fig

    def report(self, command: str = "", figure: Optional[str] = None) -> str:
        """The study as markdown."""
        d = self.hv_difference
        L = ["# Fair verdict on Pareto fronts", ""]
        if self.setup:
            L += [f"Set-up: {self.setup}.", ""]
        if command:
            L += [f"Command: `{command}`. Run time: {self.elapsed_s / 60:.1f} min.", ""]
        b = self.budget
        L.append(
            f"Budget per controller: NSGA-II, population {b.population} × {b.generations} "
            f"generations = {b.trials} trials, each on {b.draws} draws of the whole suite "
            f"({len(self.suite)} manoeuvres, {self.suite.simulated_s:g} s simulated per "
            f"draw); fronts re-evaluated on {b.fresh} fresh draws (seed {self.fresh_seed}; "
            f"tuning seed {self.seed}). Objectives (minimised): "
            + ", ".join(f"`{o}`" for o in self.objectives)
            + "; constraints: "
            + ", ".join(f"`{k}` ≤ {v:g}" for k, v in self.constraints.items())
            + ", no diverged run."
        )
        L += ["", "## Verdict", "", self.verdict, ""]
        ref = ", ".join(f"{x:.4g}" for x in self.reference_point)
        L.append("| | rise_dob | state_feedback |")
        L.append("|---|---|---|")
        fr, fs = self.fronts["rise_dob"], self.fronts["state_feedback"]
        L.append(f"| front members (fresh draws) | {len(fr.gains)} | {len(fs.gains)} |")
        for why, what in (
            ("diverged", "diverged on a fresh draw"),
            ("constraint", "broke a constraint on the fresh draws"),
            ("dominated", "dominated on the fresh draws"),
        ):
            L.append(
                f"| tuning-front members left out: {what} | {fr.dropped[why]} | {fs.dropped[why]} |"
            )
        L.append(f"| hypervolume | {fr.hypervolume:.4g} | {fs.hypervolume:.4g} |")
        hr, hs = self.half_fronts["rise_dob"], self.half_fronts["state_feedback"]
        L.append(
            f"| hypervolume at half the budget | {hr.hypervolume:.4g} | {hs.hypervolume:.4g} |"
        )
        L.append(
            f"| coverage: share of the other front it dominates | "
            f"{self.coverage['rise_over_baseline']:.2f} | {self.coverage['baseline_over_rise']:.2f} |"
        )
        knees = [", ".join(f"{x:.4g}" for x in f.objectives[f.knee]) for f in (fr, fs)]
        L.append(f"| knee ({', '.join(self.objectives)}) | {knees[0]} | {knees[1]} |")
        L += [
            "",
            f"Reference point ({', '.join(self.objectives)}): ({ref}). Hypervolume difference "
            f"rise_dob − state_feedback: {d.estimate:.4g} ({100 * d.relative_to_b:+.1f} % "
            f"of the baseline's), bootstrap {100 * d.level:.0f} % CI "
            f"[{d.ci_low:.4g}, {d.ci_high:.4g}] over the fresh draws ({d.n_boot} resamples).",
            "",
        ]
        if figure:
            L += [f"![Pareto fronts, pairwise projections]({figure})", ""]
        for c, f in self.fronts.items():
            L += [f"## {c}: front on the fresh draws", "", f.table(self.objectives), ""]
        return "\n".join(L)


def _plain(x: Any) -> Any:
    """``x`` with every NaN as None (strict JSON has no NaN)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, float) and math.isnan(x):
        return None
    return x


__all__ = ["Budget", "BUDGETS", "Front", "FairPareto", "CONTROLLERS", "CONVERGED_WITHIN"]
