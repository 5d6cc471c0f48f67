#!/usr/bin/env python3
"""The floor under ``aerostat_node``: a process that does only what any Python node with its interface must.

Benchmark-only (``bench/bench_floors.py`` runs it); of this project it imports only the suite's QoS
(``tether_sim_ros.qos.OUTPUT_QOS``, in ``--publish``). Two modes:

* ``--startup``: the start-up floor of the stack the node stands on. It imports numpy, numba and
  rclpy with the message packages of the node's outputs, calls one ``numba.njit(cache=True)``
  function (numba's first call of a cached function loads its typing and target registries, which
  import scipy.linalg for numba's BLAS check: every numba program pays that once), creates a node
  with a reliable ``/aerostat/pose`` publisher and publishes a pose every 20 ms until stopped. The
  spawn-to-first-pose time of this process is what a numba + rclpy node costs before any work of
  its own.
* ``--publish``: the 50 Hz floor. The node's endpoints (the same topics, types and QoS: the eight
  outputs, ``/diagnostics``, the winch's ros2_control state, the ``/wind`` and winch-command
  subscriptions), its wake-up (a plain lock waited on with a timeout, at absolute 20 ms slots) and
  its I/O per step: the ``/wind`` samples taken raw and non-blocking, then the outputs written as
  serialized bytes of the node's sizes (51 tether nodes; ``/tether/shape`` every 10th step,
  ``/diagnostics`` every 50th), prepared once at the start. No simulation, no encoding per step:
  the CPU share of this process is what the node's interface costs by itself on this host.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path

NODES = 51  # the default tether's nodes (50 segments): the sizes of /tether/shape and /tether/tension
DT = 0.02


def _cached_kernel():  # type: ignore[no-untyped-def]
    """One cached compiled function (its cache under NUMBA_CACHE_DIR, or bench/__pycache__)."""
    import numba
    import numpy as np

    @numba.njit(cache=True)
    def relax(values: np.ndarray, factor: float) -> float:
        total = 0.0
        for i in range(values.size):
            values[i] = factor * values[i] + 1.0
            total += values[i]
        return total

    return relax


def _serialized_outputs() -> dict[str, bytes]:
    """The node's output messages, of its sizes, serialized once by rclpy (topic -> CDR bytes)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    def stamped(msg, frame: str = "map"):  # type: ignore[no-untyped-def]
        msg.header.frame_id = frame
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 123_456_789
        return msg

    odom = stamped(Odometry())
    odom.child_frame_id = "base_link"
    shape = stamped(PathMsg())
    shape.poses = [stamped(PoseStamped()) for _ in range(NODES)]
    tension = Float64MultiArray(data=[1.0e4] * NODES)
    tension.layout.dim = [MultiArrayDimension(label="node", size=NODES, stride=NODES)]
    joint = stamped(JointState(), "")
    joint.name, joint.position, joint.velocity, joint.effort = ["winch"], [1055.0], [0.0], [1.0e4]
    diagnostics = stamped(DiagnosticArray(), "")
    values = [KeyValue(key=f"key_{k}", value="1.2345") for k in range(15)]
    diagnostics.status = [DiagnosticStatus(name=f"aerostat_node: {name}", message="ok", values=values)
                          for name in ("load", "simulator", "wind", "winch")]
    messages = {
        "aerostat/pose": stamped(PoseStamped()), "aerostat/twist": stamped(TwistStamped()), "aerostat/odom": odom,
        "tether/load": stamped(WrenchStamped()), "winch/load": stamped(WrenchStamped()), "winch/state": joint,
        "tether/tension": tension, "tether/shape": shape, "diagnostics": diagnostics,
    }
    return {topic: serialize_message(msg) for topic, msg in messages.items()}


def run_startup() -> int:
    import numpy as np

    relax = _cached_kernel()
    # the message packages the node's interface uses (a package's import loads every message type in it)
    import diagnostic_msgs.msg  # noqa: F401
    import nav_msgs.msg  # noqa: F401
    import rclpy
    import rosgraph_msgs.msg  # noqa: F401
    import sensor_msgs.msg  # noqa: F401
    import std_msgs.msg  # noqa: F401
    import std_srvs.srv  # noqa: F401
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    rclpy.init()
    node = rclpy.create_node("floor_node")
    publisher = node.create_publisher(PoseStamped, "aerostat/pose", QoSProfile(depth=100,
                                      reliability=ReliabilityPolicy.RELIABLE))
    values = np.zeros(NODES)
    pose = PoseStamped()
    pose.header.frame_id = "map"
    try:
        while rclpy.ok():
            pose.pose.position.z = relax(values, 0.5)  # the compiled call, every "step"
            publisher.publish(pose)
            time.sleep(DT)
    except (KeyboardInterrupt, rclpy.exceptions.RCLError):  # Ctrl-C, or a publish racing the shutdown
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def run_publish() -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Float64MultiArray

    from tether_sim_ros.qos import OUTPUT_QOS  # the node's own profile (one home for it)

    qos = OUTPUT_QOS

    rclpy.init()
    node = rclpy.create_node("floor_node")
    types = {"aerostat/pose": PoseStamped, "aerostat/twist": TwistStamped, "aerostat/odom": Odometry,
             "tether/load": WrenchStamped, "winch/load": WrenchStamped, "winch/state": JointState,
             "tether/shape": PathMsg, "tether/tension": Float64MultiArray, "diagnostics": DiagnosticArray}
    publishers = {topic: node.create_publisher(cls, topic, qos) for topic, cls in types.items()}
    joint_state = node.create_publisher(JointState, "/winch/joint_states", qos)
    wind = node.create_subscription(Vector3Stamped, "wind", lambda _: None, qos, raw=True)
    node.create_subscription(Float64, "winch/command", lambda _: None, qos, raw=True)
    node.create_subscription(JointState, "/winch/joint_commands", lambda _: None, qos)
    del joint_state  # matched by nobody in the benchmark; the node does not write it either
    data = _serialized_outputs()
    every_step = [(publishers[t], data[t]) for t in ("aerostat/pose", "aerostat/twist", "aerostat/odom",
                                                     "tether/load", "winch/load", "winch/state", "tether/tension")]
    shape = (publishers["tether/shape"], data["tether/shape"])
    diagnostics = (publishers["diagnostics"], data["diagnostics"])
    stop = threading.Event()
    signal_lock = threading.Lock()
    signal_lock.acquire()  # never released: waited on with a timeout, as the node's real-time loop does

    def loop() -> None:
        start, step = time.monotonic(), 0
        while not stop.is_set() and rclpy.ok():
            for _ in range(100):  # drain /wind, non-blocking, raw
                with wind.handle:
                    if wind.handle.take_message(wind.msg_type, True) is None:
                        break
            step += 1
            for publisher, message in every_step:
                publisher.publish(message)
            if step % 10 == 0:
                shape[0].publish(shape[1])
            if step % 50 == 0:
                diagnostics[0].publish(diagnostics[1])
            pause = start + step * DT - time.monotonic()
            if pause > 0:
                signal_lock.acquire(timeout=pause)

    thread = threading.Thread(target=loop, name="floor steps", daemon=True)
    thread.start()
    try:
        while rclpy.ok() and thread.is_alive():
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        stop.set()
        thread.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--startup", action="store_true", help="the start-up floor (numba + rclpy, one pose per 20 ms)")
    mode.add_argument("--publish", action="store_true", help="the 50 Hz floor (the node's endpoints and I/O)")
    args = parser.parse_args()
    os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(__file__).resolve().parent / "__pycache__"))
    return run_startup() if args.startup else run_publish()


if __name__ == "__main__":
    sys.exit(main())
