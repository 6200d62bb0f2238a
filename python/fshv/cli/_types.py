"""The argparse types of the ``fshv`` options: a bad value is a parse error (exit 2) that
names the flag and the value."""

from __future__ import annotations

import argparse
from typing import List, Tuple

from ..model.distributions import Range
from ..simulator import Simulator

CONTROLLERS = ("rise_dob", "state_feedback")


def cli_range(text: str) -> Range:
    """``"0.5:2.5"`` → (0.5, 2.5); ``"1.5"`` → 1.5 (an argparse type)."""
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number or LOW:HIGH") from None
    if len(parts) == 1:
        return parts[0]
    if len(parts) == 2:
        return (parts[0], parts[1])
    raise argparse.ArgumentTypeError(f"{text!r} is not a number or LOW:HIGH")


def cli_pair(text: str) -> Tuple[float, float]:
    """``"10,-5"`` → (10.0, -5.0); ``"3"`` → (3.0, 3.0) (an argparse type)."""
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not RUDDER,AILERON") from None
    if len(parts) == 1:
        return (parts[0], parts[0])
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r} is not RUDDER,AILERON")
    return (parts[0], parts[1])


def cli_floats(text: str) -> List[float]:
    """``"0.5,1,2"`` → [0.5, 1.0, 2.0] (an argparse type)."""
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of numbers"
        ) from None


def controller_spec(text: str) -> Simulator:
    """``"rise_dob"`` or ``"rise_dob:tuned.json"`` (gains of :meth:`Gains.save`) → a
    Simulator (an argparse type).

    Parameters
    ----------
    text : str
        ``CONTROLLER[:GAINS.json]``.

    Returns
    -------
    Simulator
        That controller with those gains (default gains without a file).

    Raises
    ------
    argparse.ArgumentTypeError
        An unknown controller, or a gains file that does not load.
    """
    from ..model.params import Gains

    name, _, path = text.partition(":")
    if name not in CONTROLLERS:
        raise argparse.ArgumentTypeError(
            f"unknown controller {name!r}: {' or '.join(CONTROLLERS)}, optionally :GAINS.json"
        )
    try:
        gains = Gains.load(path) if path else None
    except (OSError, ValueError, TypeError) as e:
        raise argparse.ArgumentTypeError(f"gains file {path!r}: {e}") from None
    return Simulator(controller=name, gains=gains)
