"""Digests of fshv's outputs on fixed cases, to show that a refactor changes no result.

``python scripts/bitwise_reference.py --write`` records them in
``tests/data/bitwise_reference.json`` (``--write CASE ...``: only those cases, e.g. a new
one, leaving every other recording as it was); ``tests/test_bitwise.py`` recomputes them and
compares bit for bit. Each array is hashed over its float64 bytes (SHA-256), so one ulp
anywhere shows, and the last few values are kept to say by how much.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import pathlib

import numpy as np

import fshv

DATA = pathlib.Path(__file__).resolve().parents[1] / "tests" / "data"
REFERENCE = DATA / "bitwise_reference.json"

SLOW = (
    "t", "roll", "yaw", "roll_rate", "yaw_rate", "north", "east", "k1", "yaw_ref",
    "delta", "delta_rate", "delta_cmd", "u_c", "f2_hat", "wave_moment",
)  # fmt: skip


def _recorded_metrics() -> frozenset:
    """The run metrics of the recordings: the golden case's in the bitwise reference (a
    metric added since is a new output, compared nowhere)."""
    return frozenset(json.loads(REFERENCE.read_text())["golden_rise_dob"]["metrics"])


RECORDED_METRICS = _recorded_metrics()


def _digest(a: np.ndarray) -> dict:
    a = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
    return {
        "sha256": hashlib.sha256(a.tobytes()).hexdigest(),
        "shape": list(a.shape),
        "tail": [float(x) for x in a.ravel()[-4:]],
    }


def _golden_sea() -> fshv.Sea:
    comp = np.genfromtxt(DATA / "turn60_components.csv", delimiter=",", names=True)
    return fshv.Sea.from_components(
        comp["omega_rad_s"], comp["amplitude_m"], comp["phase_rad"], comp["direction_rad"]
    )


def _trajectory(tr) -> dict:
    out = {k: _digest(getattr(tr, k)) for k in SLOW}
    if tr.fast is not None:
        for k in ("t", "delta", "delta_rate", "u_c"):
            out["fast." + k] = _digest(getattr(tr.fast, k))
    if tr.measured is not None:
        for k in ("roll", "yaw", "roll_rate", "yaw_rate"):
            out["measured." + k] = _digest(getattr(tr.measured, k))
    out["metrics"] = {k: _digest(np.array([v])) for k, v in sorted(tr.metrics().items())}
    return out


def golden_run():
    """The golden case: 60° in the sea of turn60_components.csv, 20 s, with the fast log."""
    return fshv.Simulator().run(
        60.0, 20.0, sea=_golden_sea(), servo_disturbance=(10.0, -5.0), fast_log=True
    )


def wave_runs():
    """(controller, trajectory) of the two 60 s runs of a perturbed plant in waves."""
    vessel, servo = fshv.model.presets.perturbed_plant()
    sea = fshv.Sea(hs=1.5, n_components=50, seed=3)
    for controller in ("rise_dob", "state_feedback"):
        sim = fshv.Simulator(controller=controller, plant_vessel=vessel, plant_servo=servo)
        yield controller, sim.run(-30.0, 60.0, sea=sea, servo_disturbance=(10.0, -5.0))


def realistic_runs():
    """(name, trajectory) of the realistic plant's parts, each on its own: the typical
    sensors (MODEL.md §13; noise from the run's seed) on the perturbed plant in a
    short-crested sea, and flap limits (§12) with the turn limits (§16) in a 150° turn
    in Hs 3 m, with the fast log (the limits act inside the substeps). The typical
    limits are never reached there; these (8°/4.8°, 12°/s) hold the flaps at a stop
    7–14 % and at the rate limit 9–17 % of the substeps, so both projections count."""
    vessel, servo = fshv.model.presets.perturbed_plant()
    sea = fshv.Sea(hs=1.5, direction_deg=30.0, n_components=50, seed=1, spreading="cos2")
    for controller in ("rise_dob", "state_feedback"):
        sim = fshv.Simulator(
            controller=controller,
            plant_vessel=vessel,
            plant_servo=servo,
            sensors=fshv.Sensors.typical(),
        )
        yield (
            f"sensors_{controller}",
            sim.run(60.0, 30.0, sea=sea, servo_disturbance=(10.0, -5.0), seed=7),
        )
    limits = fshv.FlapLimits(
        delta_max=(math.radians(8.0), math.radians(4.8)),
        rate_max=(math.radians(12.0), math.radians(12.0)),
    )
    sim = fshv.Simulator(plant_limits=limits, **fshv.model.presets.TYPICAL_TURN_LIMITS)
    sea = fshv.Sea(hs=3.0, n_components=50, seed=2)
    yield (
        "limits_rise_dob",
        sim.run(150.0, 30.0, sea=sea, servo_disturbance=(10.0, -5.0), fast_log=True),
    )


def spread_limits_runs():
    """(controller, trajectory) of the realistic plant less its sensors and estimator:
    flap limits (§12) with the controllers' ``delta_max`` at the stops and ``u_max`` = 1,
    the turn limits (§16), in a cos²-spread sea (§14), a 150° turn in Hs 3 m with the fast
    log. The typical limits are all but never reached there; these (6°/4°, 12°/s) hold
    the aileron at its stop 9–16 % and either flap at the rate limit ~0.5 % of the
    substeps (the rudder's command never passes its stop), so the projection counts."""
    limits = fshv.FlapLimits(
        delta_max=(math.radians(6.0), math.radians(4.0)),
        rate_max=(math.radians(12.0), math.radians(12.0)),
    )
    sea = fshv.Sea(hs=3.0, direction_deg=30.0, n_components=50, seed=1, spreading="cos2")
    for controller in ("rise_dob", "state_feedback"):
        sim = fshv.Simulator(
            controller=controller,
            plant_limits=limits,
            delta_max=limits.delta_max,
            u_max=1.0,
            **fshv.model.presets.TYPICAL_TURN_LIMITS,
        )
        yield (
            controller,
            sim.run(150.0, 30.0, sea=sea, servo_disturbance=(10.0, -5.0), fast_log=True),
        )


def batches():
    """(controller, result) of the two 24-run Monte Carlo batches."""
    for controller in ("rise_dob", "state_feedback"):
        yield (
            controller,
            fshv.monte_carlo(
                24,
                course_deg=45.0,
                duration=20.0,
                sea=fshv.SeaDistribution(hs=(0.5, 3.0), direction_deg=(0.0, 360.0)),
                uncertainty=fshv.Uncertainty(vessel=0.1, servo=0.1),
                simulator=fshv.Simulator(controller=controller),
                seed=11,
                workers=2,
                progress=False,
            ),
        )


def compute() -> dict:
    """Every case's digests, from the fshv that is installed."""
    cases = {"golden_rise_dob": _trajectory(golden_run())}
    for controller, tr in wave_runs():
        cases[f"waves_{controller}"] = _trajectory(tr)
    for name, tr in realistic_runs():
        cases[name] = _trajectory(tr)
    for controller, tr in spread_limits_runs():
        cases[f"spread_limits_{controller}"] = _trajectory(tr)
    for controller, res in batches():
        batch = {"param." + k: _digest(v) for k, v in sorted(res.params.items())}
        batch.update({"metric." + k: _digest(v) for k, v in sorted(res.metrics.items())})
        batch["diverged_at"] = _digest(res.diverged_at)
        cases[f"batch_{controller}"] = batch
    return cases


def differences(ref: dict, now: dict, where: str = "") -> list:
    """The recorded keys whose digests differ or that are gone, with both values' tails.

    Keys that only ``now`` has (a metric or column added since the recording) are new
    outputs, not changed ones, and are not reported."""
    out = []
    for k in sorted(ref):
        a, b = ref[k], now.get(k)
        if b is None:
            out.append(f"{where}{k}: only in the reference")
        elif "sha256" in a:
            if (a["sha256"], a["shape"]) != (b["sha256"], b["shape"]):
                out.append(f"{where}{k}: reference {a['tail']} now {b['tail']}")
        else:
            out.extend(differences(a, b, f"{where}{k}/"))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--write",
        nargs="*",
        metavar="CASE",
        help="record the digests (of the cases named, or of every case)",
    )
    args = p.parse_args()
    now = compute()
    if args.write is not None:
        unknown = sorted(set(args.write) - set(now))
        if unknown:
            raise SystemExit(f"unknown case(s) {unknown}: one of {sorted(now)}")
        ref = json.loads(REFERENCE.read_text()) if args.write else {}
        ref.update({k: v for k, v in now.items() if not args.write or k in args.write})
        REFERENCE.write_text(json.dumps(ref, indent=1, sort_keys=True) + "\n")
        print(f"wrote {REFERENCE}: {', '.join(args.write) or 'every case'}")
        return
    diff = differences(json.loads(REFERENCE.read_text()), now)
    print("\n".join(diff) if diff else "bitwise identical")
    raise SystemExit(1 if diff else 0)


if __name__ == "__main__":
    main()
