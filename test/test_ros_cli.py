"""``tether-sim-ros``, the nodes' ``--help`` and the README's ROS shell snippets, against real node processes.

One real-time gust_node + aerostat_node per module (own domain id, localhost discovery) for the
command's verbs, checked against what an in-process listener reads through rclpy itself and against
the shipped YAML. The snippets that start nodes of their own (the real-time suite, fast mode and
the replay, the reference controller) each get a domain of their own.
"""

from __future__ import annotations

import importlib
import os
import re
import signal
import subprocess
import sys

import pytest
import yaml
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters
from readme_snippets import snippet, workdir
from ros_harness import ROOT, executable, listening, ros_graph, wait_until
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

from tether_sim.messages import TOPICS
from tether_sim.params import parameter_specs
from tether_sim_ros.node_help import NODE_MODULES, node_parameter_table

CONFIG = yaml.safe_load((ROOT / "config" / "kari_32m.yaml").read_text())["/**"]["ros__parameters"]
"""The shipped defaults, read here with PyYAML (not through tether_sim.params)."""


def shipped(key: str):
    section, name = key.split(".", 1)
    return CONFIG[section][name]


def tool(graph, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    return graph.run([executable("tether-sim-ros"), *args], timeout=timeout)


@pytest.fixture(scope="module")
def nodes():
    with ros_graph() as graph, listening(graph, {"/winch/state": JointState}) as listener:
        workdir(graph.workdir)
        graph.start("gust_node")
        aerostat = graph.start("aerostat_node")
        assert listener.wait_count("/winch/state", 3, timeout=120.0), aerostat.text()
        yield graph, listener, aerostat


# -- --help ------------------------------------------------------------------------------------------

def _help_defaults(text: str) -> dict[str, str]:
    return dict(re.findall(r"^  (\S+) = (.*?) \[", text, re.M))


def test_every_node_answers_help_with_its_parameters_without_starting_ros() -> None:
    """``NODE --help`` exits 0 and lists every own parameter with its unit, under a ROS_DOMAIN_ID that would
    make rclpy.init fail: a node that started ROS exits 1 there."""
    env = {**os.environ, "ROS_DOMAIN_ID": "not-a-number"}
    for module_name in NODE_MODULES:
        module = importlib.import_module(module_name)
        result = subprocess.run([executable(module.NAME), "--help"], capture_output=True, text=True, timeout=60,
                                env=env, check=False)
        assert result.returncode == 0, (module.NAME, result.stderr)
        assert result.stdout.startswith(f"usage: {module.NAME} "), result.stdout[:200]
        listed = _help_defaults(result.stdout)
        for p in module.PARAMETERS:
            assert p.name in listed, (module.NAME, p.name)
            assert f"  {p.name} = {listed[p.name]} [{p.unit}]: {p.description}" in result.stdout
    started = subprocess.run([executable("gust_node")], capture_output=True, text=True, timeout=60, env=env,
                             check=False)
    assert started.returncode != 0 and "ROS_DOMAIN_ID" in started.stderr  # the control: without --help it inits


def test_help_defaults_are_what_the_running_node_declares(nodes) -> None:
    """Every default ``aerostat_node --help`` and ``gust_node --help`` print equals the running node's value."""
    graph, _, _ = nodes
    for name, physics_keys in (("aerostat_node", ()), ("gust_node", ("wind.speed", "gust.speed", "sim.dt"))):
        text = subprocess.run([executable(name), "--help"], capture_output=True, text=True, timeout=60,
                              check=True).stdout
        listed = _help_defaults(text)
        module = importlib.import_module(f"{name}.node")
        for key in [p.name for p in module.PARAMETERS] + list(physics_keys):
            got = tool(graph, "param", "get", name, key)
            assert got.returncode == 0, got.stderr
            value = got.stdout.strip()
            shown = listed[key]
            if shown in ('""', "[] (empty)"):
                assert value in ("", "[]"), (name, key, value)
            else:
                try:
                    assert float(value) == float(shown), (name, key, value, shown)
                except ValueError:
                    assert value == shown, (name, key, value, shown)
        for key in physics_keys:
            assert float(listed[key]) == float(shipped(key)), key


def test_the_readme_node_parameter_table_is_current() -> None:
    """The README's node table is exactly the nodes' PARAMETERS (regenerate: tools/update_readme_params.py)."""
    readme = (ROOT / "README.md").read_text()
    start = readme.index("<!-- node-params-table:start -->\n") + len("<!-- node-params-table:start -->\n")
    table = readme[start : readme.index("<!-- node-params-table:end -->")]
    assert table == node_parameter_table([importlib.import_module(m) for m in NODE_MODULES])


# -- tether-sim-ros ----------------------------------------------------------------------------------

def _node_value(listener, node: str, key: str):
    response = listener.call(GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=[key]))
    return response.values[0]


def test_param_list_get_and_set(nodes) -> None:
    graph, listener, _ = nodes
    listed = tool(graph, "param", "list", "aerostat_node")
    assert listed.returncode == 0, listed.stderr
    names = set(listed.stdout.split())
    module = importlib.import_module("aerostat_node.node")
    assert {s.name for s in parameter_specs()} | {p.name for p in module.PARAMETERS} <= names
    got = tool(graph, "param", "get", "/aerostat_node", "tether.length")
    assert got.returncode == 0 and float(got.stdout) == float(shipped("tether.length")), got
    try:
        # "1" for a float key is sent as 1.0: the parameter stays a double (rclpy itself reads it back)
        put = tool(graph, "param", "set", "aerostat_node", "winch.max_speed", "1")
        assert put.returncode == 0 and put.stdout.strip() == "set winch.max_speed = 1.0", (put.stdout, put.stderr)
        value = _node_value(listener, "aerostat_node", "winch.max_speed")
        assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 1.0
        # out of range: refused by the node with the key and the range, one line, exit 1, value unchanged
        bad = tool(graph, "param", "set", "aerostat_node", "winch.max_speed", "500")
        lines = bad.stderr.strip().splitlines()
        assert bad.returncode == 1 and len(lines) == 1 and "winch.max_speed" in lines[0] and "100" in lines[0], bad
        assert _node_value(listener, "aerostat_node", "winch.max_speed").double_value == 1.0
    finally:
        assert tool(graph, "param", "set", "aerostat_node", "winch.max_speed", "1.5").returncode == 0
    missing = tool(graph, "param", "get", "aerostat_node", "no.such_key")
    assert missing.returncode == 1 and "no parameter 'no.such_key'" in missing.stderr, missing


def test_call_answers_and_a_missing_service_is_one_line(nodes) -> None:
    graph, _, aerostat = nodes
    reset = tool(graph, "call", "aerostat_node", "reset")
    assert reset.returncode == 0 and reset.stdout.startswith("success: true"), (reset.stdout, reset.stderr)
    assert aerostat.wait_for_log("back to trim at t = 0", 10.0), aerostat.text()
    absent = tool(graph, "--timeout", "2", "call", "no_such_node", "reset")
    lines = absent.stderr.strip().splitlines()
    assert absent.returncode == 1 and len(lines) == 1 and "/no_such_node/reset" in lines[0], absent


def test_the_readme_inspect_snippet(nodes) -> None:
    """The README's shell lines against the running nodes: topics with their types, one /winch/state, sim.dt,
    the two Trigger services; compared with the topic table and the shipped YAML."""
    graph, _, _ = nodes
    result = graph.run(["bash", "-c", snippet("inspect")], timeout=180.0)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    for info in TOPICS:
        if info.publisher in ("aerostat_node", "gust_node") and info.topic != "/clock":  # /clock: fast mode only
            assert f"{info.topic} [{info.type}]" in out, info.topic
    message = yaml.safe_load(out[out.index("header:") : out.index("---")])
    assert message["name"] == ["winch"] and message["position"] == [float(shipped("tether.length"))]
    assert message["effort"][0] > 0.0 and message["velocity"] == [0.0]  # braked until a first command
    assert f"\n{float(shipped('sim.dt'))}\n" in out
    assert out.count("success: true") == 2, out


def test_topic_echo_ends_cleanly_on_ctrl_c(nodes) -> None:
    graph, _, _ = nodes
    echo = graph.start_command("echo", [executable("tether-sim-ros"), "topic", "echo", "/winch/state"])
    assert echo.wait_for_log("---", 30.0), echo.text()
    assert echo.stop(signal.SIGINT) == 0
    assert "Traceback" not in echo.text()


def test_the_readme_reach_the_nodes_snippet(nodes) -> None:
    graph, _, _ = nodes
    result = graph.run(["bash", "-e", "-c", snippet("reach-the-nodes")], timeout=120.0)
    assert result.returncode == 0, result.stderr
    assert "usage: aerostat_node" in result.stdout and "usage: tether-sim" in result.stdout


def test_the_rclpy_services_snippet_of_docs_ros(nodes) -> None:
    graph, listener, _ = nodes
    script = graph.workdir / "services.py"
    script.write_text(snippet("rclpy-services"))
    try:
        result = graph.run([sys.executable, str(script)], timeout=120.0)
        assert result.returncode == 0, result.stderr
        assert f"winch.max_speed = {float(shipped('winch.max_speed'))}" in result.stdout
        assert "set: True" in result.stdout and "reset: True back to trim" in result.stdout, result.stdout
        value = _node_value(listener, "aerostat_node", "winch.max_speed")
        assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 1.0
    finally:
        assert tool(graph, "param", "set", "aerostat_node", "winch.max_speed", "1.5").returncode == 0


# -- the README's snippets that start nodes of their own -------------------------------------------

def _run_script(graph, name: str, code: str, timeout: float) -> tuple[int, str]:
    process = graph.start_command(name, ["bash", "-c", code])
    try:
        status = process.popen.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.popen.kill()
        raise AssertionError(f"{name} did not end within {timeout} s:\n{process.text()[-3000:]}") from None
    return status, process.text()


def test_the_realtime_suite_and_ground_station_snippets() -> None:
    """Quick start (a) as a user runs it: the two nodes in the background, the ground station printing the
    tether's pull (down and upwind) until Ctrl-C, which ends it with status 0 and no traceback; then the
    snippet's last line ends both nodes (its ``wait`` returns only when they have exited)."""
    shell = snippet("realtime-suite")
    assert shell.count("\n# ") == 1
    hold = "while [ ! -e stop ]; do sleep 0.1; done   # the test's ground station runs meanwhile\n"
    code = re.sub(r"^# .*\n", hold, shell, flags=re.M)
    with ros_graph() as graph:
        workdir(graph.workdir)
        suite = graph.start_command("realtime-suite", ["bash", "-c", code])
        script = graph.workdir / "ground_station.py"
        script.write_text(snippet("ground-station"))
        station = graph.start_command("ground_station", [sys.executable, str(script)])
        try:
            assert wait_until(lambda: station.text().count("tether pulls the hull") >= 5, 120.0), (
                station.text(), suite.text())
        finally:
            status = station.stop(signal.SIGINT)
            (graph.workdir / "stop").touch()
        assert status == 0 and "Traceback" not in station.text(), station.text()
        line = [ln for ln in station.text().splitlines() if "tether pulls the hull" in ln][-1]
        fx, fz = (float(v) for v in re.search(r"\((-?\d+), (-?\d+)\) N", line).groups())
        assert fx < 0.0 and fz < 0.0  # down and upwind, towards the anchor
        assert suite.popen.wait(timeout=60.0) == 0, suite.text()


def test_the_fast_mode_and_replay_snippets() -> None:
    """Quick start (b): fast mode by hand ends every node it started and leaves a bag of 601 poses and 12
    topics (read by rosbags, not by this project's reader); the replay hands every one of those poses, in
    order and with their stamps, to the echo that subscribed after it started."""
    with ros_graph() as graph:
        workdir(graph.workdir)
        status, log = _run_script(graph, "fast-mode", snippet("fast-mode"), 300.0)
        assert status == 0, log[-3000:]
        assert "Traceback" not in log
        with AnyReader([graph.workdir / "run.mcap"]) as reader:
            topics = {c.topic for c in reader.connections}
            poses = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                     if c.topic == "/aerostat/pose"]
        readme = (ROOT / "README.md").read_text()
        assert len(poses) == int(re.search(r"holds (\d+) poses", readme).group(1))
        assert len(topics) == int(re.search(r"and (\d+) topics", readme).group(1)), topics
        assert f"--count {len(poses)} " in snippet("replay")
        status, log = _run_script(graph, "replay", snippet("replay"), 300.0)
        assert status == 0, log[-3000:]
        echoed = [doc for doc in yaml.safe_load_all((graph.workdir / "poses.yaml").read_text()) if doc]
        assert [(d["header"]["stamp"]["sec"], d["header"]["stamp"]["nanosec"]) for d in echoed] == [
            (p.header.stamp.sec, p.header.stamp.nanosec) for p in poses]
        assert [d["pose"]["position"]["z"] for d in echoed] == [p.pose.position.z for p in poses]


def test_the_reference_controller_snippet() -> None:
    """Quick start (c)'s shell lines: the set point is changed at run time (the controller reads it back) and
    the last line ends both nodes."""
    with ros_graph() as graph:
        workdir(graph.workdir)
        status, log = _run_script(graph, "reference-controller", snippet("reference-controller"), 180.0)
        assert status == 0, log[-3000:]
        assert "set tension_setpoint = 7000.0" in log, log[-3000:]
        assert "Traceback" not in log
