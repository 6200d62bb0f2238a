"""The result of :func:`fshv.tune` and its state file."""

from __future__ import annotations

import contextlib
import os
import pickle
import threading
from typing import Any, Dict, List, Optional

from ..model.params import Gains
from ..simulator import Simulator
from .objectives import Evaluation, _optuna, apply_gains, evaluate_gains


class History:
    """Every trial of a tuning run, one dict per trial: ``trial``, the searched gains,
    ``value`` (or ``value_0``, ``value_1``: the objectives; NaN when they were not
    evaluated: a run diverged or a time-scale bound was violated), ``feasible`` (False
    also for a trial that breaks a metric constraint, which keeps its objective values),
    ``n_diverged`` and each constraint's statistic and violation."""

    def __init__(self, rows: List[Dict[str, Any]]) -> None:
        self.rows = rows

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, i: int) -> Dict[str, Any]:
        return self.rows[i]

    def to_pandas(self):
        """The rows as a DataFrame indexed by trial (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("History.to_pandas() needs pandas: pip install pandas") from None
        return pd.DataFrame(self.rows).set_index("trial")

    def __repr__(self) -> str:
        return f"History({len(self)} trials)"


def _row(trial: Any, names: List[str]) -> Dict[str, Any]:
    a = trial.user_attrs
    row: Dict[str, Any] = {"trial": trial.number, **trial.params}
    objs = a["objectives"]
    for i in range(len(names)):
        key = "value" if len(names) == 1 else f"value_{i}"
        row[key] = objs[i] if objs is not None else float("nan")
    row["feasible"] = a["feasible"]
    row["n_diverged"] = a["n_diverged"]
    for k, v in a["values"].items():
        row[k] = v
    for k, v in a["violations"].items():
        row[f"violation:{k}"] = v
    return row


def _pareto(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """The feasible rows no other feasible row dominates (two or more objectives,
    minimised), sorted by their objectives."""
    ok = [r for r in rows if r["feasible"]]
    keys = sorted(
        (k for k in (ok[0] if ok else {}) if k.startswith("value_")), key=lambda k: int(k[6:])
    )

    def vec(r: Dict[str, Any]) -> tuple:
        return tuple(r[k] for k in keys)

    def dominates(p: Dict[str, Any], q: Dict[str, Any]) -> bool:
        a, b = vec(p), vec(q)
        return all(x <= y for x, y in zip(a, b)) and a != b

    front = [q for q in ok if not any(dominates(p, q) for p in ok)]
    return sorted(front, key=vec)


class TuneResult:
    """What :func:`fshv.tune` found.

    ``gains``: the best feasible :class:`~fshv.Gains` (with two or more objectives, the
    Pareto point of lowest first objective), None if no trial was feasible; ``params``: its
    searched values; ``history`` (:class:`History`); ``pareto``: the Pareto front's rows
    (two or more objectives, else None); ``start``: trial 0, the simulator's own gains;
    ``tuning`` and ``fresh``: the best gains evaluated on the tuning draws and on fresh
    ones (an :class:`~fshv.tuning.Evaluation` each, with its Monte Carlo ``result``).
    """

    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)

    gains: Optional[Gains]
    params: Optional[Dict[str, float]]
    history: History
    pareto: Optional[List[Dict[str, Any]]]
    start: Dict[str, Any]
    tuning: Optional[Evaluation]
    fresh: Optional[Evaluation]
    objective_names: List[str]
    simulator: Simulator
    seed: int
    fresh_seed: int

    @classmethod
    def _build(
        cls, study, simulator, space, objectives, cons, fingerprint, draws, seed, fresh_seed
    ) -> "TuneResult":

        optuna = _optuna()
        names = [o.name for o in objectives]
        done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        rows = [_row(t, names) for t in done]
        pareto = _pareto(rows) if len(names) >= 2 else None
        key = "value" if len(names) == 1 else "value_0"
        feasible = [r for r in (pareto if pareto is not None else rows) if r["feasible"]]
        best = min(feasible, key=lambda r: (r[key], r["trial"])) if feasible else None
        gains = params = tuning = fresh = None
        if best is not None:
            params = {n: best[n] for n in space}
            gains = apply_gains(simulator.gains, params)
            sim = simulator.replace(gains=gains)
            tuning = evaluate_gains(sim, objectives, cons, seed=seed, **draws)
            fresh = evaluate_gains(sim, objectives, cons, seed=fresh_seed, **draws)
        return cls(
            gains=gains,
            params=params,
            history=History(rows),
            pareto=pareto,
            start=rows[0] if rows else {},
            tuning=tuning,
            fresh=fresh,
            objective_names=names,
            simulator=simulator,
            seed=seed,
            fresh_seed=fresh_seed,
            _study=study,
            _fingerprint=fingerprint,
        )

    def save(self, path: str) -> None:
        """Writes the state file :func:`fshv.tune` (``resume=path``) continues from.

        Parameters
        ----------
        path : str
            The file (a pickle of the trials and the sampler: load only your own).
        """
        _save_state(path, self._fingerprint, self._study)

    def summary(self) -> str:
        """The objectives and constraints of the start and best gains, on the tuning
        draws and the fresh ones (overfitting shows as a worse fresh column)."""
        lines = [
            f"{len(self.history)} trials, {sum(r['feasible'] for r in self.history.rows)} feasible"
        ]
        if self.gains is None:
            return "\n".join(lines + ["no feasible trial"])
        lines.append(f"best trial {self.history_best['trial']}: {self.params}")
        w = (
            max(len(n) for n in self.objective_names + list(self.tuning.values) + ["n_diverged"])
            + 2
        )
        lines.append(f"{'':<{w}}{'start':>14}{'tuned':>14}{'tuned, fresh':>14}")
        for i, n in enumerate(self.objective_names):
            key = "value" if len(self.objective_names) == 1 else f"value_{i}"
            f = self.fresh.objectives[i] if self.fresh.objectives else float("nan")
            lines.append(
                f"{n:<{w}}{self.start[key]:>14.4g}{self.tuning.objectives[i]:>14.4g}{f:>14.4g}"
            )
        for k, v in self.tuning.values.items():
            f = self.fresh.values.get(k, float("nan"))
            lines.append(f"{k:<{w}}{self.start.get(k, float('nan')):>14.4g}{v:>14.4g}{f:>14.4g}")
        lines.append(
            f"{'n_diverged':<{w}}{self.start['n_diverged']:>14}{self.tuning.n_diverged:>14}{self.fresh.n_diverged:>14}"
        )
        lines.append(f"tuning draws: seed {self.seed}; fresh draws: seed {self.fresh_seed}")
        return "\n".join(lines)

    @property
    def history_best(self) -> Dict[str, Any]:
        """The best trial's history row."""
        if self.params is None:
            raise ValueError("no feasible trial")
        return next(r for r in self.history.rows if all(r[k] == v for k, v in self.params.items()))

    def plot(self, path: Optional[str] = None):
        """One objective: each trial's value (infeasible ones marked on the top edge) and
        the best so far; two: the trials in the objective plane with the Pareto front.
        Saved to ``path`` if given.

        Parameters
        ----------
        path : str, optional
            Where to save the figure (PNG).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        import numpy as np

        from .._util.plotting import pyplot

        plt = pyplot()
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        rows = self.history.rows
        ok = [r for r in rows if r["feasible"]]
        bad = [r for r in rows if not r["feasible"]]
        if self.pareto is None:
            ax.plot([r["trial"] for r in ok], [r["value"] for r in ok], "o", ms=4, label="feasible")
            top = max([r["value"] for r in ok], default=1.0)
            ax.plot(
                [r["trial"] for r in bad], [top] * len(bad), "x", color="C3", label="infeasible"
            )
            vals = np.array([r["value"] if r["feasible"] else np.inf for r in rows])
            ax.step(
                [r["trial"] for r in rows],
                np.minimum.accumulate(vals),
                where="post",
                label="best so far",
            )
            ax.set_xlabel("trial")
            ax.set_ylabel(self.objective_names[0])
        else:
            ax.plot(
                [r["value_0"] for r in ok],
                [r["value_1"] for r in ok],
                "o",
                ms=4,
                alpha=0.5,
                label="feasible trials",
            )
            ax.plot(
                [r["value_0"] for r in self.pareto],
                [r["value_1"] for r in self.pareto],
                "o-",
                color="C3",
                label="Pareto front",
            )
            ax.set_xlabel(self.objective_names[0])
            ax.set_ylabel(self.objective_names[1])
        ax.set_title(f"tuning {self.simulator.controller}: {len(rows)} trials")
        ax.legend(fontsize=8)
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=110)
        return fig

    def __repr__(self) -> str:
        return f"TuneResult(controller={self.simulator.controller!r}, trials={len(self.history)}, params={self.params})"


_STATE_FORMAT = "fshv.tune/1"


_LOCKS = (type(threading.Lock()), type(threading.RLock()))


class _StatePickler(pickle.Pickler):
    """Pickles a sampler with its locks as fresh ones (optuna's NSGA-II sampler holds a
    ``threading.Lock``, which pickle refuses; the lock carries no state of the search)."""

    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, _LOCKS):
            return (threading.RLock if isinstance(obj, _LOCKS[1]) else threading.Lock, ())
        return NotImplemented


def _save_state(path: str, fingerprint: Dict[str, Any], study: Any) -> None:
    """The completed trials and the sampler (with its random state), written atomically:
    a failed write leaves the previous state file as it was and no temporary file."""
    optuna = _optuna()
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    blob = {"format": _STATE_FORMAT, "fingerprint": fingerprint, "trials": done}
    blob["sampler"] = study.sampler
    tmp = f"{path}.tmp"
    try:
        with open(tmp, "wb") as f:
            _StatePickler(f).dump(blob)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _load_state(path: str, fingerprint: Dict[str, Any]) -> Dict[str, Any]:
    """A state file of this tuning (a pickle: load only files you wrote)."""
    with open(path, "rb") as f:
        try:
            blob = pickle.load(f)
        except Exception as e:
            raise ValueError(f"{path} is not a fshv.tune state file ({e})") from None
    if not isinstance(blob, dict) or blob.get("format") != _STATE_FORMAT:
        raise ValueError(f"{path} is not a fshv.tune state file")
    old = blob["fingerprint"]
    diff = sorted(k for k in set(old) | set(fingerprint) if old.get(k) != fingerprint.get(k))
    if diff:
        raise ValueError(
            f"{path} was written by another tuning: {', '.join(diff)} differ; "
            "resume with the same arguments (trials may grow)"
        )
    return blob
