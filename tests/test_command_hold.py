"""command_hold (MODEL.md §15): zoh is today's loop, the ramp removes the hold's u_c spikes."""

import pickle

import numpy as np
import pytest

import fshv
from fshv.model.presets import SERVO_DISTURBANCE, paper_sea, perturbed_plant

T_F = 0.0005  # the default T_f, kept while T_s changes


def _sim(controller="rise_dob", slow_dt=0.01, hold="zoh"):
    pv, ps = perturbed_plant()
    m = round(slow_dt / T_F)
    return fshv.Simulator(
        controller=controller,
        slow_dt=slow_dt,
        fast_substeps=m,
        plant_vessel=pv,
        plant_servo=ps,
        command_hold=hold,
    )


def _max_u_c_r(sim):
    r = sim.run(60.0, 60.0, sea=paper_sea(), servo_disturbance=SERVO_DISTURBANCE)
    assert not r.diverged
    return r.metrics()["max_u_c_r"]


def test_zoh_is_the_default_and_bitwise_the_same():
    sea = fshv.Sea(hs=1.5, n_components=20, seed=3)
    a = fshv.Simulator().run(30.0, 3.0, sea=sea, fast_log=True)
    b = fshv.Simulator(command_hold="zoh").run(30.0, 3.0, sea=sea, fast_log=True)
    np.testing.assert_array_equal(a.fast.u_c, b.fast.u_c)
    np.testing.assert_array_equal(a.yaw, b.yaw)
    assert fshv.Simulator().command_hold == "zoh"
    assert "command_hold" not in repr(fshv.Simulator())
    assert "command_hold='ramp'" in repr(fshv.Simulator(command_hold="ramp"))


def test_ramp_starts_as_the_hold_then_differs_and_logs_the_same_columns():
    sea = fshv.Sea(hs=1.5, n_components=20, seed=3)
    z = fshv.Simulator().run(30.0, 3.0, sea=sea, fast_log=True)
    r = fshv.Simulator(command_hold="ramp").run(30.0, 3.0, sea=sea, fast_log=True)
    m = fshv.Simulator().fast_substeps
    # first tick: δ_cmd,−1 := δ_cmd,0, so the ramp is the hold; causal: nothing earlier moves
    np.testing.assert_array_equal(r.fast.u_c[:m], z.fast.u_c[:m])
    np.testing.assert_array_equal(r.delta_cmd[:2], z.delta_cmd[:2])
    assert not np.array_equal(r.fast.u_c[m:], z.fast.u_c[m:])
    # the logged u_c is the tick's first substep's
    np.testing.assert_array_equal(r.u_c, r.fast.u_c[::m])
    assert r.metrics()["max_u_c_r"] < z.metrics()["max_u_c_r"]
    ramp = fshv.Simulator().replace(command_hold="ramp")
    assert ramp.command_hold == "ramp" and pickle.loads(pickle.dumps(ramp)) == ramp


@pytest.mark.parametrize("bad", ["ZOH", "linear", ""])
def test_bad_hold_names_the_value(bad):
    with pytest.raises(ValueError, match=f'command_hold = "{bad}" is unknown: use "zoh" or "ramp"'):
        fshv.Simulator(command_hold=bad)
    with pytest.raises(TypeError, match="command_hold must be a str"):
        fshv.Simulator(command_hold=1)


def test_section_15_the_hold_makes_the_u_c_peaks():
    # MODEL.md §15 on the paper's perturbed 60° case: max |u_c| (rudder) of rise_dob
    # 1.64 → 0.73 from T_s = 10 ms to 1 ms at the same T_f; the ramp lowers it at 10 ms
    zoh10, zoh1 = _max_u_c_r(_sim(slow_dt=0.01)), _max_u_c_r(_sim(slow_dt=0.001))
    ramp10 = _max_u_c_r(_sim(slow_dt=0.01, hold="ramp"))
    assert zoh1 < zoh10 and ramp10 < zoh10
    assert zoh10 == pytest.approx(1.64, abs=0.05) and zoh1 == pytest.approx(0.73, abs=0.05)
    assert ramp10 < 1.1 * zoh1  # the ramp at 10 ms about as smooth as the hold at 1 ms
    sf10 = _max_u_c_r(_sim("state_feedback", 0.01))
    sf1 = _max_u_c_r(_sim("state_feedback", 0.001))
    assert sf10 == pytest.approx(0.89, abs=0.05) and sf1 == pytest.approx(0.55, abs=0.05)
    assert _max_u_c_r(_sim("state_feedback", 0.01, "ramp")) < sf10
