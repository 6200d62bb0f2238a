"""Manoeuvre suites: the closed-loop tasks a controller is judged on, each named and
weighted (:class:`Manoeuvre`, :class:`Suite`, :data:`STANDARD`).

A suite is model input, plain data: :func:`fshv.monte_carlo` runs every draw of a batch on
every item of a suite and gives a :class:`fshv.batch.SuiteResult`, and
:func:`fshv.compare`, :func:`fshv.tune` and :func:`fshv.operability` take a suite where
they take a course.

Out of scope: the IMO zig-zag and the turning circle. They need sway and the speed lost
in a turn, which MODEL.md §2 does not model (no sway, constant u0), and with the
ailerons held at zero, as a zig-zag test holds them, this vessel capsizes within
seconds.
"""

from .suite import STANDARD, Manoeuvre, Suite

__all__ = ["Manoeuvre", "Suite", "STANDARD"]
