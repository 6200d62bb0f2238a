"""Durable Monte Carlo stores (fshv.store): the Parquet layout read by pandas and pyarrow,
resume and growth bitwise equal to an uninterrupted batch, and real faults: kill -9 and
SIGINT of a subprocess mid-batch, a Dask worker process killed mid-chunk, corrupted and
truncated parts, another batch's store, an unwritable directory, a full disk
(RLIMIT_FSIZE)."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import fshv
from fshv.batch import montecarlo, store

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
pd = pytest.importorskip("pandas")

SEA = fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0), n_components=20)
UNC = fshv.Uncertainty(vessel=0.2, servo=0.1, servo_disturbance=(2.0, 1.0))
#: The batch the subprocesses run: n_runs so large that it is always stopped part-way.
SCRIPT = """
import sys
import fshv
sea = fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0), n_components=20)
unc = fshv.Uncertainty(vessel=0.2, servo=0.1, servo_disturbance=(2.0, 1.0))
def batch(n, chunk):
    return fshv.monte_carlo(n, 60.0, 4.0, sea=sea, uncertainty=unc, seed=11, progress=False,
                            workers=1, chunk_size=chunk, store=sys.argv[1])
"""
BIG = 1_000_000


def batch(n=12, duration=4.0, **kw):
    kw.setdefault("sea", SEA)
    kw.setdefault("uncertainty", UNC)
    kw.setdefault("progress", False)
    kw.setdefault("seed", 11)
    return fshv.monte_carlo(n, 60.0, duration, **kw)


def same(a, b):
    """Bitwise equality of every array (NaN included), trajectories and run indices."""
    assert len(a) == len(b) and set(a.metrics) == set(b.metrics) and set(a.params) == set(b.params)
    for k in a.metrics:
        assert a.metrics[k].tobytes() == b.metrics[k].tobytes(), k
    for k in a.params:
        assert a.params[k].tobytes() == b.params[k].tobytes(), k
    assert a.diverged_at.tobytes() == b.diverged_at.tobytes()
    assert a.diverged_reason == b.diverged_reason
    assert np.array_equal(a.run_index, b.run_index)
    assert (a.trajectories is None) == (b.trajectories is None)
    for s, t in zip(a.trajectories or (), b.trajectories or ()):
        theirs = t.to_dict()
        for k, v in s.to_dict().items():
            assert v.tobytes() == theirs[k].tobytes(), k
        bits = [{k: np.float64(v).tobytes() for k, v in x.metrics().items()} for x in (s, t)]
        assert bits[0] == bits[1] and s.diverged_at == t.diverged_at


def parts(d):
    return sorted(p.name for p in Path(d).glob("part-*.parquet"))


def temporaries(d):
    return [p for p in Path(d).rglob(".*") if p.name.endswith(".tmp")]


@pytest.fixture(scope="module")
def reference():
    return batch(12, workers=1)


def test_the_store_is_a_parquet_dataset_of_one_fixed_schema(reference, tmp_path):
    d = tmp_path / "s"
    r = batch(12, store=d, chunk_size=5, workers=1)
    same(reference, r)
    assert parts(d) == [
        "part-0000000000-0000000005.parquet",
        "part-0000000005-0000000010.parquet",
        "part-0000000010-0000000012.parquet",
    ]
    assert sorted(p.name for p in d.iterdir() if p.name[0] in "._") == [".lock", "_manifest.json"]
    df = pd.read_parquet(d).sort_values("run")
    assert len(df) == 12 and np.array_equal(df["run"], np.arange(12))
    assert np.all(df["seed"] == 11)
    cols = ["run", "seed", *r.params, *r.metrics, "diverged_at", "diverged_reason"]
    assert list(df.columns) == cols, "run index, draws, metrics (with diverged), divergence"
    assert set(fshv.METRIC_NAMES) <= set(df.columns)
    for k in r.metrics:
        assert df[k].to_numpy().tobytes() == r.metrics[k].tobytes(), k
    # no run diverged and none settled in 4 s: the all-null/NaN columns keep their types
    schema = pq.read_schema(d / parts(d)[2])
    assert schema.field("diverged_reason").type == pa.string()
    assert schema.field("settling_time_s").type == pa.float64()
    assert schema.field("phase_seed").type == pa.uint64()
    assert all(pq.read_schema(d / p).equals(schema) for p in parts(d))
    assert df["diverged_reason"].isna().all() and np.isnan(r.metrics["settling_time_s"]).all()
    ds = pytest.importorskip("pyarrow.dataset")
    assert ds.dataset(d, format="parquet").count_rows() == 12
    m = json.loads((d / "_manifest.json").read_text())
    assert m["specification"]["batch"]["seed"] == 11 and m["n_runs"] == 12
    assert m["specification"]["keep"] == "metrics" and m["fshv_version"] == fshv.__version__
    assert len(m["spec_hash"]) == 64 and [c[0] for c in m["columns"]] == cols


@pytest.mark.parametrize(
    "mod, count",
    [
        ("duckdb", lambda m, g: m.sql(f"select count(*) from '{g}'").fetchone()[0]),
        ("polars", lambda m, g: m.read_parquet(g).height),
    ],
)
def test_duckdb_and_polars_read_the_runs_only(tmp_path, mod, count):
    lib = pytest.importorskip(mod)  # optional: not test dependencies
    d = tmp_path / "s"
    batch(6, store=d, chunk_size=4, keep="trajectories", decimate=5)
    assert count(lib, f"{d}/*.parquet") == 6


def test_resume_grow_and_shrink_are_bitwise_the_uninterrupted_batch(reference, tmp_path):
    d = tmp_path / "s"
    same(batch(5, workers=1), batch(5, store=d, chunk_size=2))
    before = {p: (d / p).stat().st_mtime_ns for p in parts(d)}
    grown = batch(12, store=d, chunk_size=4)  # other chunk boundaries than the first call
    same(reference, grown)
    assert {p: (d / p).stat().st_mtime_ns for p in before} == before, "nothing rewritten"
    assert parts(d)[3:] == [
        "part-0000000005-0000000009.parquet",
        "part-0000000009-0000000012.parquet",
    ]
    again = set(parts(d))
    same(reference, batch(12, store=d))  # all stored: nothing runs
    small = batch(7, store=d)
    assert set(parts(d)) == again and len(small) == 7
    for k in small.metrics:
        assert small.metrics[k].tobytes() == reference.metrics[k][:7].tobytes()
    # a hole (a part deleted) is run again, with another chunk size
    (d / "part-0000000002-0000000004.parquet").unlink()
    same(reference, batch(12, store=d, chunk_size=1))
    assert "part-0000000002-0000000003.parquet" in parts(d)


def test_load_and_save_round_trip_complete_and_partial_stores(reference, tmp_path):
    d = tmp_path / "saved"
    reference.save(d)
    assert parts(d) == ["part-0000000000-0000000012.parquet"]
    back = fshv.MonteCarloResult.load(d)
    same(reference, back)
    assert back.missing == 0 and back.controller == "rise_dob" and back.course_deg == 60.0
    assert back.sea == SEA and back.simulator == reference.simulator
    m = back.replay(7).metrics()
    assert all(np.float64(m[k]).tobytes() == np.float64(back.row(7)[k]).tobytes() for k in m)
    reference.save(d)  # the same runs again: nothing to add, nothing overwritten
    assert parts(d) == ["part-0000000000-0000000012.parquet"]
    # a partial store: the runs present, in order, and how many are missing
    p = tmp_path / "partial"
    batch(12, store=p, chunk_size=4)
    (p / "part-0000000004-0000000008.parquet").unlink()
    part = fshv.MonteCarloResult.load(p)
    assert len(part) == 8 and part.missing == 4
    assert part.run_index.tolist() == [0, 1, 2, 3, 8, 9, 10, 11]
    # rows by run index, as draw and replay take them
    assert part.row(8) == pytest.approx(reference.row(8), nan_ok=True, rel=0, abs=0)
    assert part.to_pandas().index.tolist() == part.run_index.tolist()
    with pytest.raises(IndexError, match="run 5 is not in this batch"):
        part.row(5)
    with pytest.raises(ValueError, match="i"):
        part.row(-1)
    sel = part.run_index.astype(int)
    for k in reference.metrics:
        assert part.metrics[k].tobytes() == reference.metrics[k][sel].tobytes()
    assert part.draw(9)["hs"] == reference.params["hs"][9]
    with pytest.raises(IndexError, match="run 5"):
        part.draw(5)
    assert len(pd.read_parquet(p)) == 8
    assert part.to_pandas().shape[0] == 8
    # a partial result saved elsewhere, then completed by the batch itself
    q = tmp_path / "copy"
    part.save(q)
    assert fshv.MonteCarloResult.load(q).missing == 4
    same(reference, batch(12, store=q))


def test_trajectories_are_stored_long_format_and_restored(tmp_path):
    d = tmp_path / "s"
    full = batch(6, keep="trajectories", decimate=5)
    first = batch(4, store=d, chunk_size=3, keep="trajectories", decimate=5)
    same(batch(4, keep="trajectories", decimate=5), first)
    same(full, batch(6, store=d, chunk_size=3, keep="trajectories", decimate=5))
    same(full, fshv.MonteCarloResult.load(d))
    assert sorted(p.name for p in (d / "_trajectories").iterdir()) == parts(d)
    assert len(pd.read_parquet(d)) == 6, "the trajectories are not read as runs"
    long = pd.read_parquet(d / "_trajectories")
    assert len(long) == 6 * 81 and {"run", "t", "yaw", "delta_0", "delta_1"} <= set(long.columns)
    run2 = long[long["run"] == 2]
    assert run2["yaw"].to_numpy().tobytes() == full.trajectories[2].yaw.tobytes()
    assert run2["delta_1"].to_numpy().tobytes() == full.trajectories[2].delta[:, 1].tobytes()
    # a kill between a chunk's two renames leaves trajectories without their part: they
    # are removed when the batch resumes (with other chunk boundaries), nothing is doubled
    for name in ("part-0000000003-0000000004.parquet", "part-0000000004-0000000006.parquet"):
        (d / name).unlink()
    same(full, batch(6, store=d, chunk_size=2, keep="trajectories", decimate=5))
    assert sorted(p.name for p in (d / "_trajectories").iterdir()) == parts(d)
    assert parts(d)[1:] == [
        "part-0000000003-0000000005.parquet",
        "part-0000000005-0000000006.parquet",
    ]
    assert len(pd.read_parquet(d / "_trajectories")) == 6 * 81
    # the store of a metrics-only batch is another batch
    with pytest.raises(
        store.StoreMismatchError, match="keep='trajectories', this batch has keep='metrics'"
    ):
        batch(6, store=d)


def test_a_numpy_servo_disturbance_is_stored_as_the_same_batch(tmp_path):
    d = tmp_path / "s"
    stored = batch(4, store=d, servo_disturbance=np.array([0.1, -0.1]))
    plain = batch(4, servo_disturbance=(0.1, -0.1))
    same(stored, plain)
    assert stored.spec["servo_disturbance"] == (0.1, -0.1)
    # and resumes as the batch it is, given either way
    same(batch(4, store=d, servo_disturbance=[0.1, -0.1]), plain)


def test_another_batch_or_version_is_refused_naming_the_difference(tmp_path):
    d = tmp_path / "s"
    batch(4, store=d)
    with pytest.raises(
        store.StoreMismatchError,
        match=r"written for another batch: seed=11, this batch has seed=12",
    ):
        batch(4, store=d, seed=12)
    with pytest.raises(
        ValueError,
        match=r"config.controller='rise_dob', this batch has config.controller='state_feedback'",
    ):
        batch(4, store=d, simulator=fshv.Simulator(controller="state_feedback"))
    with pytest.raises(ValueError, match=r"duration=4.0, this batch has duration=5.0"):
        batch(4, duration=5.0, store=d)
    with pytest.raises(ValueError, match=r"sea.hs\[1\]=2.5, this batch has sea.hs\[1\]=3.0"):
        batch(4, store=d, sea=fshv.SeaDistribution(hs=(0.5, 3.0), n_components=20))
    batch(4, duration=4, store=d)  # an int duration is the same batch
    m = json.loads((d / "_manifest.json").read_text())
    (d / "_manifest.json").write_text(json.dumps({**m, "fshv_version": "0.0.1"}))
    with pytest.raises(store.StoreError, match="written by fshv 0.0.1"):
        batch(4, store=d)
    assert len(fshv.MonteCarloResult.load(d)) == 4, "another version's store still reads"
    (d / "_manifest.json").write_text(json.dumps({**m, "format_version": 99}))
    with pytest.raises(store.StoreError, match="layout version 99"):
        fshv.MonteCarloResult.load(d)
    (d / "_manifest.json").write_text(
        json.dumps({**m, "specification": {**m["specification"], "course_deg": 1.0}})
    )
    with pytest.raises(store.StoreError, match="spec_hash does not match"):
        fshv.MonteCarloResult.load(d)
    # a directory that is no store is never written into
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(store.StoreError, match="not a fshv store, nothing written"):
        batch(4, store=other)
    assert sorted(p.name for p in other.iterdir()) == [".lock", "notes.txt"]
    with pytest.raises(store.StoreError, match="no _manifest.json"):
        fshv.MonteCarloResult.load(other)


def test_a_second_writer_is_refused_while_the_first_holds_the_store(tmp_path):
    d = tmp_path / "s"
    batch(2, store=d)
    first = store.Store.open_for_batch(d, fshv.MonteCarloResult.load(d).spec, 60.0, 2)
    try:
        with pytest.raises(store.StoreError, match="being written by another process"):
            batch(4, store=d)
    finally:
        first.close()
    assert len(batch(4, store=d)) == 4


def test_corrupted_and_truncated_parts_are_found_naming_the_file(tmp_path):
    d = tmp_path / "s"
    batch(12, store=d, chunk_size=4)
    name = "part-0000000004-0000000008.parquet"
    data = bytearray((d / name).read_bytes())
    mid = len(data) // 2
    data[mid : mid + 64] = bytes(b ^ 0xFF for b in data[mid : mid + 64])
    (d / name).write_bytes(bytes(data))
    for call in (lambda: fshv.MonteCarloResult.load(d), lambda: batch(12, store=d)):
        with pytest.raises(store.StoreError, match=re.escape(name) + ".*corrupted or truncated"):
            call()
    (d / name).unlink()
    batch(12, store=d)  # recomputed after its deletion, as the message says
    last = "part-0000000008-0000000012.parquet"
    size = (d / last).stat().st_size
    with open(d / last, "r+b") as f:
        f.truncate(size // 2)
    with pytest.raises(ValueError, match=re.escape(last)):
        fshv.MonteCarloResult.load(d)
    # a well-formed file that is not what its name says is refused too
    (d / last).unlink()
    (d / "part-0000000000-0000000004.parquet").rename(d / last)
    with pytest.raises(store.StoreError, match=re.escape(last) + " is damaged: its run column"):
        fshv.MonteCarloResult.load(d)
    (d / "stray.parquet").write_bytes(b"")
    with pytest.raises(store.StoreError, match="stray.parquet, which is not one of its parts"):
        fshv.MonteCarloResult.load(d)


def test_an_unwritable_store_fails_before_any_run(tmp_path, monkeypatch):
    ran = []
    monkeypatch.setattr(montecarlo, "run_chunk", lambda *a: ran.append(a))
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError, match="cannot create the store directory"):
        batch(100, store=blocker / "store")
    if os.geteuid() != 0:  # root writes through permission bits
        ro = tmp_path / "ro"
        ro.mkdir(0o500)
        with pytest.raises(OSError, match="not writable"):
            batch(100, store=ro)
    assert ran == [], "no run started"


def test_without_pyarrow_store_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ImportError, match=re.escape("pip install fshv[store]")):
        batch(2, store=tmp_path / "s")
    assert len(batch(2)) == 2


# ------------------------------------------------------------------ real faults
def start(d, *lines):
    code = SCRIPT + "\n".join(lines)
    return subprocess.Popen(
        [sys.executable, "-c", code, str(d)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_parts(d, k, proc=None, timeout=300.0):
    """Until the store holds k part files (an event, polled; the timeout only guards a
    hang). Fails if the process ends first."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if Path(d).is_dir() and len(parts(d)) >= k:
            return
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the batch ended early ({proc.returncode}): {proc.stderr.read()}")
        time.sleep(0.005)
    pytest.fail(f"no {k} parts in {d} after {timeout} s")


def whole_chunks(d, size):
    """The store holds chunks 0..k of ``size`` runs each, every one complete; returns k·size."""
    names = parts(d)
    for j, name in enumerate(names):
        assert name == f"part-{j * size:010d}-{(j + 1) * size:010d}.parquet", names
        assert pq.read_metadata(d / name).num_rows == size
    return len(names) * size


def check_stopped_store(d, size):
    k = whole_chunks(d, size)
    assert len(pd.read_parquet(d)) == k, "pandas reads the partial store"
    res = fshv.MonteCarloResult.load(d)
    assert len(res) == k and res.missing == BIG - k and res.run_index.tolist() == list(range(k))
    n = k + 10  # resume with other chunk boundaries and more runs than were stored
    same(batch(n, workers=1), batch(n, store=d, chunk_size=3))
    return k


def test_kill_9_mid_batch_leaves_whole_chunks_and_resumes_bitwise(tmp_path):
    d = tmp_path / "s"
    p = start(d, f"batch({BIG}, 4)")
    wait_for_parts(d, 2, p)
    p.kill()
    p.wait(timeout=60)
    assert p.returncode == -signal.SIGKILL
    check_stopped_store(d, 4)
    assert temporaries(d) == [], "a killed writer's temporaries are removed on resume"


def test_sigint_mid_batch_saves_every_finished_chunk_and_says_how_to_resume(tmp_path):
    d = tmp_path / "s"
    p = start(d, f"batch({BIG}, 4)")
    wait_for_parts(d, 2, p)
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        # a Ctrl-C raised inside a finalizer is lost ("Exception ignored in"); the batch
        # latches it and stops after the chunk (test_robustness), so this should not
        # happen any more: if it does, press it again rather than wait for a million runs
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    assert p.returncode != 0 and "KeyboardInterrupt: interrupted: " in err, err
    said = re.search(r"interrupted: (\d+) of 1000000 runs are saved in the store (\S+);", err)
    assert said and Path(said[2]) == d, err
    assert f"store={str(d)!r}" in err and "to resume" in err
    assert temporaries(d) == [], "Ctrl-C leaves no temporary"
    assert int(said[1]) == whole_chunks(d, 4)
    check_stopped_store(d, 4)


def test_a_full_disk_leaves_no_partial_part_and_the_batch_resumes(tmp_path):
    """RLIMIT_FSIZE (with SIGXFSZ ignored, write raises OSError EFBIG) caps each file
    above what the first small chunks need and below a large chunk's part."""
    if not hasattr(signal, "SIGXFSZ"):
        pytest.skip("no RLIMIT_FSIZE / SIGXFSZ on this platform")
    d = tmp_path / "s"
    p = start(
        d,
        "import os, resource, signal",
        "batch(8, 4)",
        "cap = int(1.3 * max(os.path.getsize(os.path.join(sys.argv[1], f)) for f in os.listdir(sys.argv[1])))",
        "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)",
        "resource.setrlimit(resource.RLIMIT_FSIZE, (cap, cap))",
        "batch(600, 256)",
    )
    _, err = p.communicate(timeout=300)
    assert p.returncode == 1, err
    assert "OSError" in err and "writing part-0000000008-0000000264.parquet failed" in err, err
    assert "that chunk was not saved, 8 runs are" in err and "resume" in err
    assert parts(d) == ["part-0000000000-0000000004.parquet", "part-0000000004-0000000008.parquet"]
    assert temporaries(d) == []
    assert fshv.MonteCarloResult.load(d).missing == 592
    same(batch(40, workers=1), batch(40, store=d))


def test_a_dask_worker_killed_mid_chunk_is_retried_and_changes_nothing(tmp_path, dask_client):
    """Two worker processes on loopback; once the first chunk is stored, the worker
    process running a chunk is killed (-9). Dask reschedules its chunk (a lost worker
    is not a task failure until distributed.scheduler.allowed-failures, default 3), the
    nanny starts a new worker, and the batch completes bitwise equal to the local one."""
    n, chunk, duration = 96, 8, 60.0
    d = tmp_path / "s"
    client = dask_client
    pids = client.run(os.getpid)
    killed = {}

    def kill_a_busy_worker():
        wait_for_parts(d, 1)
        while not killed:
            for addr, keys in client.processing().items():
                if keys and addr in pids:
                    os.kill(pids[addr], signal.SIGKILL)
                    killed.update(pid=pids[addr], stored=len(parts(d)))
                    break
            time.sleep(0.001)

    t = threading.Thread(target=kill_a_busy_worker, daemon=True)
    t.start()
    r = batch(n, duration, executor=client.get_executor(), chunk_size=chunk, store=d)
    t.join(timeout=60)
    assert killed and killed["stored"] < n // chunk, "killed part-way through"
    assert killed["pid"] not in client.run(os.getpid).values()
    same(batch(n, duration, workers=1), r)
    assert whole_chunks(d, chunk) == n
    same(r, fshv.MonteCarloResult.load(d))


def test_cli_store_resumes_and_reports_what_it_took_from_the_store(tmp_path, capsys):
    from fshv.cli import main

    args = ["montecarlo", "--duration", "2", "--n-components", "5", "--no-progress"]
    d, e = tmp_path / "a", tmp_path / "b"
    assert main([*args, "--runs", "6", "--store", str(d)]) == 0
    assert "skipping" not in capsys.readouterr().out
    assert main([*args, "--runs", "10", "--store", str(d)]) == 0
    out = capsys.readouterr().out
    assert "rise_dob: 10 runs (6 from the store, 4 run now)" in out
    assert main([*args, "--runs", "10", "--store", str(e)]) == 0
    same(fshv.MonteCarloResult.load(e), fshv.MonteCarloResult.load(d))
    c = tmp_path / "c"
    assert main([*args, "--runs", "4", "--compare", "--store", str(c)]) == 0
    assert sorted(p.name for p in c.iterdir()) == ["rise_dob", "state_feedback"]
    assert len(fshv.MonteCarloResult.load(c / "state_feedback")) == 4
    assert main([*args, "--runs", "4", "--seed", "3", "--store", str(e)]) == 2
    out, err = capsys.readouterr()
    assert "seed=0, this batch has seed=3" in err and "from the store" not in out


def test_a_loaded_store_compares_with_a_fresh_batch_of_the_same_draws(reference, tmp_path):
    from fshv.stats import compare_results

    d = tmp_path / "s"
    reference.save(d)
    loaded = fshv.MonteCarloResult.load(d)  # its spec back from JSON: lists for tuples
    other = batch(12, simulator=fshv.Simulator(controller="state_feedback"))
    c = compare_results(loaded, other, ["rms_roll_deg"], n_boot=200)
    assert c.paired["rms_roll_deg"].n == 12
