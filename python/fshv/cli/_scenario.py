"""``--scenario NAME|FILE`` and ``--save-scenario FILE``: every command's set-up as a
:class:`~fshv.Scenario`, the command's explicit flags over it.

Without ``--scenario`` a command's scenario is its own default set-up with every one of
its flags applied, default or not (so it runs as it always did); with ``--scenario`` it is
that scenario with only the flags given on the command line (``a.given``, which
:func:`fshv.cli.main` records) applied over it.
"""

from __future__ import annotations

import argparse
from typing import Any, Dict, Iterable, Optional, Tuple

from ..model.distributions import SeaDistribution, Uncertainty
from ..model.params import Sensors
from ..model.sea import Sea
from ..scenario import Scenario, ScenarioError
from ._common import UsageError, naming

#: The flags that set a part of the sea, with the SeaDistribution argument they set.
SEA_FLAGS = {
    "hs": "hs",
    "direction": "direction_deg",
    "n_components": "n_components",
    "spectrum": "spectrum",
}
#: The flags that set the plant uncertainty, with the Uncertainty argument they set.
UNCERTAINTY_FLAGS = {"uncertainty": "vessel", "servo_uncertainty": "servo"}
#: The flags that set a field of the scenario itself.
FIELD_FLAGS = {
    "servo_bias": "servo_disturbance",
    "sensors": "sensors",
    "command_hold": "command_hold",
}
#: The ``--sensors`` choices as sensor models.
_SENSORS = {"none": lambda: None, "typical": Sensors.typical}


def add_scenario(p: argparse.ArgumentParser) -> None:
    """``--scenario NAME|FILE`` and ``--save-scenario FILE``."""
    names = ", ".join(Scenario.builtin_names())
    p.add_argument(
        "--scenario",
        default=None,
        metavar="NAME|FILE",
        help=f"the set-up: a builtin scenario ({names}) or a TOML file (fshv.Scenario.save); "
        "the flags given override it, and the command prints it",
    )
    p.add_argument(
        "--save-scenario",
        default=None,
        metavar="FILE",
        help="write the effective scenario (the set-up with the flags applied) to this TOML file",
    )


def load(text: str) -> Scenario:
    """The scenario of ``--scenario``: a builtin's name, else a file.

    Raises
    ------
    UsageError
        No such builtin or file, or a file that does not read (naming the key).
    """
    if text in Scenario.builtin_names():
        return Scenario.builtin(text)
    try:
        return Scenario.load(text)
    except FileNotFoundError:
        names = ", ".join(Scenario.builtin_names())
        raise UsageError(
            f"no builtin scenario or file {text!r} (the builtins: {names})", "--scenario"
        ) from None
    except ScenarioError as e:
        raise UsageError(str(e), "--scenario") from None
    except OSError as e:
        raise UsageError(f"{text}: {e.strerror or e}", "--scenario") from None


def chosen(a: argparse.Namespace, flags: Iterable[str]) -> Dict[str, Any]:
    """The flags among ``flags`` that set the scenario: all of them without
    ``--scenario``, only those given with it."""
    given = getattr(a, "given", None)
    return {
        f: getattr(a, f)
        for f in flags
        if a.scenario is None or given is None or f in given  # no record: all were given
    }


def sea_of(sc: Scenario) -> SeaDistribution:
    """The scenario's sea to change (and ``operability``'s cells' sea): calm water is an
    Hs of 0."""
    return sc.sea if sc.sea is not None else SeaDistribution(hs=0.0)


def apply(sc: Scenario, values: Dict[str, Any]) -> Scenario:
    """``sc`` with the flags' ``values`` (dest → value) set.

    Raises
    ------
    UsageError
        A value the scenario refuses, naming its flag.
    """
    sea = {SEA_FLAGS[f]: v for f, v in values.items() if f in SEA_FLAGS}
    unc = {UNCERTAINTY_FLAGS[f]: v for f, v in values.items() if f in UNCERTAINTY_FLAGS}
    fields = {FIELD_FLAGS[f]: v for f, v in values.items() if f in FIELD_FLAGS}
    if "sensors" in fields:
        fields["sensors"] = _SENSORS[fields["sensors"]]()
    with naming():
        if sea:
            fields["sea"] = sea_of(sc).replace(**sea)
        if unc:
            base = sc.uncertainty or Uncertainty(vessel=0.0, servo=0.0)
            fields["uncertainty"] = base.replace(**unc)
        return sc.replace(**fields) if fields else sc


def effective(a: argparse.Namespace, default: Scenario, flags: Iterable[str]) -> Scenario:
    """The command's scenario: ``--scenario``'s (or ``default``) with ``flags`` applied
    (:func:`chosen`), then printed and saved as :func:`announce` does."""
    base = load(a.scenario) if a.scenario is not None else default
    sc = apply(base, chosen(a, flags))
    announce(a, sc)
    return sc


def single_run(
    a: argparse.Namespace, default: Scenario, flags: Iterable[str], seed: int
) -> Tuple[Scenario, Optional[Sea]]:
    """The scenario and the one sea of a single-run command (``demo``, ``hil``): its
    ``--hs`` and ``--direction`` are that sea's, checked as one :class:`~fshv.Sea` is."""
    flags = tuple(flags)
    base = load(a.scenario) if a.scenario is not None else default
    sc = apply(base, chosen(a, [f for f in flags if f not in SEA_FLAGS]))
    sea_flags = chosen(a, [f for f in flags if f in SEA_FLAGS])
    with naming():  # the one sea first: its errors are a Sea's (invalid hs = ...)
        sea = sc.single_sea(seed, **{SEA_FLAGS[f]: v for f, v in sea_flags.items()})
    sc = apply(sc, sea_flags)
    announce(a, sc)
    return sc, sea


def announce(a: argparse.Namespace, sc: Scenario) -> None:
    """Prints the scenario when ``--scenario`` chose it, and writes it to
    ``--save-scenario``'s file."""
    if getattr(a, "scenario", None) is not None:
        print(sc.summary())
    path = getattr(a, "save_scenario", None)
    if path is not None:
        try:
            sc.save(path)
        except OSError as e:
            raise UsageError(f"{path}: {e.strerror or e}", "--save-scenario") from None
        print(f"scenario written to {path}")


__all__ = [
    "add_scenario",
    "load",
    "effective",
    "single_run",
    "apply",
    "chosen",
    "announce",
    "sea_of",
]
