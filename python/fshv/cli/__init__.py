"""The ``fshv`` command line: one module per group of commands."""

from .app import main

# the 0.1 module's other names, still importable from here (not the API: the commands
# are the interface)
from .paper import SAMPLING_SEEDS  # noqa: F401
from .simulate import demo, montecarlo  # noqa: F401

__all__ = ["main"]
