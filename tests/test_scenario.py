"""Scenario files (docs/scenarios.md): one complete set-up that round-trips through TOML
bit for bit, builds the Simulator and the batches' draws, names the key and the file of
what it refuses, and ships ``paper`` and ``realistic`` as the studies run them."""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fshv
from fshv.model.presets import SERVO_DISTURBANCE, paper_sea, perturbed_plant
from fshv.scenario import Scenario, ScenarioError
from fshv.scenario._keys import PARAMETER_UNITS, VESSEL_UNITS, exact_degrees
from fshv.studies.paper.cases import Case
from fshv.studies.paper.realistic import realistic_settings, short_crested

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def rich() -> Scenario:
    """A scenario with every optional part, and values without an exact degree."""
    pv, ps = perturbed_plant()
    sensors = fshv.Sensors.typical().replace(
        bias={"yaw_rate": -1e-3},
        faults={
            "yaw_rate": [("dropout", 10.0, 12.5), ("spike", 20.0, 20.5, 0.1)],
            "roll": [("stuck", 5.0, 6.0)],
        },
    )
    sea = fshv.SeaDistribution(
        hs=(0.5, 2.5),
        direction_deg=(0.0, 90.0),
        spectrum="jonswap",
        n_components=40,
        tp=9.5,
        gamma=2.0,
        spreading=("cos2s", (2.0, 20.0)),
        swell=fshv.SwellDistribution(
            hs=0.8, tp=(10.0, 14.0), direction_deg=200.0, relative=False, spreading=("cos2s", 8.0)
        ),
    )
    return Scenario(
        name="rich",
        description="every part — ünïcode too",
        plant_vessel=pv,
        plant_servo=ps,
        wave_geometry=fshv.WaveGeometry(d_s=1.2),
        plant_limits=fshv.FlapLimits(delta_max=(0.4, 0.3), rate_max=0.5),
        sensors=sensors,
        servo_disturbance={"bias": (10.0, -5.0), "amplitude": (1.0, 0.5), "frequency": 0.7},
        delta_max=0.4,
        u_max=(1.0, 2.0),
        estimator=fshv.Estimator.typical().replace(gate=math.inf),
        reference_wn=0.3,
        reference_zeta=0.9,
        reference_r_max=0.1,
        reference_a_max=0.04,
        slow_dt=0.02,
        fast_substeps=10,
        command_hold="ramp",
        sea=sea,
        uncertainty=fshv.Uncertainty(
            vessel=0.1, servo=0.05, servo_disturbance=(0.5, 0.2), fields={"n_delta_r": 0.3}
        ),
    )


SCENARIOS = {
    "default": Scenario(),
    "paper": Scenario.builtin("paper"),
    "realistic": Scenario.builtin("realistic"),
    "rich": rich(),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_a_scenario_round_trips_through_toml(name, tmp_path):
    """Must hold: saved, it loads back equal, field by field and bit for bit, building the
    same Simulator and draws; saved again, the same text."""
    sc = SCENARIOS[name]
    path = tmp_path / f"{name}.toml"
    sc.save(path)
    back = Scenario.load(path)
    assert back == sc
    for f in dataclasses.fields(Scenario):
        assert getattr(back, f.name) == getattr(sc, f.name), f.name
    for ctl in ("rise_dob", "state_feedback"):
        assert back.simulator(ctl) == sc.simulator(ctl)
    assert {k: v for k, v in back.draws().items()} == sc.draws()
    assert back.to_toml() == path.read_text(encoding="utf-8")
    assert Scenario.from_toml(sc.to_toml()) == sc


@settings(max_examples=200, deadline=None)
@given(
    st.floats(1e-4, 1.5),
    st.floats(1e-4, 3.0),
    st.floats(1e-5, 1.0),
    st.floats(-0.1, 0.1),
)
def test_angles_round_trip_exactly_whatever_their_value(stop, rate, turn, bias):
    sc = Scenario(
        plant_limits=fshv.FlapLimits(delta_max=(stop, stop / 2), rate_max=rate),
        delta_max=stop,
        reference_r_max=turn,
        sensors=fshv.Sensors(bias={"roll": bias}, noise={"yaw_rate": abs(bias)}),
    )
    assert Scenario.from_toml(sc.to_toml()) == sc


def test_angles_are_written_in_degrees_when_exact_else_in_radians():
    text = SCENARIOS["realistic"].to_toml()
    assert "delta_max_deg = [25.0, 15.0]" in text and "rate_max_deg_s = [30.0, 30.0]" in text
    assert "noise_deg = 0.05" in text and "r_max_deg_s = 5.0" in text
    assert exact_degrees(math.radians(15.0)) == 15.0
    x = next(x for x in np.linspace(0.1, 0.2, 1000) if exact_degrees(float(x)) is None)
    text = Scenario(delta_max=float(x)).to_toml()
    assert f"delta_max_rad = {float(x)!r}" in text
    assert Scenario.from_toml(text).delta_max == float(x)


def _leaf_keys(data, prefix=""):
    for k, v in data.items():
        if isinstance(v, dict):
            yield from _leaf_keys(v, f"{prefix}{k}.")
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                yield from _leaf_keys(item, f"{prefix}{k}[].")
        else:
            yield prefix + k


#: The keys without a unit: names, choices, counts, flags and dimensionless numbers.
UNITLESS = {
    "format", "name", "description", "kappa_r", "kappa_a", "gate", "u_max", "zeta",
    "fast_substeps", "command_hold", "spectrum", "n_components", "gamma", "scale_to_hs",
    "spreading", "relative", "vessel", "servo", "distribution", "kind", "n_delta_r",
}  # fmt: skip
UNITS = ("_m", "_s", "_kg", "_kg_m2", "_m_s", "_deg", "_deg_s", "_deg_s2", "_rad", "_rad_s")
UNITS += ("_rad_s2", "_per_s", "_n_m_rad", "_n_m_s_rad", "_n_m_s_rad3", "_n_m_s2_rad3")
UNITS += ("_samples",)


def test_every_key_with_a_unit_ends_in_it():
    keys = set(_leaf_keys(tomllib.loads(SCENARIOS["rich"].to_toml())))
    bare = {k for k in keys if not k.rsplit(".", 1)[-1].endswith(UNITS)}
    assert {k.rsplit(".", 1)[-1] for k in bare} <= UNITLESS, sorted(bare)
    for key in ("plant.flap_limits.delta_max_deg", "controllers.estimator.tau_b_s"):
        assert key in keys
    assert "sea.hs_m" in keys and "plant.sensors.yaw_rate.faults[].offset_deg_s" in keys


def test_the_unit_tables_cover_every_field():
    for cls, units in PARAMETER_UNITS.items():
        assert set(units) == {f.name for f in dataclasses.fields(cls)}, cls
    assert list(VESSEL_UNITS) == [f.name for f in dataclasses.fields(fshv.Vessel)]


# --- what it builds ------------------------------------------------------------------


def test_the_default_scenario_is_the_default_simulator():
    assert Scenario().simulator() == fshv.Simulator()
    assert Scenario().draws() == {"sea": None, "uncertainty": None, "servo_disturbance": None}
    sim = fshv.Simulator(controller="state_feedback", sensors=fshv.Sensors.typical(), u_max=1.0)
    sc = Scenario.from_simulator(sim, sea=fshv.SeaDistribution(hs=1.0))
    assert sc.simulator("state_feedback") == sim and sc.sea == fshv.SeaDistribution(hs=1.0)


def test_the_plant_equal_to_the_model_is_the_model():
    assert Scenario(plant_vessel=fshv.Vessel()).plant_vessel is None
    assert Scenario(plant_servo=fshv.Servo()) == Scenario()


def test_a_scenario_is_immutable_and_checked():
    sc = Scenario()
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.slow_dt = 0.02  # type: ignore[misc]
    with pytest.raises(ValueError, match="slow_dt"):
        Scenario(slow_dt=-1.0)
    with pytest.raises(ValueError, match="servo_disturbance"):
        Scenario(servo_disturbance=(1.0, math.nan))
    with pytest.raises(TypeError, match="sea"):
        Scenario(sea=1.5)  # type: ignore[arg-type]
    assert sc.replace(slow_dt=0.02).slow_dt == 0.02


def test_draws_are_what_monte_carlo_takes():
    """The paper scenario's batch is the batch of its parts, bit for bit."""
    sc = Scenario.builtin("paper")
    r = fshv.monte_carlo(6, 60.0, 8.0, simulator=sc.simulator(), **sc.draws(), progress=False)
    again = fshv.monte_carlo(
        6,
        60.0,
        8.0,
        simulator=Case(60.0, "perturbed").simulator("rise_dob"),
        sea=fshv.SeaDistribution(hs=1.5, direction_deg=30.0, n_components=50),
        servo_disturbance=SERVO_DISTURBANCE,
        progress=False,
    )
    for k in ("rms_heading_error_deg", "rms_roll_deg", "max_u_c_r"):
        np.testing.assert_array_equal(r.metrics[k], again.metrics[k])


# --- the builtins ----------------------------------------------------------------------


def test_the_builtins_are_what_the_presets_build(project_module):
    script = project_module("scripts/builtin_scenarios.py")
    assert Scenario.builtin_names() == sorted(script.BUILDERS) == ["paper", "realistic"]
    for name in script.BUILDERS:
        assert Scenario.builtin(name) == script.build(name), name
        shipped = ROOT / "python" / "fshv" / "scenario" / "builtin" / f"{name}.toml"
        assert shipped.read_text(encoding="utf-8") == script.build(name).to_toml(), (
            f"{name}.toml is stale: python scripts/builtin_scenarios.py --write"
        )


def test_paper_is_the_studys_perturbed_case():
    sc = Scenario.builtin("paper")
    for ctl in ("rise_dob", "state_feedback"):
        assert sc.simulator(ctl) == Case(60.0, "perturbed").simulator(ctl)
    assert sc.servo_disturbance == Case(60.0, "perturbed").servo_disturbance
    got, want = sc.single_sea(seed=1).components(), paper_sea(seed=1).components()
    for k in want:
        np.testing.assert_array_equal(got[k], want[k])
    assert sc.uncertainty is None and sc.sensors is None and sc.plant_limits is None


def test_realistic_is_the_realistic_plant_of_the_study():
    sc = Scenario.builtin("realistic")
    pv, ps = perturbed_plant()
    for ctl in ("rise_dob", "state_feedback"):
        want = fshv.Simulator(
            controller=ctl, plant_vessel=pv, plant_servo=ps, **realistic_settings()
        )
        assert sc.simulator(ctl) == want
    assert sc.plant_limits == fshv.FlapLimits.typical() and sc.sensors == fshv.Sensors.typical()
    assert sc.estimator == fshv.Estimator.typical()
    assert sc.delta_max == fshv.FlapLimits.typical().delta_max
    assert sc.sea.spreading == "cos2" and sc.sea.swell is not None
    # its one sea: the study's sea cos2-spread, and a swell at the middle of its ranges
    sea = sc.single_sea(seed=1)
    wind = short_crested(paper_sea(seed=1))
    n = wind.n_components
    for k, v in wind.components().items():
        np.testing.assert_array_equal(sea.components()[k][:n], v)
    assert len(sea) == n + sc.sea.swell.n_components
    assert sea.hs == pytest.approx(math.hypot(wind.hs, np.mean(sc.sea.swell.hs)))


def test_an_unknown_builtin_names_the_known_ones():
    with pytest.raises(ScenarioError, match="'ideal'.*paper, realistic"):
        Scenario.builtin("ideal")


# --- errors name the key and the file ---------------------------------------------------

BAD = [
    ("[plant.flap_limits]\ndelta_max_dg = 3\n", r"plant\.flap_limits\.delta_max_dg: unknown key"),
    ("[plant.flap_limits]\ndelta_max_deg = 'x'\n", r"plant\.flap_limits\.delta_max_deg: must be"),
    ("[plant.flap_limits]\ndelta_max_deg = -3\n", r"plant\.flap_limits\.delta_max_deg = -3"),
    ("[plant.vessel]\nm_kg = true\n", r"plant\.vessel\.m_kg: must be a number"),
    ("[sampling]\nslow_dt_s = 0\n", r"sampling\.slow_dt_s: invalid slow_dt = 0"),
    ("[sampling]\nfast_substeps = 2.5\n", r"sampling\.fast_substeps: must be a int"),
    ("[sea]\nhs_m = [1, 2, 3]\n", r"sea\.hs_m: must be a number or a pair"),
    ("[sea.swell]\nhs_m = 1\n", r"sea\.swell\.hs_m: a swell needs hs_m and tp_s"),
    ("[sea]\nspreading_s = 2\n", r"sea\.spreading_s: goes with"),
    ("[uncertainty.fields]\nwarp = 1\n", r"uncertainty: unknown uncertainty field"),
    ("[plant.sensors.pitch]\nnoise_deg = 1\n", r"plant\.sensors\.pitch: unknown key"),
    ("[plant.sensors.yaw]\nfaults = [{kind = 'dropout', t0_s = 1}]\n", r"faults\[0\]\.kind"),
    ("[wat]\n", r"wat: unknown key \(known here: scenario, plant"),
    ("plant = 3\n", r"plant must be a table"),
    ("[scenario]\nformat = 2\n", r"scenario\.format: is 2"),
    ("[plant.flap_limits]\ndelta_max_deg = 3\ndelta_max_rad = 0.05\n", r"give one of them"),
    ("[plant\n", r"not TOML"),
]


@pytest.mark.parametrize("text, said", BAD, ids=[b[1][:40] for b in BAD])
def test_a_bad_file_names_the_key_and_the_file(text, said, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as e:
        Scenario.load(path)
    assert str(e.value).startswith(f"{path}: "), str(e.value)
    assert re.search(said, str(e.value)), str(e.value)


def test_a_missing_file_names_it(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(FileNotFoundError, match=re.escape(repr(str(path)))):
        Scenario.load(path)


def test_a_hand_written_file_takes_the_defaults_of_what_it_leaves_out():
    sc = Scenario.from_toml(
        "[plant.flap_limits]\ndelta_max_deg = 20\n[controllers.estimator]\n[sea]\nhs_m = [1, 2]\n"
    )
    assert sc.plant_limits == fshv.FlapLimits(delta_max=math.radians(20.0))
    assert sc.estimator == fshv.Estimator() and sc.sensors is None
    assert sc.sea == fshv.SeaDistribution(hs=(1.0, 2.0))
    assert sc.replace(plant_limits=None, estimator=None, sea=None) == Scenario()


def test_the_docs_example_file_loads():
    """docs/scenarios.md's hand-written file is a scenario, and what it says it is."""
    text = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```toml\n(.*?)^```", text, flags=re.S | re.M)
    assert len(blocks) == 1
    sc = Scenario.from_toml(blocks[0], "docs/scenarios.md")
    assert sc.name == "rough" and sc.sea.spreading == ("cos2s", (2.0, 20.0))
    assert sc.plant_limits.delta_max == fshv.FlapLimits.typical().delta_max
    assert sc.sensors.faults["yaw_rate"] == (("dropout", 20.0, 22.0),)
    assert sc.uncertainty == fshv.Uncertainty() and sc.command_hold == "ramp"


def test_summary_says_each_part():
    text = Scenario.builtin("realistic").summary()
    assert text.startswith("scenario realistic: ")
    for part in ("plant:", "controllers:", "sampling:", "sea:", "plant uncertainty:"):
        assert f"\n  {part}" in text
    assert "stops 25/15°" in text and "estimator τ_b 1 s" in text and "swell Hs 0.5–1 m" in text
    assert "calm water" in Scenario().summary()


def test_the_toml_libraries_are_core_dependencies():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert "tomli>=1.1; python_version < '3.11'" in deps
    assert any(d.startswith("tomli-w") for d in deps)
