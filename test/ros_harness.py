"""Test helpers for the process tests (test_ros_*.py): node processes and an in-process listener.

* :class:`Graph` owns a reserved ROS domain id (``domain_coordinator``), localhost-only discovery,
  and every node process the test starts (console entry points, as a person runs them); it stops
  them all at the end, also when the test failed, and cleans Fast DDS shared-memory files left by a
  SIGKILL.
* :class:`Listener` is an rclpy node in its own context, spun in a thread, that records what it
  hears and waits on conditions with a timeout (never a fixed sleep); :func:`listening` makes one
  on a graph's domain, subscribed before anything starts, and closes it at the end.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent


def executable(name: str) -> str:
    path = BIN / name
    assert path.exists(), f"{path} missing: run 'pip install -e .' (make test does)"
    return str(path)


def wait_until(predicate: Callable[[], bool], timeout: float, interval: float = 0.02) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` s have passed; returns its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


@dataclass
class NodeProcess:
    """A node started from its console entry point; output goes to a log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log: Path

    def text(self) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""

    def wait_for_log(self, needle: str, timeout: float = 20.0) -> bool:
        return wait_until(lambda: needle in self.text(), timeout)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 15.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            # a hung node: its threads' Python stacks first (SIGUSR1: faulthandler, see run_node), into its log
            self.popen.send_signal(signal.SIGUSR1)
            wait_until(lambda: "most recent call first" in self.text(), 5.0)
            self.popen.kill()
            self.popen.wait(timeout=5.0)
            log = "\n".join(self.text().splitlines()[-60:])
            raise AssertionError(f"{self.name} did not stop within {timeout} s after signal {sig}; "
                                 f"the end of its log:\n{log}") from None


@dataclass
class Graph:
    """A ROS domain for one test module, and the node processes started in it."""

    domain_id: int
    workdir: Path
    processes: list[NodeProcess] = field(default_factory=list)
    killed: bool = False

    @property
    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["PYTHONUNBUFFERED"] = "1"
        env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
        return env

    def start(self, name: str, *ros_args: str, args: Sequence[str] = ()) -> NodeProcess:
        """Start the console entry point ``name`` with ``--ros-args ros_args``."""
        command = [executable(name), *args]
        if ros_args:
            command += ["--ros-args", *ros_args]
        return self.start_command(name, command)

    def start_command(self, name: str, command: Sequence[str]) -> NodeProcess:
        """Start any command in the domain (stdout and stderr to a log file)."""
        log = self.workdir / f"{name}-{len(self.processes)}.log"
        command = list(command)
        with open(log, "wb") as out:
            popen = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=self.env, cwd=self.workdir)
        process = NodeProcess(name, popen, log)
        self.processes.append(process)
        return process

    def run(self, command: Sequence[str], timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
        return subprocess.run(list(command), env=self.env, cwd=self.workdir, capture_output=True, text=True,
                              timeout=timeout, check=False)

    def close(self) -> None:
        for process in reversed(self.processes):
            if process.popen.poll() is None:
                process.popen.send_signal(signal.SIGINT)
        for process in self.processes:
            try:
                process.popen.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.popen.kill()
                process.popen.wait(timeout=5.0)
        if self.killed:
            fastdds = BIN / "fastdds"
            if fastdds.exists():
                subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, timeout=30, check=False)


@contextmanager
def ros_graph() -> Iterator[Graph]:
    """A reserved domain id, localhost discovery, a work directory; all processes stopped on exit."""
    import domain_coordinator

    previous = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    with domain_coordinator.domain_id() as domain, tempfile.TemporaryDirectory(prefix="tether_sim_ros_") as tmp:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        graph = Graph(int(domain), Path(tmp))
        try:
            yield graph
        finally:
            graph.close()
            for key, value in previous.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value


@dataclass
class Received:
    msg: Any
    wall: float  # time.time() at reception
    mono: float


class Listener:
    """An rclpy node in its own context, spun in a background thread, recording what it hears."""

    def __init__(self, domain_id: int, name: str = "test_listener") -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Condition()
        self.messages: dict[str, list[Received]] = defaultdict(list)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def subscribe(self, topic: str, msg_type: type, depth: int = 1000) -> None:
        def received(msg: Any) -> None:
            with self.lock:
                self.messages[topic].append(Received(msg, time.time(), time.monotonic()))
                self.lock.notify_all()

        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(msg_type, topic, received, qos)

    def count(self, topic: str) -> int:
        with self.lock:
            return len(self.messages[topic])

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self.lock:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self.lock.wait(timeout=min(remaining, 0.1))
            return True

    def wait_count(self, topic: str, count: int, timeout: float) -> bool:
        return self.wait_for(lambda: len(self.messages[topic]) >= count, timeout)

    def call(self, srv_type: type, name: str, request: Any, timeout: float = 10.0) -> Any:
        client = self.node.create_client(srv_type, name)
        try:
            assert client.wait_for_service(timeout_sec=timeout), f"service {name} not available"
            future = client.call_async(request)
            assert wait_until(future.done, timeout), f"service {name} did not answer"
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@contextmanager
def listening(graph: Graph, subscriptions: Mapping[str, type]) -> Iterator[Listener]:
    """A :class:`Listener` on ``graph``'s domain, subscribed to ``subscriptions`` (topic: message class)
    before the test starts any node; closed on exit, also when the test failed."""
    listener = Listener(graph.domain_id)
    try:
        for topic, msg_type in subscriptions.items():
            listener.subscribe(topic, msg_type)
        yield listener
    finally:
        listener.close()
