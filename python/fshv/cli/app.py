"""The ``fshv`` command: the top parser, ``--version``, dispatch to the command groups,
Ctrl-C and the exit codes.

The groups, one module each: :mod:`fshv.cli.simulate` (``demo``, ``montecarlo``),
:mod:`fshv.cli.paper` (``paper``), :mod:`fshv.cli.stats` (``compare``, ``tune``,
``operability``), :mod:`fshv.cli.study` (``study fair``, ``study koyama``), :mod:`fshv.cli.hil` (``hil``).
Each has ``add_parser(s)(sub)`` and ``run(namespace)`` (its exit code, None when the
command is another group's); the shared options are in :mod:`fshv.cli._common`."""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from .. import _core
from .._util.interrupt import latched
from . import _common as common
from . import hil, paper, simulate, stats, study

#: The command groups, in the order of ``fshv --help``.
GROUPS = (simulate, paper, stats, study, hil)
#: Exit codes: success, a run that failed its goal (``tune`` found no feasible gains),
#: a usage error, Ctrl-C.
OK, FAILED, USAGE, INTERRUPTED = 0, 1, 2, 130


def parser() -> argparse.ArgumentParser:
    """The ``fshv`` parser with every subcommand.

    Returns
    -------
    argparse.ArgumentParser
        ``fshv --version``, ``fshv COMMAND [options]``.
    """
    p = argparse.ArgumentParser(
        prog="fshv",
        description="FSHV course keeping: simulator and studies",
        epilog="fshv COMMAND --help gives every option with its default. Exit codes: 0 ok, "
        "1 tune found no feasible gains, 2 usage error, 130 Ctrl-C.",
    )
    p.add_argument("--version", action="version", version=f"fshv {_core.__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    simulate.add_parsers(sub)
    paper.add_parser(sub)
    stats.add_parsers(sub)
    study.add_parser(sub)
    hil.add_parser(sub)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    """The ``fshv`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code; ``main`` returns it and never raises ``SystemExit``:

        - 0: done (also after ``--help`` and ``--version``);
        - 1: ``fshv tune`` found no feasible gains;
        - 2: a usage error: an unknown option or a bad value, whether argparse finds it
          (its usage line and ``fshv COMMAND: error: ...``) or the command does
          (``fshv COMMAND: error: argument FLAG: ...``, one line, no traceback);
        - 130: Ctrl-C (``fshv: interrupted``; with ``montecarlo --store``, how many
          runs are saved and how to resume).
    """
    try:
        a = parser().parse_args(argv)
    except SystemExit as e:  # argparse: --help, --version (0) or a parse error (2)
        return e.code if isinstance(e.code, int) else (OK if e.code is None else USAGE)
    a.given = given_options(argv)
    try:
        # a Ctrl-C that a finalizer swallows is still seen by the batches' loops
        with latched():
            return _dispatch(a)
    except (ValueError, TypeError) as e:
        flag = e.flag if isinstance(e, common.UsageError) else common.flag_of(str(e))
        where = f"argument {flag}: " if flag else ""
        print(f"{_prog(a)}: error: {where}{common.one_line(str(e))}", file=sys.stderr)
        return USAGE
    except KeyboardInterrupt as e:
        # with a store the message says how many runs are saved and how to resume
        print(f"fshv: {str(e) or 'interrupted'}", file=sys.stderr)
        return INTERRUPTED


def _suppress_defaults(p: argparse.ArgumentParser) -> None:
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _suppress_defaults(sub)
        else:
            action.default = argparse.SUPPRESS


def given_options(argv: Optional[List[str]] = None) -> frozenset:
    """The destinations of the options given on the command line (not left at their
    defaults): the flags that override a ``--scenario``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments that :func:`parser` parses (default ``sys.argv[1:]``).

    Returns
    -------
    frozenset of str
        E.g. ``{"cmd", "hs", "scenario"}`` for ``fshv montecarlo --scenario paper --hs 2``.
    """
    p = parser()
    _suppress_defaults(p)  # a fresh parser whose options have no default: only given ones
    return frozenset(vars(p.parse_args(argv)))


def _prog(a: argparse.Namespace) -> str:
    """``fshv demo``, ``fshv study fair``: the command, as argparse names it."""
    return " ".join(["fshv", a.cmd] + ([a.study] if a.cmd == "study" else []))


def _dispatch(a: argparse.Namespace) -> int:
    """Runs the parsed command; its exit code."""
    for group in GROUPS:
        code = group.run(a)
        if code is not None:
            return code
    return FAILED  # pragma: no cover - every command has a group


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
