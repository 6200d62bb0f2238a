"""Monte Carlo over sea states and plant uncertainty, at native speed.

:func:`monte_carlo` splits runs ``0..n`` into chunks; each chunk runs in Rust
(``fshv._core.run_batch``) on a pool of ``workers`` threads with the GIL released, or is
sent to a :class:`concurrent.futures.Executor` (e.g. ``dask.distributed.Client(...)
.get_executor()``) as ``(spec, start, stop)``, a plain picklable dict and two integers.
Run ``i`` draws its sea state, wave phases and plant from its own random stream, keyed by
``(seed, i)`` alone, so the results are bitwise identical for any ``workers``,
``chunk_size`` or ``executor``, and the first k runs of an n-run batch are the k-run batch.
With ``store=PATH`` each finished chunk is also written durably to a Parquet store
(:mod:`fshv.batch.store`), which the same call resumes after Ctrl-C, a crash or a lost worker.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from .. import _core
from .._util.checks import (
    course_rad,
    course_steps_deg,
    course_steps_rad,
    draw_spec,
    positive_int,
    short_repr,
)
from .._util.interrupt import latched
from .._util.progress import Progress
from ..manoeuvres import Suite
from ..model.distributions import SERVO_FIELDS, SeaDistribution, SwellDistribution, Uncertainty
from ..model.distributions import Range as Range  # a public type alias (the CLI uses it)
from ..model.params import DEFAULTS
from ..simulator import Simulator
from . import store as _store
from .result import MAIN_METRICS, MonteCarloResult
from .suite import SuiteResult

_BD = DEFAULTS["batch"]


def run_chunk(
    spec: Dict[str, Any], start: int, stop: int, workers: int = _BD["workers"]
) -> Dict[str, Any]:
    """Runs ``start..stop`` of a batch in this process (what executors are sent: a
    top-level function of plain arguments, importable in the worker)."""
    return _core.run_batch(spec, start, stop, workers)


def _chunks(n: int, size: int, start: int = 0) -> List[Tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(start, n, size)]


#: Most runs one batch may hold (their metrics and draws take ~300 B each).
MAX_BATCH_RUNS = 10_000_000
_MAX_LOGGED = DEFAULTS["limits"]["max_logged"]


def _check_memory(n_runs: int, duration: float, slow_dt: float, decimate: int) -> None:
    """Refuses batches whose results would not fit a laptop's memory, saying what to change."""
    if n_runs > MAX_BATCH_RUNS:
        raise ValueError(
            f"invalid n_runs = {short_repr(n_runs)}: at most {MAX_BATCH_RUNS} runs per batch; split the study over several seeds"
        )
    if decimate > 0:
        samples = n_runs * (_core.ticks(float(duration), slow_dt) // decimate + 1)
        if samples > _MAX_LOGGED:
            raise ValueError(
                f'keep="trajectories" would hold {samples} samples (~{samples * _core.BYTES_PER_SAMPLE / 1e9:.1f} GB) for n_runs = {n_runs}, '
                f"duration = {duration}: at most {_MAX_LOGGED}; pass a larger decimate (now {decimate}), fewer runs, "
                'or keep="metrics"'
            )


def monte_carlo(
    n_runs: int,
    course_deg: Union[float, Suite],
    duration: Optional[float] = None,
    *,
    sea: Optional[SeaDistribution] = None,
    uncertainty: Optional[Uncertainty] = None,
    simulator: Optional[Simulator] = None,
    seed: int = _BD["seed"],
    workers: Optional[int] = None,
    executor: Any = None,
    chunk_size: Optional[int] = None,
    progress: bool = True,
    keep: str = "metrics",
    decimate: Optional[int] = None,
    servo_disturbance: Union[None, Sequence[float], Mapping[str, Any]] = None,
    store: Union[None, str, "os.PathLike[str]"] = None,
    course_steps: Optional[Sequence[Tuple[float, float]]] = None,
) -> "MonteCarloResult":
    """``n_runs`` closed-loop runs of ``simulator``, each a course change in a sea and with
    a plant drawn for that run.

    Locally, chunks of ``chunk_size`` runs execute one after the other in Rust on
    ``workers`` threads, the progress bar moving after each chunk. With ``executor`` the
    chunks are submitted to it and each runs on ``workers`` threads in the worker process.
    A diverged run is counted and reported; it never stops the batch. Run ``i``'s draws
    depend on ``(seed, i)`` alone: results are bitwise identical for any ``workers``,
    ``chunk_size`` or ``executor``.

    With ``store``, every finished chunk is written to that directory as it completes
    (a Parquet part file, durably: temporary file, fsync, rename; see docs/montecarlo.md),
    in this process also when the chunks run on an executor. Calling the same batch with
    the same ``store`` again runs only the runs it does not hold yet and returns the
    whole batch, bitwise equal to an uninterrupted one; a larger ``n_runs`` runs only the
    new runs, a smaller one returns the first ``n_runs`` from the store. Chunk boundaries
    may differ between calls (parts are run-index ranges; overlapping parts are refused).

    Parameters
    ----------
    n_runs : int
        Number of runs (≥ 0).
    course_deg : float or fshv.manoeuvres.Suite
        Course command of every run, deg (as in :meth:`Simulator.run`); or a manoeuvre
        suite, every draw running every item (each item's batch on the same draws; a
        course-keeping item fixes the relative wave heading), with ``store`` a
        subdirectory per item.
    duration : float
        Simulated time per run, s (with a suite: None, the items have theirs).
    sea : SeaDistribution, optional
        Where each run's sea state is drawn from; None: calm water.
    uncertainty : Uncertainty, optional
        Where each run's plant is drawn from; None: the simulator's plant.
    simulator : Simulator, optional
        Controllers and configuration (default ``Simulator()``).
    seed : int, optional
        Seed of the batch's random streams.
    workers : int, optional
        Threads per chunk (default: every CPU locally, 1 with ``executor``).
    executor : concurrent.futures.Executor, optional
        Where the chunks run (e.g. ``dask.distributed.Client(...).get_executor()``).
    chunk_size : int, optional
        Runs per chunk (default: about 50 chunks locally, 32 with ``executor``).
    progress : bool, optional
        A progress bar on a terminal, a one-line summary on stderr elsewhere (a pipe, a
        CI log); False: nothing.
    keep : {"metrics", "trajectories"}, optional
        ``"trajectories"`` also keeps each run's trajectory.
    decimate : int, optional
        With ``keep="trajectories"``: every ``decimate``-th slow sample (default
        ``_core.defaults()["batch"]["trajectory_decimate"]``, 10).
    servo_disturbance : pair of float or dict, optional
        The servo disturbance d2 of every run, as in :meth:`Simulator.run`.
    store : path-like, optional
        A directory (created if needed) that keeps every finished chunk and that later
        calls resume from (needs pyarrow: ``pip install fshv[store]``).
    course_steps : sequence of (float, float), optional
        Later course commands of every run, ``(t_s, course_deg)`` pairs, as in
        :meth:`Simulator.run`; part of the batch (its spec, its store's specification,
        and each :meth:`MonteCarloResult.replay`). None: ``course_deg`` throughout.

    Returns
    -------
    MonteCarloResult or SuiteResult
        The runs' drawn parameters and metrics, in run order (a suite: a
        :class:`~fshv.batch.SuiteResult`, per item and weighted).

    Raises
    ------
    ValueError
        When a value is out of range (named with its value), or the results would not
        fit in memory. :class:`fshv.batch.StoreError` (a ValueError) when ``store`` is
        not a store, is corrupted, or was written by another version;
        :class:`fshv.batch.StoreMismatchError` when it holds another batch (the message
        names each difference).
    TypeError
        When an argument has the wrong type.
    OSError
        When ``store`` cannot be created or written (before any run starts), or a part
        cannot be written (a full disk: no partial file is left; the message says how
        many runs are saved).
    ImportError
        With ``store`` but without pyarrow.
    KeyboardInterrupt
        On Ctrl-C: the runs stop within tens of ms, no thread is left behind; with
        ``store`` every chunk finished before is saved and the message says how many
        runs are and how to resume.
    """
    run = dict(
        sea=sea,
        uncertainty=uncertainty,
        simulator=simulator,
        seed=seed,
        workers=workers,
        executor=executor,
        chunk_size=chunk_size,
        progress=progress,
        keep=keep,
        decimate=decimate,
        servo_disturbance=servo_disturbance,
    )
    # before a suite's branch too: it opens the store and submits its items' chunks
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            f"executor must be a concurrent.futures.Executor (or have its submit), "
            f"got {type(executor).__name__}"
        )
    if store is not None and not isinstance(store, (str, os.PathLike)):
        raise TypeError(f"store must be a path (str or os.PathLike), got {type(store).__name__}")
    if isinstance(course_deg, Suite):
        for name, v in (("duration", duration), ("course_steps", course_steps)):
            if v is not None:
                raise ValueError(
                    f"{name} = {v!r} with a suite: each manoeuvre has its own (pass None)"
                )
        return _suite(n_runs, course_deg, store, run)
    if duration is None:
        raise TypeError("monte_carlo needs a duration (s) with a course")
    n_runs = positive_int("n_runs", n_runs, minimum=0)
    if keep not in ("metrics", "trajectories"):
        raise ValueError(f'keep = {keep!r} is unknown: use "metrics" or "trajectories"')
    if keep == "metrics" and decimate is not None:
        raise ValueError('decimate applies to keep="trajectories" only')
    dec = (
        0
        if keep == "metrics"
        else (
            _BD["trajectory_decimate"] if decimate is None else positive_int("decimate", decimate)
        )
    )
    if sea is not None and not isinstance(sea, SeaDistribution):
        raise TypeError(f"sea must be a fshv.SeaDistribution or None, got {type(sea).__name__}")
    if uncertainty is not None and not isinstance(uncertainty, Uncertainty):
        raise TypeError(
            f"uncertainty must be a fshv.Uncertainty or None, got {type(uncertainty).__name__}"
        )
    simulator = Simulator() if simulator is None else simulator
    if not isinstance(simulator, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(simulator).__name__}")
    steps = course_steps_deg(course_steps)
    spec = {
        "config": simulator.config(),
        "course": course_rad(course_deg),  # the binding sees rad
        "duration": duration,
        # plain values (pairs as tuples, NumPy ones too): specs are compared and stored
        **draw_spec(sea, uncertainty, servo_disturbance),
        "seed": seed,
        "decimate": dec,
    }
    if steps:
        # only when given: a batch without steps keeps the spec (and the store's
        # specification and hash) it had before steps existed
        spec["course_steps"] = course_steps_rad(steps)
    _core.check_batch(spec)
    _check_memory(n_runs, duration, simulator.slow_dt, dec)
    if workers is None:
        workers = 1 if executor is not None else (os.cpu_count() or 1)
    workers = positive_int("workers", workers)
    if chunk_size is None:
        chunk_size = (
            max(1, math.ceil(n_runs / 32))
            if executor is not None
            else max(4 * workers, math.ceil(n_runs / 50))
        )
    chunk_size = positive_int("chunk_size", chunk_size)
    parts: Dict[int, Dict[str, Any]] = {}
    todo = [(0, n_runs)]
    st = None
    if store is not None:
        # everything that can fail for the store's sake (not writable, another batch, a
        # damaged part) fails here, before any run starts
        st = _store.Store.open_for_batch(store, spec, float(course_deg), n_runs, steps)
        try:
            parts = {int(p["index"][0]): p for p in st.read(n_runs)}
        except BaseException:
            st.close()
            raise
        todo = st.missing_ranges(n_runs)
    chunks = [c for lo, hi in todo for c in _chunks(hi, chunk_size, lo)]
    bar = Progress(
        sum(b - a for a, b in chunks),
        bool(progress),
        unit="run",
        desc=f"monte_carlo {simulator.controller}",
    )
    try:
        with _store.writing(st, n_runs), latched() as interrupted:

            def finished(a: int, b: int, part: Dict[str, Any]) -> None:
                """Chunk a..b is done: kept, stored, counted; then a Ctrl-C that a
                finalizer swallowed stops the batch."""
                parts[a] = part
                if st is not None:
                    st.write(part)
                bar.step(n=b - a)
                if interrupted():
                    raise KeyboardInterrupt

            if executor is None:
                # Ctrl-C inside a chunk: the Rust side stops its runs and threads within tens of
                # ms and raises KeyboardInterrupt here.
                for a, b in chunks:
                    finished(a, b, run_chunk(spec, a, b, workers))
            else:
                from concurrent.futures import as_completed

                futures = {
                    executor.submit(run_chunk, spec, a, b, workers): (a, b) for a, b in chunks
                }
                try:
                    # chunks are written here, in the client, as they complete: a worker that
                    # dies mid-chunk leaves nothing in the store, and its retry is the same chunk
                    for f in as_completed(futures):
                        finished(*futures[f], f.result())
                except BaseException:
                    # Ctrl-C or a failed chunk: drop what has not started; chunks already running
                    # in other processes finish there on their own.
                    for f in futures:
                        f.cancel()
                    raise
    finally:
        bar.close()
    ordered = [parts[a] for a in sorted(parts)]
    return MonteCarloResult._from_parts(
        ordered, spec, simulator, float(course_deg), duration, sea, n_runs, steps
    )


def _suite(n_runs: int, suite: Suite, store: Any, run: Dict[str, Any]) -> SuiteResult:
    """Every item of ``suite`` on the same ``n_runs`` draws (the seed's), a course-keeping
    item with its wave direction fixed: the batch draws the direction's uniform whatever
    the range, so Hs, phases, plant and noise are the draws' own in every item."""
    sea = run.pop("sea")
    items = {}
    for m in suite:
        direction = m.wave_direction_deg()
        item_sea = sea if sea is None or direction is None else sea.replace(direction_deg=direction)
        items[m.name] = monte_carlo(
            n_runs,
            m.course_deg,
            m.duration_s,
            sea=item_sea,
            store=None if store is None else os.path.join(os.fspath(store), m.name),
            course_steps=m.course_steps,
            **run,
        )
    return SuiteResult(suite, items, None if sea is None else sea.to_dict())


__all__ = [
    "monte_carlo",
    "MonteCarloResult",
    "SuiteResult",
    "SeaDistribution",
    "SwellDistribution",
    "Uncertainty",
    "run_chunk",
    "MAIN_METRICS",
    "SERVO_FIELDS",
]
