"""``fshv hil``: the plant served over UDP to firmware in the loop (docs/hil.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Optional

from ..scenario import Scenario
from . import _common as common
from . import _scenario as scenarios

#: The flags of ``hil`` that set a part of the scenario.
HIL_FLAGS = ("hs", "direction", "sensors", "command_hold", "servo_bias")


def host_port(text: str) -> str:
    """``"127.0.0.1:47115"``, unchanged when it is HOST:PORT (an argparse type)."""
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not HOST:PORT")
    if int(port) > 65535:
        raise argparse.ArgumentTypeError(f"invalid port = {port} in {text!r}: must be in 0..=65535")
    return text


def add_parser(sub: Any) -> None:
    """Adds ``hil`` to the ``fshv`` subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of :func:`fshv.cli.main`.
    """
    p = common.add_command(
        sub, "hil", "serve the plant over UDP to firmware in the loop (docs/hil.md): one session"
    )
    p.add_argument(
        "--listen",
        type=host_port,
        default="127.0.0.1:0",
        metavar="HOST:PORT",
        help="address to bind (port 0: any free one)",
    )
    p.add_argument("--rate", default="fast", choices=("fast", "slow"), help="the client's loop")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument(
        "--realtime",
        action="store_true",
        help="one step per T_f or T_s of wall-clock (default: lock-step with the client)",
    )
    pace.add_argument(
        "--free",
        action="store_true",
        help="as fast as possible, no waiting (default: lock-step with the client)",
    )
    common.add_duration(p)
    common.add_controller(p, "rise_dob")
    p.add_argument(
        "--sensors",
        default="none",
        choices=("none", "typical"),
        help="the plant's sensor model (MODEL.md §13): the frames carry measurements",
    )
    p.add_argument(
        "--command-hold",
        default="zoh",
        choices=("zoh", "ramp"),
        help="how δ_cmd reaches the fast loop (MODEL.md §15)",
    )
    p.add_argument(
        "--noise-seed",
        type=int,
        default=0,
        metavar="N",
        help="seed of the sensor noise (as Simulator.run's seed)",
    )
    common.add_hs(p, 0.0)
    common.add_direction(p, 30.0)
    common.add_seed(p, 1, of="phases")
    common.add_servo_bias(p)
    p.add_argument(
        "--command-timeout", type=float, default=1.0, metavar="S", help="lock-step hold, s"
    )
    p.add_argument(
        "--hello-timeout",
        type=float,
        default=None,
        metavar="S",
        help="give up without a client after, s (default: wait for one)",
    )
    scenarios.add_scenario(p)


def run(a: argparse.Namespace) -> Optional[int]:
    """Runs ``fshv hil``; None if ``a.cmd`` is not ``hil``.

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options.

    Returns
    -------
    int or None
        The exit code: 0, or 130 after Ctrl-C.
    """
    return hil(a) if a.cmd == "hil" else None


def hil(a: argparse.Namespace) -> int:
    """``fshv hil``: serves one session, then prints its report (Ctrl-C stops it).

    Parameters
    ----------
    a : argparse.Namespace
        The parsed options of the ``hil`` subcommand.

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    ValueError, TypeError
        When an option is invalid (:func:`fshv.cli.main` prints it and returns 2).
    """
    from ..hil.server import PlantServer

    host, _, port = a.listen.rpartition(":")  # host_port checked it
    # without --scenario: the ideal plant, a sea of --hs (0: calm) towards --direction
    sc, sea = scenarios.single_run(a, Scenario(), HIL_FLAGS, a.seed)
    pace = "realtime" if a.realtime else "free" if a.free else "lockstep"
    with common.naming(seed="--noise-seed"):  # the server's seed is the sensor noise's
        server = PlantServer(
            sc.simulator(a.controller.controller, a.controller.gains),
            a.duration,
            host=host,
            port=int(port),
            sea=sea,
            servo_disturbance=sc.servo_disturbance,
            rate=a.rate,
            pace=pace,
            command_timeout=a.command_timeout,
            hello_timeout=a.hello_timeout,
            record=False,
            seed=a.noise_seed,
        )
    h, p = server.address
    print(f"fshv hil: listening on {h}:{p} ({a.rate} rate, {pace}), {a.duration:g} s", flush=True)
    try:
        r = server.serve()
    except KeyboardInterrupt:
        print("fshv hil: interrupted", file=sys.stderr)
        return 130
    n, t = r["counters"], r["timing"]
    print(f"steps {r['steps']} client {r['client']} stopped {r['stopped']}")
    print(
        "commands: "
        + ", ".join(f"{k} {n[k]}" for k in ("applied", "held", "late", "lost", "duplicate"))
        + f", out_of_order {n['out_of_order']}, wrong_kind {n['wrong_kind']}, malformed {n['malformed']}"
    )
    print(
        f"timing: period p50 {t['p50_s'] * 1e3:.4f} ms, p99 {t['p99_s'] * 1e3:.4f} ms, "
        f"max {t['max_s'] * 1e3:.4f} ms, deadline misses {t['deadline_misses']}, "
        f"elapsed {t['elapsed_s']:.3f} s"
    )
    return 0
