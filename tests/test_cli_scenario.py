"""``--scenario NAME|FILE`` on every command (docs/scenarios.md, docs/cli.md): the
Simulator and the draws a command builds are those of ``Scenario.simulator`` and
``Scenario.draws``; the flags given override the file; without ``--scenario`` a command
builds what it always built; ``--save-scenario`` writes the effective scenario."""

from __future__ import annotations

import numpy as np
import pytest

import fshv
import fshv.batch.montecarlo as mc
import fshv.hil.server as hil_server
from fshv._util.checks import draw_spec
from fshv.cli import app, main
from fshv.scenario import Scenario
from fshv.stats.operability import wave_direction_deg

pytest.importorskip("optuna")  # tune and study fair


def custom() -> Scenario:
    """Not a builtin: the realistic plant drawn over a range, with plant uncertainty."""
    r = Scenario.builtin("realistic")
    return r.replace(
        name="custom",
        command_hold="ramp",
        sea=r.sea.replace(hs=(1.0, 2.0), direction_deg=(0.0, 90.0)),
        uncertainty=fshv.Uncertainty(vessel=0.1, servo=0.05),
    )


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "custom.toml"
    custom().save(path)
    return path


@pytest.fixture
def batches(monkeypatch):
    """Every batch spec a command runs (each chunk's), in order."""
    specs = []
    real = mc.run_chunk

    def spy(spec, start, stop, workers=1):
        specs.append(spec)
        return real(spec, start, stop, workers)

    monkeypatch.setattr(mc, "run_chunk", spy)
    return specs


def _draws(sc: Scenario, **sea_changes):
    """``sc.draws()`` as a batch spec holds them."""
    sea = sc.sea.replace(**sea_changes) if sea_changes else sc.sea
    return draw_spec(sea, sc.uncertainty, sc.servo_disturbance)


#: Each batch command at its smallest, and the controllers its batches run, in order.
BATCH_COMMANDS = {
    "montecarlo": (["montecarlo", "--runs", "2"], ["rise_dob"]),
    "compare": (["compare", "--runs", "2", "--n-boot", "100"], ["rise_dob", "state_feedback"]),
    "tune": (["tune", "--trials", "1", "--runs", "2"], ["rise_dob"]),
    "operability": (["operability", "--runs", "2", "--hs", "1", "--headings", "90"], ["rise_dob"]),
    "study koyama": (
        ["study", "koyama", "--trials", "1", "--runs", "2", "--compare-runs", "2"],
        ["rise_dob", "state_feedback"],
    ),
}


def _out(argv, tmp_path):
    if argv[0] in ("tune", "study"):
        return ["--out", str(tmp_path / "out")]
    return []


@pytest.mark.parametrize("command", sorted(BATCH_COMMANDS))
def test_the_scenario_reaches_each_batch_command(command, scenario_file, batches, tmp_path):
    """Must hold: the Simulator each batch runs is ``Scenario.simulator``'s (the spec holds
    its configuration: equal configurations are equal Simulators), and the draws are
    ``Scenario.draws``'s."""
    argv, controllers = BATCH_COMMANDS[command]
    code = main(
        [*argv, "--duration", "1", "--no-progress", "--scenario", str(scenario_file)]
        + _out(argv, tmp_path)
    )
    assert code == 0
    sc = Scenario.load(scenario_file)
    assert sc == custom()
    configs = []
    for spec in batches:  # one config per batch, in order (a batch may be several chunks)
        if not configs or spec["config"] != configs[-1]:
            configs.append(spec["config"])
    assert {c["controller"] for c in configs} == set(controllers)
    for ctl in controllers:  # the first batch of each controller: its stock gains
        first = next(c for c in configs if c["controller"] == ctl)
        assert fshv.Simulator(**_simulator_args(first)) == sc.simulator(ctl)
    changes = {}
    if command == "operability":
        changes = dict(hs=1.0, direction_deg=wave_direction_deg(0.0, 90.0))
    for spec in batches:
        assert {k: spec[k] for k in ("sea", "uncertainty", "servo_disturbance")} == _draws(
            sc, **changes
        )
    if command == "study koyama":  # the result names the scenario and quotes it
        text = (tmp_path / "out").read_text(encoding="utf-8")
        assert f"--scenario {scenario_file}" in text and "scenario custom: " in text


def _simulator_args(config):
    """A Simulator's arguments from its plain configuration."""
    kinds = {
        "vessel": fshv.Vessel,
        "plant_vessel": fshv.Vessel,
        "servo": fshv.Servo,
        "plant_servo": fshv.Servo,
        "gains": fshv.Gains,
        "wave_geometry": fshv.WaveGeometry,
        "plant_limits": fshv.FlapLimits,
        "sensors": fshv.Sensors,
        "estimator": fshv.Estimator,
    }
    return {k: (kinds[k](**v) if k in kinds and v is not None else v) for k, v in config.items()}


def test_the_scenario_reaches_demo(scenario_file, monkeypatch, tmp_path):
    runs = []
    real = fshv.Simulator.run

    def spy(self, course_deg, duration, sea=None, servo_disturbance=(0.0, 0.0), **kw):
        runs.append((self, sea, servo_disturbance))
        return real(self, course_deg, duration, sea, servo_disturbance, **kw)

    monkeypatch.setattr(fshv.Simulator, "run", spy)
    argv = ["demo", "--duration", "1", "--seed", "3", "--plot", str(tmp_path / "d.png")]
    assert main([*argv, "--scenario", str(scenario_file)]) == 0
    sc = custom()
    assert [r[0] for r in runs] == [sc.simulator("rise_dob"), sc.simulator("state_feedback")]
    want = sc.single_sea(3).components()
    for _, sea, dist in runs:
        assert dist == sc.servo_disturbance
        for k, v in want.items():
            np.testing.assert_array_equal(sea.components()[k], v)


class FakeServer:
    """Records what ``fshv hil`` serves, serves nothing."""

    seen: dict = {}

    def __init__(self, simulator, duration, **kw):
        FakeServer.seen = dict(simulator=simulator, duration=duration, **kw)
        self.address = ("127.0.0.1", 1)

    def serve(self):
        counters = dict.fromkeys(
            ("applied", "held", "late", "lost", "duplicate", "out_of_order", "wrong_kind"), 0
        )
        timing = dict(p50_s=0.0, p99_s=0.0, max_s=0.0, deadline_misses=0, elapsed_s=0.0)
        return dict(
            steps=0, client=None, stopped="x", counters={**counters, "malformed": 0}, timing=timing
        )


def test_the_scenario_reaches_hil(scenario_file, monkeypatch):
    monkeypatch.setattr(hil_server, "PlantServer", FakeServer)
    argv = ["hil", "--controller", "state_feedback", "--seed", "4"]
    assert main([*argv, "--scenario", str(scenario_file)]) == 0
    sc, seen = custom(), FakeServer.seen
    assert seen["simulator"] == sc.simulator("state_feedback")
    assert seen["servo_disturbance"] == sc.servo_disturbance
    want = sc.single_sea(4).components()
    for k, v in want.items():
        np.testing.assert_array_equal(seen["sea"].components()[k], v)
    # the flags given override it
    argv += ["--sensors", "none", "--command-hold", "zoh", "--hs", "0.5", "--servo-bias", "1,2"]
    assert main([*argv, "--scenario", "paper"]) == 0
    seen = FakeServer.seen
    paper = Scenario.builtin("paper")
    assert seen["simulator"] == paper.simulator("state_feedback")  # paper has no sensors
    assert seen["sea"].hs == 0.5 and seen["servo_disturbance"] == (1.0, 2.0)
    # without --scenario: what it served before
    assert main(["hil", "--sensors", "typical", "--hs", "1"]) == 0
    seen = FakeServer.seen
    assert seen["simulator"] == fshv.Simulator(sensors=fshv.Sensors.typical())
    want = fshv.Sea(1.0, direction_deg=30.0, n_components=50, seed=1).components()
    for k, v in want.items():
        np.testing.assert_array_equal(seen["sea"].components()[k], v)
    assert seen["servo_disturbance"] is None


def test_the_flags_given_override_the_file(scenario_file, batches, capsys):
    argv = ["montecarlo", "--runs", "2", "--duration", "1", "--no-progress"]
    argv += ["--scenario", str(scenario_file), "--hs", "2.5", "--uncertainty", "0.3"]
    argv += ["--servo-bias", "1,2", "--controller", "state_feedback"]
    assert main(argv) == 0
    sc = custom()
    spec = batches[0]
    assert spec["sea"] == sc.sea.replace(hs=2.5).to_dict()  # its spreading and swell kept
    assert spec["uncertainty"] == fshv.Uncertainty(vessel=0.3, servo=0.05).to_dict()
    assert spec["servo_disturbance"] == (1.0, 2.0)
    assert spec["config"] == sc.simulator("state_feedback").config()
    out = capsys.readouterr().out
    assert "scenario custom" in out and "Hs 2.5 m" in out  # the effective scenario, printed


def test_without_a_scenario_each_command_builds_what_it_built(batches):
    assert main(["montecarlo", "--runs", "2", "--duration", "1", "--no-progress"]) == 0
    spec = batches[0]
    assert spec["config"] == fshv.Simulator().config()
    assert spec["sea"] == fshv.SeaDistribution(hs=(0.5, 2.5)).to_dict()
    assert spec["uncertainty"] == fshv.Uncertainty().to_dict()
    assert spec["servo_disturbance"] is None
    batches.clear()
    argv = ["operability", "--runs", "2", "--duration", "1", "--hs", "1", "--headings", "90"]
    assert main([*argv, "--spectrum", "jonswap", "--no-progress"]) == 0
    want = fshv.SeaDistribution(
        hs=1.0, direction_deg=wave_direction_deg(0.0, 90.0), spectrum="jonswap", n_components=50
    )
    assert batches[0]["sea"] == want.to_dict()


def test_save_scenario_writes_the_effective_scenario(tmp_path, batches, capsys):
    path = tmp_path / "eff.toml"
    argv = ["montecarlo", "--runs", "2", "--duration", "1", "--no-progress"]
    assert main([*argv, "--scenario", "paper", "--hs", "2", "--save-scenario", str(path)]) == 0
    paper = Scenario.builtin("paper")
    assert Scenario.load(path) == paper.replace(sea=paper.sea.replace(hs=2.0))
    assert f"scenario written to {path}" in capsys.readouterr().out
    # without --scenario: the command's own set-up, its flags in it
    assert main([*argv, "--save-scenario", str(path)]) == 0
    saved = Scenario.load(path)
    assert (
        saved.sea == fshv.SeaDistribution(hs=(0.5, 2.5)) and saved.uncertainty == fshv.Uncertainty()
    )


def test_demo_without_a_scenario_is_the_paper_scenario(monkeypatch, tmp_path, capsys):
    sims = []
    real = fshv.Simulator.run
    monkeypatch.setattr(
        fshv.Simulator, "run", lambda self, *a, **k: sims.append(self) or real(self, *a, **k)
    )
    argv = ["demo", "--duration", "1", "--plot", str(tmp_path / "d.png")]
    assert main(argv) == 0
    plain = capsys.readouterr().out
    assert main([*argv, "--scenario", "paper"]) == 0
    assert sims[:2] == sims[2:]
    table = [ln for ln in plain.splitlines() if ln.startswith("rms_")]
    assert table == [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("rms_")]
    assert "perturbed plant and servo bias d2 = (10.0, -5.0)" in plain


@pytest.mark.parametrize(
    "argv, said",
    [
        (["demo", "--realistic", "--scenario", "paper"], "--realistic compares its own"),
        (["montecarlo", "--scenario", "nope"], "no builtin scenario or file 'nope'"),
        (["compare", "--scenario", "BAD"], "plant.flap_limits.delta_max_dg: unknown key"),
        (["montecarlo", "--scenario", "paper", "--hs", "3:1"], "sea.hs (high) = 1"),
        (["hil", "--scenario", "realistic", "--hs", "-1", "--hello-timeout", "0.1"], "hs = -1"),
    ],
)
def test_a_bad_scenario_is_a_usage_error(argv, said, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant.flap_limits]\ndelta_max_dg = 3\n", encoding="utf-8")
    argv = [str(bad) if x == "BAD" else x for x in argv]
    assert main([*argv, "--no-progress"] if argv[0] in ("montecarlo", "compare") else argv) == 2
    err = capsys.readouterr().err
    assert said in err and "Traceback" not in err and err.count("\n") == 1, err
    if "BAD" in argv or str(bad) in argv:
        assert str(bad) in err


def test_the_given_options_are_those_on_the_command_line():
    got = app.given_options(["montecarlo", "--scenario", "paper", "--hs", "2", "--compare"])
    assert got == {"cmd", "scenario", "hs", "compare"}
    assert app.given_options(["study", "koyama", "--trials", "3"]) == {"cmd", "study", "trials"}


def test_every_command_takes_a_scenario():
    for command in (["demo"], ["montecarlo"], ["compare"], ["tune"], ["operability"], ["hil"]):
        a = app.parser().parse_args([*command, "--scenario", "paper", "--save-scenario", "x"])
        assert (a.scenario, a.save_scenario) == ("paper", "x")
    for study in ("fair", "koyama"):
        a = app.parser().parse_args(["study", study, "--scenario", "realistic"])
        assert a.scenario == "realistic"
