"""Test only: ``aerostat_node`` with faults a test can arm through ``/wind`` (run as a script by the harness).

Started in place of the console entry point (``python test/fault_injection.py --ros-args ...``); the
node is the product's, with three functions wrapped in this process only, so nothing of it ships:

* a /wind sample with ``vector.x`` = :data:`RAISE_IN_INPUT` raises in the input path (the wind check);
* :data:`RAISE_IN_STEP` arms a fault in the next step (``Simulation.step``);
* :data:`RAISE_IN_PUBLISH` arms a fault in the next publication (``TelemetryEncoder.encode``).

An arming sample is then taken as a sample of :data:`CARRIER_WIND` m/s (the default mean wind), so
the simulator's wind stays as it was.
"""

from __future__ import annotations

import sys

import aerostat_node.node as node_module
from tether_sim.simulation import Simulation
from tether_sim_ros.cdr import TelemetryEncoder

RAISE_IN_INPUT, RAISE_IN_STEP, RAISE_IN_PUBLISH = 101.0, 102.0, 103.0
CARRIER_WIND = 20.0
_armed = {"step": False, "publish": False}


def _install() -> None:
    check_wind, step, encode = node_module.check_wind, Simulation.step, TelemetryEncoder.encode

    def checked(frame_id, x, y, z, max_speed):
        if x == RAISE_IN_INPUT:
            raise RuntimeError("injected fault in the input path")
        if x in (RAISE_IN_STEP, RAISE_IN_PUBLISH):
            _armed["step" if x == RAISE_IN_STEP else "publish"] = True
            x = CARRIER_WIND
        return check_wind(frame_id, x, y, z, max_speed)

    def stepped(self, dt=None):
        if _armed["step"]:
            _armed["step"] = False
            raise ZeroDivisionError("injected fault in the step")
        return step(self, dt)

    def encoded(self, *args, **kwargs):
        if _armed["publish"]:
            _armed["publish"] = False
            raise OSError("injected fault in publishing")
        return encode(self, *args, **kwargs)

    node_module.check_wind = checked
    Simulation.step = stepped
    TelemetryEncoder.encode = encoded


if __name__ == "__main__":
    _install()
    sys.exit(node_module.main())
