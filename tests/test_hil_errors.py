"""Bad integer and number arguments of the HIL bindings are ValueErrors naming the
argument and its range, as everywhere else in the package, not the OverflowError of the
binding's integer conversion; nothing here opens a session (no client ever comes)."""

from __future__ import annotations

import math

import pytest

from fshv import Simulator, _core
from fshv.hil import PlantServer, run_client

HUGE = 10**400  # past every Rust integer and past f64


@pytest.mark.parametrize("port", [99999, -1, 65536, HUGE])
def test_a_port_out_of_range_names_port_and_its_range(port):
    with pytest.raises(ValueError, match=r"port = .*0\.\.=65535"):
        PlantServer(Simulator(), 1.0, port=port)
    with pytest.raises(ValueError, match=r"port = .*0\.\.=65535"):
        run_client(("127.0.0.1", port), Simulator(), 0.0, timeout=0.1)


@pytest.mark.parametrize("port", [8.0, True, "80"])
def test_a_port_of_another_type_is_a_type_error_naming_port(port):
    with pytest.raises(TypeError, match="port"):
        PlantServer(Simulator(), 1.0, port=port)


def test_timeouts_out_of_range_name_the_timeout():
    with pytest.raises(ValueError, match="command_timeout"):
        PlantServer(Simulator(), 1.0, command_timeout=HUGE)
    with pytest.raises(ValueError, match="hello_timeout"):
        PlantServer(Simulator(), 1.0, hello_timeout=-HUGE)
    with pytest.raises(ValueError, match="timeout"):
        run_client(("127.0.0.1", 9), Simulator(), 0.0, timeout=HUGE)
    with pytest.raises(ValueError, match="course"):
        _core.hil_client("127.0.0.1", 9, Simulator().config(), HUGE)
    server = PlantServer(Simulator(), 1.0)
    for t in (-1.0, math.nan, HUGE):
        with pytest.raises(ValueError, match="timeout"):
            server.wait(timeout=t)
    server.stop()


def test_a_stepper_command_out_of_range_names_its_entry():
    stepper = _core.Stepper(Simulator().config(), 1.0)
    with pytest.raises(ValueError, match=r"command\[0\]"):
        stepper.step((HUGE, 0.0))
    with pytest.raises(ValueError, match=r"command\[1\]"):
        stepper.step((0.0, math.inf))
    with pytest.raises(TypeError, match="command"):
        stepper.step([0.0, 0.0, 0.0])
    assert len(stepper.step((0.0, 0.0))) == 9
