"""The simulated plant in the loop with real firmware (docs/hil.md).

:class:`PlantServer` serves the plant of a :class:`~fshv.Simulator` over UDP, its loop in
Rust on a thread of its own (the GIL is never held while it serves): lock-stepped to the
client (deterministic), in real time, or as fast as possible. :func:`run_client` runs the
simulator's own controllers (f64) as firmware against a server; :func:`encode` and
:func:`decode` are the wire format in Python, for firmware prototypes and tests.

>>> from fshv import Simulator
>>> from fshv.hil import PlantServer, run_client
>>> sim = Simulator()
>>> with PlantServer(sim, duration=0.05, rate="slow") as server:
...     _ = run_client(server.address, sim, course_deg=10.0, rate="slow")
...     report = server.wait()
>>> report["steps"], report["counters"]["held"]
(5, 0)
"""

from __future__ import annotations

import math
import operator
import struct
import warnings
import zlib
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

from .. import _core
from .._util.checks import course_rad, is_real, real, short_repr
from ..model.sea import Sea
from ..simulator import Simulator

#: The first four bytes of every frame.
MAGIC = b"FSHV"
#: The wire format's version (docs/hil.md).
VERSION = 1
#: Frame kinds (byte 5 of the header).
HELLO, SENSORS, END, DELTA_CMD, U_C = 1, 2, 3, 4, 5
#: The payload length of each kind, bytes.
PAYLOAD_LEN = {HELLO: 0, SENSORS: 72, END: 72, DELTA_CMD: 16, U_C: 16}
#: The sensor frame's values, in wire order.
SENSOR_FIELDS = (
    "t",
    "roll",
    "yaw",
    "roll_rate",
    "yaw_rate",
    "delta_r",
    "delta_a",
    "delta_rate_r",
    "delta_rate_a",
)
_HEADER = struct.Struct("<4sBBHQ")
_CRC = struct.Struct("<I")

Address = Tuple[str, int]


def encode(kind: int, seq: int, values: Sequence[float] = ()) -> bytes:
    """One frame: header, payload of little-endian f64, CRC-32 trailer.

    Parameters
    ----------
    kind : int
        :data:`HELLO`, :data:`SENSORS`, :data:`END`, :data:`DELTA_CMD` or :data:`U_C`.
    seq : int
        The sequence number (a command carries the one of the sensor frame it answers).
    values : sequence of float
        The payload: 0, 2 or 9 values by kind. Non-finite values are encoded as given
        (the server refuses a command that carries one: a way to test that it does).

    Returns
    -------
    bytes
        The datagram.

    Raises
    ------
    ValueError
        When the kind is unknown, ``seq`` is outside 0 … 2⁶⁴ − 1, or the number of
        values does not match the kind.
    TypeError
        When ``seq`` is not an integer or a value is not a number.

    Examples
    --------
    >>> encode(U_C, 7, (0.25, -1.5))[:8]
    b'FSHV\\x01\\x05\\x10\\x00'
    """
    if kind not in PAYLOAD_LEN:
        raise ValueError(f"invalid kind = {kind}: must be one of {sorted(PAYLOAD_LEN)}")
    n = PAYLOAD_LEN[kind]
    if len(values) * 8 != n:
        raise ValueError(f"kind {kind} carries {n // 8} values, got {len(values)}")
    if isinstance(seq, bool):
        raise TypeError(f"seq must be an integer, got {seq!r}")
    try:
        seq = operator.index(seq)  # int and NumPy integers
    except TypeError:
        raise TypeError(f"seq must be an integer, got {seq!r}") from None
    if not 0 <= seq < 2**64:
        raise ValueError(f"invalid seq = {short_repr(seq)}: must be in 0 ... 2**64 - 1")
    for i, v in enumerate(values):
        if is_real(v):
            real(f"values[{i}]", v)  # an int past a float's range, named
    try:
        payload = struct.pack(f"<{n // 8}d", *values)
    except struct.error:
        raise TypeError(f"values must be numbers, got {tuple(values)!r}") from None
    body = _HEADER.pack(MAGIC, VERSION, kind, n, seq) + payload
    return body + _CRC.pack(zlib.crc32(body))


def decode(data: bytes) -> Tuple[int, int, Tuple[float, ...]]:
    """Reads one datagram, refusing it as the server does.

    Parameters
    ----------
    data : bytes
        The datagram.

    Returns
    -------
    (kind, seq, values)
        The frame.

    Raises
    ------
    ValueError
        When it is short, oversized, of another magic, version or kind, of a wrong
        length or checksum, or carries a non-finite value (but for a NaN in a sensor
        or end frame's φ, ψ, p or r: a dropout, MODEL.md §18).
    """
    if len(data) < _HEADER.size + _CRC.size:
        raise ValueError("not an fshv HIL frame: short")
    magic, version, kind, n, seq = _HEADER.unpack_from(data)
    if magic != MAGIC or version != VERSION or PAYLOAD_LEN.get(kind) != n:
        raise ValueError("not an fshv HIL frame: magic, version, kind or length")
    if len(data) != _HEADER.size + n + _CRC.size:
        raise ValueError("not an fshv HIL frame: size")
    (crc,) = _CRC.unpack_from(data, _HEADER.size + n)
    if zlib.crc32(data[: _HEADER.size + n]) != crc:
        raise ValueError("not an fshv HIL frame: checksum")
    values = struct.unpack_from(f"<{n // 8}d", data, _HEADER.size)
    # a sensor frame's vessel channels (values 1 to 4) may be NaN: a dropout (MODEL.md §18)
    may_drop_out = range(1, 5) if kind in (SENSORS, END) else range(0)
    for i, v in enumerate(values):
        if not math.isfinite(v) and not (math.isnan(v) and i in may_drop_out):
            raise ValueError("not an fshv HIL frame: non_finite")
    return kind, seq, values


#: The warning :class:`PlantServer` and :func:`~fshv.hil.build_fmu` give, once per process
#: each, when handed a simulator with an estimator (MODEL.md §17): the plant has none.
_ESTIMATOR_IGNORED = (
    "the simulator's estimator is ignored: the {what} is the plant; on the rig the "
    "estimator runs in the firmware"
)
#: Who has said so already in this process ("HIL server", "FMU").
_ESTIMATOR_WARNED: set = set()


def _plant_config(sim: Simulator, what: str) -> Dict[str, Any]:
    """``sim``'s configuration for the plant side (the HIL server, the FMU): without its
    estimator, which belongs to the firmware; says so once per process per ``what``
    (explicitly once, whatever the warning filters)."""
    cfg = sim.config()
    if cfg.get("estimator") is not None:
        cfg["estimator"] = None
        _warn_once(what, _ESTIMATOR_IGNORED.format(what=what), stacklevel=4)
    return cfg


def _warn_once(what: str, message: str, stacklevel: int) -> None:
    """``message`` as a UserWarning, once per process per ``what`` (explicitly once,
    whatever the warning filters)."""
    if what not in _ESTIMATOR_WARNED:
        _ESTIMATOR_WARNED.add(what)
        warnings.warn(message, UserWarning, stacklevel=stacklevel)


def _sea_arg(sea: Optional[Sea]) -> Any:
    if sea is not None and not isinstance(sea, Sea):
        raise TypeError(f"sea must be a fshv.Sea or None, got {type(sea).__name__}")
    return None if sea is None else sea._as_core()


class PlantServer:
    """The plant of ``simulator`` (vessel, servo, waves, and its flap limits and
    sensors when set) behind a UDP socket, for one session of ``duration`` s.

    ``rate="fast"``: the client runs the fast loop; a step is T_f and it sends u_c.
    ``rate="slow"``: the client runs only the slow loop and sends δ_cmd each T_s; the
    server runs the configured fast loop (``Dob`` for ``rise_dob``, ``ServoFeedback``
    for the baseline), δ_cmd reaching it through the simulator's ``command_hold``
    (MODEL.md §15). ``pace``: ``"lockstep"`` (the command triggers the next step;
    deterministic), ``"realtime"`` (a step per T_f or T_s of wall-clock; a command not
    in by the end of its step is held and counted) or ``"free"`` (no waiting at all).
    With the simulator's ``sensors`` (MODEL.md §13) the frames carry what the
    instruments measure, the noise keyed by ``seed`` as in :meth:`Simulator.run`: the
    lock-stepped session then equals ``simulator.run(..., seed=seed)`` bit for bit.
    The server is the plant: a simulator's ``estimator`` (MODEL.md §17) is ignored, with
    a ``UserWarning`` the first time in a process (on the rig it runs in the firmware).

    Parameters
    ----------
    simulator : Simulator, optional
        The plant (``plant_vessel``, ``plant_servo``, T_s, m) and, for a slow client,
        the fast loop; default ``Simulator()``.
    duration : float
        Simulated time of the session, s.
    host : str, optional
        Address to bind (only 127.0.0.1 is tested).
    port : int, optional
        Port; 0 (default) lets the OS pick one: see :attr:`address`.
    sea : Sea, optional
        The waves; None: calm water.
    servo_disturbance : pair of float or dict, optional
        d2, as in :meth:`Simulator.run`.
    initial : dict, optional
        Initial state, as in :meth:`Simulator.run`.
    rate : {"fast", "slow"}, optional
        Which loop the client runs.
    pace : {"lockstep", "realtime", "free"}, optional
        What paces the steps.
    hello_timeout : float, optional
        How long to wait for a client, s (None: until stopped).
    command_timeout : float, optional
        Lock-step: how long to wait for a command before holding the last one, s.
    record : bool, optional
        Keep every sensor frame and applied command in the report's ``record``.
    seed : int, optional
        Keys the sensor noise of the session (MODEL.md §13; unused without ``sensors``),
        as ``seed`` of :meth:`Simulator.run`. The sea's phases have their own seed.

    Raises
    ------
    ValueError
        When a value is out of range.
    TypeError
        When an argument has the wrong type.
    OSError
        When the address cannot be bound.
    """

    def __init__(
        self,
        simulator: Optional[Simulator] = None,
        duration: float = 60.0,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        sea: Optional[Sea] = None,
        servo_disturbance: Union[Sequence[float], Mapping[str, Any], None] = None,
        initial: Optional[Mapping[str, float]] = None,
        rate: str = "fast",
        pace: str = "lockstep",
        hello_timeout: Optional[float] = None,
        command_timeout: float = 1.0,
        record: bool = True,
        seed: int = 0,
    ) -> None:
        sim = Simulator() if simulator is None else simulator
        if not isinstance(sim, Simulator):
            raise TypeError(f"simulator must be a fshv.Simulator, got {type(sim).__name__}")
        self.simulator = sim
        self.rate = rate
        self._core = _core.PlantServer(
            _plant_config(sim, "HIL server"),
            duration,
            host,
            port,
            _sea_arg(sea),
            servo_disturbance,
            None if initial is None else dict(initial),
            rate,
            pace,
            hello_timeout,
            command_timeout,
            record,
            seed,
        )

    @property
    def address(self) -> Address:
        """(host, port) the server is bound to."""
        return self._core.address

    @property
    def running(self) -> bool:
        """True while the session is being served."""
        return self._core.running

    def start(self) -> "PlantServer":
        """Starts serving on a Rust thread; returns self.

        Returns
        -------
        PlantServer
            self.

        Raises
        ------
        RuntimeError
            When it was already started.
        """
        self._core.start()
        return self

    def wait(self, timeout: Optional[float] = None) -> Optional[Dict[str, Any]]:
        """Waits for the session to end; Ctrl-C stops the server and is re-raised.

        Parameters
        ----------
        timeout : float, optional
            At most this long, s (None: until the session ends).

        Returns
        -------
        dict or None
            The report (``steps``, ``client``, ``stopped``, ``counters``, ``timing``,
            ``record``: ``sensors`` as sent, ``commands``, ``held``, ``truth``, the
            true states, the very ``sensors`` array without a sensor model), or None
            if still serving at the timeout.

        Raises
        ------
        KeyboardInterrupt
            On Ctrl-C, after the server stopped.
        OSError
            When the socket failed.
        """
        return self._core.wait(timeout)

    def stop(self) -> Dict[str, Any]:
        """Stops the session (the client gets the end frame) and returns the report.

        Returns
        -------
        dict
            The report, as :meth:`wait`'s.

        Raises
        ------
        OSError
            When the socket failed.
        """
        return self._core.stop()

    def serve(self) -> Dict[str, Any]:
        """Starts and waits for the end of the session (Ctrl-C stops it).

        Returns
        -------
        dict
            The report, as :meth:`wait`'s.

        Raises
        ------
        KeyboardInterrupt
            On Ctrl-C, after the server stopped.
        """
        self.start()
        report = self.wait()
        assert report is not None
        return report

    def __enter__(self) -> "PlantServer":
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        if self.running:
            self._core.stop()

    def __repr__(self) -> str:
        host, port = self.address
        return f"PlantServer({host}:{port}, rate={self.rate!r}, running={self.running})"


def run_client(
    address: Address,
    simulator: Simulator,
    course_deg: float,
    rate: str = "fast",
    timeout: float = 10.0,
) -> Dict[str, Any]:
    """Runs ``simulator``'s controllers (f64, in Rust, GIL released) as firmware
    against the server at ``address`` until its end frame: lock-stepped, the server's
    record then equals :meth:`Simulator.run` bit for bit. At ``rate="fast"`` the
    firmware's fast loop takes δ_cmd through the simulator's ``command_hold``
    (MODEL.md §15: held, or ramped over the tick's substeps).

    Parameters
    ----------
    address : (str, int)
        The server's (host, port).
    simulator : Simulator
        Whose controllers and reference model (MODEL.md §9) to run.
    course_deg : float
        The course command, deg.
    rate : {"fast", "slow"}, optional
        Run the fast loop too (send u_c), or only the slow loop (send δ_cmd).
    timeout : float, optional
        Longest wait for one frame, s.

    Returns
    -------
    dict
        ``answered``, ``repeated``, ``refused``, ``malformed``, ``end_seq`` and
        ``end_sensors``.

    Raises
    ------
    OSError
        When the server does not answer within ``timeout``.
    ValueError
        When a value is out of range.
    """

    host, port = address
    if simulator.estimator is not None:
        _warn_once(
            "HIL client",
            "run_client flies the simulator's controllers on the measurements without its "
            "estimator (the Rust HIL client has none; examples/firmware_loop.rs --hil runs "
            "the estimator as firmware does)",
            stacklevel=3,
        )
    return _core.hil_client(host, port, simulator.config(), course_rad(course_deg), rate, timeout)


__all__ = [
    "PlantServer",
    "run_client",
    "encode",
    "decode",
    "SENSOR_FIELDS",
    "HELLO",
    "SENSORS",
    "END",
    "DELTA_CMD",
    "U_C",
]
