"""Ctrl-C that a long loop cannot lose.

Python raises KeyboardInterrupt wherever the main thread is when its handler runs; inside
a finalizer (``__del__``, a weakref callback: pyarrow and NumPy objects have them) the
exception is printed as "Exception ignored in ..." and lost, and a batch of thousands of
chunks would run on. :func:`latched` installs, for the duration of a loop, a handler that
first records the interrupt and then raises as Python's does; the loop asks
``interrupted()`` between its steps and raises itself if the first one was swallowed.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Callable, Iterator


@contextlib.contextmanager
def latched() -> Iterator[Callable[[], bool]]:
    """A context whose value says whether Ctrl-C was pressed in it. Only on the main
    thread and over Python's own SIGINT handler: a handler of the program's is left alone
    (the value is then always False)."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield lambda: False
        return
    hit = []

    def handler(signum: int, frame: Any) -> None:
        hit.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    try:
        yield lambda: bool(hit)
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
