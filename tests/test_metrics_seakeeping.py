"""The seakeeping and autopilot metrics against a direct numpy computation from the log."""

import numpy as np
import pytest

import fshv

KOYAMA_LAMBDA = 0.1  # Rust's metrics::KOYAMA_LAMBDA


@pytest.fixture(scope="module")
def run():
    sim = fshv.Simulator()
    sea = fshv.Sea(hs=1.5, n_components=20, direction_deg=30.0, seed=5)
    return sim.run(30.0, 6.0, sea=sea, fast_log=True)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_each_metric_is_that_of_the_log(run):
    m, d = run.metrics(), np.degrees
    e = d(np.angle(np.exp(1j * (run.yaw_ref - run.yaw))))  # ψ_d − ψ wrapped
    expected = {
        "rms_roll_rate_deg_s": _rms(d(run.roll_rate)),
        "max_roll_rate_deg_s": np.max(np.abs(d(run.roll_rate))),
        "rms_delta_rate_r_deg_s": _rms(d(run.delta_rate[:, 0])),
        "rms_delta_rate_a_deg_s": _rms(d(run.delta_rate[:, 1])),
        "rms_delta_r_deg": _rms(d(run.delta[:, 0])),
        "rms_delta_a_deg": _rms(d(run.delta[:, 1])),
        "max_u_c_r": np.max(np.abs(run.fast.u_c[:, 0])),
        "max_u_c_a": np.max(np.abs(run.fast.u_c[:, 1])),
        "koyama_cost": np.mean(e**2 + KOYAMA_LAMBDA * d(run.delta[:, 0]) ** 2),
        "rms_u_c_fast_r": _rms(run.fast.u_c[:, 0]),
        "rms_u_c_fast_a": _rms(run.fast.u_c[:, 1]),
        # both surfaces' δ̇ over every substep, as the slow one over the ticks
        "rms_delta_rate_fast_deg_s": _rms(d(run.fast.delta_rate)),
        "rms_delta_rate_deg_s": _rms(d(run.delta_rate)),
    }
    turning = np.abs(d(run.yaw_ref) - 30.0) > 1.0
    expected["max_roll_turn_deg"] = np.max(np.abs(d(run.roll[turning])))
    for name, value in expected.items():
        assert name in fshv.METRIC_NAMES
        assert m[name] == pytest.approx(value, rel=1e-10, abs=1e-12), name
    # the substeps' peak, which the logged first u_c of each tick can miss
    assert m["max_u_c_r"] >= np.max(np.abs(run.u_c[:, 0]))
    assert m["koyama_cost"] > 0 and m["max_roll_turn_deg"] > 0
    # each tick's first u_c is its zero-order-hold spike: the per-tick rms overstates
    assert m["rms_u_c_fast_r"] < m["rms_u_c_r"] and m["rms_u_c_fast_a"] < m["rms_u_c_a"]


def test_new_names_come_after_the_old_ones():
    names = list(fshv.METRIC_NAMES)
    assert names[:2] == ["rms_heading_error_deg", "max_heading_error_deg"]
    # the flap activity of both surfaces over every substep, the newest; at the ticks
    # before it
    assert names[-2:] == ["rms_delta_rate_deg_s", "rms_delta_rate_fast_deg_s"]
    # MODEL.md §18's counts, before them
    assert names[-7:-2] == [
        "held_ticks_slow",
        "rejected_roll",
        "rejected_yaw",
        "rejected_roll_rate",
        "rejected_yaw_rate",
    ]
    assert names[-19:-7] == [
        "rms_roll_rate_deg_s",
        "max_roll_rate_deg_s",
        "rms_delta_rate_r_deg_s",
        "rms_delta_rate_a_deg_s",
        "rms_delta_r_deg",
        "rms_delta_a_deg",
        "max_u_c_r",
        "max_u_c_a",
        "max_roll_turn_deg",
        "koyama_cost",
        "rms_u_c_fast_r",
        "rms_u_c_fast_a",
    ]


def test_decimation_leaves_the_metrics_unchanged(run):
    sim = fshv.Simulator()
    sea = fshv.Sea(hs=1.5, n_components=20, direction_deg=30.0, seed=5)
    thin = sim.run(30.0, 6.0, sea=sea, decimate=7)
    a, b = thin.metrics(), run.metrics()
    assert list(a) == list(b)
    np.testing.assert_array_equal(list(a.values()), list(b.values()))  # NaN == NaN here
