"""Ctrl-C that a long loop cannot lose.

Python raises KeyboardInterrupt wherever the main thread is when its handler runs; inside
a finalizer (``__del__``, a weakref callback: pyarrow and NumPy objects have them) the
exception is printed as "Exception ignored in ..." and lost, and a batch of thousands of
chunks would run on. :func:`latched` installs, for the duration of a loop (or of a whole
CLI command), a handler that first records the interrupt and then raises as Python's
does; the loop asks ``interrupted()`` between its steps and raises itself if the first
one was swallowed. Nested uses share the outer one's record.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Callable, Iterator, List

_hits: List[int] = []


def _handler(signum: int, frame: Any) -> None:
    _hits.append(signum)
    raise KeyboardInterrupt


@contextlib.contextmanager
def latched() -> Iterator[Callable[[], bool]]:
    """A context whose value says whether Ctrl-C was pressed in it (or in the enclosing
    latched context). Only on the main thread and over Python's own SIGINT handler: a
    handler of the program's is left alone (the value is then always False)."""
    current = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    if current is _handler:  # nested: the outer context installed it and restores it
        yield lambda: bool(_hits)
        return
    if current is not signal.default_int_handler:
        yield lambda: False
        return
    _hits.clear()
    signal.signal(signal.SIGINT, _handler)
    try:
        yield lambda: bool(_hits)
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        _hits.clear()
