#!/usr/bin/env python3
"""Whole-product figures (issue 8 item 6), measured as processes and recorded with the machine's state.

Each figure runs the product as a person does (console commands, node processes) and records wall
time, CPU time (``os.wait4`` rusage or ``/proc/PID/stat``), peak/sampled resident memory, and the
load average before and after, in ``bench/results_product.json`` (figures already there and not
re-run are kept, so ``--only`` updates one figure at a time). The figures run one at a time.

    make bench-product                                   # everything (about 50 minutes)
    .venv/bin/python bench/bench_product.py --only turbulence_1h spectral_table3
    .venv/bin/python bench/bench_product.py --list

Figures (names for ``--only``):

* ``turbulence_1h``: ``tether-sim turbulence --wind 17.5 --sigma 0.9 --duration 3600 --out DIR``;
* ``table3_default``, ``table3_note_trim``: ``tether-sim table3 --out DIR --jobs 2`` (target <= 60 s),
  the second with ``--config config/kari_32m_note_trim.yaml`` (the default ground policy, as docs/results.md's table);
* ``spectral_table3``: ``tether-sim spectral --table3 --out DIR`` (compared with results_spectral.json);
* ``node_cpu``: ``aerostat_node`` in real time at 50 Hz (``sim.dt:=0.02``) fed by ``gust_node``
  (turbulence, same step), every output heard by a subscriber in this process; CPU time of the node
  process (``/proc/PID/stat`` utime+stime) over ``--node-window`` s after the first pose plus
  ``--node-settle`` s, in % of one core (target <= 5 %), and the pacer summary from /diagnostics;
* ``startup``: spawn to the first ``/aerostat/pose`` heard by a subscriber that was ready before the
  spawn (target <= 1.5 s warm), and ``tether-sim trim --json`` / ``tether-sim cable --top 430 880
  --json``, each cold (``NUMBA_CACHE_DIR`` a fresh empty directory: everything compiles) and then
  warm (the same directory again, ``--warm-repeat`` times);
* ``offline_24h``: ``tether-sim turbulence --duration 86400``, run under a pseudo-terminal so the
  command's own progress percentage maps wall time to simulated time; VmRSS sampled every 0.25 s;
* ``suite_long``: ``python -m tether_sim_ros.suite --model turbulence`` in fast mode: a 600 s probe
  run, then as long a run as fits in ``--suite-budget`` wall seconds (86400 s if it fits); VmRSS of
  aerostat_node and recorder_node sampled against the simulated time read from /diagnostics;
* ``bench_cable``, ``bench_coupled``: the existing benchmarks, re-recorded in their own JSON files;
* ``make_test``: ``make test`` (lint and the whole test suite) once, wall time.

ROS figures run in a domain reserved with ``domain_coordinator`` and localhost-only discovery.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import pty
import re
import select
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
RESULTS = ROOT / "bench" / "results_product.json"
TICK = os.sysconf("SC_CLK_TCK")
PACKAGES = (
    "tether_sim",
    "numpy",
    "numba",
    "llvmlite",
    "scipy",
    "matplotlib",
    "mcap",
    "rosbags",
    "ros-jazzy-rclpy",
    "ros-jazzy-rmw-fastrtps-cpp",
    "ros-jazzy-domain-coordinator",
)


# -- the machine -------------------------------------------------------------------------------
def machine() -> dict[str, Any]:
    cpu = ""
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    mem_kb = 0
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            mem_kb = int(line.split()[1])
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "uname": " ".join(platform.uname()),
        "cpu_model": cpu,
        "cores": os.cpu_count(),
        "memory_GiB": round(mem_kb / 2**20, 1),
        "python": platform.python_version(),
        "packages": versions,
    }


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


# -- processes ---------------------------------------------------------------------------------
def rss_kb(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def cpu_s(pid: int) -> float | None:
    """utime + stime of ``pid`` from /proc/PID/stat, in seconds."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2 :].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def children(pid: int) -> dict[int, str]:
    """Direct children of ``pid``: {pid: argv joined}."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
            if ppid == pid:
                found[int(entry.name)] = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (FileNotFoundError, ProcessLookupError, ValueError):
            continue
    return found


def run_process(
    command: Sequence[str],
    env: dict[str, str] | None = None,
    timeout: float = 3600.0,
    sample: Callable[[int, float], None] | None = None,
    period: float = 0.25,
    use_pty: bool = False,
    on_output: Callable[[str, float], None] | None = None,
    cwd: Path = ROOT,
) -> dict[str, Any]:
    """Run ``command`` to its end; wall time, CPU time and peak RSS of the process and its children.

    ``sample(pid, elapsed)`` is called every ``period`` s while it runs. With ``use_pty`` the
    command's stdout and stderr are a pseudo-terminal (so it shows progress) and every chunk it
    writes goes to ``on_output(text, elapsed)``; otherwise output goes to a log that is returned.
    """
    log = tempfile.TemporaryFile()
    master = None
    if use_pty:
        master, slave = pty.openpty()
        out = err = slave
    else:
        out, err = log, subprocess.STDOUT
    load_before = load()
    start = time.monotonic()
    popen = subprocess.Popen(list(command), stdout=out, stderr=err, env=env, cwd=cwd)
    if use_pty:
        os.close(slave)
    captured = []
    status = rusage = None
    next_sample = start
    while True:
        pid, st, ru = os.wait4(popen.pid, os.WNOHANG)
        if pid:
            status, rusage = st, ru
            break
        now = time.monotonic()
        if now - start > timeout:
            popen.send_signal(signal.SIGINT)
            timeout = float("inf")
        if sample is not None and now >= next_sample:
            sample(popen.pid, now - start)
            next_sample += period
        wait = max(0.0, min(period, next_sample - time.monotonic()))
        if master is not None:
            ready, _, _ = select.select([master], [], [], wait)
            if ready:
                try:
                    chunk = os.read(master, 65536).decode(errors="replace")
                except OSError:
                    chunk = ""
                captured.append(chunk)
                if on_output is not None:
                    on_output(chunk, time.monotonic() - start)
        else:
            time.sleep(min(wait, 0.05) if sample is not None else 0.005)
    wall = time.monotonic() - start
    popen.returncode = os.waitstatus_to_exitcode(status)
    if master is not None:
        while True:
            ready, _, _ = select.select([master], [], [], 0)
            if not ready:
                break
            try:
                chunk = os.read(master, 65536).decode(errors="replace")
            except OSError:
                break
            if not chunk:
                break
            captured.append(chunk)
        os.close(master)
        text = "".join(captured)
    else:
        log.seek(0)
        text = log.read().decode(errors="replace")
    log.close()
    return {
        "command": " ".join(str(c) for c in command),
        "exit_status": popen.returncode,
        "wall_s": round(wall, 3),
        "user_s": round(rusage.ru_utime, 2),
        "sys_s": round(rusage.ru_stime, 2),
        "peak_rss_MB": round(rusage.ru_maxrss / 1024, 1),
        "load_before": load_before,
        "load_after": load(),
        "_output": text,
    }


def tail(text: str, lines: int = 8) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


def tether_sim(*args: str) -> list[str]:
    return [str(BIN / "tether-sim"), *args]


WARNING = re.compile(r"/[\w/.-]+\.py:\d+: \w*Warning: [^\r\n]*")


def cli_figure(*args: str, timeout: float = 1800.0) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="bench_product_") as tmp:
        result = run_process(tether_sim(*[tmp if a == "{out}" else a for a in args]), timeout=timeout)
        result["command"] = result["command"].replace(tmp, "DIR")
        out = Path(tmp)
        summary = out / "summary.json"
        if summary.exists():
            result["summary"] = json.loads(summary.read_text())
    output = result.pop("_output")
    if result["exit_status"] != 0:
        result["output_tail"] = tail(output)
    else:
        warnings = WARNING.findall(output)
        if warnings:
            result["warning_count"] = len(warnings)
            result["warnings_first"] = warnings[:5]
    return result


# -- ROS ---------------------------------------------------------------------------------------
@contextmanager
def ros_domain():
    import domain_coordinator

    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(domain)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["PYTHONUNBUFFERED"] = "1"
        env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
        yield int(domain), env


class Listener:
    """An rclpy node in its own context, spun in a thread: counts messages, keeps the first arrival
    time (monotonic) and the last message of each topic."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node("bench_listener", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Condition()
        self.counts: dict[str, int] = {}
        self.first: dict[str, float] = {}
        self.last: dict[str, Any] = {}
        self.history: dict[str, list[tuple[float, Any]]] = {}
        self.keep: set[str] = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def subscribe(self, topic: str, msg_type: type, keep: bool = False) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        if keep:
            self.keep.add(topic)

        def received(msg: Any) -> None:
            now = time.monotonic()
            with self.lock:
                self.counts[topic] = self.counts.get(topic, 0) + 1
                self.first.setdefault(topic, now)
                self.last[topic] = msg
                if topic in self.keep:
                    self.history.setdefault(topic, []).append((now, msg))
                self.lock.notify_all()

        self.node.create_subscription(
            msg_type, topic, received, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        )

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self.lock:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self.lock.wait(timeout=min(remaining, 0.05))
            return True

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def stop(popen: subprocess.Popen[bytes], sig: int = signal.SIGINT, timeout: float = 15.0) -> int:
    if popen.poll() is None:
        popen.send_signal(sig)
    try:
        return popen.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        popen.kill()
        return popen.wait(timeout=5.0)


def stop_suite(node: subprocess.Popen[bytes], gust: subprocess.Popen[bytes], listener: Listener,
               logs: dict[str, Any]) -> dict[str, int]:
    """Stop the simulator and the gust node (SIGINT), close the listener and the logs; the exit statuses."""
    status = {"aerostat_node": stop(node), "gust_node": stop(gust)}
    listener.close()
    for f in logs.values():
        f.close()
    return status


def listener_and_gust(domain: int, env: dict[str, str]) -> tuple[Listener, subprocess.Popen[bytes]]:
    """A listener on every output of the suite and a ``gust_node`` feeding turbulence at 50 Hz
    (``sim.dt`` 0.02 s), in ``domain``: the set-up of the side-by-side node benchmarks."""
    listener = Listener(domain)
    for topic in OUTPUT_TYPES:
        listener.subscribe(topic, msg_type(topic))
    gust = subprocess.Popen([str(BIN / "gust_node"), "--ros-args", "-p", "model:=turbulence", "-p", "sim.dt:=0.02"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    return listener, gust


def wait_until_both_publish(listener: Listener, processes: Sequence[subprocess.Popen[bytes]],
                            timeout: float = 600.0) -> None:
    """Wait until two processes that both write ``/aerostat/pose`` at 50 Hz both do (100 poses a second
    heard; a node never run before compiles first), then 3 s more; RuntimeError if one stops or the
    ``timeout`` (s) passes first."""
    deadline = time.monotonic() + timeout
    while True:
        before = listener.counts.get("/aerostat/pose", 0)
        listener.wait_for(lambda: False, 2.0)
        if listener.counts.get("/aerostat/pose", 0) - before >= 180:
            break
        if time.monotonic() > deadline or any(p.poll() is not None for p in processes):
            raise RuntimeError(f"the two processes did not both publish poses at 50 Hz within {timeout:g} s")
    listener.wait_for(lambda: False, 3.0)  # settle


def cpu_windows(listener: Listener, processes: Sequence[subprocess.Popen[bytes]], window: float,
                windows: int, report: Callable[[int, list[float]], None]) -> list[list[float]]:
    """Each process's CPU share (% of one core, ``/proc/PID/stat``) over ``windows`` consecutive windows of
    ``window`` s; ``report(k, shares)`` after each. RuntimeError if a process stops meanwhile."""
    result: list[list[float]] = []
    for k in range(windows):
        cpu0 = [cpu_s(p.pid) for p in processes]
        t0 = time.monotonic()
        listener.wait_for(lambda: any(p.poll() is not None for p in processes), window)
        cpu1 = [cpu_s(p.pid) for p in processes]
        span = time.monotonic() - t0
        if any(p.poll() is not None for p in processes) or None in cpu0 + cpu1:
            raise RuntimeError("a process stopped during the measurement")
        shares = [100.0 * (c1 - c0) / span for c0, c1 in zip(cpu0, cpu1, strict=True)]  # type: ignore[operator]
        result.append(shares)
        report(k, shares)
    return result


def simulator_values(msg: Any) -> dict[str, str]:
    """The key/value pairs of the ``aerostat_node: simulator`` status, with its message and level."""
    for status in msg.status:
        if status.name.endswith("simulator"):
            level = status.level
            level = int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)
            return {kv.key: kv.value for kv in status.values} | {"_message": status.message, "_level": level}
    return {}


OUTPUT_TYPES = {
    "/aerostat/pose": ("geometry_msgs.msg", "PoseStamped"),
    "/aerostat/twist": ("geometry_msgs.msg", "TwistStamped"),
    "/aerostat/odom": ("nav_msgs.msg", "Odometry"),
    "/tether/load": ("geometry_msgs.msg", "WrenchStamped"),
    "/winch/load": ("geometry_msgs.msg", "WrenchStamped"),
    "/tether/shape": ("nav_msgs.msg", "Path"),
    "/tether/tension": ("std_msgs.msg", "Float64MultiArray"),
    "/winch/state": ("sensor_msgs.msg", "JointState"),
    "/diagnostics": ("diagnostic_msgs.msg", "DiagnosticArray"),
    "/wind": ("geometry_msgs.msg", "Vector3Stamped"),
}


def msg_type(topic: str) -> type:
    import importlib

    module, name = OUTPUT_TYPES[topic]
    return getattr(importlib.import_module(module), name)


# -- figures -----------------------------------------------------------------------------------
def fig_turbulence_1h(args: argparse.Namespace) -> dict[str, Any]:
    return cli_figure("turbulence", "--wind", "17.5", "--sigma", "0.9", "--duration", "3600", "--out", "{out}")


def fig_table3_default(args: argparse.Namespace) -> dict[str, Any]:
    result = cli_figure("table3", "--out", "{out}", "--jobs", "2")
    result["target_wall_s"] = 60.0
    return result


def fig_table3_note_trim(args: argparse.Namespace) -> dict[str, Any]:
    result = cli_figure(
        "table3",
        "--out",
        "{out}",
        "--jobs",
        "2",
        "--config",
        "config/kari_32m_note_trim.yaml",
    )
    result["target_wall_s"] = 60.0
    return result


def fig_spectral_table3(args: argparse.Namespace) -> dict[str, Any]:
    result = cli_figure("spectral", "--table3", "--out", "{out}")
    result["before"] = (
        "15-17 s (the numpy solver; bench/results_spectral.json: 1.0 / 2.0 / 4.3 s per wind at 21 / 51 / 101 nodes)"
    )
    return result


def machine_speed() -> dict[str, Any]:
    """How fast the host is right now, for figures that scale with it (a node's CPU share): the compiled
    residual and the whole coupled step of ``bench/bench_step_parts.py``, run just after the measurement.
    On a quiet host (2026-12-15, bench/results_step_parts.json) they were 4.5 and 78 us."""
    with tempfile.TemporaryDirectory(prefix="bench_speed_") as tmp:
        out = Path(tmp) / "parts.json"
        subprocess.run([sys.executable, str(ROOT / "bench" / "bench_step_parts.py"), "--repeat", "5000",
                        "--out", str(out)], check=True, capture_output=True, timeout=600)
        parts = json.loads(out.read_text())["us"]
    return {
        "residual_us": round(parts["residual (one evaluation)"], 2),
        "coupled_step_from_python_us": round(parts["whole step, CoupledSystem.step() from Python"], 1),
        "quiet_host_2026_12_15_us": {"residual": 4.5, "coupled_step_from_python": 78.1},
    }


def fig_node_cpu(args: argparse.Namespace) -> dict[str, Any]:
    window, settle = args.node_window, args.node_settle
    with ros_domain() as (domain, env), tempfile.TemporaryDirectory(prefix="bench_node_") as tmp:
        listener = Listener(domain)
        for topic in OUTPUT_TYPES:
            listener.subscribe(topic, msg_type(topic), keep=topic == "/diagnostics")
        logs = {name: open(Path(tmp) / f"{name}.log", "wb") for name in ("gust_node", "aerostat_node")}
        load_before = load()
        gust = subprocess.Popen(
            [str(BIN / "gust_node"), "--ros-args", "-p", "model:=turbulence", "-p", "sim.dt:=0.02"],
            stdout=logs["gust_node"],
            stderr=subprocess.STDOUT,
            env=env,
        )
        spawned = time.monotonic()
        node = subprocess.Popen(
            [str(BIN / "aerostat_node"), "--ros-args", "-p", "mode:=realtime", "-p", "sim.dt:=0.02"],
            stdout=logs["aerostat_node"],
            stderr=subprocess.STDOUT,
            env=env,
        )
        try:
            if not listener.wait_for(lambda: "/aerostat/pose" in listener.first, 60.0):
                raise RuntimeError("no /aerostat/pose within 60 s")
            first_pose = listener.first["/aerostat/pose"] - spawned
            listener.wait_for(lambda: False, settle)  # settle: let discovery and the first steps pass
            with listener.lock:
                counts0 = dict(listener.counts)
                diag0 = simulator_values(listener.last["/diagnostics"]) if "/diagnostics" in listener.last else {}
            t0 = time.monotonic()
            node0, gust0, self0 = cpu_s(node.pid), cpu_s(gust.pid), time.process_time()
            rss0 = rss_kb(node.pid)
            listener.wait_for(lambda: node.poll() is not None, window)
            t1 = time.monotonic()
            node1, gust1, self1 = cpu_s(node.pid), cpu_s(gust.pid), time.process_time()
            rss1 = rss_kb(node.pid)
            with listener.lock:
                counts1 = dict(listener.counts)
                diag1 = simulator_values(listener.last["/diagnostics"])
                diag_history = [(t, simulator_values(m)) for t, m in listener.history.get("/diagnostics", [])]
        finally:
            status = stop_suite(node, gust, listener, logs)
        log_tail = tail((Path(tmp) / "aerostat_node.log").read_text(errors="replace"), 5)
    span = t1 - t0
    speed = machine_speed()
    rates = {topic: round((counts1.get(topic, 0) - counts0.get(topic, 0)) / span, 2) for topic in OUTPUT_TYPES}
    # /diagnostics comes at 1 Hz: the last one heard before the window and the last one in it
    steps_window = int(diag1.get("steps", 0)) - int(diag0.get("steps", 0)) if diag0 else None
    overruns_window = int(diag1.get("overruns", 0)) - int(diag0.get("overruns", 0)) if diag0 else None
    latencies = [float(v["latency_mean_ms"]) for _, v in diag_history if "latency_mean_ms" in v]
    return {
        "command": "aerostat_node --ros-args -p mode:=realtime -p sim.dt:=0.02 "
        "(+ gust_node -p model:=turbulence -p sim.dt:=0.02, + a subscriber to every output in the bench process)",
        "first_pose_after_spawn_s": round(first_pose, 3),
        "window_s": round(span, 2),
        "window_starts_after_first_pose_s": settle,
        "aerostat_node_cpu_s": round(node1 - node0, 3),
        "aerostat_node_cpu_percent_of_one_core": round(100 * (node1 - node0) / span, 2),
        "target_percent": 5.0,
        "gust_node_cpu_percent_of_one_core": round(100 * (gust1 - gust0) / span, 2),
        "bench_listener_cpu_percent_of_one_core": round(100 * (self1 - self0) / span, 2),
        "aerostat_node_rss_MB": [round(rss0 / 1024, 1), round(rss1 / 1024, 1)] if rss0 and rss1 else None,
        "rates_heard_hz": rates,
        "not_heard": "/winch/joint_states (the ros2_control view of /winch/state, written only when matched)",
        "machine_speed_reference": speed,
        "diagnostics_at_window_start": diag0,
        "diagnostics_at_end": diag1,
        "steps_between_those_diagnostics": steps_window,
        "overruns_between_those_diagnostics": overruns_window,
        "latency_mean_ms_cumulative_range": [min(latencies), max(latencies)] if latencies else None,
        "exit_status_after_SIGINT": status,
        "log_tail": log_tail,
        "load_before": load_before,
        "load_after": load(),
    }


def winch_values(msg: Any) -> dict[str, str]:
    """The key/value pairs of the ``aerostat_node: winch`` status (empty if absent)."""
    for status in msg.status:
        if status.name.endswith("winch"):
            return {kv.key: kv.value for kv in status.values} | {"_message": status.message}
    return {}


def fig_realtime_winch(args: argparse.Namespace) -> dict[str, Any]:
    """The simulator node in real time at 50 Hz (``sim.dt`` 0.02 s) with a winch controller's commands, over
    ``--realtime-window`` wall seconds (default 600): the share of steps that start within 5 ms of their slot
    (the node's own bookkeeping, ``tether_sim_ros.timing``, differenced over the window), overruns and slips,
    and the command-to-state latency measured here: a command flips between +-0.3 m/s every 2 s (ideal drive,
    0.5 m/s^2: the reel speed moves by 0.01 m/s in the first step that applies it), published at a wall time
    T; the latency is the wall time from T to the arrival of the first ``/winch/state`` whose velocity has
    moved towards the new command (the step that applied it, published and delivered).
    """
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    window, settle = args.realtime_window, args.node_settle
    flip_every, speed = 2.0, 0.3
    with ros_domain() as (domain, env), tempfile.TemporaryDirectory(prefix="bench_rt_") as tmp:
        listener = Listener(domain)
        listener.subscribe("/diagnostics", msg_type("/diagnostics"), keep=True)
        listener.subscribe("/winch/state", JointState, keep=True)
        publisher = listener.node.create_publisher(Float64, "/winch/command", 10)
        logs = {name: open(Path(tmp) / f"{name}.log", "wb") for name in ("gust_node", "aerostat_node")}
        load_before = load()
        gust = subprocess.Popen(
            [str(BIN / "gust_node"), "--ros-args", "-p", "model:=turbulence", "-p", "sim.dt:=0.02"],
            stdout=logs["gust_node"], stderr=subprocess.STDOUT, env=env,
        )
        node = subprocess.Popen(
            [str(BIN / "aerostat_node"), "--ros-args", "-p", "mode:=realtime", "-p", "sim.dt:=0.02",
             "-p", "winch.drive:=ideal"],
            stdout=logs["aerostat_node"], stderr=subprocess.STDOUT, env=env,
        )
        flips: list[tuple[float, float]] = []  # (wall time published, command)
        try:
            if not listener.wait_for(lambda: "/winch/state" in listener.first, 60.0):
                raise RuntimeError("no /winch/state within 60 s")
            listener.wait_for(lambda: False, settle)
            with listener.lock:
                diag0 = simulator_values(listener.last["/diagnostics"]) if "/diagnostics" in listener.last else {}
            t0 = time.monotonic()
            node0 = cpu_s(node.pid)
            command, next_flip = speed, t0
            while time.monotonic() - t0 < window and node.poll() is None:
                now = time.monotonic()
                if now >= next_flip:
                    command = -command if flips else speed
                    publisher.publish(Float64(data=command))
                    flips.append((time.monotonic(), command))
                    next_flip += flip_every
                else:  # the same command again at 10 Hz, as a controller would (inside the 1 s timeout)
                    publisher.publish(Float64(data=command))
                listener.wait_for(lambda: False, min(0.1, max(0.0, next_flip - time.monotonic())))
            t1 = time.monotonic()
            node1 = cpu_s(node.pid)
            listener.wait_for(lambda: False, 1.5)  # the last diagnostics of the window (1 Hz)
            with listener.lock:
                diag1 = simulator_values(listener.last["/diagnostics"])
                winch1 = winch_values(listener.last["/diagnostics"])
                states = list(listener.history.get("/winch/state", []))
        finally:
            status = stop_suite(node, gust, listener, logs)
        log_tail = tail((Path(tmp) / "aerostat_node.log").read_text(errors="replace"), 5)
    latencies = []
    arrivals = [(t, float(m.velocity[0])) for t, m in states]
    for published, target in flips:
        before = [v for t, v in arrivals if t <= published]
        if not before:
            continue
        v_then = before[-1]
        if v_then == target:
            continue
        for t, v in arrivals:
            if t > published and (v - v_then) * (target - v_then) > 0.0:
                latencies.append(t - published)
                break
    steps = int(diag1.get("steps", 0)) - int(diag0.get("steps", 0))
    on_time = int(diag1.get("steps_started_on_time", 0)) - int(diag0.get("steps_started_on_time", 0))
    lat = sorted(1e3 * x for x in latencies)
    return {
        "command": "aerostat_node --ros-args -p mode:=realtime -p sim.dt:=0.02 -p winch.drive:=ideal (+ gust_node "
        "turbulence at 0.02 s, + /winch/command at 10 Hz flipping +-0.3 m/s every 2 s from the bench process)",
        "window_s": round(t1 - t0, 1),
        "steps_in_window": steps,
        "steps_started_within_5ms": on_time,
        "share_started_within_5ms": round(on_time / steps, 5) if steps else None,
        "target_share": 0.999,
        "overruns_in_window": int(diag1.get("overruns", 0)) - int(diag0.get("overruns", 0)),
        "slips_in_window": int(diag1.get("slips", 0)) - int(diag0.get("slips", 0)),
        "steps_started_early": diag1.get("steps_started_early"),
        "start_late_max_ms_whole_run": diag1.get("start_late_max_ms"),
        "real_time_factor_whole_run": diag1.get("real_time_factor"),
        "command_to_state_latency_ms": {
            "flips": len(flips), "measured": len(lat),
            "median": round(statistics.median(lat), 2) if lat else None,
            "p99": round(lat[min(len(lat) - 1, int(0.99 * len(lat)))], 2) if lat else None,
            "max": round(lat[-1], 2) if lat else None,
        },
        "aerostat_node_cpu_percent_of_one_core": round(100 * (node1 - node0) / (t1 - t0), 2),
        "winch_diagnostics_at_end": winch1,
        "exit_status_after_SIGINT": status,
        "log_tail": log_tail,
        "load_before": load_before,
        "load_after": load(),
    }


def node_startup(env: dict[str, str], domain: int, cache: Path, complete_cache: bool = False,
                 command: Sequence[str] | None = None) -> dict[str, Any]:
    """Spawn ``aerostat_node`` in real time (or ``command``, another process that publishes ``/aerostat/pose``)
    and time it to the first ``/aerostat/pose``; stop it (SIGINT).

    ``complete_cache`` (the cold run): keep it running until it has published 20 poses, i.e. taken its first
    steps. numba compiles lazily: the step's functions are compiled at the first step, after the first pose,
    so a cold run stopped at the first pose leaves them to the next runs, and a "warm" run would compile
    them (measured: one warm run of three took 40-70 s, each run compiling the next few callees).
    """
    env = dict(env, NUMBA_CACHE_DIR=str(cache))
    listener = Listener(domain)
    listener.subscribe("/aerostat/pose", msg_type("/aerostat/pose"))
    try:
        with tempfile.TemporaryFile() as log:
            load_before = load()
            spawned = time.monotonic()
            node = subprocess.Popen(
                list(command) if command else [str(BIN / "aerostat_node"), "--ros-args", "-p", "mode:=realtime"],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
            )
            heard = listener.wait_for(lambda: "/aerostat/pose" in listener.first, 300.0)
            first = listener.first.get("/aerostat/pose")
            cpu = cpu_s(node.pid)
            if complete_cache:
                listener.wait_for(lambda: listener.counts.get("/aerostat/pose", 0) >= 20, 600.0)
            status = stop(node)
            log.seek(0)
            text = log.read().decode(errors="replace")
    finally:
        listener.close()
    return {
        "spawn_to_first_pose_s": round(first - spawned, 3) if heard else None,
        "node_cpu_s_until_then": cpu,
        "exit_status_after_SIGINT": status,
        "load_before": load_before,
        "load_after": load(),
        **({} if heard else {"log_tail": tail(text)}),
    }


def fig_startup(args: argparse.Namespace) -> dict[str, Any]:
    result: dict[str, Any] = {"target_warm_node_s": 1.5}
    with tempfile.TemporaryDirectory(prefix="bench_numba_cache_") as tmp:
        with ros_domain() as (domain, env):
            cache = Path(tmp) / "node"
            cache.mkdir()
            cold = node_startup(env, domain, cache, complete_cache=True)
            warm = [node_startup(env, domain, cache) for _ in range(args.warm_repeat)]
            values = [w["spawn_to_first_pose_s"] for w in warm if w["spawn_to_first_pose_s"] is not None]
            result["aerostat_node"] = {
                "cold": cold,
                "warm": warm,
                "warm_median_s": statistics.median(values) if values else None,
                "warm_min_s": min(values) if values else None,
            }
        for name, command in (
            ("trim", tether_sim("trim", "--json")),
            ("cable", tether_sim("cable", "--top", "430", "880", "--json")),
        ):
            cache = Path(tmp) / name
            cache.mkdir()
            env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
            runs = [run_process(command, env=env) for _ in range(1 + args.warm_repeat)]
            for r in runs:
                output = r.pop("_output")
                if r["exit_status"] != 0:
                    r["output_tail"] = tail(output)
            warm_walls = [r["wall_s"] for r in runs[1:]]
            result[f"tether-sim {name}"] = {
                "command": runs[0]["command"],
                "cold": runs[0],
                "warm": runs[1:],
                "warm_median_s": statistics.median(warm_walls),
            }
    return result


PERCENT = re.compile(r"(\d+)%")


def fig_offline_24h(args: argparse.Namespace) -> dict[str, Any]:
    duration = 86400.0
    samples: list[tuple[float, int]] = []
    progress: list[tuple[float, int]] = []

    def on_output(text: str, elapsed: float) -> None:
        for match in PERCENT.finditer(text):
            progress.append((elapsed, int(match.group(1))))

    def sample(pid: int, elapsed: float) -> None:
        value = rss_kb(pid)
        if value is not None:
            samples.append((elapsed, value))

    with tempfile.TemporaryDirectory(prefix="bench_offline_") as tmp:
        result = run_process(
            tether_sim(
                "turbulence", "--wind", "17.5", "--sigma", "0.9", "--duration", str(int(duration)), "--out", tmp
            ),
            sample=sample,
            use_pty=True,
            on_output=on_output,
            timeout=3600,
        )
        result["command"] = result["command"].replace(tmp, "DIR")
        summary = Path(tmp) / "summary.json"
        if summary.exists():
            result["summary"] = json.loads(summary.read_text())
        sizes = {p.name: p.stat().st_size for p in Path(tmp).iterdir()}
    output = result.pop("_output")
    if result["exit_status"] != 0:
        result["output_tail"] = tail(output.replace("\r", "\n"))

    def wall_at(percent: float) -> float | None:
        """Wall time at which the progress first reached ``percent`` (linear between reports)."""
        previous = (0.0, 0)
        for elapsed, p in progress:
            if p >= percent:
                if p == previous[1]:
                    return elapsed
                return previous[0] + (elapsed - previous[0]) * (percent - previous[1]) / (p - previous[1])
            previous = (elapsed, p)
        return None

    def rss_at(elapsed: float | None) -> float | None:
        if elapsed is None or not samples:
            return None
        best = min(samples, key=lambda s: abs(s[0] - elapsed))
        return round(best[1] / 1024, 1)

    first = progress[0][0] if progress else None
    marks = {}
    for hours in (1, 2, 6, 12, 18, 24):
        w = wall_at(100.0 * hours / 24.0)
        marks[f"{hours}h"] = {"wall_s": None if w is None else round(w, 1), "rss_MB": rss_at(w)}
    end_of_stepping = wall_at(100.0)
    result.update(
        {
            "mapping": "simulated time from the command's own progress percentage (shown on a terminal: the command "
            "runs under a pseudo-terminal), interpolated linearly between percent reports; RSS = the VmRSS "
            "sample nearest that wall time (sampled every 0.25 s)",
            "first_progress_report_wall_s": None if first is None else round(first, 2),
            "stepping_wall_s": None if first is None or end_of_stepping is None else round(end_of_stepping - first, 1),
            "rss_at_simulated": marks,
            "rss_max_sampled_MB": round(max(s[1] for s in samples) / 1024, 1) if samples else None,
            "rss_samples_every_30s": [(round(t, 1), round(v / 1024, 1)) for t, v in samples[::120]],
            "output_files_bytes": sizes,
        }
    )
    if marks["1h"]["rss_MB"] and marks["24h"]["rss_MB"]:
        result["rss_growth_1h_to_24h_MB"] = round(marks["24h"]["rss_MB"] - marks["1h"]["rss_MB"], 1)
        result["rss_slope_MB_per_simulated_hour"] = round(result["rss_growth_1h_to_24h_MB"] / 23.0, 2)
    return result


def suite_run(env: dict[str, str], domain: int, duration: float, bag: Path, timeout: float) -> dict[str, Any]:
    """One suite run (fast mode, turbulence), RSS of its nodes against the simulated time."""
    listener = Listener(domain)
    listener.subscribe("/diagnostics", msg_type("/diagnostics"))
    pids: dict[str, int] = {}
    samples: dict[str, list[tuple[float, float, int]]] = {"aerostat_node": [], "recorder_node": [], "gust_node": []}

    def sim_time() -> float | None:
        with listener.lock:
            msg = listener.last.get("/diagnostics")
        if msg is None:
            return None
        values = simulator_values(msg)
        return float(values["time_s"]) if "time_s" in values else None

    def sample(pid: int, elapsed: float) -> None:
        if len(pids) < 3:
            for child, argv in children(pid).items():
                for name in samples:
                    if f"/{name} " in argv or argv.rstrip().endswith(f"/{name}"):
                        pids[name] = child
        t = sim_time()
        for name, child in pids.items():
            value = rss_kb(child)
            if value is not None:
                samples[name].append((elapsed, -1.0 if t is None else t, value))

    try:
        result = run_process(
            [
                sys.executable,
                "-m",
                "tether_sim_ros.suite",
                "--duration",
                str(duration),
                "--model",
                "turbulence",
                "--output",
                str(bag),
                "--timeout",
                str(timeout),
            ],
            env=env,
            sample=sample,
            period=1.0,
            timeout=timeout + 60,
        )
    finally:
        listener.close()
    output = result.pop("_output")
    try:
        result["suite_summary"] = json.loads(output[output.index("{") : output.rindex("}") + 1])
    except ValueError:
        result["output_tail"] = tail(output, 15)
    if result["exit_status"] != 0:
        result["output_tail"] = tail(output, 15)
    errors = [line for line in output.splitlines() if "error" in line.lower() or "warn" in line.lower()]
    if errors:
        result["log_warnings_errors"] = errors[:15]
    stepping = [s for s in samples["aerostat_node"] if s[1] > 0]
    if len(stepping) >= 2:
        (w0, t0, _), (w1, t1, _) = stepping[0], stepping[-1]
        result["simulated_s_per_wall_s"] = round((t1 - t0) / (w1 - w0), 2)
    result["bag_bytes"] = bag.stat().st_size if bag.exists() else None
    result["_samples"] = samples
    return result


def rss_at_sim(samples: list[tuple[float, float, int]], t: float) -> float | None:
    known = [s for s in samples if s[1] >= 0]
    if not known:
        return None
    best = min(known, key=lambda s: abs(s[1] - t))
    return round(best[2] / 1024, 1)


def fig_suite_long(args: argparse.Namespace) -> dict[str, Any]:
    result: dict[str, Any] = {}
    with ros_domain() as (domain, env), tempfile.TemporaryDirectory(prefix="bench_suite_", dir="/tmp") as tmp:
        bag = Path(tmp) / "probe.mcap"
        probe = suite_run(env, domain, 600.0, bag, 900.0)
        probe.pop("_samples")
        bag.unlink(missing_ok=True)
        result["probe_600s"] = probe
        rate = probe.get("simulated_s_per_wall_s")
        if not rate:
            return result
        overhead = probe["wall_s"] - 600.0 / rate
        duration = (
            86400.0
            if 86400.0 / rate + overhead <= args.suite_budget
            else float(int(rate * (args.suite_budget - overhead) / 600) * 600)
        )
        result["planned"] = {
            "rate_sim_per_wall": rate,
            "overhead_s": round(overhead, 1),
            "budget_wall_s": args.suite_budget,
            "duration_s": duration,
            "predicted_wall_for_86400_s": round(86400.0 / rate + overhead),
        }
        bag = Path(tmp) / "long.mcap"
        run = suite_run(env, domain, duration, bag, 2.0 * duration / rate + 300.0)
        bag.unlink(missing_ok=True)
    samples = run.pop("_samples")
    for name in ("aerostat_node", "recorder_node", "gust_node"):
        s = samples[name]
        if not s:
            continue
        known = [x for x in s if x[1] >= 0]
        at_1h = rss_at_sim(s, 3600.0)
        # the end: the first sample at the last simulated time (later ones are the shutdown, when the
        # last /diagnostics still says the same time while the processes free their memory and exit)
        last = next((x for x in known if x[1] >= max(y[1] for y in known)), None) if known else None
        end = round(last[2] / 1024, 1) if last else None
        end_t = last[1] if last else None
        entry: dict[str, Any] = {
            "rss_MB_at_1h": at_1h,
            "rss_MB_at_end": end,
            "end_simulated_s": end_t,
            "rss_MB_max": round(max(x[2] for x in s) / 1024, 1),
        }
        later = [x for x in known if x[1] >= 3600.0]
        if at_1h is not None and end is not None and end_t and end_t > 3600.0 + 1800.0 and later:
            slope = (end - at_1h) / ((end_t - 3600.0) / 3600.0)
            entry["slope_MB_per_simulated_h"] = round(slope, 2)
            entry["rss_MB_at_24h_extrapolated"] = (
                round(end + slope * (86400.0 - end_t) / 3600.0, 1) if end_t < 86400 else end
            )
        step = max(1, len(known) // 40)
        entry["samples_sim_s_rss_MB"] = [(round(x[1]), round(x[2] / 1024, 1)) for x in known[::step]]
        run[name] = entry
    result["long"] = run
    return result


def fig_bench_script(name: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    def figure(args: argparse.Namespace) -> dict[str, Any]:
        out = ROOT / "bench" / f"results_{name.removeprefix('bench_')}.json"
        result = run_process([sys.executable, str(ROOT / "bench" / f"{name}.py"), "--out", str(out)])
        result["printed"] = result.pop("_output").strip().splitlines()
        result["recorded_in"] = str(out.relative_to(ROOT))
        return result

    return figure


def fig_make_test(args: argparse.Namespace) -> dict[str, Any]:
    result = run_process(["make", "test"], timeout=3600)
    output = result.pop("_output")
    result["pytest_summary"] = [line for line in output.splitlines() if re.search(r"\d+ (passed|failed)", line)][-1:]
    result["before"] = "6 min 43 s (CI 370-398 s) on the numpy solver"
    if result["exit_status"] != 0:
        result["output_tail"] = tail(output, 20)
    return result


FIGURES: dict[str, Callable[[argparse.Namespace], dict[str, Any]]] = {
    "turbulence_1h": fig_turbulence_1h,
    "table3_default": fig_table3_default,
    "table3_note_trim": fig_table3_note_trim,
    "spectral_table3": fig_spectral_table3,
    "node_cpu": fig_node_cpu,
    "realtime_winch": fig_realtime_winch,
    "startup": fig_startup,
    "offline_24h": fig_offline_24h,
    "suite_long": fig_suite_long,
    "bench_cable": fig_bench_script("bench_cable"),
    "bench_coupled": fig_bench_script("bench_coupled"),
    "make_test": fig_make_test,
}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", choices=sorted(FIGURES), metavar="NAME", help="these figures only")
    parser.add_argument("--list", action="store_true", help="list the figures and exit")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results file (default %(default)s)")
    parser.add_argument("--node-window", type=float, default=60.0, help="node_cpu: measured wall seconds")
    parser.add_argument(
        "--node-settle", type=float, default=5.0, help="node_cpu: seconds after the first pose before the window"
    )
    parser.add_argument("--warm-repeat", type=int, default=3, help="startup: warm runs after the cold one")
    parser.add_argument("--realtime-window", type=float, default=600.0,
                        help="realtime_winch: measured wall seconds (default 10 min)")
    parser.add_argument("--suite-budget", type=float, default=1500.0, help="suite_long: wall seconds for the long run")
    parser.add_argument(
        "--label", default="", help="suffix for the figure's key (e.g. '_rerun' for a second measurement)"
    )
    args = parser.parse_args(argv)
    if args.list:
        print("\n".join(FIGURES))
        return 0
    names = args.only or list(FIGURES)
    record = json.loads(args.out.read_text()) if args.out.exists() else {}
    record.setdefault("figures", {})
    record["machine"] = machine()
    record["note"] = (
        "shared 2-core machine: other engineers' jobs run at the same time; load averages (1, 5, 15 min) "
        "are recorded before and after each figure"
    )
    failed = False
    for name in names:
        print(f"== {name}", flush=True)
        started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        try:
            result = FIGURES[name](args)
        except Exception as exc:  # record the failure and go on with the other figures
            result = {"error": f"{type(exc).__name__}: {exc}"}
            failed = True
        result = {"date": started, **result}
        record["figures"][name + args.label] = result
        record["date"] = time.strftime("%Y-%m-%d")
        args.out.write_text(json.dumps(record, indent=2) + "\n")
        shown = {k: v for k, v in result.items() if k not in ("summary", "printed", "rss_samples_every_30s")}
        print(json.dumps(shown, indent=1)[:3000], flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
