"""The slow estimator of MODEL.md §17 and the sensor faults of §18 (issue #21's "must
hold"): the steady gain against scipy and python-control; §17's case (rates ≥ 3× lower,
within 2× of perfect sensors, heading and roll no worse, few false rejections); the full
typical preset on the perturbed plant; a 64-run paired Monte Carlo; §18's dropouts,
spikes and stuck gyro; bitwise protection of runs without an estimator; the bad-input
errors; batch determinism and replay; the HIL server and FMU ignoring the estimator.

Every figure is printed (``pytest -s``); docs/estimation.md quotes them. The time-varying
K = L∞ (gate off), the NEES consistency and f32 checks are Rust tests
(``crates/fshv-core/src/control/estimator/tests``, ``crates/fshv-core/tests/estimator_f32.rs``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import fshv
from fshv.model.presets import SERVO_DISTURBANCE, perturbed_plant

SLOW = ("roll", "yaw", "roll_rate", "yaw_rate")
CONTROLLERS = ("state_feedback", "rise_dob")
COURSE, DURATION = 60.0, 60.0
RATES = ("rms_delta_rate_r_deg_s", "rms_delta_rate_a_deg_s")
DEG = math.pi / 180.0


def slow_typical(**changes) -> fshv.Sensors:
    """The typical preset's slow channels only: σ of φ, ψ, p, r and the 1-tick delay; no
    fast-channel noise or encoder quantum (§17's case)."""
    t = fshv.Sensors.typical()
    s = fshv.Sensors(
        noise={k: v for k, v in t.noise.items() if k in SLOW},
        delay={k: v for k, v in t.delay.items() if k in SLOW},
    )
    return s.replace(**changes) if changes else s


@pytest.fixture(scope="module")
def sea() -> fshv.Sea:
    return fshv.Sea(1.5, 30.0, 50, seed=1)


def run(sea, controller, fast_log=False, **sim):
    return fshv.Simulator(controller=controller, **sim).run(
        COURSE, DURATION, sea=sea, servo_disturbance=SERVO_DISTURBANCE, fast_log=fast_log
    )


def heading_error_deg(tr) -> np.ndarray:
    return np.degrees(np.angle(np.exp(1j * (tr.yaw_ref - tr.yaw))))


def rejections(m) -> list:
    return [int(m["rejected_" + ch]) for ch in SLOW]


# --- the steady gain ------------------------------------------------------------------


def test_steady_gain_is_the_dare_solution_of_scipy_and_python_control():
    """L∞ = P∞Hᵀ(HP∞Hᵀ + R)⁻¹ with scipy's DARE, to 1e-9 (2-norm, relative); P∞ too;
    python-control's dlqe gain is A_d L∞. Q_d and R are §17's, from the parameters and
    the sensors."""
    linalg = pytest.importorskip("scipy.linalg")
    control = pytest.importorskip("control")
    sim = fshv.Simulator(sensors=fshv.Sensors.typical(), estimator=fshv.Estimator.typical())
    d = sim._core.estimator_design()
    a, q, r, p, gain = (np.asarray(d[k]) for k in ("a_d", "q_d", "r", "p_inf", "l_inf"))
    assert a.shape == q.shape == p.shape == (6, 6) and r.shape == (4, 4) and gain.shape == (6, 4)
    h = np.hstack([np.eye(4), np.zeros((4, 2))])
    p_scipy = linalg.solve_discrete_are(a.T, h.T, q, r)
    l_scipy = p_scipy @ h.T @ np.linalg.inv(h @ p_scipy @ h.T + r)

    def rel(x, y):
        return np.linalg.norm(x - y, 2) / np.linalg.norm(y, 2)

    l_dlqe, p_dlqe, _ = control.dlqe(a, np.eye(6), h, q, r)
    errs = {
        "P_inf vs scipy": rel(p, p_scipy),
        "L_inf vs scipy": rel(gain, l_scipy),
        "dlqe vs A_d L_inf": rel(np.asarray(l_dlqe), a @ l_scipy),
        "dlqe P vs scipy": rel(np.asarray(p_dlqe), p_scipy),
    }
    print("\nsteady gain, relative 2-norm errors:", {k: f"{v:.1e}" for k, v in errs.items()})
    assert max(errs.values()) <= 1e-9, errs
    # Q_d = T_s diag(0, 0, 0, 0, 2σ_bp²/τ_b, 2σ_br²/τ_b); R = diag(σ²) of the sensors
    e, ts = fshv.Estimator.typical(), sim.slow_dt
    q_expected = np.diag([0, 0, 0, 0, *(ts * 2 * s**2 / e.tau_b for s in e.sigma_b)])
    np.testing.assert_allclose(q, q_expected, rtol=1e-12, atol=0)
    sigma = [fshv.Sensors.typical().noise[ch] for ch in SLOW]
    np.testing.assert_allclose(np.diag(r), np.square(sigma), rtol=1e-12)
    assert d["delay"] == 1
    post = np.sqrt(np.diag((np.eye(6) - l_scipy @ h) @ p_scipy))
    print(
        "posterior σ: φ, ψ %.4f° %.4f°, p, r %.4f %.4f °/s, b_p, b_r %.4f %.4f rad/s²"
        % (*np.degrees(post[:4]), *post[4:])
    )
    # §17: the Gauss–Markov b keeps the posterior σ_r well under the gyro's 0.1°/s
    assert np.degrees(post[3]) < 0.05
    # R's floors: at least q²/12 of a slow channel's quantum, at least 1e-12
    q_yaw = 0.01
    d2 = fshv.Simulator(
        sensors=fshv.Sensors(quantum={"yaw": q_yaw}, delay={ch: 3 for ch in SLOW}),
        estimator=fshv.Estimator.typical(),
    )._core.estimator_design()
    np.testing.assert_allclose(np.diag(d2["r"]), [1e-12, q_yaw**2 / 12, 1e-12, 1e-12])
    assert d2["delay"] == 3
    assert fshv.Simulator()._core.estimator_design() is None


# --- §17's case -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def case17(sea):
    """§17's case for both controllers: perfect sensors, the slow channels without and
    with the typical estimator."""
    out = {}
    for c in CONTROLLERS:
        out[c, "perfect"] = run(sea, c).metrics()
        out[c, "noisy"] = run(sea, c, sensors=slow_typical()).metrics()
        out[c, "estimated"] = run(
            sea, c, sensors=slow_typical(), estimator=fshv.Estimator.typical()
        ).metrics()
    return out


#: MODEL.md §17's reference figures, rms rudder and aileron rates (°/s):
#: (perfect, unfiltered, estimated); the reference gives no perfect aileron rate.
REFERENCE_17 = {
    "state_feedback": ((1.3, 9.8, 2.0), (None, 8.7, 1.4)),
    "rise_dob": ((3.8, 22.0, 5.3), (None, 18.7, 4.5)),
}


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_section_17_case_the_estimator_cuts_the_flap_rates(case17, controller):
    perfect, noisy, est = (case17[controller, v] for v in ("perfect", "noisy", "estimated"))
    print(f"\n§17 case, {controller} (perfect / without / with estimator; ratio; × perfect):")
    for i, k in enumerate(RATES):
        ref = REFERENCE_17[controller][i]
        print(
            f"  {k}: {perfect[k]:.2f} / {noisy[k]:.2f} / {est[k]:.2f}; "
            f"{noisy[k] / est[k]:.2f}× lower; {est[k] / perfect[k]:.2f}× perfect "
            f"(reference {ref[1]} → {ref[2]}, perfect {ref[0]})"
        )
    for k in ("rms_heading_error_deg", "rms_roll_deg"):
        print(f"  {k}: {perfect[k]:.4f} / {noisy[k]:.4f} / {est[k]:.4f}; {est[k] / noisy[k]:.3f}×")
    print(f"  rejected (φ, ψ, p, r): {rejections(est)}; held ticks {est['held_ticks_slow']:.0f}")
    for k in RATES:
        assert noisy[k] >= 3.0 * est[k], k
        assert est[k] <= 2.0 * perfect[k], k
    for k in ("rms_heading_error_deg", "rms_roll_deg"):
        assert est[k] <= 1.1 * noisy[k], k
    assert max(rejections(est)) <= 30
    assert est["held_ticks_slow"] == 0 and est["diverged"] == 0
    assert rejections(noisy) == [0, 0, 0, 0]


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_full_typical_preset_on_the_perturbed_plant(sea, controller):
    """Fast channels included (flap-rate noise, encoder quantum), the paper's perturbed
    plant: still ≥ 3× lower, within 2.5× of perfect sensors."""
    vessel, servo = perturbed_plant()
    plant = dict(plant_vessel=vessel, plant_servo=servo)
    perfect = run(sea, controller, **plant).metrics()
    noisy = run(sea, controller, sensors=fshv.Sensors.typical(), **plant).metrics()
    est = run(
        sea,
        controller,
        sensors=fshv.Sensors.typical(),
        estimator=fshv.Estimator.typical(),
        **plant,
    ).metrics()
    print(f"\nfull typical preset, perturbed plant, {controller}:")
    for k in (*RATES, "rms_heading_error_deg", "rms_roll_deg"):
        print(
            f"  {k}: {perfect[k]:.3f} / {noisy[k]:.3f} / {est[k]:.3f}; "
            f"{noisy[k] / est[k]:.2f}× lower; {est[k] / perfect[k]:.2f}× perfect"
        )
    print(f"  rejected (φ, ψ, p, r): {rejections(est)}")
    for k in RATES:
        assert noisy[k] >= 3.0 * est[k], k
        assert est[k] <= 2.5 * perfect[k], k
    assert max(rejections(est)) <= 30 and est["diverged"] == 0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_monte_carlo_64_runs_paired_with_and_without(controller):
    """64 paired runs, Hs 0.5–2.5 m towards every direction, default plant uncertainty,
    typical sensors, a 60° turn over 30 s: the flap rates' paired mean difference
    (without − with) has its CI above 0 and the means fall ≥ 3×."""
    a = fshv.Simulator(controller=controller, sensors=fshv.Sensors.typical())
    b = a.replace(estimator=fshv.Estimator.typical())
    c = fshv.compare(
        a,
        b,
        64,
        COURSE,
        30.0,
        sea=fshv.SeaDistribution(hs=(0.5, 2.5), direction_deg=(0.0, 360.0)),
        uncertainty=fshv.Uncertainty(),
        seed=21,
        metrics=[*RATES, "rms_heading_error_deg", "rms_roll_deg"],
        n_boot=2000,
    )
    print(f"\n64-run Monte Carlo, {controller} (mean without / with; diff CI):")
    for k in (*RATES, "rms_heading_error_deg", "rms_roll_deg"):
        p = c.paired[k]
        print(
            f"  {k}: {p.mean_a:.3f} / {p.mean_b:.3f} = {p.mean_a / p.mean_b:.2f}×; "
            f"diff {p.mean_diff:.3f} [{p.ci_low:.3f}, {p.ci_high:.3f}], n {p.n}"
        )
    assert c.paired["rms_roll_deg"].n == 64  # no pair left out (nothing diverged)
    for k in RATES:
        p = c.paired[k]
        assert p.ci_low > 0.0, k
        assert p.mean_a >= 3.0 * p.mean_b, k


# --- §18's cases ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def nofault(sea):
    """§17's case with the estimator, no fault: the references of §18's cases."""
    return {
        c: run(sea, c, fast_log=True, sensors=slow_typical(), estimator=fshv.Estimator.typical())
        for c in CONTROLLERS
    }


@pytest.mark.parametrize("channel", ["yaw_rate", "yaw"])
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_dropout_mid_turn_is_bridged_by_the_estimator(sea, nofault, controller, channel):
    """The gyro (or the compass) delivers nothing from 10 to 20 s: with the estimator the
    turn completes and every missing sample is marked; without it the loop holds its last
    δ_cmd for the 1,000 ticks and the run completes (its heading error recorded)."""
    i = SLOW.index(channel)
    sensors = slow_typical(faults={channel: [("dropout", 10.0, 20.0)]})
    tr = run(sea, controller, sensors=sensors, estimator=fshv.Estimator.typical())
    raw = run(sea, controller, sensors=sensors)
    m, mr, m0 = tr.metrics(), raw.metrics(), nofault[controller].metrics()
    window = (tr.t >= 10.0 - 1e-9) & (tr.t < 20.0 - 1e-9)
    assert window.sum() == 1000
    measured = getattr(tr.measured, channel)
    assert np.isnan(measured[window]).all() and np.isfinite(measured[~window]).all()
    err, err0, err_raw = (np.abs(heading_error_deg(x)) for x in (tr, nofault[controller], raw))
    final = math.degrees(tr.yaw[-1])
    print(
        f"\n{channel} dropout 10–20 s, {controller}: with the estimator final heading "
        f"{final:.4f}°, max |e_ψ| {err.max():.3f}° (no fault {err0.max():.3f}°), "
        f"rejected {rejections(m)}, max |δ̇_R| {m['max_delta_rate_r_deg_s']:.2f} °/s "
        f"(no fault {m0['max_delta_rate_r_deg_s']:.2f}); without it held "
        f"{mr['held_ticks_slow']:.0f} ticks, final heading {math.degrees(raw.yaw[-1]):.4f}°, "
        f"max |e_ψ| {err_raw.max():.3f}°, max |δ̇_R| {mr['max_delta_rate_r_deg_s']:.1f} °/s"
    )
    # with the estimator: the turn completes, no divergence, every missing sample marked
    assert not tr.diverged and abs(final - COURSE) <= 0.1
    assert err.max() <= 0.5
    assert m["rejected_" + channel] >= 1000
    assert tr.estimated.rejected[window, i].all()
    assert m["held_ticks_slow"] == 0
    # without it: the run completes, the dropout is held, the heading stays finite
    assert not raw.diverged and len(raw.t) == len(tr.t)
    assert mr["held_ticks_slow"] == 1000
    assert np.isfinite(raw.yaw).all() and np.isfinite(err_raw).all()
    assert raw.estimated is None and rejections(mr) == [0, 0, 0, 0]


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_spike_every_second_is_rejected(sea, nofault, controller):
    """A 5°/s spike on r for one sample every second (t = 1, 2, …, 59 s): every spiked
    sample is marked rejected and the max rudder rate stays within 1.2× of the spike-free
    run's."""
    ts = 0.01
    spikes = [("spike", k - ts / 2, k + ts / 2, 5.0 * DEG) for k in range(1, 60)]
    tr = run(
        sea,
        controller,
        fast_log=True,
        sensors=slow_typical(faults={"yaw_rate": spikes}),
        estimator=fshv.Estimator.typical(),
    )
    ref = nofault[controller]

    def added(x):  # y_k − r_{k−1} (1-tick delay): the noise, and the spike (same seed)
        return x.measured.yaw_rate[1:] - x.yaw_rate[:-1]

    extra = added(tr) - added(ref)
    spiked = 1 + np.flatnonzero(np.abs(extra) > 1e-9)
    np.testing.assert_array_equal(spiked, np.arange(1, 60) * 100)  # one tick per window
    np.testing.assert_allclose(extra[spiked - 1], 5.0 * DEG, rtol=1e-9)
    m = tr.metrics()
    peak, peak0 = (np.degrees(np.abs(x.fast.delta_rate[:, 0]).max()) for x in (tr, ref))
    print(
        f"\nspike 5°/s on r every second, {controller}: "
        f"{int(tr.estimated.rejected[spiked, 3].sum())} of {len(spiked)} rejected, "
        f"rejected_yaw_rate {m['rejected_yaw_rate']:.0f}; max |δ̇_R| {peak:.2f} °/s against "
        f"{peak0:.2f} spike-free ({peak / peak0:.3f}×); final heading "
        f"{math.degrees(tr.yaw[-1]):.4f}°"
    )
    assert tr.estimated.rejected[spiked, 3].all()
    assert peak == pytest.approx(m["max_delta_rate_r_deg_s"], rel=1e-12)
    assert peak <= 1.2 * peak0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_stuck_gyro_is_not_caught_by_gating(sea, controller):
    """§18: the gyro stuck from 10 to 20 s is NOT caught by gating. Its first stuck
    samples pass the gate and drag the estimate away; the gate then leaves out the
    (healthy) compass, on almost every sample after 10 s, and the heading ends far off.
    Recorded: the counts, the heading, and the run without an estimator."""
    sensors = slow_typical(faults={"yaw_rate": [("stuck", 10.0, 20.0)]})
    tr = run(sea, controller, sensors=sensors, estimator=fshv.Estimator.typical())
    raw = run(sea, controller, sensors=sensors)
    t, rej = tr.t, tr.estimated.rejected
    window = (t >= 10.0 - 1e-9) & (t < 20.0 - 1e-9)
    after = t >= 10.0 - 1e-9
    stuck = tr.measured.yaw_rate[window]
    assert (stuck == stuck[0]).all()  # the last good sample, repeated
    first_gyro = t[window][rej[window, 3]].min() if rej[window, 3].any() else math.inf
    first_compass = t[after][rej[after, 1]].min()
    off = abs(math.degrees(tr.yaw[-1]) - COURSE)
    mr = raw.metrics()
    print(
        f"\ngyro stuck 10–20 s, {controller}: stuck samples rejected "
        f"{int(rej[window, 3].sum())} of 1000 (first at {first_gyro:.2f} s); compass rejected "
        f"{int(rej[after, 1].sum())} of {int(after.sum())} samples after 10 s (first at "
        f"{first_compass:.2f} s); final heading {math.degrees(tr.yaw[-1]):.2f}° ({off:.1f}° "
        f"off); without the estimator final heading {math.degrees(raw.yaw[-1]):.2f}°, max "
        f"|e_ψ| {np.abs(heading_error_deg(raw)).max():.2f}°, max |δ̇_R| "
        f"{mr['max_delta_rate_r_deg_s']:.0f} °/s, held {mr['held_ticks_slow']:.0f}"
        + (f", diverged at {raw.diverged_at:.2f} s" if raw.diverged else "")
    )
    # with the estimator the run completes; without it, whether the stuck rate makes the
    # loop diverge depends on the noise's draw (rise_dob's does for some seeds)
    assert not tr.diverged
    # the stuck samples get in first: the compass is left out before any of them is
    assert first_compass < first_gyro and first_compass < 11.0
    assert not rej[window, 3].all()  # the gate never isolates the stuck gyro
    assert rej[after, 1].sum() >= 0.9 * after.sum()  # … but the healthy compass
    assert off > 5.0  # and the turn is lost
    assert mr["held_ticks_slow"] == 0  # a stuck sample is finite: nothing is held


# --- bitwise protection, bad input, determinism ---------------------------------------


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _same_run(a, b):
    for k, v in a.to_dict().items():
        np.testing.assert_array_equal(_bits(v), _bits(b.to_dict()[k]), err_msg=k)
    ma, mb = a.metrics(), b.metrics()
    assert set(ma) == set(mb)
    for k in ma:
        assert np.float64(ma[k]).tobytes() == np.float64(mb[k]).tobytes(), k


def test_no_estimator_and_no_faults_run_bitwise_as_before(sea):
    """``estimator=None`` is the default; ``faults={}`` is no faults (bitwise, sensors
    on); an empty fault list of a channel too."""
    assert fshv.Simulator(estimator=None) == fshv.Simulator()
    assert fshv.Sensors(faults={}) == fshv.Sensors()
    assert fshv.Sensors(faults={"yaw": []}) == fshv.Sensors()
    t = fshv.Sensors.typical()
    kw = dict(sea=sea, servo_disturbance=SERVO_DISTURBANCE, seed=3)
    for c in CONTROLLERS:
        a = fshv.Simulator(controller=c, sensors=t).run(COURSE, 5.0, **kw)
        b = fshv.Simulator(controller=c, sensors=t.replace(faults={}), estimator=None).run(
            COURSE, 5.0, **kw
        )
        _same_run(a, b)
        assert a.estimated is None and b.estimated is None
        assert a.metrics()["held_ticks_slow"] == 0.0
        d = fshv.Simulator(controller=c).run(COURSE, 5.0, **kw)
        e = fshv.Simulator(controller=c, sensors=fshv.Sensors(faults={})).run(COURSE, 5.0, **kw)
        _same_run(d, e)


SLOW_DELAY = {ch: 1 for ch in SLOW}
BAD = [
    (lambda: fshv.Estimator(tau_b=0.0), ValueError, r"estimator\.tau_b = 0"),
    (lambda: fshv.Estimator(tau_b=-1.0), ValueError, r"estimator\.tau_b = -1"),
    (lambda: fshv.Estimator(tau_b=math.nan), ValueError, r"estimator\.tau_b = NaN"),
    (lambda: fshv.Estimator(sigma_b=(0.0, 0.01)), ValueError, r"estimator\.sigma_b\[0\].* = 0"),
    (
        lambda: fshv.Estimator(sigma_b=(0.085, -0.01)),
        ValueError,
        r"estimator\.sigma_b\[1\].* = -0\.01",
    ),
    (lambda: fshv.Estimator(sigma_b=(0.1,)), ValueError, r"estimator\.sigma_b"),
    (lambda: fshv.Estimator(tau_b="1"), TypeError, r"estimator\.tau_b.*'1'"),
    (lambda: fshv.Estimator(gate=0.0), ValueError, r"estimator\.gate = 0"),
    (lambda: fshv.Estimator(gate=-1.0), ValueError, r"estimator\.gate = -1"),
    (lambda: fshv.Estimator(gate=math.nan), ValueError, r"estimator\.gate = NaN"),
    (
        lambda: fshv.Simulator(
            sensors=fshv.Sensors(delay={**SLOW_DELAY, "yaw": 2}),
            estimator=fshv.Estimator(),
        ),
        ValueError,
        r"sensors\.delay\.yaw = 2.*sensors\.delay\.roll",
    ),
    (
        lambda: fshv.Simulator(sensors=fshv.Sensors(delay={ch: 17 for ch in SLOW}), estimator={}),
        ValueError,
        r"sensors\.delay\.roll = 17.*at most 16 ticks with an estimator",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": [("dropout", 0.0, 1.0)]}),
        ValueError,
        r"sensors\.faults\.yaw_rate\.t0 = 0",
    ),
    (
        lambda: fshv.Sensors(faults={"roll": [("stuck", -1.0, 1.0)]}),
        ValueError,
        r"sensors\.faults\.roll\.t0 = -1",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw": [("dropout", 2.0, 2.0)]}),
        ValueError,
        r"sensors\.faults\.yaw\.t1 = 2",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw": [("dropout", 3.0, 2.0)]}),
        ValueError,
        r"sensors\.faults\.yaw\.t1 = 2",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": [("dropout", 1.0, 3.0), ("stuck", 2.0, 4.0)]}),
        ValueError,
        r"sensors\.faults\.yaw_rate\.t0 = 2.*overlap|sensors\.faults\.yaw_rate\.t0 = 2.*other",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": [("freeze", 1.0, 2.0)]}),
        ValueError,
        r"fault kind 'freeze'.*sensors\.faults\.yaw_rate\[0\]",
    ),
    (
        lambda: fshv.Sensors(faults={"pitch": [("dropout", 1.0, 2.0)]}),
        ValueError,
        r"sensors\.faults channel 'pitch'",
    ),
    (
        lambda: fshv.Sensors(faults={"delta_r": [("dropout", 1.0, 2.0)]}),
        ValueError,
        r"sensors\.faults channel 'delta_r'",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": [("spike", 1.0, 2.0)]}),
        ValueError,
        r"sensors\.faults\.yaw_rate\[0\].*spike.*offset.*\('spike', 1\.0, 2\.0\)",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": [("spike", 1.0, 2.0, math.nan)]}),
        ValueError,
        r"sensors\.faults\.yaw_rate\.offset = NaN",
    ),
    (
        lambda: fshv.Sensors(faults={"yaw_rate": ("dropout", 1.0, 2.0)}),
        TypeError,
        r"sensors\.faults\.yaw_rate\[0\].*'dropout'",
    ),
    (lambda: fshv.Sensors(faults=[("dropout", 1.0, 2.0)]), TypeError, r"sensors\.faults.*list"),
    (lambda: fshv.Simulator(estimator=3), TypeError, r"estimator must be a fshv\.Estimator"),
]


@pytest.mark.parametrize("make, error, match", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_input_names_the_field_and_value(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_what_stays_valid():
    """Without an estimator, different slow delays (and d > 16) stay valid (§13); the
    gate ∞ turns gating off; windows that touch do not overlap; an estimator without
    sensors takes R's floor."""
    fshv.Simulator(sensors=fshv.Sensors(delay={"roll": 1, "yaw": 2}))
    fshv.Simulator(sensors=fshv.Sensors(delay={"yaw": 17}))
    fshv.Simulator(sensors=fshv.Sensors(delay={ch: 16 for ch in SLOW}), estimator={})
    assert fshv.Estimator(gate=math.inf).gate == math.inf
    fshv.Sensors(faults={"yaw_rate": [("dropout", 1.0, 3.0), ("stuck", 3.0, 4.0)]})
    assert fshv.Simulator(estimator=fshv.Estimator())._core.estimator_design()["delay"] == 0


def test_a_batch_with_estimator_and_faults_is_deterministic_and_replays():
    sim = fshv.Simulator(
        sensors=fshv.Sensors.typical().replace(
            faults={
                "yaw_rate": [("dropout", 2.0, 3.0), ("spike", 4.0, 4.005, 0.1)],
                "yaw": [("stuck", 5.0, 6.0)],
            }
        ),
        estimator=fshv.Estimator.typical(),
    )
    kw = dict(
        sea=fshv.SeaDistribution(hs=(0.5, 2.5)),
        uncertainty=fshv.Uncertainty(),
        simulator=sim,
        seed=4,
        progress=False,
    )
    one = fshv.monte_carlo(6, COURSE, 8.0, workers=1, **kw)
    two = fshv.monte_carlo(6, COURSE, 8.0, workers=2, chunk_size=2, **kw)
    assert set(one.metrics) == set(two.metrics)
    for k in one.metrics:
        np.testing.assert_array_equal(_bits(one.metrics[k]), _bits(two.metrics[k]), err_msg=k)
    assert (one.metrics["rejected_yaw_rate"] >= 100).all()  # the dropout, in every run
    assert (one.metrics["held_ticks_slow"] == 0).all()
    for i in (0, 5):
        tr = one.replay(i)
        assert tr.estimated is not None
        m, row = tr.metrics(), one.row(i)
        assert set(m) == set(row)
        for k in m:
            assert np.float64(m[k]).tobytes() == np.float64(row[k]).tobytes(), (i, k)


# --- the HIL server and the FMU are the plant -----------------------------------------


def test_the_hil_server_ignores_the_estimator_and_says_so_once():
    from fshv.hil import PlantServer, run_client, server

    server._ESTIMATOR_WARNED.discard("HIL server")  # whatever ran before in this process
    sim = fshv.Simulator(sensors=fshv.Sensors.typical(), estimator=fshv.Estimator.typical())
    plant = sim.replace(estimator=None)
    with pytest.warns(UserWarning, match="estimator is ignored: the HIL server is the plant"):
        srv = PlantServer(sim, 0.3, rate="slow", seed=5)
    with srv:
        client = run_client(srv.address, plant, 20.0, rate="slow")
        report = srv.wait(timeout=60.0)
    assert report is not None and report["stopped"] is None
    assert client["answered"] == report["steps"] == 30
    # the session is the plant without an estimator: the run's measurements, bit for bit
    tr = plant.run(20.0, 0.3, seed=5)
    np.testing.assert_array_equal(_bits(report["record"]["sensors"][:, 1]), _bits(tr.measured.roll))
    np.testing.assert_array_equal(_bits(report["record"]["commands"]), _bits(tr.delta_cmd[:-1]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        PlantServer(sim, 0.3, rate="slow")  # once per process, whatever the filters
        PlantServer(plant, 0.3, rate="slow")  # and never without an estimator
    assert [w for w in caught if "estimator" in str(w.message)] == []


def test_the_fmu_ignores_the_estimator_and_says_so_once(tmp_path):
    pytest.importorskip("pythonfmu", reason="the [fmu] extra: pip install fshv[fmu]")
    import json
    import zipfile

    from fshv.hil import build_fmu, server

    server._ESTIMATOR_WARNED.discard("FMU")
    sim = fshv.Simulator(sensors=fshv.Sensors.typical(), estimator=fshv.Estimator.typical())
    with pytest.warns(UserWarning, match="estimator is ignored: the FMU is the plant"):
        path = build_fmu(tmp_path / "a", sim, duration=1.0)
    with zipfile.ZipFile(path) as z:
        name = next(n for n in z.namelist() if n.endswith("fshv_fmu_config.json"))
        cfg = json.loads(z.read(name))
    assert cfg["config"]["estimator"] is None
    assert cfg["config"]["sensors"] == sim.config()["sensors"]  # the rest is kept
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build_fmu(tmp_path / "b", sim, duration=1.0)
    assert [w for w in caught if "estimator" in str(w.message)] == []


def test_run_client_says_once_it_flies_without_the_estimator():
    from fshv.hil import PlantServer, run_client
    from fshv.hil import server as hil_server

    hil_server._ESTIMATOR_WARNED.difference_update({"HIL client", "HIL server"})
    sim = fshv.Simulator(sensors=fshv.Sensors.typical(), estimator=fshv.Estimator.typical())
    with pytest.warns(UserWarning, match="HIL server is the plant"):
        server = PlantServer(sim, duration=0.05, rate="slow")
    with server:
        with pytest.warns(UserWarning, match="run_client flies the simulator's controllers"):
            run_client(server.address, sim, course_deg=10.0, rate="slow")
        server.wait()


def test_a_window_starting_just_after_zero_spares_tick_zero():
    """t0 > 0: tick 0 (which starts the reference and the filter) is never in a window,
    however close to 0 a t0 is."""
    s = fshv.Sensors(faults={"yaw": [("dropout", 1e-12, 1.0)]})
    for est in (None, fshv.Estimator.typical()):
        tr = fshv.Simulator(sensors=s, estimator=est).run(10.0, 2.0)
        assert not tr.diverged and np.isfinite(tr.measured.yaw[0])
        assert np.isnan(tr.measured.yaw[1:100]).all() and np.isfinite(tr.measured.yaw[100:]).all()


def test_only_a_faulty_sample_is_held_and_only_without_an_estimator():
    """A slow-controller error that no fault caused ends the run (MODEL.md §18): with the
    gate off, a 20 rad roll spike drives the estimate to where B̄ is singular; a dropout
    on another channel at the same time must not turn that into held ticks."""
    spike = [("spike", 1.0, 1.2, 20.0)]
    for faults in ({"roll": spike}, {"roll": spike, "yaw_rate": [("dropout", 0.5, 3.0)]}):
        sim = fshv.Simulator(
            sensors=fshv.Sensors(faults=faults), estimator=fshv.Estimator(gate=math.inf)
        )
        tr = sim.run(10.0, 3.0)
        assert tr.diverged and "slow controller" in tr.diverged_reason, tr.diverged_reason
        assert tr.diverged_at < 1.2 and tr.metrics()["held_ticks_slow"] == 0.0
    # without an estimator the dropout alone is held, tick by tick
    alone = fshv.Simulator(sensors=fshv.Sensors(faults={"yaw_rate": [("dropout", 0.5, 3.0)]}))
    assert alone.run(10.0, 3.0).metrics()["held_ticks_slow"] == 250.0


def test_windows_in_another_order_are_the_same_sensors():
    a = fshv.Sensors(faults={"yaw_rate": [("dropout", 5.0, 6.0), ("stuck", 1.0, 2.0)]})
    b = fshv.Sensors(faults={"yaw_rate": [("stuck", 1.0, 2.0), ("dropout", 5.0, 6.0)]})
    assert a == b and hash(a) == hash(b) and a.to_dict() == b.to_dict()
    with pytest.raises(TypeError, match=r"sensors\.faults\.yaw_rate\[0\] must be a tuple"):
        fshv.Sensors(faults={"yaw_rate": [{"kind": "dropout"}]})
    with pytest.raises(ValueError, match=r"sigma_b must have 2 entries \(roll, yaw\)"):
        fshv.Estimator(sigma_b=(0.1, 0.1, 0.1))
