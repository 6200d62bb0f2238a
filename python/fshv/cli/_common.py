"""What the command groups share: the argparse types (from :mod:`fshv.cli._types`), the
help formatter that shows every default, one ``add_*`` helper per shared option (the same
flag name, type and help in every command; docs/cli.md lists them), and the usage errors
found after parsing (exit code 2, the flag named)."""

from __future__ import annotations

import argparse
import re
from contextlib import contextmanager
from typing import Any, Dict, Iterator, Optional

from ._types import CONTROLLERS, cli_floats, cli_pair, cli_range, controller_spec

#: Old spelling → the flag that replaced it, per command (``fshv COMMAND``): still
#: accepted, hidden from ``--help`` (:func:`add_old_spelling`).
OLD_SPELLINGS: Dict[str, Dict[str, str]] = {}
#: The API parameter a validation message starts with (``invalid NAME = VALUE: ...``) →
#: the flag that sets it: a usage error found after parsing names the flag.
PARAM_FLAGS: Dict[str, str] = {
    "n_runs": "--runs",
    "course_deg": "--course",
    "duration": "--duration",
    "hs": "--hs",
    "sea.hs": "--hs",
    "direction_deg": "--direction",
    "sea.direction_deg": "--direction",
    "n_components": "--n-components",
    "sea.n_components": "--n-components",
    "spectrum": "--spectrum",
    "sea.spectrum": "--spectrum",
    "seed": "--seed",
    "workers": "--workers",
    "chunk_size": "--chunk-size",
    "n_boot": "--n-boot",
    "trials": "--trials",
    "compare_runs": "--compare-runs",
    "seeds": "--seeds",
    "sampling_seeds": "--sampling-seeds",
    "command_timeout": "--command-timeout",
    "hello_timeout": "--hello-timeout",
    "wave_heading_deg": "--headings",
    "servo_disturbance": "--servo-bias",
    "servo_disturbance.bias": "--servo-bias",
}
_SERVO_FIELDS = ("a2", "b2")
_INVALID = re.compile(r"invalid (?P<name>[A-Za-z_][\w.]*)")


class UsageError(ValueError):
    """A bad option value found after parsing: :func:`fshv.cli.main` prints
    ``fshv COMMAND: error: argument FLAG: MESSAGE`` and returns 2.

    Parameters
    ----------
    message : str
        What is wrong, with the value.
    flag : str, optional
        The option it came from (None: the message names it).
    """

    def __init__(self, message: str, flag: Optional[str] = None) -> None:
        super().__init__(message)
        self.flag = flag


def flag_of(message: str, names: Optional[Dict[str, str]] = None) -> Optional[str]:
    """The flag a validation message of the API is about, or None.

    Parameters
    ----------
    message : str
        ``invalid NAME = VALUE: ...`` (``NAME (high)``, ``NAME[0]``, ``NAME entry VALUE``).
    names : dict, optional
        API name → flag, before :data:`PARAM_FLAGS` (a command whose two options reach two
        ``seed`` parameters).

    Returns
    -------
    str or None
        ``--runs`` for ``invalid n_runs = 0: ...``.
    """
    m = _INVALID.match(message)
    if not m:
        return None
    name = m.group("name")
    table = {**PARAM_FLAGS, **(names or {})}
    if name in table:
        return table[name]
    head, _, field = name.partition(".")
    if head == "uncertainty" and field:
        servo = field.split("_")[0] in _SERVO_FIELDS
        return "--servo-uncertainty" if servo else "--uncertainty"
    return table.get(head)


@contextmanager
def naming(**names: str) -> Iterator[None]:
    """Inside, a ``ValueError``/``TypeError`` of the API becomes a :class:`UsageError`
    naming its flag (``names``: API name → flag, before :data:`PARAM_FLAGS`)."""
    try:
        yield
    except UsageError:
        raise
    except (ValueError, TypeError) as e:
        raise UsageError(str(e), flag_of(str(e), names)) from e


def one_line(text: str) -> str:
    """A message on one line (its lines joined by spaces)."""
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


# --- the parsers ----------------------------------------------------------------


def _show(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple) and len(value) == 2:
        return ":".join(_show(v) for v in value)
    if isinstance(value, (list, tuple)):
        return ",".join(_show(v) for v in value) if value else "none"
    return str(value)


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default (``(default: 0.5:2.5)``, ``off`` for a
    flag), unless the help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default:" in text or "%(default)" in text or action.default is argparse.SUPPRESS:
            return text
        if not action.option_strings:
            return text
        shown = "off" if action.nargs == 0 and not action.default else _show(action.default)
        return f"{text} (default: {shown.replace('%', '%%')})"


def add_command(sub: Any, name: str, help: str) -> argparse.ArgumentParser:
    """A subcommand whose ``--help`` shows every default."""
    return sub.add_parser(name, help=help, description=help, formatter_class=HelpFormatter)


def add_old_spelling(p: argparse.ArgumentParser, old: str, action: argparse.Action) -> None:
    """Accepts ``old`` as ``action``'s option (same destination, type and choices),
    hidden from ``--help`` (``help=argparse.SUPPRESS``); recorded in :data:`OLD_SPELLINGS`."""
    kw: Dict[str, Any] = dict(dest=action.dest, default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    if action.nargs == 0:
        p.add_argument(old, action="store_const", const=action.const, **kw)
    else:
        p.add_argument(old, type=action.type, choices=action.choices, metavar=action.metavar, **kw)
    OLD_SPELLINGS.setdefault(p.prog, {})[old] = action.option_strings[0]


def add_runs(p: argparse.ArgumentParser, default: int, per: str = "batch") -> None:
    """``--runs N``: Monte Carlo runs (draws) per batch, trial or grid cell."""
    p.add_argument("--runs", type=int, default=default, metavar="N", help=f"runs per {per}")


def add_course(p: argparse.ArgumentParser, default: float = 60.0) -> None:
    """``--course DEG``: the course command."""
    p.add_argument(
        "--course", type=float, default=default, metavar="DEG", help="course command, deg"
    )


def add_duration(p: argparse.ArgumentParser, default: float = 60.0) -> None:
    """``--duration S``: simulated time of one run."""
    p.add_argument(
        "--duration", type=float, default=default, metavar="S", help="simulated time per run, s"
    )


def add_hs(p: argparse.ArgumentParser, default: Any, form: str = "value") -> None:
    """``--hs``: significant wave height, m; ``form`` ``value`` (one sea), ``range``
    (drawn: VALUE or LOW:HIGH) or ``grid`` (comma-separated, one cell each)."""
    if form == "value":
        p.add_argument(
            "--hs",
            type=float,
            default=default,
            metavar="M",
            help="significant wave height, m (0: calm water)",
        )
    elif form == "range":
        p.add_argument(
            "--hs",
            type=cli_range,
            default=default,
            metavar="M|LOW:HIGH",
            help="significant wave height, m: VALUE or LOW:HIGH (uniform draws)",
        )
    else:
        p.add_argument(
            "--hs",
            type=cli_floats,
            default=default,
            metavar="M,M,...",
            help="significant wave heights of the grid, m: comma-separated",
        )


def add_direction(p: argparse.ArgumentParser, default: Any, form: str = "value") -> None:
    """``--direction``: wave direction, deg; ``form`` ``value`` or ``range``."""
    if form == "value":
        p.add_argument(
            "--direction", type=float, default=default, metavar="DEG", help="wave direction, deg"
        )
    else:
        p.add_argument(
            "--direction",
            type=cli_range,
            default=default,
            metavar="DEG|LOW:HIGH",
            help="wave direction, deg: VALUE or LOW:HIGH (uniform draws)",
        )


_SEED_HELP = {
    "phases": "seed of the wave phases",
    "draws": "seed of the Monte Carlo draws",
    "tuning": "seed of the tuning draws (the comparison's fresh draws: seed + 1)",
}


def add_seed(p: argparse.ArgumentParser, default: int, of: str = "draws") -> None:
    """``--seed N``: the seed of the wave phases (one sea) or of the draws (batches)."""
    p.add_argument("--seed", type=int, default=default, metavar="N", help=_SEED_HELP[of])


def add_workers(p: argparse.ArgumentParser) -> None:
    """``--workers N``: threads of the batches."""
    p.add_argument(
        "--workers", type=int, default=None, metavar="N", help="threads (default: every CPU)"
    )


def add_no_progress(p: argparse.ArgumentParser) -> None:
    """``--no-progress``: no bar on a terminal, no summary line in a log."""
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar on stderr (nor the summary line when stderr is no terminal)",
    )


def add_plot(p: argparse.ArgumentParser, default: Optional[str] = None) -> argparse.Action:
    """``--plot PNG``: write the command's figure (none by default, unless ``default``)."""
    return p.add_argument(
        "--plot", default=default, metavar="PNG", help="write the figure to this PNG file"
    )


def add_out(p: argparse.ArgumentParser, default: str, what: str) -> None:
    """``--out PATH``: what the command always writes."""
    p.add_argument("--out", default=default, metavar="PATH", help=what)


def add_controller(p: argparse.ArgumentParser, default: str, flag: str = "--controller") -> None:
    """``--controller CONTROLLER[:GAINS.json]`` (a :class:`Simulator` once parsed)."""
    p.add_argument(
        flag,
        type=controller_spec,
        default=default,  # a string: argparse passes it through controller_spec
        metavar="CONTROLLER[:GAINS.json]",
        help=f"{' or '.join(CONTROLLERS)}, optionally with gains of Gains.save (fshv tune --out)",
    )


def add_draw_options(p: argparse.ArgumentParser) -> None:
    """``--n-components``, ``--spectrum``, ``--uncertainty``, ``--servo-uncertainty``:
    the sea and the plant of each drawn run."""
    p.add_argument(
        "--n-components", type=int, default=50, metavar="N", help="wave components per run"
    )
    p.add_argument("--spectrum", default="ittc", choices=("ittc", "jonswap"), help="wave spectrum")
    p.add_argument(
        "--uncertainty",
        type=float,
        default=0.2,
        metavar="REL",
        help="relative uncertainty of every vessel parameter (uniform half-width)",
    )
    p.add_argument(
        "--servo-uncertainty",
        type=float,
        default=0.1,
        metavar="REL",
        help="relative uncertainty of the servo's a2, b2 (uniform half-width)",
    )


def add_servo_bias(p: argparse.ArgumentParser) -> None:
    """``--servo-bias R,A``: the servo disturbance bias d2."""
    p.add_argument(
        "--servo-bias",
        type=cli_pair,
        default=None,
        metavar="R,A",
        help="servo disturbance bias d2, rad/s^2: RUDDER,AILERON (one value: both)",
    )


def add_trials(p: argparse.ArgumentParser, default: int = 100, per: str = "") -> None:
    """``--trials N``: tuning trials (``per``: of what, e.g. per controller)."""
    text = f"tuning trials per {per}" if per else "tuning trials"
    p.add_argument("--trials", type=int, default=default, metavar="N", help=text)
