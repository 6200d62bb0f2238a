"""The ``fshv`` command line (docs/cli.md): ``--version``, one vocabulary of options across
the commands (each shared flag reads the same everywhere, every flag of release 0.1 still
parses, an old spelling to the same value), every default in ``--help``, and exit code 2
with a one-line message naming the flag for a usage error, found by argparse or after."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

import fshv
from fshv.cli import _common, app, main

COMMANDS = [
    ["demo"],
    ["paper"],
    ["montecarlo"],
    ["compare"],
    ["tune"],
    ["operability"],
    ["study", "fair"],
    ["study", "koyama"],
    ["hil"],
]
IDS = [" ".join(c) for c in COMMANDS]

#: Every option of every command before the vocabulary was unified, with a value to give
#: it (None: a flag): they must all keep parsing.
FLAGS_BEFORE = {
    "demo": "--out x.png --course 30 --duration 5 --hs 1 --seed 2 --realistic",
    "paper": "--out d --duration 5 --seed 2 --no-progress --seeds 3 --sampling-seeds 4",
    "montecarlo": "--runs 3 --course 30 --duration 5 --hs 1:2 --direction 0:90 "
    "--n-components 5 --spectrum jonswap --uncertainty 0.1 --servo-uncertainty 0.05 "
    "--servo-bias 10,-5 --controller state_feedback --compare --seed 2 --workers 1 "
    "--chunk-size 2 --plot mc.png --no-progress --store st",
    "tune": "--controller state_feedback --trials 3 --out t.json --objective p95:rms_roll_deg "
    "--constraint p95:max_delta_r_deg=25 --gains kp_sf --sampler tpe --state s.json "
    "--runs 3 --course 30 --duration 5 --n-components 5 --spectrum ittc --uncertainty 0.1 "
    "--servo-uncertainty 0.05 --seed 2 --workers 1 --plot t.png --no-progress --hs 1:2 "
    "--direction 0:90",
    "compare": "--a state_feedback --b rise_dob --metrics rms_roll_deg --n-boot 200 --runs 3 "
    "--course 30 --duration 5 --n-components 5 --spectrum ittc --uncertainty 0.1 "
    "--servo-uncertainty 0.05 --seed 2 --workers 1 --plot c.png --no-progress --hs 1 "
    "--direction 45",
    "operability": "--controller state_feedback --hs 1,2 --headings 0,90 "
    "--criterion rms_roll_deg=1 --runs 3 --course 30 --duration 5 --n-components 5 "
    "--spectrum ittc --uncertainty 0.1 --servo-uncertainty 0.05 --seed 2 --workers 1 "
    "--plot o.png --no-progress",
    "study koyama": "--trials 3 --runs 3 --duration 5 --course 30 --compare-runs 4 --seed 2 "
    "--even-search --workers 1 --out f.md --no-progress",
    "hil": "--listen 127.0.0.1:9 --rate slow --realtime --duration 5 "
    "--controller state_feedback --sensors typical --command-hold ramp --noise-seed 3 "
    "--hs 1 --direction 45 --seed 2 --servo-bias 1 --command-timeout 2 --hello-timeout 3",
}
#: The defaults before: a command without a flag runs as it did.
DEFAULTS_BEFORE = {
    "demo": dict(plot="fshv_demo.png", course=60.0, duration=60.0, hs=1.5, seed=1),
    "paper": dict(out="paper", duration=60.0, seed=1, seeds=200, sampling_seeds=10),
    "montecarlo": dict(
        runs=1000,
        course=60.0,
        duration=60.0,
        hs=(0.5, 2.5),
        direction=(0.0, 360.0),
        n_components=50,
        spectrum="ittc",
        uncertainty=0.2,
        servo_uncertainty=0.1,
        servo_bias=None,
        compare=False,
        seed=0,
        workers=None,
        chunk_size=None,
        plot=None,
        no_progress=False,
        store=None,
    ),
    "tune": dict(trials=100, out="tuned.json", objective=None, constraint=[], runs=64, seed=0),
    "compare": dict(metrics=None, n_boot=9999, runs=200, course=60.0, hs=(0.5, 2.5)),
    "operability": dict(hs=[0.5, 1.0, 1.5, 2.0, 2.5], runs=16, course=0.0, criterion=[]),
    "study koyama": dict(trials=100, runs=64, compare_runs=200, seed=0, out="fair.md"),
    "study fair": dict(budget="default", seed=0, out="fair"),
    "hil": dict(listen="127.0.0.1:0", rate="fast", duration=60.0, hs=0.0, direction=30.0, seed=1),
}
#: Flags whose help names what they count or seed per command; the others read the same
#: in every command that has them.
PER_COMMAND = {"--runs", "--trials", "--seed", "--out", "--hs", "--direction"}


def parse(argv):
    return app.parser().parse_args(argv)


def options(command, capsys):
    """``fshv COMMAND --help`` as {option: its help, on one line}."""
    assert main([*command, "--help"]) == 0
    text = capsys.readouterr().out
    body = text.split("options:\n", 1)[1]
    entries, current = {}, None
    for line in body.splitlines():
        m = re.match(r"^  (-[^\s,]+)", line)
        if m:
            current = m.group(1)
            entries[current] = line.strip()
        elif current and line.strip():
            entries[current] += " " + line.strip()
    entries.pop("-h")
    return entries


def without_default(text):
    return " ".join(re.sub(r" \(default: [^)]*\)", "", text).split())


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"fshv {fshv.__version__}\n"
    p = subprocess.run(
        [sys.executable, "-m", "fshv.cli", "--version"], capture_output=True, text=True
    )
    assert p.returncode == 0 and p.stdout == f"fshv {fshv.__version__}\n"


@pytest.mark.parametrize("command", COMMANDS, ids=IDS)
def test_help_shows_every_default(command, capsys):
    entries = options(command, capsys)
    assert entries
    for flag, text in entries.items():
        assert "(default" in text or "default:" in text, (flag, text)


def test_the_top_help_lists_the_commands_and_exit_codes(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "--version" in out and "130 Ctrl-C" in out
    for c in ("demo", "paper", "montecarlo", "compare", "tune", "operability", "study", "hil"):
        assert c in out


def test_a_shared_flag_reads_the_same_in_every_command(capsys):
    seen = {}
    for command in COMMANDS:
        for flag, text in options(command, capsys).items():
            seen.setdefault(flag, {})[" ".join(command)] = without_default(text)
    shared = {f: by for f, by in seen.items() if len(by) > 1 and f not in PER_COMMAND}
    assert {"--duration", "--course", "--workers", "--no-progress", "--plot"} <= set(shared)
    assert {"--controller", "--servo-bias", "--uncertainty", "--n-components"} <= set(shared)
    for flag, by in shared.items():
        assert len(set(by.values())) == 1, (flag, by)
    # the per-command ones share their metavar and say what they count or seed
    assert {t.split()[1] for t in seen["--runs"].values()} == {"N"}
    assert all("runs per" in t for t in seen["--runs"].values())
    assert all("seed of the" in t for t in seen["--seed"].values())
    assert all("significant wave height" in t for t in seen["--hs"].values())


@pytest.mark.parametrize("command", sorted(FLAGS_BEFORE))
def test_every_flag_of_before_still_parses(command):
    for flag in re.findall(r"--[\w-]+(?: [^-\s][^\s]*)?", FLAGS_BEFORE[command]):
        parse([*command.split(), *flag.split()])
    parse([*command.split(), *FLAGS_BEFORE[command].split()])
    if command == "hil":
        parse(["hil", "--free"])


@pytest.mark.parametrize("command", sorted(DEFAULTS_BEFORE))
def test_the_defaults_are_those_of_before(command):
    a = parse(command.split())
    for dest, value in DEFAULTS_BEFORE[command].items():
        assert getattr(a, dest) == value, dest


def test_a_controller_is_the_same_option_everywhere():
    for argv in (["montecarlo"], ["tune"], ["operability"], ["hil"]):
        assert parse(argv).controller == fshv.Simulator(controller="rise_dob")
        a = parse([*argv, "--controller", "state_feedback"])
        assert a.controller == fshv.Simulator(controller="state_feedback")
    a = parse(["compare"])
    assert (a.a.controller, a.b.controller) == ("rise_dob", "state_feedback")


def test_an_old_spelling_parses_to_the_new_value_and_is_hidden(capsys):
    app.parser()  # registers the old spellings
    assert _common.OLD_SPELLINGS == {"fshv demo": {"--out": "--plot"}}
    for prog, spellings in _common.OLD_SPELLINGS.items():
        command = prog.split()[1:]
        help_text = options(command, capsys)
        for old, new in spellings.items():
            assert old not in help_text and new in help_text
            assert vars(parse([*command, old, "a.png"])) == vars(parse([*command, new, "a.png"]))
    assert parse(["demo", "--out", "a.png"]).plot == "a.png"


@pytest.mark.parametrize("command", COMMANDS, ids=IDS)
def test_a_bad_flag_and_a_bad_type_exit_2(command, capsys):
    assert main([*command, "--warp", "1"]) == 2
    assert "unrecognized arguments: --warp" in capsys.readouterr().err
    # study fair has no duration (its suite has them): its seed's type, then
    flag, kind = ("--seed", "int") if command == ["study", "fair"] else ("--duration", "float")
    assert main([*command, flag, "soon"]) == 2
    err = capsys.readouterr().err
    assert f"error: argument {flag}: invalid {kind} value: 'soon'" in err
    assert "Traceback" not in err


#: A value that parses but the command refuses: (argv, the flag and value in the message).
BAD_VALUES = [
    (["demo", "--hs", "-1"], "--hs", "hs = -1"),
    (["demo", "--seed", "-1"], "--seed", "seed = -1"),
    (["paper", "--duration", "-1"], "--duration", "duration = -1"),
    (["paper", "--seeds", "-1"], "--seeds", "seeds = -1"),
    (["montecarlo", "--runs", "-1"], "--runs", "n_runs = -1"),
    (["montecarlo", "--runs", "2", "--hs", "3:1"], "--hs", "sea.hs (high) = 1"),
    (["montecarlo", "--runs", "2", "--uncertainty", "2"], "--uncertainty", "= 2"),
    (["montecarlo", "--runs", "2", "--servo-uncertainty", "2"], "--servo-uncertainty", "= 2"),
    (["montecarlo", "--runs", "2", "--workers", "0"], "--workers", "workers = 0"),
    (["compare", "--runs", "2", "--duration", "-1"], "--duration", "duration = -1"),
    (["compare", "--runs", "2", "--n-boot", "0"], "--n-boot", "n_boot = 0"),
    (["tune", "--trials", "0", "--runs", "2"], "--trials", "trials = 0"),
    (["operability", "--hs", "-1", "--runs", "1"], "--hs", "hs entry -1"),
    (["operability", "--headings", "nan", "--runs", "1"], "--headings", "entry nan"),
    (["study", "koyama", "--runs", "0"], "--runs", "n_runs = 0"),
    (["study", "koyama", "--seed", "-1"], "--seed", "seed = -1"),
    (["hil", "--hs", "-1"], "--hs", "hs = -1"),
    (["hil", "--noise-seed", "-1", "--hello-timeout", "0.1"], "--noise-seed", "seed = -1"),
    (["hil", "--command-timeout", "-1"], "--command-timeout", "command_timeout = -1"),
]


@pytest.mark.parametrize("argv, flag, said", BAD_VALUES, ids=[" ".join(b[0]) for b in BAD_VALUES])
def test_a_bad_value_exits_2_with_one_line_naming_the_flag(argv, flag, said, capsys, tmp_path):
    n = 2 if argv[0] == "study" else 1
    extra = [] if argv[0] in ("demo", "hil") else ["--no-progress"]
    out = ["--out", str(tmp_path / "out")] if argv[0] in ("paper", "tune", "study") else []
    assert main([*argv, *extra, *out]) == 2
    err = capsys.readouterr().err
    prog = "fshv " + " ".join(argv[:n])
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"{prog}: error: argument {flag}: ") and said in err, err
    assert not (tmp_path / "out").exists()


def test_a_bad_value_in_a_subprocess_exits_2_without_a_traceback():
    p = subprocess.run(
        [sys.executable, "-m", "fshv.cli", "hil", "--hs", "-1"], capture_output=True, text=True
    )
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == (
        "fshv hil: error: argument --hs: invalid hs = -1: must be finite, >= 0 and <= 100 (m)\n"
    )


def test_main_returns_the_code_instead_of_raising_system_exit(capsys):
    assert main([]) == 2
    assert "required: COMMAND" in capsys.readouterr().err
    assert main(["demo", "--help"]) == 0
    assert main(["compare", "--a", "pid"]) == 2
    assert "unknown controller 'pid'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "message, flag",
    [
        ("invalid n_runs = 0: must be an integer >= 1", "--runs"),
        ("invalid sea.hs (high) = 1: must be finite", "--hs"),
        ("invalid servo_disturbance.bias[0] = NaN: must be finite", "--servo-bias"),
        ("invalid uncertainty.u0 = 2: must be < 1", "--uncertainty"),
        ("invalid uncertainty.b2_a = 2: must be < 1", "--servo-uncertainty"),
        ("invalid wave_heading_deg entry nan: must be finite", "--headings"),
        ("invalid fresh_seed = -1", None),
        ("unknown metric 'warp'", None),
    ],
)
def test_an_api_message_names_its_flag(message, flag):
    assert _common.flag_of(message) == flag
    assert _common.flag_of("invalid seed = -1", {"seed": "--noise-seed"}) == "--noise-seed"


def test_the_0_1_names_of_the_cli_and_hil_modules_still_import():
    from fshv.cli import SAMPLING_SEEDS, demo, montecarlo
    from fshv.hil import Address

    assert callable(demo) and callable(montecarlo) and SAMPLING_SEEDS > 0
    assert Address is fshv.hil.server.Address


def test_a_port_out_of_range_is_a_usage_error_naming_listen(capsys):
    assert main(["hil", "--listen", "127.0.0.1:99999"]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]  # after argparse's usage
    assert last.startswith("fshv hil: error: argument --listen") and "99999" in last, last


@pytest.mark.parametrize(
    "study, module, function",
    [
        ("koyama", "fshv.studies.fair", "fair_study"),
        ("fair", "fshv.studies.fair_pareto", "fair_pareto"),
    ],
)
def test_a_study_without_feasible_gains_is_a_failed_goal(
    monkeypatch, capsys, study, module, function
):
    """Exit 1, as fshv tune's: the command ran, its goal failed (2 is a usage error)."""
    import importlib

    import fshv.studies.fair as fair

    def none_feasible(*a, **k):
        raise fair.NoFeasibleGains("no feasible gains for rise_dob: relax the constraints")

    monkeypatch.setattr(importlib.import_module(module), function, none_feasible)
    assert main(["study", study, "--no-progress"]) == 1
    assert "no feasible gains" in capsys.readouterr().err
