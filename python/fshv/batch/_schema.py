"""The encoding of a Monte Carlo store (:mod:`fshv.batch.store`): the batch specification a
store records and compares, the columns of its parts (from the batch itself), and the
conversion of chunk dicts to Arrow tables and Parquet bytes. No file is touched here;
:mod:`fshv.batch.store` does the durable writing and reading.
"""

from __future__ import annotations

import json
from typing import Any, Dict, Iterator, Sequence, Tuple

import numpy as np

from .. import _core


def _pyarrow() -> Tuple[Any, Any]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError(
            "a Monte Carlo store (store=..., MonteCarloResult.load/save) needs pyarrow: "
            "pip install fshv[store]"
        ) from None
    return pa, pq


def _jsonable(x: Any) -> Any:
    """Plain JSON values (tuples and numpy arrays as lists, numpy scalars as Python
    numbers)."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def _canonical(x: Any) -> str:
    return json.dumps(x, sort_keys=True, separators=(",", ":"))


def specification(
    spec: Dict[str, Any],
    course_deg: float,
    course_steps_deg: Sequence[Tuple[float, float]] = (),
) -> Dict[str, Any]:
    """What a store records and compares: the batch spec the Rust core runs (simulator
    configuration, sea and plant draws, course and course steps, duration, servo
    disturbance, seed, decimate), the course (and the steps, when there are) in degrees
    and ``keep``, as plain JSON values.

    Parameters
    ----------
    spec : dict
        The batch spec of :func:`fshv.monte_carlo` (``MonteCarloResult.spec``).
    course_deg : float
        The course command, deg.
    course_steps_deg : sequence of (float, float), optional
        The course steps as given, ``(t_s, course_deg)``: recorded (when there are any)
        so that a loaded batch replays from the very degrees it ran.

    Returns
    -------
    dict
        JSON-ready; its canonical JSON is hashed into the manifest's ``spec_hash``.
    """
    keep = "trajectories" if spec["decimate"] > 0 else "metrics"
    d = {"batch": spec, "course_deg": float(course_deg), "keep": keep}
    if course_steps_deg:
        # only then: a batch without steps keeps the specification and hash it had
        d["course_steps_deg"] = course_steps_deg
    return _jsonable(d)


def _differences(old: Any, new: Any, path: str = "") -> Iterator[Tuple[str, Any, Any]]:
    """(dotted path, stored value, new value) of every leaf that differs (1 == 1.0)."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            # the Rust spec's keys read best without their "batch." prefix: seed=1
            sub = f"{path}.{k}" if path and path != "batch" else k
            if k not in old or k not in new:
                yield sub, old.get(k, "(absent)"), new.get(k, "(absent)")
            else:
                yield from _differences(old[k], new[k], sub)
    elif isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        for j, (a, b) in enumerate(zip(old, new)):
            yield from _differences(a, b, f"{path}[{j}]")
    else:
        numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (old, new))
        if (type(old) is not type(new) and not numbers) or old != new:
            yield path, old, new


def _arrow_schema(batch_columns: Sequence[Tuple[str, str]]) -> Any:
    pa, _ = _pyarrow()
    return pa.schema([(name, pa.type_for_alias(t)) for name, t in batch_columns])


def _layout(spec: Dict[str, Any]) -> Dict[str, Any]:
    """The columns of this batch's parts, from an empty chunk of the batch itself (so new
    metrics and drawn parameters flow in): ``run``, ``seed``, the drawn parameters, the
    metrics (with ``diverged``), ``diverged_at``, ``diverged_reason``; and the
    trajectory columns (``run``, then each log column, ``name_0``/``name_1`` for the
    rudder/aileron or roll/yaw pairs)."""
    pa, _ = _pyarrow()
    empty = _core.run_batch(spec, 0, 0, 1)

    def alias(arr: np.ndarray) -> str:
        return str(pa.from_numpy_dtype(arr.dtype))

    params = list(empty["params"])
    metrics = list(empty["metrics"])
    columns = [("run", alias(empty["index"])), ("seed", "uint64")]
    columns += [(k, alias(empty["params"][k])) for k in params]
    columns += [(k, alias(empty["metrics"][k])) for k in metrics]
    columns += [("diverged_at", alias(empty["diverged_at"])), ("diverged_reason", "string")]
    names = [n for n, _ in columns]
    if len(set(names)) != len(names):  # pragma: no cover - a programming error
        raise RuntimeError(f"store columns repeat a name: {names}")
    traj = [("run", "uint64")]
    for name, width in _core.LOG_COLUMNS:
        traj += [(name if width == 1 else f"{name}_{j}", "double") for j in range(width)]
    return {
        "columns": [list(c) for c in columns],
        "params": params,
        "metrics": metrics,
        "trajectory_columns": [list(c) for c in traj] if spec["decimate"] > 0 else None,
    }


def _column(values: Any, kind: Any) -> Any:
    """An Arrow array of ``kind`` over ``values`` (a numpy array, or a list of str/None for
    a string column), built from its buffers: ``pa.array`` would import pandas (~1 s) in a
    process that had not, a cost that is not the store's."""
    pa, _ = _pyarrow()
    if kind == pa.string():
        valid = np.array([v is not None for v in values], dtype=bool)
        data = [v.encode() if v is not None else b"" for v in values]
        offsets = np.zeros(len(data) + 1, np.int32)
        offsets[1:] = np.cumsum([len(b) for b in data])
        nulls = int(len(valid) - valid.sum())
        bitmap = pa.py_buffer(np.packbits(valid, bitorder="little")) if nulls else None
        buffers = [bitmap, pa.py_buffer(offsets), pa.py_buffer(b"".join(data))]
        return pa.Array.from_buffers(kind, len(data), buffers, null_count=nulls)
    arr = np.ascontiguousarray(values)
    if pa.from_numpy_dtype(arr.dtype) != kind or arr.ndim != 1:
        raise TypeError(f"a {kind} column got a {arr.dtype} array of shape {arr.shape}")
    return pa.Array.from_buffers(kind, len(arr), [None, pa.py_buffer(arr)])


def _table(schema: Any, cols: Dict[str, Any]) -> Any:
    pa, _ = _pyarrow()
    arrays = [_column(cols[f.name], f.type) for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


def _parquet_bytes(table: Any) -> Any:
    """The Parquet file of ``table`` in memory, with page checksums (so a flipped bit in a
    stored part is found when read)."""
    pa, pq = _pyarrow()
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, write_page_checksum=True)
    return sink.getvalue()


def _cut(part: Dict[str, Any], n: int) -> Dict[str, Any]:
    """The first ``n`` runs of a chunk dict."""
    return {
        "index": part["index"][:n],
        "params": {k: v[:n] for k, v in part["params"].items()},
        "metrics": {k: v[:n] for k, v in part["metrics"].items()},
        "diverged_at": part["diverged_at"][:n],
        "diverged_reason": part["diverged_reason"][:n],
        "trajectories": None if part["trajectories"] is None else part["trajectories"][:n],
    }


def result_parts(result: Any, ranges: Sequence[Tuple[int, int]]) -> Iterator[Dict[str, Any]]:
    """Chunk dicts of the runs of ``result`` (a :class:`MonteCarloResult`) inside
    ``ranges``, one per contiguous run of run indices (what ``save`` writes)."""
    idx = np.asarray(result.run_index)
    for a, b in ranges:
        lo, hi = np.searchsorted(idx, a), np.searchsorted(idx, b)
        sel = np.arange(lo, hi)
        if len(sel) == 0:
            continue
        breaks = np.flatnonzero(np.diff(idx[sel]) != 1) + 1
        for block in np.split(sel, breaks):
            s, e = int(block[0]), int(block[-1]) + 1
            trajs = None if result.trajectories is None else result.trajectories[s:e]
            yield {
                "index": idx[s:e],
                "params": {k: v[s:e] for k, v in result.params.items()},
                "metrics": {k: v[s:e] for k, v in result.metrics.items()},
                "diverged_at": result.diverged_at[s:e],
                "diverged_reason": list(result.diverged_reason[s:e]),
                "trajectories": trajs,
            }
