"""Python-side benchmark of fshv (run: ``python benches/bench_python.py``).

Prints, on this machine:

1. single-thread speed-up of one 60 s run (60° course change, Hs = 1.5 m ITTC, 50
   components, RISE + DOB) over a straightforward NumPy implementation of MODEL.md written
   here, in the same process. The NumPy loop is timed on a shorter run (``--numpy-seconds``,
   default 5 s of simulated time, best of 3) and scaled per simulated second (its cost per
   tick is constant); the Rust run is the best of 10 whole 60 s runs. The NumPy heading is
   checked against the Rust run's to 1e-6 rad first, so both compute the same thing;
2. the throughput of a 2-worker Monte Carlo batch over a 1-worker one (the same runs,
   best of 2 each, and bitwise the same results);
3. the memory (RSS) that 10,000 metrics-only runs add to the process;
4. issue 23's figures (``--issue23-only`` prints these alone): the CPU time
   (``time.process_time``, minimum of ``--issue23-repeat`` interleaved runs) of one 60 s run
   (60° turn, Hs 1.5 m ITTC towards 30°, 50 components, seed 1, RISE + DOB) on the ideal
   plant (``fshv.Simulator()``) and on the realistic configuration
   (``fshv.studies.paper.realistic.realistic_settings()``: typical flap limits, sensors,
   estimator and turn limits, the controllers' limits at the stops) in the ``cos2``
   short-crested sea of the same Hs, direction, seed and components, without swell, and
   their ratio (issue 23's aim: at most 1.5); the runs per second per core of a
   ``fshv.monte_carlo`` batch of each (``--issue23-batch`` runs of 60 s at Hs 1.5 m, 50
   components, any direction, ``workers=1``, CPU time, best of 3 interleaved) and their
   ratio, realistic / ideal (aim: at least 0.65); and the Python / Rust ratio of each run
   (aim: at most 1.05), against ``examples/profile_run N realistic-time`` (thread CPU
   time, best of N) run as a subprocess in turns with the Python rounds. The Rust binary
   is ``target/release/examples/profile_run`` (``--rust-bin``; ``--build-rust`` builds it
   first with cargo); without it that ratio is skipped. Both sides' rms heading errors
   are compared, so that they are known to be the same runs. The Python runs keep two
   slow samples (``decimate=6000``), the nearest to ``profile_run``'s metrics-only runs
   (``--issue23-decimate 1``: the full log).

``--quick`` shrinks the batch sizes and repeats (a smoke test, under a minute); the
figures in docs/performance.md come from the default settings.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

# Single-threaded means single-threaded: NumPy's BLAS pool would otherwise spin on the
# cores the Rust runs use (seen as blas_thread_server in a profile).
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

import fshv  # noqa: E402
from fshv.studies.paper.realistic import realistic_settings  # noqa: E402

G = 9.81


class NumpyFSHV:
    """MODEL.md §2–§9 in NumPy: vectors and matrices as arrays, the wave sums vectorised over
    components, a Python loop over slow ticks and fast substeps. RISE + DOB only."""

    def __init__(
        self,
        vessel,
        servo,
        gains,
        geometry,
        components,
        slow_dt=0.01,
        substeps=20,
        wn=0.35,
        zeta=1.0,
    ):
        v = vessel
        self.u0 = v["u0"]
        self.v = v
        mxg = v["m"] * v["x_g"]
        self.mxg = mxg
        self.M = np.array(
            [[v["ix"] - v["k_pdot"], mxg - v["k_rdot"]], [mxg - v["n_pdot"], v["iz"] - v["n_rdot"]]]
        )
        self.Minv = np.linalg.inv(self.M)
        self.B = np.array([[v["k_delta_r"], v["k_delta_a"]], [v["n_delta_r"], v["n_delta_a"]]])
        self.MinvB = self.Minv @ self.B
        self.mgz = v["m"] * G * v["gm_t"]
        self.a2 = np.array(servo["a2"], dtype=float)
        self.b2 = np.array(servo["b2"], dtype=float)
        g = gains
        self.g = g
        self.ts, self.m = slow_dt, substeps
        self.tf = slow_dt / substeps
        c1, c2, eps, l = np.array(g["c1"]), np.array(g["c2"]), g["eps"], np.array(g["l"])
        self.kp = c1 / eps**2
        self.kd = c2 / eps - self.a2
        self.l = l
        self.decay = np.exp(-l * self.tf)
        self.one_m_decay = -np.expm1(-l * self.tf)
        k = 2.0 * zeta + 1.0
        self.ref_a = (wn**3, k * wn**2, k * wn)
        w = np.asarray(components["omega"])
        a = np.asarray(components["amplitude"])
        mu = np.asarray(components["direction"])
        self.k = w * w / G
        self.w = w
        self.phase = np.asarray(components["phase"])
        self.mu, self.cmu, self.smu = mu, np.cos(mu), np.sin(mu)
        geo = geometry
        self.gain_r = geo["kappa_r"] * a * w * np.exp(-self.k * geo["d_s"]) / self.u0
        self.gain_a = geo["kappa_a"] * a * w * np.exp(-self.k * geo["d_f"]) / self.u0
        self.ky = self.k * geo["y_f"]

    # §8
    def tau(self, t, x):
        X, Y, psi = x[4], x[5], x[1]
        theta = self.k * (X * self.cmu + Y * self.smu) - self.w * t + self.phase
        s = np.sin(self.mu - psi)
        ct = np.cos(theta)
        alpha = np.array(
            [np.sum(self.gain_r * ct * s), np.sum(self.gain_a * ct * np.sin(self.ky * s))]
        )
        return self.B @ alpha

    # §2
    def passive(self, phi, nu):
        v = self.v
        p, r = nu
        d0 = -v["k_p"] * p + (-v["k_r"] - v["k_rphiphi"] * phi * phi) * r
        d1 = -v["n_p"] * p + (-v["n_r"] - v["n_rrphi"] * r * phi) * r
        return np.array([-d0 - self.mgz * np.sin(phi), -self.mxg * self.u0 * r - d1])

    def derivative(self, x, delta, tau):
        phi, psi = x[0], x[1]
        nu = x[2:4]
        nd = self.Minv @ (self.B @ delta + tau + self.passive(phi, nu))
        return np.array(
            [x[2], x[3] * np.cos(phi), nd[0], nd[1], self.u0 * np.cos(psi), self.u0 * np.sin(psi)]
        )

    def b_bar(self, phi):
        return np.diag([1.0, np.cos(phi)]) @ self.MinvB

    # §3
    def servo_rk4(self, z1, z2, u, d, h):
        def acc(v):
            return -self.a2 * v + self.b2 * u + d

        a1 = acc(z2)
        v2 = z2 + a1 * h / 2
        a2 = acc(v2)
        v3 = z2 + a2 * h / 2
        a3 = acc(v3)
        v4 = z2 + a3 * h
        a4 = acc(v4)
        return z1 + (z2 + 2 * v2 + 2 * v3 + v4) * h / 6, z2 + (a1 + 2 * a2 + 2 * a3 + a4) * h / 6

    def run(self, course, duration, d2=(0.0, 0.0)):
        g = self.g
        ts, m, tf = self.ts, self.m, self.tf
        n = int(round(duration / ts))
        d2 = np.asarray(d2, dtype=float)
        x = np.zeros(6)
        z1, z2 = np.zeros(2), np.zeros(2)
        ref = np.zeros(3)  # ψ_d, ψ̇_d, ψ̈_d from ψ(0) = 0
        xi = None
        e2_0 = None
        u_int, S = np.zeros(2), 0.0
        yaw = np.empty(n + 1)
        a0, a1_, a2_ = self.ref_a

        def fref(r):
            return np.array([r[1], r[2], a0 * (course - r[0]) - a1_ * r[1] - a2_ * r[2]])

        for k in range(n + 1):
            t = k * ts
            yaw[k] = x[1]
            # §4 RISE
            phi = x[0]
            x2 = np.array([x[2], x[3] * np.cos(phi)])
            e1 = np.array([-phi, (ref[0] - x[1] + np.pi) % (2 * np.pi) - np.pi])
            e2 = np.array([-x2[0], ref[1] - x2[1]]) + g["alpha1"] * e1
            if e2_0 is None:
                e2_0 = e2.copy()
            k1 = g["k1_0"] + g["alpha3"] * (0.5 * e2 @ e2 - 0.5 * e2_0 @ e2_0 + g["alpha2"] * S)
            k1 = min(max(k1, 0.0), g["k1_max"])
            v = (k1 + 1) * (e2 - e2_0) + u_int
            delta_cmd = np.linalg.solve(self.b_bar(phi), v)
            u_int = u_int + ts * ((k1 + 1) * g["alpha2"] * e2 + g["beta"] * np.sign(e2))
            S += ts * (e2 @ e2)
            if k == n:
                break
            tau0 = self.tau(t, x)
            # §5 DOB and §3 servo, m substeps
            z1_0 = z1
            for j in range(m):
                lz2 = self.l * z2
                if xi is None:
                    xi = -lz2
                f2 = xi + lz2
                u = (self.kp * (delta_cmd - z1) - self.kd * z2 - f2) / self.b2
                xi = self.decay * xi - self.one_m_decay * (lz2 - self.a2 * z2 + self.b2 * u)
                z1, z2 = self.servo_rk4(z1, z2, u, d2, tf)
                if j + 1 == m // 2:
                    z1_mid = z1
            # §9 vessel RK4, waves at every stage
            h = ts
            k1v = self.derivative(x, z1_0, tau0)
            xa = x + k1v * h / 2
            k2v = self.derivative(xa, z1_mid, self.tau(t + h / 2, xa))
            xb = x + k2v * h / 2
            k3v = self.derivative(xb, z1_mid, self.tau(t + h / 2, xb))
            xc = x + k3v * h
            k4v = self.derivative(xc, z1, self.tau(t + h, xc))
            x = x + (k1v + 2 * k2v + 2 * k3v + k4v) * h / 6
            # §7 reference model
            r1 = fref(ref)
            r2 = fref(ref + r1 * h / 2)
            r3 = fref(ref + r2 * h / 2)
            r4 = fref(ref + r3 * h)
            ref = ref + (r1 + 2 * r2 + 2 * r3 + r4) * h / 6
        return yaw


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def best_of(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def speedup_vs_numpy(numpy_seconds: float, repeat: int, numpy_repeat: int = 3) -> dict:
    course, hs = 60.0, 1.5
    sea = fshv.Sea(hs, direction_deg=30.0, n_components=50, seed=1)
    sim = fshv.Simulator()
    cfg = sim.config()
    ref = NumpyFSHV(
        cfg["vessel"], cfg["servo"], cfg["gains"], cfg["wave_geometry"], sea.components()
    )
    # same computation: heading of the NumPy loop against the Rust run's
    short = sim.run(course, numpy_seconds, sea=sea)
    out = []
    t_numpy = best_of(
        lambda: out.append(ref.run(math.radians(course), numpy_seconds)), numpy_repeat
    )
    dev = float(np.max(np.abs(out[0] - short.yaw)))
    if not dev <= 1e-6:
        raise SystemExit(
            f"NumPy implementation disagrees with the Rust run: max heading difference {dev:.3e} rad"
        )
    t_rust = best_of(lambda: sim.run(course, 60.0, sea=sea), repeat)
    numpy_60 = t_numpy * 60.0 / numpy_seconds
    return {
        "numpy_s_per_60s": numpy_60,
        "rust_s_per_60s": t_rust,
        "speedup": numpy_60 / t_rust,
        "heading_dev": dev,
    }


def batch_scaling(n_runs: int) -> dict:
    kw = dict(
        sea=fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0)),
        uncertainty=fshv.Uncertainty(0.2, 0.1),
    )
    fshv.monte_carlo(4, 60.0, 10.0, workers=2, progress=False, **kw)  # warm up
    out = {}
    for w in (1, 2):
        res = []
        out[w] = best_of(
            lambda res=res, w=w: res.append(
                fshv.monte_carlo(n_runs, 60.0, 60.0, workers=w, progress=False, **kw)
            ),
            2,
        )
        out[f"result{w}"] = res[0]
    same = all(
        np.array_equal(out["result1"].metrics[k], out["result2"].metrics[k], equal_nan=True)
        for k in out["result1"].metrics
    )
    return {"t1": out[1], "t2": out[2], "ratio": out[1] / out[2], "runs": n_runs, "identical": same}


def memory_for_runs(n_runs: int) -> dict:
    gc.collect()
    before = rss_bytes()
    r = fshv.monte_carlo(
        n_runs,
        60.0,
        2.0,
        workers=2,
        progress=False,
        sea=fshv.SeaDistribution(hs=(0.5, 2.5)),
        uncertainty=fshv.Uncertainty(0.2, 0.1),
    )
    gc.collect()
    after = rss_bytes()
    return {"runs": len(r), "added_mb": (after - before) / 1e6}


# Issue 23: the realistic configuration against the ideal one, and Python against Rust.
ROOT = Path(__file__).resolve().parents[1]
COURSE, DURATION, HS, N_COMPONENTS, SEA_SEED, DIRECTION = 60.0, 60.0, 1.5, 50, 1, 30.0


def issue23_plants():
    """The two configurations of issue 23: name, simulator, sea of its runs, batch sea."""
    sea = fshv.Sea(HS, direction_deg=DIRECTION, n_components=N_COMPONENTS, seed=SEA_SEED)
    short = fshv.Sea(
        HS, direction_deg=DIRECTION, n_components=N_COMPONENTS, seed=SEA_SEED, spreading="cos2"
    )
    return [
        ("ideal", fshv.Simulator(), sea, fshv.SeaDistribution(hs=HS, n_components=N_COMPONENTS)),
        (
            "realistic",
            fshv.Simulator(**realistic_settings()),
            short,
            fshv.SeaDistribution(hs=HS, n_components=N_COMPONENTS, spreading="cos2"),
        ),
    ]


def cpu_time(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def default_rust_bin() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    return target / "release" / "examples" / "profile_run"


def rust_round(binary: Path, runs: int) -> dict:
    """One ``profile_run runs realistic-time``: best ms and rms heading error of each."""
    out = subprocess.run(
        [str(binary), str(runs), "realistic-time"], check=True, capture_output=True, text=True
    ).stdout
    best = re.search(r"best ([0-9.]+) / ([0-9.]+) ms", out)
    rms = re.search(r"ideal ([-+0-9.eE]+) deg, realistic ([-+0-9.eE]+) deg", out)
    if not (best and rms and "thread CPU time" in out):
        raise SystemExit(f"unexpected output of {binary}:\n{out}")
    return {
        "ideal": float(best.group(1)) * 1e-3,
        "realistic": float(best.group(2)) * 1e-3,
        "rms": {"ideal": float(rms.group(1)), "realistic": float(rms.group(2))},
    }


def issue23_figures(
    repeat: int, rounds: int, batch_runs: int, batch_repeat: int, decimate: int, rust_bin
) -> dict:
    plants = issue23_plants()
    run = {
        name: (lambda sim=sim, sea=sea: sim.run(COURSE, DURATION, sea=sea, decimate=decimate))
        for name, sim, sea, _ in plants
    }
    rms = {}
    for name, fn in run.items():  # warm up, and the runs' rms heading errors
        tr = fn()
        if tr.diverged:
            raise SystemExit(f"the {name} run diverged")
        rms[name] = tr.metrics()["rms_heading_error_deg"]
    best = {name: math.inf for name in run}
    rust = {"ideal": math.inf, "realistic": math.inf} if rust_bin else None
    rust_rms = None
    for _ in range(rounds):  # Python and Rust rounds in turns, both see the same load
        for _ in range(repeat):
            for name, fn in run.items():
                best[name] = min(best[name], cpu_time(fn))
        if rust_bin:
            r = rust_round(rust_bin, repeat)
            rust_rms = r["rms"]
            for name in rust:
                rust[name] = min(rust[name], r[name])
    batch, diverged = {}, {}
    for name, sim, _, dist in plants:
        fshv.monte_carlo(2, COURSE, 5.0, sea=dist, simulator=sim, workers=1, progress=False)
        batch[name] = math.inf
    for _ in range(batch_repeat):
        for name, sim, _, dist in plants:
            out = []
            t = cpu_time(
                lambda sim=sim, dist=dist, out=out: out.append(
                    fshv.monte_carlo(
                        batch_runs,
                        COURSE,
                        DURATION,
                        sea=dist,
                        simulator=sim,
                        workers=1,
                        progress=False,
                    )
                )
            )
            batch[name] = min(batch[name], t)
            diverged[name] = out[0].n_diverged
    return {
        "run": best,
        "rms": rms,
        "rust": rust,
        "rust_rms": rust_rms,
        "same_runs": rust_rms == rms if rust_bin else None,
        "batch": batch,
        "batch_runs": batch_runs,
        "diverged": diverged,
    }


def print_issue23(f: dict, label: str = "4.") -> None:
    run, batch, rust = f["run"], f["batch"], f["rust"]
    rate = {k: f["batch_runs"] / v for k, v in batch.items()}
    r_run = run["realistic"] / run["ideal"]
    r_batch = rate["realistic"] / rate["ideal"]

    def met(ok):
        return "met" if ok else "not met"

    print(
        f"{label} issue 23, one 60 s run from Python (CPU time, min of interleaved runs): "
        f"ideal {run['ideal'] * 1e3:.2f} ms, realistic {run['realistic'] * 1e3:.2f} ms"
    )
    print(f"   realistic / ideal run: {r_run:.2f}x (aim <= 1.5: {met(r_run <= 1.5)})")
    print(
        f"   batch of {f['batch_runs']} x 60 s, workers=1 (CPU time, best of interleaved): "
        f"ideal {rate['ideal']:.1f} runs/s per core, realistic {rate['realistic']:.1f} "
        f"(diverged: {f['diverged']['ideal']}, {f['diverged']['realistic']})"
    )
    print(
        f"   realistic / ideal batch throughput: {r_batch:.2f}x (aim >= 0.65: {met(r_batch >= 0.65)})"
    )
    if rust is None:
        print(f"   Python / Rust: skipped (no {default_rust_bin()}; --build-rust builds it)")
        return
    for k in ("ideal", "realistic"):
        q = run[k] / rust[k]
        print(
            f"   Python / Rust, {k}: {run[k] * 1e3:.2f} / {rust[k] * 1e3:.2f} ms = {q:.3f}x "
            f"(aim <= 1.05: {met(q <= 1.05)})"
        )
    same = "yes" if f["same_runs"] else f"NO (Python {f['rms']}, Rust {f['rust_rms']})"
    print(f"   the same runs in both (rms heading error equal): {same}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--numpy-seconds", type=float, default=5.0, help="simulated seconds of the timed NumPy run"
    )
    p.add_argument(
        "--batch-runs", type=int, default=200, help="60 s runs of the worker-scaling batch"
    )
    p.add_argument(
        "--memory-runs", type=int, default=10_000, help="metrics-only runs of the memory check"
    )
    p.add_argument(
        "--issue23-repeat",
        type=int,
        default=15,
        help="interleaved 60 s runs of each plant per round (Python, and profile_run's N)",
    )
    p.add_argument(
        "--issue23-rounds",
        type=int,
        default=3,
        help="rounds of Python runs and a profile_run, in turns (minimum over all)",
    )
    p.add_argument(
        "--issue23-batch", type=int, default=64, help="60 s runs of each plant's batch (workers=1)"
    )
    p.add_argument(
        "--issue23-decimate",
        type=int,
        default=6000,
        help="decimate of the Python runs (6000: two samples, the nearest to metrics only)",
    )
    p.add_argument(
        "--issue23-only", action="store_true", help="only issue 23's figures (section 4)"
    )
    p.add_argument(
        "--rust-bin",
        type=Path,
        default=None,
        help="the release build of examples/profile_run (default target/release/examples/profile_run)",
    )
    p.add_argument(
        "--build-rust",
        action="store_true",
        help="cargo build --release -p fshv-core --example profile_run first",
    )
    p.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    a = p.parse_args(argv)
    if a.quick:
        a.numpy_seconds, a.batch_runs, a.memory_runs = 1.0, 8, 200
        a.issue23_repeat, a.issue23_rounds, a.issue23_batch = 5, 1, 16
    print(
        f"fshv {fshv.__version__}, Python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} CPUs"
    )
    if a.build_rust:
        subprocess.run(
            ["cargo", "build", "--release", "-p", "fshv-core", "--example", "profile_run"],
            cwd=ROOT,
            check=True,
        )
    rust_bin = a.rust_bin or default_rust_bin()
    if not rust_bin.exists():
        if a.rust_bin is not None:
            raise SystemExit(f"--rust-bin {rust_bin}: no such file")
        rust_bin = None
    if a.issue23_only:
        f = issue23_figures(
            a.issue23_repeat,
            a.issue23_rounds,
            a.issue23_batch,
            1 if a.quick else 3,
            a.issue23_decimate,
            rust_bin,
        )
        print_issue23(f)
        return 0
    s = speedup_vs_numpy(
        a.numpy_seconds, repeat=3 if a.quick else 10, numpy_repeat=1 if a.quick else 3
    )
    print(
        f"1. one 60 s run, Hs 1.5 m, 50 components, one thread: Rust {s['rust_s_per_60s'] * 1e3:.1f} ms, "
        f"NumPy {s['numpy_s_per_60s']:.2f} s (timed over {a.numpy_seconds:g} s, scaled; heading agrees to {s['heading_dev']:.1e} rad)"
    )
    print(f"   speed-up vs NumPy: {s['speedup']:.0f}x")
    b = batch_scaling(a.batch_runs)
    print(
        f"2. batch of {b['runs']} 60 s runs: 1 worker {b['t1']:.2f} s, 2 workers {b['t2']:.2f} s; "
        f"2-worker / 1-worker throughput: {b['ratio']:.2f}x (results identical: {b['identical']})"
    )
    m = memory_for_runs(a.memory_runs)
    print(f"3. {m['runs']} metrics-only runs add {m['added_mb']:.1f} MB to the process (RSS)")
    f = issue23_figures(
        a.issue23_repeat,
        a.issue23_rounds,
        a.issue23_batch,
        1 if a.quick else 3,
        a.issue23_decimate,
        rust_bin,
    )
    print_issue23(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
