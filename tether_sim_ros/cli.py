"""``tether-sim-ros``: the few ``ros2`` CLI verbs the suite needs, for machines without the ``ros2`` CLI.

The ``ros2`` command line (ros2cli) is not on PyPI, so a venv with the Jazzy wheels has none. This
command does what a user of the suite needs from it, through the public rclpy API and the standard
services every rclpy node offers:

* ``param list NODE``: ``rcl_interfaces/srv/ListParameters`` on ``/NODE/list_parameters``;
* ``param get NODE KEY``: ``rcl_interfaces/srv/GetParameters`` on ``/NODE/get_parameters``;
* ``param set NODE KEY VALUE``: ``rcl_interfaces/srv/SetParameters`` on ``/NODE/set_parameters``.
  VALUE is read as YAML (``1.5``, ``true``, ``fast``, ``[a, b]``) and then given the type of the
  parameter's current value, so ``1`` for a float parameter is sent as 1.0 (``ros2 param set`` would
  send an integer); a refused change exits 1 with the node's reason;
* ``call NODE SERVICE``: ``std_srvs/srv/Trigger`` on ``/NODE/SERVICE`` (``aerostat_node reset``,
  ``gust_node trigger_gust``); exits 1 when the service answers ``success: false``;
* ``topic list [-t]``: the topics on the graph (with their types);
* ``topic echo TOPIC [--count N]``: every message on TOPIC as YAML, ``---`` between messages.

Node names may be given with or without the leading ``/``. The domain is ``ROS_DOMAIN_ID`` as for
any node. Exit status: 0 done (also after Ctrl-C), 1 no answer within ``--timeout`` or a refusal,
2 a bad argument; errors are one line on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import yaml

__all__ = ["main", "message_to_yaml"]

DISCOVERY_SETTLE_S = 2.0
"""``topic list``: the graph is taken as discovered once its nodes and topics have not changed for this long (s)."""


ECHO_DEPTH = 10000
"""``topic echo``'s reader history: DDS receives (and acknowledges) into it on its own thread, so a burst (a
replay at ten times its speed) waits there while Python prints, instead of being dropped as the oldest of
a short history."""

RESEND_AFTER_S = 1.0
"""A service request with no answer after this long is sent again (see :func:`_call`)."""


class CommandError(Exception):
    """A verb that cannot be done: one line on stderr, exit status 1."""


def _service_name(node: str, service: str) -> str:
    return "/" + node.strip("/") + "/" + service


def _call(ros: Any, srv_type: type, name: str, request: Any, timeout: float) -> Any:
    """The response of service ``name``, or CommandError after ``timeout`` s.

    A request is sent again when it has had no answer for RESEND_AFTER_S: a server that has not yet
    discovered a brand-new client's response reader drops the response (Fast DDS logs "failed to send
    response"), which a one-shot command would otherwise wait out. The verbs here are safe to repeat
    (a get, a set to the same value, a reset to trim).
    """
    import rclpy

    deadline = time.monotonic() + timeout
    client = ros.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise CommandError(f"no service {name} within {timeout:g} s (is the node running, in this ROS_DOMAIN_ID?)")
        while time.monotonic() < deadline:
            future = client.call_async(request)
            rclpy.spin_until_future_complete(ros, future, timeout_sec=min(RESEND_AFTER_S, deadline - time.monotonic()))
            if future.done():
                return future.result()
            client.remove_pending_request(future)
        raise CommandError(f"{name} did not answer within {timeout:g} s")
    finally:
        ros.destroy_client(client)


def _parameter_value_text(value: Any) -> str:
    """A ``rcl_interfaces/msg/ParameterValue`` as text (YAML flow style for arrays)."""
    from rclpy.parameter import parameter_value_to_python

    python = parameter_value_to_python(value)
    if isinstance(python, (list, tuple)):
        return yaml.safe_dump(list(python), default_flow_style=True).strip()
    if isinstance(python, bool):
        return str(python).lower()
    return str(python)


def _get(ros: Any, node: str, key: str, timeout: float) -> Any:
    from rcl_interfaces.msg import ParameterType
    from rcl_interfaces.srv import GetParameters

    response = _call(ros, GetParameters, _service_name(node, "get_parameters"), GetParameters.Request(names=[key]),
                     timeout)
    if not response.values or response.values[0].type == ParameterType.PARAMETER_NOT_SET:
        raise CommandError(f"{node.strip('/')} has no parameter {key!r} (tether-sim-ros param list {node.strip('/')})")
    return response.values[0]


def _typed(key: str, text: str, current: Any) -> Any:
    """VALUE read as YAML, given the current parameter's type where the two agree (1 -> 1.0 for a float)."""
    from rcl_interfaces.msg import ParameterType

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    if current.type == ParameterType.PARAMETER_DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if current.type == ParameterType.PARAMETER_STRING and not isinstance(value, str):
        return text
    if current.type == ParameterType.PARAMETER_STRING_ARRAY and isinstance(value, list):
        return [str(v) for v in value]
    if value is None:
        raise CommandError(f"{key} = {text!r}: an empty value cannot be set")
    return value


def _param(ros: Any, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import ListParameters, SetParameters
    from rclpy.parameter import Parameter

    if args.verb == "list":
        response = _call(ros, ListParameters, _service_name(args.node, "list_parameters"), ListParameters.Request(),
                         args.timeout)
        for name in sorted(response.result.names):
            print(name)
        return 0
    current = _get(ros, args.node, args.key, args.timeout)
    if args.verb == "get":
        print(_parameter_value_text(current))
        return 0
    value = _typed(args.key, args.value, current)
    request = SetParameters.Request(parameters=[Parameter(args.key, value=value).to_parameter_msg()])
    response = _call(ros, SetParameters, _service_name(args.node, "set_parameters"), request, args.timeout)
    result = response.results[0]
    if not result.successful:
        raise CommandError(f"{args.node.strip('/')} refused {args.key} = {args.value}: {result.reason}")
    print(f"set {args.key} = {_parameter_value_text(Parameter(args.key, value=value).get_parameter_value())}")
    return 0


def _trigger(ros: Any, args: argparse.Namespace) -> int:
    from std_srvs.srv import Trigger

    name = _service_name(args.node, args.service)
    response = _call(ros, Trigger, name, Trigger.Request(), args.timeout)
    print(f"success: {str(response.success).lower()}\nmessage: {response.message}")
    return 0 if response.success else 1


def _topics(ros: Any, timeout: float) -> dict[str, list[str]]:
    """The graph's topics once discovery has settled, at most ``timeout`` s.

    Settled: neither the nodes nor the topics seen have changed for DISCOVERY_SETTLE_S (each
    participant is discovered on its own, and its topics after it), and at least one node besides
    this one is seen.
    """
    import rclpy

    deadline = time.monotonic() + timeout
    seen: tuple[Any, Any] = (None, None)
    stable_since = time.monotonic()
    while time.monotonic() < deadline:
        rclpy.spin_once(ros, timeout_sec=0.1)
        now = (sorted(ros.get_node_names_and_namespaces()), dict(ros.get_topic_names_and_types()))
        if now != seen:
            seen, stable_since = now, time.monotonic()
        elif len(now[0]) > 1 and time.monotonic() - stable_since >= DISCOVERY_SETTLE_S:
            break
    return seen[1] or {}


def _plain(value: Any) -> Any:
    """A message as plain Python (dicts in field order, lists, numbers, strings), for YAML."""
    if hasattr(value, "get_fields_and_field_types"):
        return {field: _plain(getattr(value, field)) for field in value.get_fields_and_field_types()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (str, bool, int, float)):
        return value
    if hasattr(value, "tolist"):  # numpy arrays and scalars (fixed-size arrays, e.g. covariances)
        return _plain(value.tolist())
    if hasattr(value, "__iter__"):  # lists and array.array (sequences of numbers)
        return [_plain(v) for v in value]
    return value


def message_to_yaml(msg: Any) -> str:
    """``msg`` as YAML, its fields in definition order, arrays of numbers on one line."""
    return yaml.safe_dump(_plain(msg), sort_keys=False, default_flow_style=None, width=1000)


def _message_class(type_name: str) -> type:
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _topic_list(ros: Any, args: argparse.Namespace) -> int:
    for name, types in sorted(_topics(ros, args.timeout).items()):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _topic_echo(ros: Any, args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    topic = args.topic if args.topic.startswith("/") else "/" + args.topic
    deadline = time.monotonic() + args.timeout
    types: list[str] = []
    while not types and time.monotonic() < deadline:
        types = dict(ros.get_topic_names_and_types()).get(topic, [])
        if not types:
            rclpy.spin_once(ros, timeout_sec=0.1)
    if not types:
        raise CommandError(f"no topic {topic} within {args.timeout:g} s (tether-sim-ros topic list)")
    received = 0

    def show(msg: Any) -> None:
        nonlocal received
        if args.count and received >= args.count:
            return
        received += 1
        print(message_to_yaml(msg) + "---", flush=True)

    ros.create_subscription(_message_class(types[0]), topic, show,
                            QoSProfile(depth=ECHO_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
    while not args.count or received < args.count:
        rclpy.spin_once(ros, timeout_sec=0.5)
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tether-sim-ros",
        description="Parameters, services and topics of running nodes, for machines without the ros2 CLI "
                    "(ros2 param / service call / topic in their simplest forms). The domain is ROS_DOMAIN_ID.",
    )
    parser.add_argument("--timeout", type=float, default=10.0, metavar="S",
                        help="seconds to wait for a node's service or a topic to appear (default 10)")
    commands = parser.add_subparsers(dest="command", required=True)
    param = commands.add_parser("param", help="list, get or set a node's parameters").add_subparsers(
        dest="verb", required=True)
    listed = param.add_parser("list", help="the names of NODE's parameters")
    listed.add_argument("node", metavar="NODE")
    get = param.add_parser("get", help="the value of KEY on NODE")
    get.add_argument("node", metavar="NODE")
    get.add_argument("key", metavar="KEY")
    put = param.add_parser("set", help="set KEY on NODE to VALUE (YAML, typed as the current value)")
    put.add_argument("node", metavar="NODE")
    put.add_argument("key", metavar="KEY")
    put.add_argument("value", metavar="VALUE")
    for part in (listed, get, put):
        part.set_defaults(handler=_param)
    call = commands.add_parser("call", help="call NODE's std_srvs/Trigger service SERVICE (reset, trigger_gust)")
    call.add_argument("node", metavar="NODE")
    call.add_argument("service", metavar="SERVICE")
    call.set_defaults(handler=_trigger)
    topic = commands.add_parser("topic", help="list the topics, or print a topic's messages").add_subparsers(
        dest="verb", required=True)
    topics = topic.add_parser("list", help="every topic on the graph")
    topics.add_argument("-t", "--show-types", action="store_true", help="with the message types")
    topics.set_defaults(handler=_topic_list)
    echo = topic.add_parser("echo", help="print TOPIC's messages as YAML")
    echo.add_argument("topic", metavar="TOPIC")
    echo.add_argument("--count", type=int, default=0, metavar="N", help="exit after N messages (default: never)")
    echo.set_defaults(handler=_topic_echo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tether-sim-ros``; returns the exit status (see the module docstring)."""
    args = _parser().parse_args(argv)
    if args.timeout <= 0 or getattr(args, "count", 0) < 0:
        print("tether-sim-ros: error: --timeout must be > 0 and --count >= 0", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    ros = rclpy.create_node(f"tether_sim_ros_{os.getpid()}", start_parameter_services=False)
    try:
        return int(args.handler(ros, args))
    except CommandError as exc:
        print(f"tether-sim-ros: error: {exc}", file=sys.stderr, flush=True)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except BrokenPipeError:  # stdout closed by its reader (| head): not an error of this command
        sys.stdout = open(os.devnull, "w")  # the interpreter flushes and closes it at exit
        return 0
    finally:
        ros.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
