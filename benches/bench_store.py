"""What a durable store adds to a metrics-only Monte Carlo batch (docs/performance.md).

Times ``fshv.monte_carlo(n, 60°, 60 s)`` over 50-component seas and the default plant
uncertainty, without and with ``store=`` (a fresh directory each time), alternating,
and reports the medians; then times the store's writes alone (the same parts written
again into a fresh store, fsync included), the steadier figure on a shared machine.

    python benches/bench_store.py                 # 10,000 runs, 3 repeats
    python benches/bench_store.py --runs 2000     # shorter
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import fshv
from fshv.batch import store


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=60.0)
    a = ap.parse_args()
    kw = dict(
        sea=fshv.SeaDistribution(hs=(0.5, 2.5), n_components=50),
        uncertainty=fshv.Uncertainty(),
        seed=1,
        progress=False,
    )
    plain, stored = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for j in range(a.repeat):
            t0 = time.perf_counter()
            fshv.monte_carlo(a.runs, 60.0, a.duration, **kw)
            plain.append(time.perf_counter() - t0)
            d = Path(tmp) / f"run{j}"
            t0 = time.perf_counter()
            res = fshv.monte_carlo(a.runs, 60.0, a.duration, store=d, **kw)
            stored.append(time.perf_counter() - t0)
            print(f"repeat {j}: {plain[-1]:.2f} s without, {stored[-1]:.2f} s with the store")
        src = store.Store.open_for_reading(d)
        chunks = src.read()
        dst = store.Store.open_for_batch(Path(tmp) / "rewrite", res.spec, 60.0, a.runs)
        t0 = time.perf_counter()
        for part in chunks:
            dst.write(part)
        writes = time.perf_counter() - t0
        dst.close()
        size = sum(p.stat().st_size for p in d.iterdir())
    mp, ms = statistics.median(plain), statistics.median(stored)
    print(
        f"{a.runs} runs of {a.duration:g} s, {len(chunks)} parts ({size / 1e6:.1f} MB): "
        f"median {mp:.2f} s without, {ms:.2f} s with the store: {100 * (ms / mp - 1):+.1f} %"
    )
    print(
        f"the {len(chunks)} part writes alone: {writes:.3f} s = {100 * writes / mp:.2f} % of the batch"
    )


if __name__ == "__main__":
    main()
