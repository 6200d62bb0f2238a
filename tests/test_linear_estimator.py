"""fshv.analysis.linearize and margins with MODEL.md §17's slow estimator in the loop: the
filter's model against the core's design, the closed loop's stability, the linear
estimate against the simulator's, and nothing changed without an estimator."""

import math

import numpy as np
import pytest

import fshv
from fshv import analysis as an
from fshv.analysis import _estimator

ct = pytest.importorskip("control")

SLOW = ("roll", "yaw", "roll_rate", "yaw_rate")
TYPICAL = fshv.Sensors.typical()
# the typical slow delay alone: exact measurements, R at its floor (1e−12), one tick late
DELAY_ONLY = fshv.Sensors(delay=dict(TYPICAL.delay))
# gating is a nonlinearity the linearisation leaves out; with it off the filter is linear
LINEAR_EST = fshv.Estimator.typical().replace(gate=math.inf)


def _sim(sensors=TYPICAL, **kw):
    return fshv.Simulator(sensors=sensors, estimator=LINEAR_EST, **kw)


def _delayed(d):
    return fshv.Sensors(noise=dict(TYPICAL.noise), delay={c: d for c in SLOW})


def test_filter_model_is_the_cores_design_and_the_rk4_step():
    for sensors in (TYPICAL, fshv.Sensors(), _delayed(3)):
        f = _estimator.discrete_filter(_sim(sensors))
        a_d = np.asarray(f["design"]["a_d"])
        # one RK4 step's linearisation is e^{A_c T_s} to (|A_c| T_s)⁵/120: the same A_c
        assert np.abs(f["phi"] - a_d).max() <= 1e-8 * np.abs(a_d).max()
        d = f["design"]["delay"]
        assert f["a"].shape == (6 + 6 * d, 6 + 6 * d) and f["d"].shape == (6, 6)
        # on the discrete nominal plant (Φ, Γ) the steady filter's estimate is the state,
        # whatever δ̂ does: the delay is predicted away exactly
        plant = ct.ss(f["phi"], f["gamma"], np.eye(6), np.zeros((6, 2)), f["ts"])
        filt = ct.ss(f["a"], f["b"], f["c"], f["d"], f["ts"])
        for w in (0.03, 1.0, 30.0, 300.0):
            z = np.exp(1j * w * f["ts"])
            g = plant(z)
            x_hat = filt(z) @ np.vstack([g[:4], np.eye(2)])
            np.testing.assert_allclose(x_hat[:4], g[:4], atol=1e-9 * np.abs(g).max())


def test_tustin_continuous_filter_is_the_discrete_one_at_the_warped_frequency():
    sim = _sim()
    m = an.linearize(sim)
    cont, disc = m["estimator"], m["estimator_discrete"]
    ts = sim.slow_dt
    assert disc.dt == ts and cont.isctime()
    assert cont.input_labels == ["phi", "psi", "p", "r", "delta_r", "delta_a"]
    assert cont.output_labels == _estimator.ESTIMATE
    for w in (0.1, 10.0, 250.0):
        wc = 2 / ts * math.tan(w * ts / 2)
        np.testing.assert_allclose(cont(1j * wc), disc(np.exp(1j * w * ts)), atol=1e-10)
    back = ct.sample_system(cont, ts, method="tustin")
    np.testing.assert_allclose(back(np.exp(0.3j)), disc(np.exp(0.3j)), atol=1e-10)
    assert np.all(cont.poles().real < 0) and np.all(np.abs(disc.poles()) < 1)


@pytest.mark.parametrize("controller", an.CONTROLLERS)
def test_closed_loop_with_the_estimator_is_stable(controller):
    pv, ps = fshv.scenarios.perturbed_plant()
    for sim in (
        _sim(controller=controller),
        _sim(controller=controller, plant_vessel=pv, plant_servo=ps),
        _sim(_delayed(3), controller=controller),
    ):
        m = an.linearize(sim)
        for key in ("coupled", "slow", "course"):
            assert np.all(m[key].poles().real < 0), key
        for surf in ("rudder", "aileron"):
            # the broken loop, closed by negative unity feedback, is the coupled loop
            cl = ct.feedback(m[f"loop_{surf}"], 1)
            np.testing.assert_allclose(
                np.sort_complex(cl.poles()), np.sort_complex(m["coupled"].poles()), rtol=1e-6
            )
        assert m["course"].dcgain()[0] == pytest.approx(1.0)
    t = an.margins(_sim())
    assert all(r["closed_loop_stable"] for r in t.rows) and not t.notes()


@pytest.mark.parametrize("controller", an.CONTROLLERS)
def test_the_estimators_dynamics_are_in_the_loop(controller):
    base = fshv.Simulator(controller=controller)
    n0 = 12 if controller == "rise_dob" else 8
    for d in (1, 3):
        m = an.linearize(_sim(_delayed(d), controller=controller))
        # x⁻ (6), the stored δ̂ (2d) and the sensors' delay line (4d)
        assert m["coupled"].nstates == n0 + 6 + 6 * d
        assert m["loop_mimo"].nstates == m["loop_rudder"].nstates == n0 + 6 + 6 * d
        assert {"est_b_p", "est_b_r", f"est_y_psi_{d}"} <= set(m["coupled"].state_labels)
        assert m["slow"].nstates == n0 - (6 if controller == "rise_dob" else 4) + 6 + 6 * d
    m = an.linearize(_sim(controller=controller))
    # each tick of delay is a Tustin pole at −2/T_s; the filter's error poles Φ(I − L∞H)
    # are there too, moved a little: the continuous plant is not the filter's discrete one
    poles = m["coupled"].poles()
    assert np.sum(np.isclose(poles, -2 / 0.01, rtol=1e-9)) == 6
    for p in m["estimator"].poles():
        assert np.min(np.abs(poles - p)) < 0.15 * abs(p)
    # the margins move, a little (docs/analysis.md: the filter is fed the measured δ)
    with_est = an.margins(_sim(), controllers=(controller,))
    without = an.margins(base, controllers=(controller,))
    for surf in ("rudder", "aileron"):
        pm1 = with_est.row(controller, surf)["phase_margin_deg"]
        pm0 = without.row(controller, surf)["phase_margin_deg"]
        assert pm1 != pm0 and abs(pm1 - pm0) < 0.5


def _linear_estimate(sim, t, course_deg):
    """The linear loop's estimate x̂ (``coupled`` behind ``reference``) in a course step."""
    m = an.linearize(sim)
    cp, est = m["coupled"], m["estimator"]
    lab = cp.state_labels
    c = np.zeros((6, cp.nstates))
    c[:, [lab.index(s) for s in ("phi", "psi", "p", "r", "delta_r", "delta_a")]] = est.D
    c[:, [lab.index(s) for s in est.state_labels]] = est.C
    x_hat = ct.ss(cp.A, cp.B, c, 0, inputs=cp.input_labels, outputs=est.output_labels, name="x_hat")
    sys = ct.interconnect(
        [m["reference"], x_hat], inputs=["psi_c"], outputs=est.output_labels, name="steps"
    )
    res = ct.forced_response(sys, T=t, U=np.full(len(t), math.radians(course_deg)))
    return np.asarray(res.outputs)


@pytest.mark.parametrize("controller", an.CONTROLLERS)
def test_linear_estimate_matches_the_simulators_filter(controller):
    # a perturbed plant, so that the filter has something to estimate: b̂ carries the model
    # error (peaks 0.03 rad/s² roll, 0.001 yaw in a 10° turn); β = 0 keeps the loop smooth
    pv, ps = fshv.scenarios.perturbed_plant()
    sim = _sim(
        DELAY_ONLY,
        controller=controller,
        gains=fshv.Gains(beta=0.0),
        plant_vessel=pv,
        plant_servo=ps,
    )
    tr = sim.run(10.0, 30.0)
    lin = _linear_estimate(sim, tr.t, 10.0)
    for k, name in enumerate(("roll", "yaw", "roll_rate", "yaw_rate", "b_p", "b_r")):
        est = getattr(tr.estimated, name)
        peak = np.abs(lin[k]).max()
        assert peak > 0 and np.abs(est - lin[k]).max() < 0.02 * peak, name


def test_step_with_the_estimator_matches_the_simulator(record_property):
    for controller in an.CONTROLLERS:
        sim = _sim(DELAY_ONLY, controller=controller, gains=fshv.Gains(beta=0.0))
        for model in ("course", "coupled"):
            d = an.step_comparison(sim, 1.0, 30.0, model=model)
            assert d["yaw_error_rel"] < 1e-3, (controller, model, d["yaw_error_rel"])
        # the roll of a turn (0.001–0.003°) comes from the servo: "course" has none for
        # the baseline, whose feedback linearisation decouples the axes
        assert d["max_roll_error_deg"] < 0.1 * d["roll_peak_lin_deg"], controller
    # the typical sensors (noise on every channel, the encoders' quantum): over 8 noise
    # seeds the run differs from the linear model by 0.43-1.03 % of a 10° change (0.7 % on
    # average: one draw is no measure of it), and still by 0.3 % with a tenth of the noise
    # (the quantised flap encoders and δ̇ noise the linear model has not)
    sim = fshv.Simulator(sensors=TYPICAL, estimator=LINEAR_EST)
    errs = [an.step_comparison(sim, 10.0, 30.0, seed=s)["yaw_error_rel"] for s in range(8)]
    record_property("yaw_error_rel_10deg_typical", errs)
    assert np.mean(errs) < 0.01 and max(errs) < 0.015, errs
    quiet = TYPICAL.replace(noise={k: 0.1 * v for k, v in TYPICAL.noise.items()})
    d = an.step_comparison(sim.replace(sensors=quiet), 10.0, 30.0)
    assert d["yaw_error_rel"] < 0.005, d["yaw_error_rel"]


def test_measured_loop_with_the_estimator_lags_the_linear_one_by_the_hold():
    # as tests/test_linear.py's baseline at the default sampling: ωT_f/2, and no more
    sim = _sim(DELAY_ONLY, controller="state_feedback", gains=fshv.Gains(beta=0.0))
    omegas = np.array([100.0, 340.0, 1000.0])
    meas = an.frequency_response(sim, "rudder", omegas, settle_s=0.5)
    lin = np.array([an.linearize(sim)["loop_rudder"](1j * w) for w in omegas]).ravel()
    lag = -np.degrees(np.angle(meas.response / lin))
    np.testing.assert_allclose(lag, np.degrees(omegas * sim.fast_dt / 2), atol=0.5)
    np.testing.assert_allclose(meas.gain / np.abs(lin), 1.0, atol=0.02)


#: ``margins(Simulator())`` before the estimator (GM, PM °, delay margin s, disk α)
BEFORE = {
    ("rise_dob", "rudder"): (0.01567118145, 80.79208512, 0.0008257772279, 1.544489573),
    ("rise_dob", "aileron"): (0.01502661755, 81.20486451, 0.001370738878, 1.554895895),
    ("rise_dob", "mimo"): (math.nan, math.nan, math.nan, 1.544489572),
    ("state_feedback", "rudder"): (math.inf, 85.26792927, 0.004372044394, 1.749168402),
    ("state_feedback", "aileron"): (math.inf, 83.45237346, 0.007440724517, 1.721684939),
    ("state_feedback", "mimo"): (math.nan, math.nan, math.nan, 1.720767573),
}


def test_without_an_estimator_nothing_changes():
    keys = ("gain_margin", "phase_margin_deg", "delay_margin_s", "disk_margin")
    t = an.margins()
    for r in t.rows:
        got = [r[k] for k in keys]
        np.testing.assert_allclose(got, BEFORE[(r["controller"], r["loop"])], rtol=1e-7)
    # the sensors alone change no model (their delay is modelled with the estimator only)
    m0, m1 = an.linearize(), an.linearize(fshv.Simulator(sensors=TYPICAL))
    assert "estimator" not in m0 and set(m0) == set(m1)
    for k in m0:
        for attr in ("A", "B", "C", "D"):
            np.testing.assert_array_equal(getattr(m0[k], attr), getattr(m1[k], attr))
    # repr: NaN (the MIMO rows' classical margins) equal to itself
    assert repr(an.margins(_sim().replace(estimator=None)).rows) == repr(t.rows)


def test_a_pole_at_the_origin_is_no_phase_crossover():
    # python-control's polynomials put a −180° crossing at ω = 0 for the baseline's
    # rudder loop of the perturbed plant (GM 6.5e−16); L has the servo's integrator there
    pv, ps = fshv.scenarios.perturbed_plant()
    sim = fshv.Simulator(controller="state_feedback", plant_vessel=pv, plant_servo=ps)
    r = an.loop_margins(an.linearize(sim)["loop_rudder"])
    assert math.isinf(r["gain_margin"]) and math.isnan(r["phase_crossover_rad_s"])
    s = ct.tf("s")
    # a genuine crossing at ω = 0 (negative DC gain, no pole there) is kept: GM = 1/2
    assert an.loop_margins(-2 / (s + 1))["gain_margin"] == pytest.approx(0.5)
