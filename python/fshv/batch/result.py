"""The result of a Monte Carlo batch (:class:`MonteCarloResult`): per-run draws,
metrics and optional trajectories, with summaries, plots, replay and the store
round trip (:meth:`MonteCarloResult.load`, :meth:`MonteCarloResult.save`).
Re-exported by :mod:`fshv.batch`.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _core
from .._util.checks import positive_int
from ..model.distributions import SeaDistribution
from ..model.params import Servo, Vessel
from ..model.sea import Sea
from ..simulator import METRIC_NAMES, Simulator, Trajectory
from . import store as _store

#: Metrics :meth:`MonteCarloResult.plot` and the CLI show by default.
MAIN_METRICS: Tuple[str, ...] = (
    "rms_heading_error_deg",
    "max_heading_error_deg",
    "rms_roll_deg",
    "max_delta_r_deg",
    "settling_time_s",
    "steady_rms_heading_error_deg",
)


def _concat(
    parts: List[Dict[str, Any]], key: str, empty: Dict[str, np.ndarray]
) -> Dict[str, np.ndarray]:
    if not parts:
        return empty
    return {name: np.concatenate([p[key][name] for p in parts]) for name in parts[0][key]}


class MonteCarloResult:
    """The runs of :func:`monte_carlo`, in run order.

    ``params``: the drawn values per run (``hs``, ``direction_deg``, each perturbed plant
    field, ``phase_seed``, and ``noise_seed`` when the simulator has sensors); ``metrics``: the :meth:`Trajectory.metrics` of every run, plus
    ``diverged`` (0/1); ``diverged_at`` (s, NaN when not) and ``diverged_reason``;
    ``trajectories`` with ``keep="trajectories"`` (decimated), else None.
    ``course_deg`` and ``course_steps_deg`` (``(t_s, course_deg)`` pairs, empty without
    steps) are every run's course commands, as given.

    ``run_index``: the run index of each row (``0..n`` for a batch; the runs present for
    a partial store read by :meth:`load`), and ``missing``: how many runs of the batch
    are not in it (0 but for such a store). :meth:`draw` and :meth:`replay` take run
    indices; the arrays, :meth:`row` and :meth:`to_pandas` rows are in run-index order."""

    #: The batch's course steps (a class default: results pickled before steps existed
    #: have none).
    course_steps_deg: Tuple[Tuple[float, float], ...] = ()

    def __init__(
        self,
        params: Dict[str, np.ndarray],
        metrics: Dict[str, np.ndarray],
        diverged_at: np.ndarray,
        diverged_reason: List[Optional[str]],
        trajectories: Optional[List[Trajectory]],
        spec: Dict[str, Any],
        simulator: Simulator,
        course_deg: float,
        duration: float,
        sea: Optional[SeaDistribution],
        *,
        run_index: Optional[np.ndarray] = None,
        missing: int = 0,
        course_steps_deg: Sequence[Tuple[float, float]] = (),
    ) -> None:
        self.params = params
        self.metrics = metrics
        self.diverged_at = diverged_at
        self.diverged_reason = diverged_reason
        self.trajectories = trajectories
        self.spec = spec
        self.simulator = simulator
        self.course_deg = course_deg
        self.duration = duration
        self.sea = sea
        n = len(diverged_at)
        self.run_index = np.arange(n, dtype=np.uint64) if run_index is None else run_index
        self.missing = missing
        if course_steps_deg:
            self.course_steps_deg = tuple(course_steps_deg)

    @classmethod
    def _from_parts(
        cls, parts, spec, simulator, course_deg, duration, sea, n_runs, course_steps_deg=()
    ) -> "MonteCarloResult":
        empty_m = {k: np.empty(0) for k in METRIC_NAMES + ("diverged",)}
        metrics = _concat(parts, "metrics", empty_m)
        params = _concat(parts, "params", {"hs": np.empty(0), "direction_deg": np.empty(0)})
        diverged_at = np.concatenate([p["diverged_at"] for p in parts]) if parts else np.empty(0)
        reasons = [r for p in parts for r in p["diverged_reason"]]
        index = (
            np.concatenate([p["index"] for p in parts]) if parts else np.empty(0, dtype=np.uint64)
        )
        if n_runs is not None and not np.array_equal(index, np.arange(n_runs)):
            raise RuntimeError("the chunks do not cover the runs in order")  # pragma: no cover
        # the steps as float pairs once, for the result and its trajectories alike
        course_steps_deg = tuple((float(t), float(c)) for t, c in course_steps_deg)
        trajs = None
        if spec["decimate"] > 0:
            trajs = [
                Trajectory(d, course_deg, simulator.controller, course_steps_deg)
                for p in parts
                for d in p["trajectories"]
            ]
        return cls(
            params,
            metrics,
            diverged_at,
            reasons,
            trajs,
            spec,
            simulator,
            course_deg,
            duration,
            sea,
            run_index=index,
            course_steps_deg=course_steps_deg,
        )

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "MonteCarloResult":
        """The runs of a store (written by ``monte_carlo(..., store=path)`` or :meth:`save`),
        complete or not: the arrays hold the runs present in run-index order,
        ``run_index`` their indices, ``missing`` the count of runs not stored yet.

        Parameters
        ----------
        path : path-like
            The store directory.

        Returns
        -------
        MonteCarloResult
            With the trajectories when the batch kept them.

        Raises
        ------
        fshv.batch.StoreError
            (a ValueError) When ``path`` is not a store, was written in another layout
            version, or a part is corrupted or truncated (the message names the file).
        ImportError
            Without pyarrow (``pip install fshv[store]``).
        """
        st = _store.Store.open_for_reading(path)
        d = st.manifest["specification"]
        spec = d["batch"]
        try:
            sim = Simulator(**spec["config"])
            sea = None if spec["sea"] is None else SeaDistribution(**spec["sea"])
        except (TypeError, ValueError) as e:
            raise _store.StoreError(
                f"store manifest {st.root / _store.MANIFEST} holds a batch this fshv cannot rebuild: {e}"
            ) from None
        n = st.manifest["n_runs"]
        res = cls._from_parts(
            st.read(),
            spec,
            sim,
            d["course_deg"],
            spec["duration"],
            sea,
            None,
            d.get("course_steps_deg", ()),
        )
        res.missing = n - st.stored(n)
        return res

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes these runs as a store (what ``monte_carlo(..., store=path)`` writes, so
        that call resumes from it). Into a store of the same batch, only the runs it does
        not hold are added; nothing is overwritten.

        Parameters
        ----------
        path : path-like
            A new or empty directory, or a store of the same batch.

        Raises
        ------
        fshv.batch.StoreMismatchError
            (a ValueError) When ``path`` holds another batch.
        fshv.batch.StoreError
            When ``path`` is a non-empty directory that is not a store, or a damaged one.
        OSError
            When the directory cannot be written.
        ImportError
            Without pyarrow (``pip install fshv[store]``).
        """
        n = len(self) + self.missing
        st = _store.Store.open_for_batch(path, self.spec, self.course_deg, n, self.course_steps_deg)
        with _store.writing(st, n):
            for part in _store.result_parts(self, st.missing_ranges(n)):
                st.write(part)

    def __len__(self) -> int:
        return len(self.diverged_at)

    @property
    def n_diverged(self) -> int:
        """How many runs diverged."""
        return int(np.sum(self.metrics["diverged"]))

    @property
    def controller(self) -> str:
        return self.simulator.controller

    def summary(self, metrics: Optional[Sequence[str]] = None) -> Dict[str, Dict[str, float]]:
        """Per metric: ``mean``, ``std``, ``p5``, ``p50``, ``p95`` over the runs where it is
        finite (NaN settling times are the runs that never settled), and ``n`` of them;
        ``diverged`` gives the count of diverged runs as its ``mean`` × runs."""
        return summarise(self.metrics, metrics or list(METRIC_NAMES) + ["diverged"])

    def summary_table(self, metrics: Sequence[str] = MAIN_METRICS) -> str:
        """:meth:`summary` as a text table, with the diverged count."""
        s = self.summary(metrics)
        w = max(len(m) for m in metrics) + 2
        cols = ("mean", "std", "p5", "p50", "p95")
        lines = [" " * w + "".join(f"{c:>12}" for c in cols) + f"{'n':>8}"]
        for m in metrics:
            lines.append(
                f"{m:<{w}}" + "".join(f"{s[m][c]:>12.4g}" for c in cols) + f"{s[m]['n']:>8}"
            )
        lines.append(f"diverged: {self.n_diverged} of {len(self)} runs")
        return "\n".join(lines)

    def to_pandas(self):
        """One row per run, indexed by the run's index in the batch (``run_index``): the
        drawn parameters, then the metrics (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError(
                "MonteCarloResult.to_pandas() needs pandas: pip install pandas"
            ) from None
        cols = {**self.params, **self.metrics, "diverged_at": self.diverged_at}
        return pd.DataFrame(cols, index=pd.Index(self.run_index, name="run"))

    def plot(
        self,
        path: Optional[str] = None,
        others: Sequence["MonteCarloResult"] = (),
        labels: Optional[Sequence[str]] = None,
        metrics: Sequence[str] = MAIN_METRICS,
    ):
        """Histogram (top) and ECDF (bottom) of each metric; ``others`` (e.g. the other
        controller on the same draws) are drawn on the same axes. Saved to ``path`` if given."""
        from .._util.plotting import pyplot

        plt = pyplot()
        results = [self, *others]
        labels = (
            list(labels)
            if labels is not None
            else [f"{r.controller} ({len(r)} runs)" for r in results]
        )
        fig, ax = plt.subplots(2, len(metrics), figsize=(3.2 * len(metrics), 6), squeeze=False)
        for j, name in enumerate(metrics):
            vals = [np.asarray(r.metrics[name], dtype=float) for r in results]
            totals = [
                len(v) for v in vals
            ]  # the ECDF over every run: NaN (never settled) never arrives
            vals = [v[np.isfinite(v)] for v in vals]
            allv = np.concatenate(vals) if vals else np.empty(0)
            bins = np.histogram_bin_edges(allv, bins=30) if len(allv) else 10
            for v, lab, total in zip(vals, labels, totals):
                ax[0, j].hist(v, bins=bins, alpha=0.5, label=lab)
                xs = np.sort(v)
                ax[1, j].step(
                    xs, np.arange(1, len(xs) + 1) / max(total, 1), where="post", label=lab
                )
            ax[0, j].set_title(name, fontsize=9)
            ax[1, j].set_xlabel(name, fontsize=8)
            ax[1, j].set_ylim(0, 1)
        ax[0, 0].set_ylabel("runs")
        ax[1, 0].set_ylabel("ECDF")
        ax[0, 0].legend(fontsize=7)
        fig.suptitle(f"Monte Carlo: {self.course_deg:g}° course change, {self.duration:g} s")
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=110)
        return fig

    def draw(self, i: int) -> Dict[str, Any]:
        """Run ``i``'s draws, re-derived by the same Rust code as the batch: ``hs``,
        ``direction_deg``, ``phase_seed``, ``plant_vessel``, ``plant_servo``,
        ``servo_disturbance``, ``spreading`` (as :class:`Sea` takes it, None when
        long-crested) and ``swell`` (``hs``, ``tp``, absolute ``direction_deg``,
        ``phase_seed``; None without one), ``noise_seed`` (the run's sensor noise)."""
        i = self._position(i)[0]
        return _core.batch_draw(self.spec, i)

    def _position(self, i: int) -> "tuple[int, int]":
        """(run index ``i``, its row): a partial store holds only some runs, in order."""
        i = positive_int("i", i, minimum=0)
        pos = int(np.searchsorted(self.run_index, i))
        if pos >= len(self) or self.run_index[pos] != i:
            raise IndexError(f"run {i} is not in this batch of {len(self)} runs")
        return i, pos

    def replay(self, i: int, **run_options: Any) -> Trajectory:
        """Run ``i`` again with full logging through the plain :meth:`Simulator.run`, with
        the batch's course and course steps: its metrics equal the batch row exactly.
        ``run_options`` go to :meth:`Simulator.run` (e.g. ``fast_log=True``)."""
        d = self.draw(i)
        sim = self.simulator.replace(
            plant_vessel=Vessel(**d["plant_vessel"]), plant_servo=Servo(**d["plant_servo"])
        )
        sea = None
        s = self.sea
        if s is not None and d["hs"] > 0:
            sea = Sea(
                d["hs"],
                d["direction_deg"],
                s.n_components,
                d["phase_seed"],
                s.spectrum,
                tp=s.tp,
                gamma=s.gamma,
                scale_to_hs=s.scale_to_hs,
                spreading=d["spreading"],
            )
        sw = d["swell"]
        if s is not None and s.swell is not None and sw["hs"] > 0:
            swell = Sea(
                sw["hs"],
                sw["direction_deg"],
                s.swell.n_components,
                sw["phase_seed"],
                "jonswap",
                tp=sw["tp"],
                gamma=s.swell.gamma,
                spreading=s.swell.spreading,
            )
            sea = swell if sea is None else Sea.combine(sea, swell)
        return sim.run(
            self.course_deg,
            self.duration,
            sea=sea,
            servo_disturbance=d["servo_disturbance"],
            **{"seed": d["noise_seed"], "course_steps": self.course_steps_deg, **run_options},
        )

    def row(self, i: int) -> Dict[str, float]:
        """Run ``i``'s metrics as a dict (the shape of :meth:`Trajectory.metrics`); ``i`` is
        the run's index in the batch, as for :meth:`draw` and :meth:`replay` (in a partial
        store not the row: see ``run_index``)."""
        pos = self._position(i)[1]
        return {k: float(v[pos]) for k, v in self.metrics.items()}

    def __repr__(self) -> str:
        return f"MonteCarloResult(controller={self.controller!r}, runs={len(self)}, diverged={self.n_diverged})"


def summarise(metrics: Dict[str, np.ndarray], names: Sequence[str]) -> Dict[str, Dict[str, float]]:
    """Per metric of ``names``: ``mean``, ``std``, ``p5``, ``p50``, ``p95`` of its finite
    values in ``metrics`` and ``n`` of them (NaN and 0 when there is none)."""
    out = {}
    for name in names:
        v = np.asarray(metrics[name], dtype=float)
        v = v[np.isfinite(v)]
        if len(v):
            p5, p50, p95 = np.percentile(v, [5, 50, 95])
            out[name] = {
                "mean": float(v.mean()),
                "std": float(v.std()),
                "p5": float(p5),
                "p50": float(p50),
                "p95": float(p95),
                "n": len(v),
            }
        else:
            out[name] = {k: math.nan for k in ("mean", "std", "p5", "p50", "p95")} | {"n": 0}
    return out


__all__ = ["MonteCarloResult", "MAIN_METRICS"]
