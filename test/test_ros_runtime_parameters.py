"""aerostat_node's parameters set at run time through the parameter service: each takes effect when its
descriptor says (at once, or at ~/reset) or is refused with the reason.

One aerostat_node in real time on its own mean wind (no gust node), and an in-process listener that
calls ``/aerostat_node/set_parameters`` and ``~/reset`` as ``ros2 param set`` and ``ros2 service call``
would. A key of every section the node declares is changed in turn (the changes accumulate), each
against an oracle outside the node:

* the trim (tether, wind, hull, aero, environment, atmosphere): the first pose after the reset (step 0,
  the trim) and the drum tension in /winch/state against the core's statics, ``solve_trim`` of the
  same parameters (``tether-sim trim`` computes the same), to 1e-6 relative: the node's trim is that
  solve, and the published numbers go through CDR doubles unchanged; each change moves the trim by
  far more than that (checked), so a key left unapplied fails;
* ``sim.dt``: the spacing of the pose stamps (every step is published) is the new step, to the 1 ns of
  a stamp's rounding;
* ``winch.max_speed`` 0.5: a 1.4 m/s command is clipped to 0.5 m/s on /winch/state, and the warning
  quotes +-0.5;
* ``ground.height``: a grounded trim (buoyancy 1000 kg, wind 8 m/s: 363 m of tether on the ground) has
  no static shape over a ground 3 m below the anchor (the core's solve raises); the reset says so and
  is refused, the simulator keeps its last good state, and the ground back at 0 resets;
* at once: ``tether.breaking_load`` below the tension turns the load status ERROR without a reset;
  ``output_rate`` spaces the poses at once;
* refused with the reason: ``mode`` (read-only), ``gust.speed`` (not this node's), a string for a
  float; an integer for a float key is taken as a float and stays one.
"""

from __future__ import annotations

import itertools
import time

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from ros_harness import listening, ros_graph, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from tether_sim.params import load_params, with_overrides
from tether_sim.statics import StaticsError
from tether_sim.system import solve_trim
from tether_sim_ros.qos import OUTPUT_QOS

REL = 1e-6  # module docstring


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def node():
    heard = {"/aerostat/pose": PoseStamped, "/winch/state": JointState, "/diagnostics": DiagnosticArray}
    with ros_graph() as graph, listening(graph, heard) as listener:
        aerostat = graph.start("aerostat_node", "-p", "mode:=realtime")
        assert listener.wait_count("/aerostat/pose", 1, timeout=40.0), aerostat.text()
        yield listener, aerostat


APPLIED: dict = {}
"""Every physics key accepted so far in this module (the changes accumulate on the one node)."""


def _set(listener, **values) -> list:
    """Set ``values`` (``section__key`` for ``section.key``) through the parameter service; the results."""
    parameters = {name.replace("__", "."): value for name, value in values.items()}
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()
                                                for name, value in parameters.items()])
    results = listener.call(SetParameters, "/aerostat_node/set_parameters", request).results
    APPLIED.update({name: value for (name, value), result in zip(parameters.items(), results, strict=True)
                    if result.successful and "." in name})
    return results


def _new_origin(listener, called: float) -> float | None:
    """The stamp (s) of the new run's step 0: the first /diagnostics after ``called`` at simulated time 0 (its
    simulator status's ``time_s``); the run before the reset is further on, and its stamps are earlier."""
    for received in listener.messages["/diagnostics"]:
        if _stamp(received.msg) < called:
            continue
        for status in received.msg.status:
            if status.name == "aerostat_node: simulator" and {kv.key: kv.value for kv in status.values}.get(
                    "time_s") == "0.000":
                return _stamp(received.msg)
    return None


def _reset_and_trim(listener) -> tuple[str, PoseStamped, JointState]:
    """~/reset; the message, and the pose and winch state of the new run's step 0 (the trim)."""
    called = time.time()
    answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request())
    assert answer.success, answer.message

    def at_origin(topic: str):
        origin = _new_origin(listener, called)
        if origin is None:
            return None
        return next((r.msg for r in listener.messages[topic] if abs(_stamp(r.msg) - origin) < 1e-9), None)

    assert listener.wait_for(lambda: at_origin("/aerostat/pose") is not None
                             and at_origin("/winch/state") is not None, 40.0)
    return answer.message, at_origin("/aerostat/pose"), at_origin("/winch/state")


def test_every_section_takes_effect_at_reset_as_the_statics_predict(node):
    listener, _ = node
    base = load_params()
    previous = solve_trim(base)
    for key, value in (("tether.elastic_modulus", 5.0e9), ("wind.speed", 15.0), ("hull.buoyancy", 1400.0),
                       ("aero.cn_alpha", -0.02), ("environment.gravity", 9.7), ("atmosphere.anchor_altitude", 1000.0)):
        assert all(r.successful for r in _set(listener, **{key.replace(".", "__"): value})), key
        message, pose, winch = _reset_and_trim(listener)
        assert f"{key} = {value!r}" in message
        trim = solve_trim(with_overrides(base, APPLIED))
        assert pose.pose.position.z == pytest.approx(trim.hull_state[1], rel=REL), key
        assert winch.effort[0] == pytest.approx(trim.tether.tension_ground, rel=REL), key
        moved = abs(trim.tether.tension_ground - previous.tether.tension_ground) / previous.tether.tension_ground
        assert moved > 100 * REL, key  # the change is visible: an unapplied key fails the checks above
        previous = trim
    print(f"\ntrim after {len(APPLIED)} changes: z = {previous.hull_state[1]:.1f} m, drum tension "
          f"{previous.tether.tension_ground:.0f} N (defaults {solve_trim(base).hull_state[1]:.1f} m)")


def test_sim_dt_changes_the_step(node):
    listener, _ = node
    assert _set(listener, sim__dt=0.05)[0].successful
    _, first, _ = _reset_and_trim(listener)
    start = next(i for i, r in enumerate(listener.messages["/aerostat/pose"]) if r.msg is first)
    assert listener.wait_count("/aerostat/pose", start + 20, timeout=20.0)
    with listener.lock:
        stamps = [_stamp_ns(r.msg) for r in listener.messages["/aerostat/pose"][start:start + 20]]
    assert all(abs((b - a) - 50_000_000) <= 1 for a, b in itertools.pairwise(stamps)), stamps  # ns (rounded)


def test_winch_max_speed_applies_at_reset(node):
    listener, aerostat = node
    assert _set(listener, winch__max_speed=0.5)[0].successful
    _reset_and_trim(listener)
    publisher = listener.node.create_publisher(Float64, "/winch/command", OUTPUT_QOS)
    try:
        assert wait_until(lambda: publisher.get_subscription_count() >= 1, 10.0)
        start = listener.count("/winch/state")

        def settled() -> bool:
            publisher.publish(Float64(data=1.4))
            tail = [r.msg.velocity[0] for r in listener.messages["/winch/state"][start:]][-10:]
            return len(tail) == 10 and all(abs(v - 0.5) < 1e-9 for v in tail)

        assert wait_until(settled, 20.0, interval=0.1)
        with listener.lock:
            assert max(r.msg.velocity[0] for r in listener.messages["/winch/state"][start:]) <= 0.5
        assert aerostat.wait_for_log("/winch/command 1.4 m/s clipped to +0.5 m/s (allowed [-0.5, 0.5] m/s", 5.0)
    finally:
        listener.node.destroy_publisher(publisher)


def test_ground_height_applies_at_reset_and_a_reset_it_makes_impossible_is_refused(node):
    listener, _ = node
    grounded = {"hull.buoyancy": 1000.0, "wind.speed": 8.0, "environment.gravity": 9.81,
                "atmosphere.anchor_altitude": 0.0}
    assert all(r.successful for r in _set(listener, **{k.replace(".", "__"): v for k, v in grounded.items()}))
    _, pose, winch = _reset_and_trim(listener)
    params = with_overrides(load_params(), APPLIED)
    trim = solve_trim(params)
    assert trim.tether.grounded_length > 300.0  # a grounded trim, which the node flies too
    assert pose.pose.position.z == pytest.approx(trim.hull_state[1], rel=REL)
    assert winch.effort[0] == pytest.approx(trim.tether.tension_ground, rel=REL)
    assert _set(listener, ground__height=-3.0)[0].successful
    with pytest.raises(StaticsError) as statics:  # the oracle: the core's statics over that ground
        solve_trim(with_overrides(params, {"ground.height": -3.0}))
    answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request(), timeout=60.0)  # ~11 s of trying
    assert not answer.success and "cannot trim the aerostat" in answer.message and str(statics.value) in answer.message
    assert _set(listener, ground__height=0.0)[0].successful
    message, _, _ = _reset_and_trim(listener)
    assert "ground.height = 0.0" in message


def test_at_once_keys_apply_without_a_reset(node):
    listener, _ = node
    diagnostics = listener.count("/diagnostics")
    assert _set(listener, tether__breaking_load=1000.0)[0].successful  # below any trim tension here

    def overloaded() -> bool:
        return any(s.level == b"\x02" and "exceeds the breaking load 1000 N" in s.message
                   for r in listener.messages["/diagnostics"][diagnostics:] for s in r.msg.status)

    assert listener.wait_for(overloaded, 10.0)
    assert _set(listener, tether__breaking_load=60000.0, output_rate=2.0)[0].successful
    start = listener.count("/aerostat/pose")
    assert listener.wait_count("/aerostat/pose", start + 4, timeout=10.0)
    with listener.lock:
        stamps = [_stamp_ns(r.msg) for r in listener.messages["/aerostat/pose"][start + 1:start + 4]]
    assert all(abs((b - a) - 500_000_000) <= 1 for a, b in itertools.pairwise(stamps)), stamps  # ns (rounded)


def test_refused_with_the_reason_and_types_fixed(node):
    listener, _ = node
    mode = _set(listener, mode="fast")[0]
    assert not mode.successful and "read-only" in mode.reason
    gust = _set(listener, gust__speed=5.0)[0]
    assert not gust.successful and gust.reason == "gust.speed: not used by aerostat_node; set it on gust_node"
    text = _set(listener, tether__elastic_modulus="stiff")[0]
    assert not text.successful and "DOUBLE" in text.reason
    below = _set(listener, tether__elastic_modulus=-1.0)[0]  # rclpy's check of the descriptor's closed range
    assert not below.successful and "out of range Min: 0.0, Max: 10000000000000.0, value: -1.0" in below.reason
    at_open_end = _set(listener, tether__elastic_modulus=0.0)[0]  # the table's open end: the table's check
    assert not at_open_end.successful
    assert at_open_end.reason == "tether.elastic_modulus = 0.0: expected a number in (0, 1e+13]"
    assert _set(listener, tether__elastic_modulus=7_000_000_000)[0].successful  # an integer for a float key
    answer = listener.call(GetParameters, "/aerostat_node/get_parameters",
                           GetParameters.Request(names=["tether.elastic_modulus"]))
    value = answer.values[0]
    assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 7.0e9
