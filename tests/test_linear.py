"""fshv.analysis.linearize, margins and frequency_response: the python-control models
against time_scales, closed-form margins and the nonlinear simulator itself."""

import math
import pathlib
import sys

import numpy as np
import pytest

import fshv
from fshv import analysis as an

ct = pytest.importorskip("control")

# the test sampling: the models are continuous, the simulator's loop digital; at
# T_f = 10 µs the hold's lag ωT_f/2 is 0.5° at 1700 rad/s (docs/analysis.md)
FINE = {"slow_dt": 0.001, "fast_substeps": 100}
KEYS = {
    "vessel",
    "servo_rudder",
    "servo_aileron",
    "reference",
    "slow",
    "course",
    "fast_rudder",
    "fast_aileron",
    "coupled",
    "loop_rudder",
    "loop_aileron",
    "loop_mimo",
}


@pytest.mark.parametrize("controller", an.CONTROLLERS)
def test_coupled_poles_are_time_scales_and_closing_the_broken_loop_gives_them(controller):
    pv, ps = fshv.scenarios.perturbed_plant()
    for sim in (
        fshv.Simulator(controller=controller),
        fshv.Simulator(controller=controller, plant_vessel=pv, plant_servo=ps),
    ):
        m = an.linearize(sim)
        assert set(m) == KEYS
        ts = np.sort_complex(an.time_scales(simulator=sim)["coupled_poles"])
        np.testing.assert_allclose(np.sort_complex(m["coupled"].poles()), ts, rtol=1e-9)
        # sign convention: the loop closed by negative unity feedback is the coupled loop
        cl = ct.feedback(m["loop_mimo"], np.eye(2))
        np.testing.assert_allclose(np.sort_complex(cl.poles()), ts, rtol=1e-7)
        for surf in ("rudder", "aileron"):
            cl1 = ct.feedback(m[f"loop_{surf}"], 1)
            np.testing.assert_allclose(np.sort_complex(cl1.poles()), ts, rtol=1e-7)
    n = 12 if controller == "rise_dob" else 8
    assert m["coupled"].nstates == n and len(m["coupled"].state_labels) == n
    assert ("f2_hat_r" in m["coupled"].state_labels) == (controller == "rise_dob")


def test_named_signals_and_the_vessel_is_the_slow_jacobian():
    m = an.linearize()
    v = m["vessel"]
    assert v.input_labels == ["delta_r", "delta_a"]
    assert v.output_labels == ["phi", "psi", "p", "r"]
    assert v.state_labels == ["phi", "psi", "p", "r"]
    jac = fshv._core.slow_jacobian(fshv.Vessel().to_dict())
    np.testing.assert_array_equal(v.A[2:, :2], jac["f_x1"])
    np.testing.assert_array_equal(v.B[2:], jac["b_bar"])
    assert m["slow"].input_labels == ["psi_d", "psi_d_dot", "psi_d_ddot"]
    assert m["slow"].output_labels[:2] == ["psi", "phi"]
    assert m["loop_rudder"].input_labels == ["u_in_r"]
    assert m["loop_mimo"].output_labels == ["u_ret_r", "u_ret_a"]
    assert m["servo_aileron"].input_labels == ["u_c_a"]
    # steady state: the heading follows the course, the servo position loop has unit gain
    assert m["course"].dcgain()[0] == pytest.approx(1.0)
    assert m["fast_rudder"].dcgain()[0] == pytest.approx(1.0)
    # slow-loop poles with an ideal servo are time_scales' (nominal plant)
    np.testing.assert_allclose(
        np.sort_complex(m["slow"].poles()),
        np.sort_complex(an.time_scales()["slow_poles"]),
        rtol=1e-9,
    )
    # the fast loop's poles: eig([[0, 1], [−c1, −c2]])/ε and the observer's −l
    g = fshv.Gains()
    expect = np.append(np.roots([1.0, g.c2[0], g.c1[0]]) / g.eps, -g.l[0])
    np.testing.assert_allclose(
        np.sort(m["fast_rudder"].poles().real), np.sort(expect.real), rtol=1e-9
    )


def test_baseline_slow_loop_is_the_pd_error_dynamics():
    m = an.linearize(fshv.Simulator(controller="state_feedback"))
    g = fshv.Gains()
    # feedback linearisation + PD: each axis s² + k_d s + k_p (MODEL.md §6)
    expect = np.roots([1.0, g.kd_sf, g.kp_sf])
    np.testing.assert_allclose(
        np.sort(m["slow"].poles().real), np.repeat(expect.real, 2), atol=1e-6
    )
    assert an.time_scales(simulator=fshv.Simulator(controller="state_feedback"))[
        "observer_poles"
    ].shape == (0,)


def test_linear_step_matches_the_simulator_for_one_degree(record_property):
    # with β = 0 the loop is smooth: the linearisation is the simulator to 0.1 % even with
    # the digital controllers; the default β·sgn(e2) moves the heading by < 1 % of the step
    for model in ("course", "coupled"):
        smooth = an.step_comparison(
            fshv.Simulator(gains=fshv.Gains(beta=0.0)), 1.0, 30.0, model=model
        )
        assert smooth["yaw_error_rel"] < 1e-3, smooth["yaw_error_rel"]
        # roll peaks at 0.003°; the ideal servo of "course" misses 6 % of it, "coupled" less
        assert smooth["max_roll_error_deg"] < 0.1 * smooth["roll_peak_lin_deg"]
        base = an.step_comparison(fshv.Simulator(controller="state_feedback"), 1.0, 30.0)
        assert base["yaw_error_rel"] < 1e-3
    d = an.step_comparison(None, 1.0, 30.0)
    record_property("yaw_error_rel_1deg", d["yaw_error_rel"])
    assert d["yaw_error_rel"] < 0.01, d["yaw_error_rel"]
    assert d["yaw_sim"][-1] == pytest.approx(math.radians(1.0), rel=0.01)


def test_sixty_degree_step_difference_is_reported(record_property):
    d = an.step_comparison(None, 60.0, 40.0)
    smooth = an.step_comparison(fshv.Simulator(gains=fshv.Gains(beta=0.0)), 60.0, 40.0)
    for k in ("max_yaw_error_deg", "max_roll_error_deg", "roll_peak_sim_deg", "roll_peak_lin_deg"):
        record_property(f"{k}_60deg", d[k])
        record_property(f"{k}_60deg_beta0", smooth[k])
    print(
        f"60° course change, default gains: max |Δψ| = {d['max_yaw_error_deg']:.3g}°, "
        f"roll peak {d['roll_peak_sim_deg']:.3g}° simulated vs {d['roll_peak_lin_deg']:.3g}° "
        f"linear; with β = 0: max |Δψ| = {smooth['max_yaw_error_deg']:.3g}°"
    )
    # reported, not asserted tight: both stay within a few percent of the change
    assert d["yaw_error_rel"] < 0.05 and np.isfinite(d["max_roll_error_deg"])
    assert smooth["yaw_error_rel"] < 1e-3  # the large angle itself hardly matters


@pytest.mark.parametrize(
    ("controller", "surface", "omegas"),
    [
        ("rise_dob", "rudder", [100.0, 300.0, 1000.0, 1700.0, 3000.0]),
        ("rise_dob", "aileron", [100.0, 300.0, 1000.0, 2000.0]),
        ("state_feedback", "rudder", [30.0, 100.0, 340.0, 1000.0, 2000.0]),
    ],
)
def test_simulated_frequency_response_matches_the_linear_loop(controller, surface, omegas):
    sim = fshv.Simulator(controller=controller, gains=fshv.Gains(beta=0.0), **FINE)
    meas = an.frequency_response(sim, surface, omegas, settle_s=0.5)
    lin = np.array([an.linearize(sim)[f"loop_{surface}"](1j * w) for w in omegas]).ravel()
    ratio = meas.gain / np.abs(lin)
    dphase = np.degrees(np.angle(meas.response / lin))
    np.testing.assert_allclose(ratio, 1.0, atol=0.02)  # 2 % in gain
    np.testing.assert_allclose(dphase, 0.0, atol=2.0)  # 2° in phase
    assert np.all(meas.fit_residual < 0.01)
    assert np.min(np.abs(np.abs(lin) - 1)) < 0.1  # the points straddle the crossover
    assert np.max(np.abs(lin)) > 1 > np.min(np.abs(lin))
    frd = meas.to_frd()
    assert frd.input_labels == [f"u_in_{surface[0]}"]


def test_default_sampling_lags_the_linear_loop_by_the_hold():
    # the baseline's fast loop at T_f = 0.5 ms: the measured phase lags by ωT_f/2
    sim = fshv.Simulator(controller="state_feedback", gains=fshv.Gains(beta=0.0))
    omegas = np.array([100.0, 340.0, 1000.0])
    meas = an.frequency_response(sim, "rudder", omegas, settle_s=0.5)
    lin = np.array([an.linearize(sim)["loop_rudder"](1j * w) for w in omegas]).ravel()
    lag = -np.degrees(np.angle(meas.response / lin))
    np.testing.assert_allclose(lag, np.degrees(omegas * sim.fast_dt / 2), atol=0.5)


def test_the_relay_moves_the_measured_response_less_at_larger_amplitude():
    # β·sgn(e2) adds a fixed-size square wave to u_int's rate: its share of u_ctrl falls
    # as the injection grows (describing-function gain 4β/(π a)); docs/analysis.md
    sim0 = fshv.Simulator(gains=fshv.Gains(beta=0.0), **FINE)
    lin = an.linearize(sim0)["loop_rudder"](300j)
    sim = fshv.Simulator(**FINE)  # default β = 0.05
    err = [
        abs(
            an.frequency_response(sim, "rudder", [300.0], amplitude=a, settle_s=0.5).response[0]
            / lin
            - 1
        )
        for a in (0.01, 1.0)
    ]
    assert err[0] > 0.3 and err[1] < 0.05, err


def test_textbook_margins_are_the_closed_form_values():
    s = ct.tf("s")
    # second-order plant 1/(s(s + 2)) with PD 4 + s: |L(jω)| = 1 at ω² = (√73 − 3)/2
    m = an.loop_margins((s + 4) / (s * (s + 2)))
    wgc = math.sqrt((math.sqrt(73) - 3) / 2)
    pm = 90 + math.degrees(math.atan(wgc / 4) - math.atan(wgc / 2))
    assert m["gain_crossover_rad_s"] == pytest.approx(wgc, rel=1e-6)
    assert m["phase_margin_deg"] == pytest.approx(pm, rel=1e-6)
    assert m["delay_margin_s"] == pytest.approx(math.radians(pm) / wgc, rel=1e-6)
    assert math.isinf(m["gain_margin"])
    # K/(s + 1)³: phase −180° at ω = √3 where |L| = K/8, so GM = 8/K
    m3 = an.loop_margins(4 / (s + 1) ** 3)
    assert m3["phase_crossover_rad_s"] == pytest.approx(math.sqrt(3), rel=1e-6)
    assert m3["gain_margin"] == pytest.approx(2.0, rel=1e-6)
    assert m3["gain_margin_db"] == pytest.approx(20 * math.log10(2), rel=1e-6)
    # k/s: PM 90° at ω = k, balanced disk margin α = 1/max|(S − T)/2| = 2
    mk = an.loop_margins(3 / s)
    assert mk["phase_margin_deg"] == pytest.approx(90.0)
    assert mk["delay_margin_s"] == pytest.approx(math.pi / 6)
    assert mk["disk_margin"] == pytest.approx(2.0, rel=1e-6)


def test_margins_table_both_controllers():
    t = an.margins()
    assert len(t) == 6
    assert {(r["controller"], r["loop"]) for r in t.rows} == {
        (c, l) for c in an.CONTROLLERS for l in ("rudder", "aileron", "mimo")
    }
    for r in t.rows:
        assert r["closed_loop_stable"]
        assert 0 < r["disk_margin"] < 2
        if r["loop"] != "mimo":
            assert 30 < r["phase_margin_deg"] < 180 and r["delay_margin_s"] > 0
    # the MIMO disk margin is no larger than each loop-at-a-time one
    for c in an.CONTROLLERS:
        mimo = t.row(c, "mimo")["disk_margin"]
        assert mimo <= min(t.row(c, s)["disk_margin"] for s in ("rudder", "aileron")) + 1e-9
    df = t.to_pandas()
    assert list(df.columns) == list(an._margins.COLUMNS) and len(df) == 6
    assert str(t).startswith("| controller")
    paper = an.margins(fshv.Simulator(gains=fshv.Gains.paper()))
    assert not paper.row("rise_dob", "rudder")["closed_loop_stable"]
    assert "unstable" in paper.row("rise_dob", "mimo")["note"]


def test_disk_margin_without_slycot_is_a_note_not_an_error(monkeypatch):
    def no_slycot(*a, **k):
        raise ct.ControlSlycot("can't find slycot module ab13md")

    monkeypatch.setattr(ct, "disk_margins", no_slycot)
    r = an.margins(controllers=("state_feedback",)).row("state_feedback", "mimo")
    assert math.isnan(r["disk_margin"]) and "pip install slycot" in r["note"]


def test_margins_report_lines():
    lines = an.margins_report()
    text = "\n".join(lines)
    assert lines[0].startswith("## Stability margins")
    assert "### Default gains" in text and "### Paper gains" in text
    assert text.count("| rise_dob | rudder |") == 2
    assert text.count("| state_feedback | mimo |") == 2
    assert "margins not meaningful" in text  # the paper's RISE gains are unstable


def test_figures_are_nonempty_images(tmp_path):
    sim = fshv.Simulator(gains=fshv.Gains(beta=0.0), **FINE)
    meas = an.frequency_response(sim, "rudder", [300.0, 1700.0], settle_s=0.3, periods=5)
    paths = [
        an.bode_figure(tmp_path / "bode.png", measured=[meas]),
        an.nyquist_figure(tmp_path / "nyquist.png"),
        an.step_figure(tmp_path / "step.png", course_deg=1.0, duration=15.0),
    ]
    for p in paths:
        data = pathlib.Path(p).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_bad_arguments_name_the_argument():
    sim = fshv.Simulator()
    with pytest.raises(TypeError, match="simulator"):
        an.linearize("rise_dob")
    with pytest.raises(ValueError, match="controller"):
        an.linearize(sim, controller="pid")
    with pytest.raises(ValueError, match="k1"):
        an.linearize(sim, k1=-1.0)
    with pytest.raises(TypeError, match="k1"):
        an.margins(sim, k1="4")
    with pytest.raises(TypeError, match="simulator= or gains"):
        an.time_scales(fshv.Gains(), simulator=sim)
    with pytest.raises(ValueError, match="surface"):
        an.frequency_response(sim, "keel", [10.0])
    with pytest.raises(ValueError, match=r"frequencies\[1\]"):
        an.frequency_response(sim, "rudder", [10.0, 1e5])
    with pytest.raises(ValueError, match="frequencies"):
        an.frequency_response(sim, "rudder", [])
    with pytest.raises(ValueError, match="amplitude"):
        an.frequency_response(sim, "rudder", [10.0], amplitude=0.0)
    with pytest.raises(TypeError, match="simulator"):
        an.frequency_response(None, "rudder", [10.0])
    with pytest.raises(ValueError, match="omega"):
        an.margins(sim, omega=[1.0])
    with pytest.raises(ValueError, match="model"):
        an.step_comparison(sim, model="nonlinear")
    with pytest.raises(TypeError, match="path"):
        an.nyquist_figure(3)


def test_without_python_control_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # import control now fails
    for f in (an.linearize, an.margins):
        with pytest.raises(ImportError, match=r"pip install fshv\[analysis\]"):
            f()
    assert an.time_scales()["coupled_stable"]  # numpy only


def test_margins_without_slycot_say_the_disk_margin_is_unavailable():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['slycot'] = None\n"
        "import fshv, fshv.analysis\n"
        "t = fshv.analysis.margins(fshv.Simulator(), controllers=('state_feedback',))\n"
        "print(t.row('state_feedback', 'mimo')['note'])\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "disk margin unavailable" in p.stdout and "pip install slycot" in p.stdout
