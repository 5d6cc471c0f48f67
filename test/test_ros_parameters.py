"""The nodes' parameter descriptors carry the parameter table's ranges (one in-process node, no DDS traffic)."""

from __future__ import annotations

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

import domain_coordinator
import rclpy
from rclpy.context import Context
from rclpy.node import Node

from aerostat_node.node import PARAMETERS as AEROSTAT_PARAMETERS
from gust_node.node import PARAMETERS as GUST_PARAMETERS
from recorder_node.node import PARAMETERS as RECORDER_PARAMETERS
from replay_node.node import PARAMETERS as REPLAY_PARAMETERS
from tether_sim.params import ParameterError, parameter_specs, range_text
from tether_sim_ros.parameters import NodeParameter, ParameterSet
from winch_controller.node import PARAMETERS as WINCH_CONTROLLER_PARAMETERS

OWN = {
    "aerostat_node": AEROSTAT_PARAMETERS,
    "gust_node": GUST_PARAMETERS,
    "recorder_node": RECORDER_PARAMETERS,
    "replay_node": REPLAY_PARAMETERS,
    "winch_controller": WINCH_CONTROLLER_PARAMETERS,
}


@pytest.fixture(scope="module")
def context():
    """An rclpy context of its own, on a reserved domain id, discovery limited to this machine."""
    with pytest.MonkeyPatch.context() as env, domain_coordinator.domain_id() as domain:
        env.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        ros = Context()
        rclpy.init(context=ros, domain_id=int(domain))
        try:
            yield ros
        finally:
            rclpy.try_shutdown(context=ros)


def _ranges(descriptor) -> tuple:
    floats = [(r.from_value, r.to_value) for r in descriptor.floating_point_range]
    ints = [(r.from_value, r.to_value) for r in descriptor.integer_range]
    return floats, ints


def _expected(kind: type, lo, hi) -> tuple:
    if lo is None or hi is None:
        return [], []
    if kind is float:
        return [(float(lo), float(hi))], []
    if kind is int:
        return [], [(int(lo), int(hi))]
    return [], []


def test_every_physics_descriptor_has_the_table_range(context):
    node = Node("parameter_table_check", context=context)
    try:
        ParameterSet(node, own=())
        specs = parameter_specs()
        descriptors = node.describe_parameters([spec.name for spec in specs])
        for spec, descriptor in zip(specs, descriptors, strict=True):
            assert descriptor.name == spec.name
            assert _ranges(descriptor) == _expected(spec.kind, spec.lo, spec.hi), spec.name
            assert descriptor.additional_constraints == spec.allowed, spec.name
    finally:
        node.destroy_node()


@pytest.mark.parametrize("node_name", sorted(OWN))
def test_every_own_descriptor_has_the_range_its_check_applies(context, node_name):
    """A node's own parameters: descriptor range and text are the ones the table's check (params.check_value) uses."""
    own: tuple[NodeParameter, ...] = OWN[node_name]
    node = Node(f"{node_name}_check", context=context)
    try:
        ParameterSet(node, own=own, physics=())
        descriptors = node.describe_parameters([p.name for p in own])
        for p, descriptor in zip(own, descriptors, strict=True):
            assert _ranges(descriptor) == _expected(p.kind, p.lo, p.hi), p.name
            assert descriptor.additional_constraints == range_text(p.kind, p.lo, p.hi, p.lo_open, p.hi_open, p.choices)
            assert p.check(p.default if p.default is not None else []) is not None
    finally:
        node.destroy_node()


def test_a_node_parameter_is_refused_with_the_table_message():
    rate = NodeParameter("shape_rate", 5.0, "rate", "Hz", lo=0.0, lo_open=True, hi=1000.0)
    with pytest.raises(ParameterError, match=r"^shape_rate = 0\.0: expected a number in \(0, 1000\]$"):
        rate.check(0.0)
    topics = NodeParameter("topics", [], "topics", kind=list)
    assert topics.check(None) == [] and topics.check(["/a"]) == ["/a"]
    with pytest.raises(ParameterError, match=r"^topics = '/a': expected a list of strings$"):
        topics.check("/a")
