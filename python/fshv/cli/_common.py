"""Argument types shared by the command groups (a parse error names the flag's value)."""

from __future__ import annotations

import argparse
from typing import Tuple

from ..model.distributions import Range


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
