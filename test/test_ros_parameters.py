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


def test_when_a_change_applies_comes_from_the_table_and_types_stay(context):
    """Which keys wait for the reset is the table's (ParameterSpec.applies, NodeParameter.at_once), for every key;
    a change of such a key waits in ``pending``, an at-once one does not; an integer for a float key is taken
    as that float and the parameter stays a double; another node's key is refused with the reason."""
    from rclpy.parameter import Parameter

    from aerostat_node.node import ELSEWHERE, PHYSICS

    node = Node("applies_check", context=context)
    try:
        settings = ParameterSet(node, AEROSTAT_PARAMETERS, physics=PHYSICS, elsewhere=ELSEWHERE, reset=True)
        specs = {spec.name: spec for spec in parameter_specs()}
        for name, spec in specs.items():
            section = name.split(".")[0]
            expected = spec.applies if section in PHYSICS else f"refused ({ELSEWHERE[section]}'s)"
            assert settings.applies(name) == expected, name
            assert node.describe_parameter(name).description.endswith(
                f"a change applies {expected}" if expected.startswith("at ") else expected), name
        assert [name for name, spec in specs.items() if spec.at_once] == ["tether.breaking_load"]
        results = node.set_parameters([Parameter("tether.length", value=900), Parameter("output_rate", value=2),
                                       Parameter("tether.breaking_load", value=50000)])
        assert all(r.successful for r in results)
        assert settings.pending == {"tether.length": 900.0}
        assert node.get_parameter("tether.length").type_ is Parameter.Type.DOUBLE
        assert settings.params.tether.length == 900.0 and settings.params.tether.breaking_load == 50000.0
        assert settings.take_pending() == {"tether.length": 900.0} and settings.pending == {}
        refused = node.set_parameters([Parameter("turbulence.sigma", value=2.0)])[0]
        assert not refused.successful and refused.reason == ("turbulence.sigma: not used by applies_check; set it on "
                                                             "gust_node")
    finally:
        node.destroy_node()


def test_the_committed_applies_table_is_the_generated_one():
    import importlib.util

    from ros_harness import ROOT

    spec = importlib.util.spec_from_file_location("gen_node_parameters", ROOT / "tools" / "gen_node_parameters.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert (ROOT / "docs" / "aerostat_node_parameters.md").read_text() == tool.render(), \
        "run .venv/bin/python tools/gen_node_parameters.py"


def test_an_integer_at_start_for_a_float_key_is_that_float_and_a_string_is_refused(context):
    """``-p tether.length:=900`` (an integer override) declares a double 900.0; ``-p tether.length:=long`` stops
    the start with the key and its allowed values."""
    from rclpy.parameter import Parameter

    from tether_sim_ros.parameters import StartupParameterError

    node = Node("override_check", context=context, parameter_overrides=[Parameter("tether.length", value=900)])
    try:
        settings = ParameterSet(node, own=(), physics=("tether",))
        assert settings.params.tether.length == 900.0
        assert node.get_parameter("tether.length").type_ is Parameter.Type.DOUBLE
    finally:
        node.destroy_node()
    node = Node("override_bad", context=context, parameter_overrides=[Parameter("tether.length", value="long")])
    try:
        with pytest.raises(StartupParameterError, match=r"^tether.length = 'long': expected a number in \(0, 100000\]"):
            ParameterSet(node, own=(), physics=("tether",))
    finally:
        node.destroy_node()


def test_aerostat_node_help_lists_every_parameter_with_when_it_applies_and_starts_nothing():
    import subprocess

    from ros_harness import executable

    done = subprocess.run([executable("aerostat_node"), "--help"], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert "trimmed at" not in done.stdout + done.stderr  # the simulator did not start
    rows = {line.split("|")[1].strip(" `"): line.split("|")[2].strip() for line in done.stdout.splitlines()
            if line.startswith("| `")}
    assert rows["winch.max_speed"] == "at ~/reset" and rows["tether.breaking_load"] == "at once"
    assert rows["mode"] == "read-only" and rows["gust.speed"] == "refused (gust_node's)"
    assert set(rows) == {p.name for p in AEROSTAT_PARAMETERS} | {s.name for s in parameter_specs()}
