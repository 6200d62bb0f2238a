"""The progress of the studies and batches, drawn by tqdm.

On a terminal: a tqdm bar redrawn in place (in a notebook: tqdm's widget). Anywhere
else (a pipe, a CI log, captured output) no bar, which would print a line per update,
but one summary line when the work is done:

>>> import io
>>> log = io.StringIO()  # not a terminal
>>> bar = Progress(3, stream=log, unit="run", desc="fshv demo")
>>> for _ in range(3):
...     bar.step()
>>> bar.close()
>>> log.getvalue().startswith("fshv demo: 3 of 3 runs done in ")
True
"""

from __future__ import annotations

import sys
import time
from typing import IO, Optional

from tqdm.auto import tqdm


class _Bar(tqdm):
    # No tqdm_monitor thread: it only unsticks bars whose loop updates rarely, and it would
    # outlive a batch stopped by Ctrl-C (tests/test_robustness.py checks no thread is left).
    monitor_interval = 0


class Progress:
    """A progress bar of ``total`` steps.

    Parameters
    ----------
    total : int
        Steps until done.
    enabled : bool or None, optional
        True: the bar on a terminal (or notebook), else a summary line at :meth:`close`;
        None: the bar on a terminal, else nothing; False: nothing.
    stream : file-like, optional
        Where to write (default ``sys.stderr``).
    unit : str, optional
        What a step is, singular (``"run"``).
    desc : str, optional
        The bar's and the summary's label.
    """

    def __init__(
        self,
        total: int,
        enabled: Optional[bool] = True,
        stream: Optional[IO[str]] = None,
        unit: str = "step",
        desc: str = "",
    ) -> None:
        self.total, self.done, self.unit, self.desc = total, 0, unit, desc
        self.stream = stream if stream is not None else sys.stderr
        # disable=None: tqdm draws only when the stream is a terminal (or in a notebook)
        self._bar = (
            None
            if enabled is False
            else _Bar(
                total=total,
                disable=None,
                file=self.stream,
                unit=unit,
                desc=desc or None,
                dynamic_ncols=True,
            )
        )
        self._summary = enabled is True and self._bar is not None and self._bar.disable
        self._t0 = time.perf_counter()

    def step(self, what: str = "", n: int = 1) -> None:
        """Marks ``n`` more steps done, the last being ``what``.

        Parameters
        ----------
        what : str, optional
            Shown beside the bar.
        n : int, optional
            Number of steps just done.
        """
        self.done += n
        if self._bar is None:
            return
        if what:
            self._bar.set_postfix_str(what, refresh=False)
        self._bar.update(n)

    def close(self) -> None:
        """Ends the bar; without one (``enabled=True`` off a terminal), writes the summary."""
        if self._bar is not None:
            self._bar.close()
        if self._summary:
            self._summary = False
            elapsed = time.perf_counter() - self._t0
            label = f"{self.desc}: " if self.desc else ""
            self.stream.write(
                f"{label}{self.done} of {self.total} {self.unit}s done in {elapsed:.2f} s\n"
            )
            self.stream.flush()


__all__ = ["Progress"]
