"""Durable Monte Carlo batches: a directory of Parquet part files that survives Ctrl-C,
a killed process or a lost Dask worker, and that a later call resumes bit for bit.

Layout of a store ``PATH`` (see docs/montecarlo.md)::

    PATH/_manifest.json                  the batch's specification, its hash, the schema
    PATH/part-0000000000-0000000200.parquet   runs 0..200, one row per run
    PATH/part-0000000200-0000000400.parquet   ...
    PATH/_trajectories/part-…parquet     keep="trajectories": one row per (run, sample)
    PATH/.lock, PATH/.part-….tmp         the writer's lock, files being written

Every name but the parts starts with ``_`` or ``.``, which ``pandas.read_parquet(PATH)``,
``pyarrow.dataset``, DuckDB and polars skip, so ``pandas.read_parquet(PATH)`` reads the runs
stored so far, complete or not. A part is written to a temporary file, flushed and
fsync'd, renamed into place and its directory fsync'd: a reader never sees half of one.
Run ``i`` depends on ``(seed, i)`` alone, so a resumed batch equals an uninterrupted one
bit for bit. pyarrow is an optional dependency: ``pip install fshv[store]``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ._schema import (
    _arrow_schema,
    _canonical,
    _cut,
    _differences,
    _layout,
    _parquet_bytes,
    _pyarrow,
    _table,
    specification,
)
from ._schema import (
    result_parts as result_parts,  # public here: MonteCarloResult.save writes through it
)

#: What the manifest's ``format`` says, and the layout version this code reads and writes.
FORMAT = "fshv.montecarlo-store"
FORMAT_VERSION = 1
MANIFEST = "_manifest.json"
TRAJECTORIES = "_trajectories"
_LOCK = ".lock"
_PART = re.compile(r"^part-(\d{10})-(\d{10})\.parquet$")
_TMP_SUFFIX = ".tmp"


class StoreError(ValueError):
    """A store that cannot be read or resumed: corrupted, truncated, not a store, or
    written by an incompatible version. The message names the file."""


class StoreMismatchError(StoreError):
    """The store was written for another batch specification (the message names each
    difference)."""


def _fsync_dir(path: Path) -> None:
    if os.name != "posix":  # pragma: no cover - Windows has no directory fsync
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_durably(path: Path, data: Any) -> None:
    """``data`` (bytes or a buffer) to ``path``: a temporary ``.NAME.PID.tmp`` beside it,
    flushed and fsync'd, renamed over ``path``, then the directory fsync'd. On any error
    (a full disk, Ctrl-C) the temporary is removed and ``path`` is untouched."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}{_TMP_SUFFIX}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(path.parent)


def _part_name(a: int, b: int) -> str:
    return f"part-{a:010d}-{b:010d}.parquet"


def _read_manifest(root: Path) -> Dict[str, Any]:
    path = root / MANIFEST
    if not path.is_file():
        raise StoreError(f"{root} is not a fshv store: it has no {MANIFEST}")
    try:
        m = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise StoreError(f"store manifest {path} is unreadable or corrupted: {e}") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise StoreError(f"{path} is not the manifest of a fshv store")
    if m.get("format_version") != FORMAT_VERSION:
        raise StoreError(
            f"store {root} has layout version {m.get('format_version')!r} (written by fshv "
            f"{m.get('fshv_version')}); this fshv {_core.__version__} reads version {FORMAT_VERSION}"
        )
    want = hashlib.sha256(_canonical(m.get("specification")).encode()).hexdigest()
    if m.get("spec_hash") != want:
        raise StoreError(f"store manifest {path} is corrupted: its spec_hash does not match")
    return m


class Store:
    """A store directory opened for writing by one batch (holds its ``.lock``) or for
    reading. Made by :meth:`open_for_batch` and :meth:`open_for_reading`."""

    def __init__(self, root: Path, manifest: Dict[str, Any]) -> None:
        self.root = root
        self.manifest = manifest
        self.schema = _arrow_schema(manifest["columns"])
        tc = manifest["trajectory_columns"]
        self.trajectory_schema = None if tc is None else _arrow_schema(tc)
        self.ranges: List[Tuple[int, int, Path]] = []
        self._lock_fd: Optional[int] = None

    # ---------------------------------------------------------------- opening
    @classmethod
    def open_for_reading(cls, path: "os.PathLike[str] | str") -> "Store":
        """A store to read; ValueError (:class:`StoreError`) when it is none or of an
        incompatible layout."""
        _pyarrow()
        root = Path(path)
        st = cls(root, _read_manifest(root))
        st._scan()
        return st

    @classmethod
    def open_for_batch(
        cls,
        path: "os.PathLike[str] | str",
        spec: Dict[str, Any],
        course_deg: float,
        n_runs: int,
        course_steps_deg: Sequence[Tuple[float, float]] = (),
    ) -> "Store":
        """Creates the store, or opens it to resume the same batch: checks the layout, the
        fshv version and the specification (refused with :class:`StoreMismatchError`
        naming the differences), takes the writer's lock, removes temporaries a killed
        writer left, and records ``n_runs`` if larger. Everything that can fail for want of
        a writable directory fails here, before any run starts."""
        _pyarrow()
        root = Path(path)
        try:
            root.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise type(e)(e.errno, f"cannot create the store directory {root}: {e.strerror}") from e
        desc = specification(spec, course_deg, course_steps_deg)
        layout = _layout(spec)
        st: Optional[Store] = None
        lock = cls._lock(root)
        try:
            if (root / MANIFEST).exists():
                m = _read_manifest(root)
                cls._check_same_batch(root, m, desc, layout)
            else:
                visible = [p.name for p in root.iterdir() if p.name[0] not in "._"]
                if visible:
                    raise StoreError(
                        f"{root} is not empty and has no {MANIFEST}: not a fshv store, nothing "
                        f"written (it holds {', '.join(sorted(visible)[:3])}); choose a new or empty directory"
                    )
                m = {
                    "format": FORMAT,
                    "format_version": FORMAT_VERSION,
                    "fshv_version": _core.__version__,
                    "spec_hash": hashlib.sha256(_canonical(desc).encode()).hexdigest(),
                    "specification": desc,
                    "n_runs": 0,
                    **layout,
                }
            st = cls(root, m)
            st._lock_fd = lock
            st._remove_temporaries()
            if layout["trajectory_columns"] is not None:
                (root / TRAJECTORIES).mkdir(exist_ok=True)
            if n_runs > m["n_runs"] or not (root / MANIFEST).exists():
                m["n_runs"] = max(n_runs, m["n_runs"])
                st._write_manifest()
            st._scan()
            st._remove_orphan_trajectories()
            return st
        except BaseException:
            if st is None:
                cls._unlock(lock)
            else:
                st.close()
            raise

    @staticmethod
    def _check_same_batch(
        root: Path, m: Dict[str, Any], desc: Dict[str, Any], layout: Dict[str, Any]
    ) -> None:
        if m.get("fshv_version") != _core.__version__:
            raise StoreError(
                f"store {root} was written by fshv {m.get('fshv_version')}, this is fshv "
                f"{_core.__version__}: its runs may differ bit for bit from this version's; "
                f"resume it with fshv {m.get('fshv_version')} or use a new store"
            )
        diffs = list(_differences(m["specification"], desc))
        if diffs:
            said = "; ".join(f"{p}={a!r}, this batch has {p}={b!r}" for p, a, b in diffs[:6])
            more = f" (and {len(diffs) - 6} more)" if len(diffs) > 6 else ""
            raise StoreMismatchError(
                f"store {root} was written for another batch: {said}{more}; use another store "
                "or the same arguments"
            )
        for key in ("columns", "params", "metrics", "trajectory_columns"):
            if m.get(key) != layout[key]:
                raise StoreMismatchError(
                    f"store {root} has other {key} than this batch: {m.get(key)} vs {layout[key]}"
                )

    @staticmethod
    def _lock(root: Path) -> Optional[int]:
        """The writer's lock (advisory, released by the kernel if the process dies)."""
        try:
            fd = os.open(root / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise type(e)(
                e.errno, f"the store directory {root} is not writable: {e.strerror}"
            ) from e
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no advisory lock
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise StoreError(
                f"store {root} is being written by another process (its {_LOCK} is locked)"
            ) from None
        return fd

    @staticmethod
    def _unlock(fd: Optional[int]) -> None:
        if fd is not None:
            os.close(fd)  # closing the descriptor releases the flock

    def close(self) -> None:
        """Releases the writer's lock."""
        self._unlock(self._lock_fd)
        self._lock_fd = None

    def _remove_temporaries(self) -> None:
        for d in (self.root, self.root / TRAJECTORIES):
            if d.is_dir():
                for p in d.iterdir():
                    if p.name.startswith(".") and p.name.endswith(_TMP_SUFFIX):
                        p.unlink()

    def _remove_orphan_trajectories(self) -> None:
        """Trajectory files whose part is absent (a kill between the two renames): their
        chunk is not stored and will run again, maybe with other boundaries."""
        d = self.root / TRAJECTORIES
        if d.is_dir():
            names = {p.name for _, _, p in self.ranges}
            for p in d.iterdir():
                if _PART.match(p.name) and p.name not in names:
                    p.unlink()

    def _write_manifest(self) -> None:
        text = json.dumps(self.manifest, indent=1, sort_keys=True)
        _write_durably(self.root / MANIFEST, text.encode())

    # ---------------------------------------------------------------- parts
    def _scan(self) -> None:
        """The part files present, by run range; overlapping parts are refused."""
        found = []
        for p in self.root.iterdir():
            if p.name[0] in "._":
                continue
            match = _PART.match(p.name)
            if match is None or not p.is_file():
                raise StoreError(
                    f"store {self.root} holds {p.name}, which is not one of its parts: move it "
                    "out (pandas.read_parquet would read it too)"
                )
            a, b = int(match[1]), int(match[2])
            if b <= a:
                raise StoreError(f"store part {p} has an empty run range")
            found.append((a, b, p))
        found.sort()
        for (_, b0, p0), (a1, _, p1) in zip(found, found[1:]):
            if a1 < b0:
                raise StoreError(
                    f"store parts {p0.name} and {p1.name} of {self.root} overlap (runs {a1}..{b0}); "
                    "remove one of them"
                )
        self.ranges = found

    def stored(self, n_runs: Optional[int] = None) -> int:
        """How many runs the store holds (of runs ``0..n_runs``, if given)."""
        stop = n_runs if n_runs is not None else float("inf")
        return int(sum(max(0, min(b, stop) - a) for a, b, _ in self.ranges))

    def missing_ranges(self, n_runs: int) -> List[Tuple[int, int]]:
        """The run ranges of ``0..n_runs`` no part holds, in order."""
        out, at = [], 0
        for a, b, _ in self.ranges:
            if a >= n_runs:
                break
            if a > at:
                out.append((at, a))
            at = max(at, b)
        if at < n_runs:
            out.append((at, n_runs))
        return out

    def write(self, part: Dict[str, Any]) -> None:
        """One finished chunk (as :func:`fshv.batch.montecarlo.run_chunk` returns it) as a part
        file (and its trajectories first: the part file is what says the chunk is
        stored). An OSError (a full disk) leaves no partial file and says how to resume."""
        _pyarrow()
        index = np.asarray(part["index"])
        a, b = int(index[0]), int(index[-1]) + 1
        seed = np.full(len(index), self.manifest["specification"]["batch"]["seed"], np.uint64)
        cols: Dict[str, Any] = {"run": index, "seed": seed}
        cols.update({k: part["params"][k] for k in self.manifest["params"]})
        cols.update({k: part["metrics"][k] for k in self.manifest["metrics"]})
        cols["diverged_at"] = part["diverged_at"]
        cols["diverged_reason"] = list(part["diverged_reason"])
        name = _part_name(a, b)
        try:
            if self.trajectory_schema is not None:
                table = self._trajectory_table(index, part["trajectories"])
                _write_durably(self.root / TRAJECTORIES / name, _parquet_bytes(table))
            table = _table(self.schema, cols)
            _write_durably(self.root / name, _parquet_bytes(table))
        except OSError as e:
            raise type(e)(
                e.errno,
                f"store {self.root}: writing {name} failed ({e.strerror or e}); that chunk was not "
                f"saved, {self.stored()} runs are; free space and run the same batch again to resume",
            ) from e
        self.ranges.append((a, b, self.root / name))
        self.ranges.sort()

    def _trajectory_table(self, index: np.ndarray, trajectories: Sequence[Any]) -> Any:
        logs = [t if isinstance(t, dict) else t.to_dict() for t in trajectories]
        lengths = [len(d["t"]) for d in logs]
        cols: Dict[str, Any] = {"run": np.repeat(index.astype(np.uint64), lengths)}
        for name, width in _core.LOG_COLUMNS:
            arr = [np.asarray(d[name], dtype=np.float64).reshape(len(d["t"]), width) for d in logs]
            stacked = np.concatenate(arr) if arr else np.empty((0, width))
            for j in range(width):
                cols[name if width == 1 else f"{name}_{j}"] = np.ascontiguousarray(stacked[:, j])
        return _table(self.trajectory_schema, cols)

    def read(self, n_runs: Optional[int] = None) -> List[Dict[str, Any]]:
        """Every part holding runs of ``0..n_runs`` (all if None), in run order, as chunk
        dicts (the shape :func:`fshv.batch.montecarlo.run_chunk` returns), cut at ``n_runs``.
        Raises :class:`StoreError` naming the file for a corrupted or truncated part."""
        out = []
        for a, b, path in self.ranges:
            if n_runs is not None and a >= n_runs:
                break
            part = self._read_part(a, b, path)
            if n_runs is not None and b > n_runs:
                part = _cut(part, n_runs - a)
            out.append(part)
        return out

    def _read_part(self, a: int, b: int, path: Path) -> Dict[str, Any]:
        _, pq = _pyarrow()
        m = self.manifest
        try:
            t = pq.read_table(path, page_checksum_verification=True)
        except (OSError, ValueError) as e:  # pyarrow's ArrowInvalid is a ValueError
            raise StoreError(
                f"store part {path} is corrupted or truncated ({e}); delete it and run the same "
                "batch again to recompute its runs"
            ) from None
        problem = None
        if not t.schema.equals(self.schema):
            problem = f"its schema is not the manifest's:\n{t.schema}"
        elif t.num_rows != b - a:
            problem = f"it holds {t.num_rows} rows, its name says {b - a}"
        else:
            run = t.column("run").to_numpy()
            if not np.array_equal(run, np.arange(a, b, dtype=run.dtype)):
                problem = f"its run column is not {a}..{b}"
            elif not np.all(t.column("seed").to_numpy() == m["specification"]["batch"]["seed"]):
                problem = "its seed column is not the manifest's seed"
        if problem is not None:
            raise StoreError(f"store part {path} is damaged: {problem}; delete it and resume")
        part: Dict[str, Any] = {
            "index": t.column("run").to_numpy(),
            "params": {k: t.column(k).to_numpy() for k in m["params"]},
            "metrics": {k: t.column(k).to_numpy() for k in m["metrics"]},
            "diverged_at": t.column("diverged_at").to_numpy(),
            "diverged_reason": t.column("diverged_reason").to_pylist(),
            "trajectories": None,
        }
        if self.trajectory_schema is not None:
            part["trajectories"] = self._read_trajectories(part, path.name)
        return part

    def _read_trajectories(self, part: Dict[str, Any], name: str) -> List[Dict[str, Any]]:
        _, pq = _pyarrow()
        path = self.root / TRAJECTORIES / name
        try:
            t = pq.read_table(path, page_checksum_verification=True)
            if not t.schema.equals(self.trajectory_schema):
                raise ValueError(f"its schema is not the manifest's:\n{t.schema}")
        except (OSError, ValueError) as e:
            raise StoreError(
                f"store trajectories {path} are missing, corrupted or truncated ({e}); delete "
                f"{name} (and its part) and resume"
            ) from None
        runs = t.column("run").to_numpy()
        cols = {c: t.column(c).to_numpy() for c in t.column_names}
        metrics = [k for k in self.manifest["metrics"] if k != "diverged"]
        out = []
        for j, i in enumerate(part["index"]):
            s, e = np.searchsorted(runs, i, "left"), np.searchsorted(runs, i, "right")
            d: Dict[str, Any] = {}
            for c, width in _core.LOG_COLUMNS:
                if width == 1:
                    d[c] = cols[c][s:e].copy()
                else:
                    d[c] = np.column_stack([cols[f"{c}_{k}"][s:e] for k in range(width)])
            diverged = part["metrics"]["diverged"][j] != 0
            d["metrics"] = {k: float(part["metrics"][k][j]) for k in metrics}
            d["diverged_at"] = float(part["diverged_at"][j]) if diverged else None
            d["diverged_reason"] = part["diverged_reason"][j]
            d["fast"] = None
            out.append(d)
        return out


@contextlib.contextmanager
def writing(store: Optional[Store], n_runs: int) -> Iterator[None]:
    """Around a batch's chunk loop: turns Ctrl-C into a KeyboardInterrupt that says how
    many runs are saved and how to resume, and releases the store's lock."""
    if store is None:
        yield
        return
    try:
        yield
    except KeyboardInterrupt:
        # counted from the directory: Ctrl-C may land between a part's rename and its
        # bookkeeping
        with contextlib.suppress(OSError, StoreError):
            store._scan()
        raise KeyboardInterrupt(
            f"interrupted: {store.stored(n_runs)} of {n_runs} runs are saved in the store "
            f"{store.root}; run the same batch with store={str(store.root)!r} (or fshv "
            f"montecarlo ... --store {store.root}) to resume with the others"
        ) from None
    finally:
        store.close()


def stored_runs(path: "os.PathLike[str] | str", n_runs: int) -> int:
    """How many of runs ``0..n_runs`` the store at ``path`` holds, from its part names
    (0 if there is no store yet); for the CLI's report of what the batch took from the
    store, once the batch has accepted it.

    Parameters
    ----------
    path : path-like
        The store directory.
    n_runs : int
        The batch's number of runs.

    Returns
    -------
    int
        Runs already stored (the batch will skip them if the specification matches).
    """
    root = Path(path)
    if not (root / MANIFEST).is_file():
        return 0
    n = 0
    for p in root.iterdir():
        match = _PART.match(p.name)
        if match:
            n += max(0, min(int(match[2]), n_runs) - int(match[1]))
    return n


__all__ = [
    "Store",
    "StoreError",
    "StoreMismatchError",
    "specification",
    "stored_runs",
    "writing",
    "FORMAT_VERSION",
]
