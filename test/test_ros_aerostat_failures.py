"""aerostat_node in-process: a solver failure or a non-finite state is reported and the last good state held."""

from __future__ import annotations

import dataclasses
import math

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

import domain_coordinator
import rclpy
from std_srvs.srv import Trigger

from aerostat_node.node import AerostatNode
from tether_sim.system import CoupledSolverError


@pytest.fixture(scope="module")
def node():
    with domain_coordinator.domain_id() as domain:
        rclpy.init(args=["--ros-args", "-p", "mode:=fast"], domain_id=int(domain))
        try:
            aerostat = AerostatNode()
            published: dict[str, list] = {"diagnostics": [], "outputs": []}
            aerostat._diagnostics.publish = published["diagnostics"].append
            for publisher in aerostat._outputs.values():
                publisher.publish = published["outputs"].append
            aerostat.published = published
            yield aerostat
            aerostat.destroy_node()
        finally:
            rclpy.try_shutdown()


def errors(node) -> list:
    return [s for msg in node.published["diagnostics"] for s in msg.status if s.level == b"\x02"]


def test_solver_failure_is_reported_and_the_state_held(node, monkeypatch):
    node.system.step()  # one good step
    good_time, good_state = node.system.time, node.system.X.copy()

    def fail(dt=None):
        raise CoupledSolverError("coupled Newton iteration did not converge", good_time + node.dt, "hull state 2")

    monkeypatch.setattr(node.system, "step", fail)
    assert not node._advance()
    assert "solver failure" in node._failure
    assert any("solver failure" in s.message for s in errors(node))
    outputs = len(node.published["outputs"])
    assert not node._advance()  # held: no further steps, nothing published
    assert len(node.published["outputs"]) == outputs
    assert node.system.time == good_time and (node.system.X == good_state).all()
    monkeypatch.undo()
    answer = node._on_reset(Trigger.Request(), Trigger.Response())
    assert answer.success and node._failure == "" and node.system.time == 0.0


def test_non_finite_state_is_never_published(node, monkeypatch):
    real = node.system.telemetry

    def nan_telemetry():
        tel = real()
        return dataclasses.replace(tel, pitch_rad=math.nan)

    monkeypatch.setattr(node.system, "telemetry", nan_telemetry)
    before = len(node.published["outputs"])
    assert not node._advance()
    assert len(node.published["outputs"]) == before
    assert "non-finite" in node._failure
    monkeypatch.undo()
    assert node._on_reset(Trigger.Request(), Trigger.Response()).success
