"""aerostat_node: the coupled aerostat-tether simulator, driven by /wind, publishing its state.

It carries the anemometer wind of ``/wind`` (measured at the anchor) downwind to the hull and the
tether nodes (:class:`tether_sim.wind.StreamingWind`, frozen turbulence), steps
:class:`tether_sim.system.CoupledSystem` at ``sim.dt`` and publishes the topics of
:data:`tether_sim.messages.TOPICS`. Two clocks (parameter ``mode``):

* ``realtime`` (default): steps paced to the wall clock (stamps are wall-clock time; step 0 is the
  start), overruns reported on /diagnostics;
* ``fast``: as fast as the wind comes; announces each step's time on ``/clock`` and takes the step
  only once it holds the /wind sample stamped at (or after) that time, so a run is reproducible.

Services: ``~/reset`` (std_srvs/Trigger) returns to trim at time 0 (physics parameters changed at
run time take effect there). Bad /wind messages are refused (the last good wind is kept), the
simulator never publishes NaN, and a solver failure is reported (log and /diagnostics ERROR) while
the last good state is held until ``~/reset``.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from tether_sim.messages import (
    ERROR,
    OK,
    WARN,
    BadWindError,
    DiagnosticStatus,
    NonFiniteError,
    check_wind,
    clock_message,
    diagnostics_message,
    load_status,
    stamp_ns,
    telemetry_messages,
)
from tether_sim.params import ParameterError
from tether_sim.system import CoupledSolverError, CoupledSystem, TrimError
from tether_sim.telemetry import Telemetry
from tether_sim.wind import MeanWind, StreamingWind
from tether_sim_ros.conversions import fill
from tether_sim_ros.parameters import NodeParameter, ParameterSet
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.runner import StartupError, run_node
from tether_sim_ros.timing import RealTimePacer

NAME = "aerostat_node"

PARAMETERS = (
    NodeParameter("mode", "realtime", "'realtime': paced to the wall clock; 'fast': as fast as the wind comes, "
                  "publishing /clock", kind=str, choices=("realtime", "fast"), read_only=True),
    NodeParameter("output_rate", 0.0, "rate of pose, twist, odom, loads and tensions in simulated time; 0: every "
                  "step (1/sim.dt)", "Hz", lo=0.0, hi=1000.0),
    NodeParameter("shape_rate", 5.0, "rate of tether/shape in simulated time", "Hz", lo=0.0, lo_open=True, hi=1000.0),
    NodeParameter("diagnostics_rate", 1.0, "rate of /diagnostics in simulated time (and at once on an ERROR)", "Hz",
                  lo=0.0, lo_open=True, hi=100.0),
    NodeParameter("max_wind_speed", 100.0, "a /wind message faster than this is refused", "m/s", lo=0.0,
                  lo_open=True, hi=200.0),
    NodeParameter("duration", 0.0, "stop (exit 0) after this much simulated time; 0: run until stopped", "s",
                  lo=0.0, hi=1.0e7),
    NodeParameter("wait_for_subscribers", 0, "before step 0, wait until every output topic has at least this many "
                  "subscribers (a recorder that must see everything)", kind=int, lo=0, hi=100),
    NodeParameter("max_catchup_steps", 3, "realtime: steps taken at once to catch up before the schedule slips",
                  kind=int, lo=1, hi=100),
)

_OUTPUTS = {
    "aerostat/pose": PoseStamped,
    "aerostat/twist": TwistStamped,
    "aerostat/odom": Odometry,
    "tether/load": WrenchStamped,
    "winch/load": WrenchStamped,
    "tether/shape": Path,
    "tether/tension": Float64MultiArray,
}
_MAIN = [name for name in _OUTPUTS if name != "tether/shape"]
_RESTART_KEYS = ("tether.", "sim.", "environment.", "atmosphere.", "wind.", "hull.", "aero.")


class AerostatNode(Node):
    """The simulator node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=None, on_change=self._on_parameters)
        self.fast = self.settings["mode"] == "fast"
        self.done = Future()
        self._physics_changed = False
        self._build(self.settings.params)
        self._outputs = {name: self.create_publisher(cls, name, OUTPUT_QOS) for name, cls in _OUTPUTS.items()}
        self._diagnostics = self.create_publisher(DiagnosticArray, "diagnostics", OUTPUT_QOS)
        self._clock_pub = self.create_publisher(Clock, "clock", OUTPUT_QOS) if self.fast else None
        self.create_subscription(Vector3Stamped, "wind", self._on_wind, OUTPUT_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self._refused = 0
        self._refused_reported = 0
        self._last_refusal = ""
        self._received = 0
        self._started = False
        self._initial_published = False
        self._announced = 0.0
        self._announced_at = math.inf
        self._load_error = False
        self._tick = self.create_timer(self.dt, self._on_tick)
        self.get_logger().info(
            f"{self.settings['mode']} mode, step {self.dt:g} s, trimmed at x = {self.x_hull:.1f} m, "
            f"z = {self.system.X[1]:.1f} m, top tension {self.system.trim.tension_top:.0f} N; "
            f"a gust at the anchor reaches the hull {self.x_hull / self.wind.convection_speed:.1f} s later"
        )

    # -- set-up --------------------------------------------------------------------------------
    def _build(self, params: Any) -> None:
        try:
            self.system = CoupledSystem.at_trim(params)
        except (TrimError, ParameterError, ValueError) as exc:
            raise StartupError(f"cannot trim the aerostat: {exc}") from None
        self.params = params
        self.dt = params.sim.dt
        self.x_hull = float(self.system.X[0])
        self.mean = MeanWind.from_params(params.wind)
        self.convection = float(self.mean.speed_at(float(self.system.X[1])))
        self.wind = self._new_wind()
        self.system.set_wind(self.wind)
        self._refused_until = -math.inf
        self._failure = ""
        self.origin_ns = 0 if self.fast else time.time_ns()
        self.pacer = RealTimePacer(self.dt, self.settings["max_catchup_steps"])
        self._set_rates()

    def _new_wind(self) -> StreamingWind:
        return StreamingWind(
            self.mean,
            convection_speed=self.convection,
            reference_x=self.x_hull,
            gusts_on_tether=self.params.wind.gusts_on_tether,
        )

    def _set_rates(self) -> None:
        def every(rate: float) -> int:
            return 1 if rate <= 0.0 else max(1, round(1.0 / (rate * self.dt)))

        self.output_every = every(self.settings["output_rate"])
        self.shape_every = every(self.settings["shape_rate"])
        self.diagnostics_every = every(self.settings["diagnostics_rate"])

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        self._set_rates()
        self.pacer.max_catchup = self.settings["max_catchup_steps"]
        restart = [name for name in changes if name.startswith(_RESTART_KEYS) and name != "tether.breaking_load"]
        if restart:
            self._physics_changed = True
            self.get_logger().info(f"{', '.join(restart)} changed: takes effect at the next ~/reset")

    # -- the clock -----------------------------------------------------------------------------
    def _time_ns(self, t: float) -> int:
        return stamp_ns(t, self.origin_ns)

    def _subscribers_ready(self) -> bool:
        wanted = self.settings["wait_for_subscribers"]
        publishers = [*self._outputs.values(), self._diagnostics]
        return all(p.get_subscription_count() >= wanted for p in publishers)

    def _start(self) -> None:
        if not self._subscribers_ready():
            return
        self._started = True
        if self.fast:
            self.origin_ns = 0
            self._announce(0.0)
            self._pump()
        else:
            origin = time.time_ns()
            self._shift_wind((origin - self.origin_ns) * 1e-9)
            self.origin_ns = origin
            self._tick.reset()  # ticks at step times from now on
            self.pacer.start()
            self._publish_state(self.system.telemetry(), 0)

    def _announce(self, t: float) -> None:
        assert self._clock_pub is not None
        self._announced = t
        self._announced_at = time.monotonic()
        self._clock_pub.publish(fill(Clock(), clock_message(self._time_ns(t))[1]))

    def _remind(self) -> None:
        """Fast mode, no wind for 3 s of wall time: announce the clock again (a gust node may have missed
        it). The repeat has the same stamp; it is the one message that can differ between two runs."""
        if self._failure or self.done.done() or time.monotonic() - self._announced_at < 3.0:
            return
        self.get_logger().warning(
            f"waiting for /wind stamped {self._announced:.3f} s (is gust_node running with use_sim_time:=true?)",
            throttle_duration_sec=5.0,
        )
        self._announce(self._announced)

    def _wind_ready(self, t: float) -> bool:
        return self.wind.covers(t) or self._refused_until >= t - 1e-9

    def _on_tick(self) -> None:
        if not self._started:
            self._start()
            return
        if self.fast:
            self._pump()
            self._remind()
            return
        for _ in range(self.pacer.due()):
            if not self._advance():
                break

    def _pump(self) -> None:
        """Fast mode: take every step whose wind sample is held; announce the next one on /clock."""
        if not self._started or self._failure or self.done.done():
            return
        while True:
            steps = round(self.system.time / self.dt)
            if steps == 0 and not self._initial_published:
                if not self._wind_ready(0.0):
                    return
                self._initial_published = True
                self._publish_state(self.system.telemetry(), 0)
                if self._finished():
                    return
                self._announce(self.dt)
                continue
            target = (steps + 1) * self.dt
            if not self._wind_ready(target):
                return
            if not self._advance():
                return
            if self._finished():
                return
            self._announce((steps + 2) * self.dt)

    # -- stepping ------------------------------------------------------------------------------
    def _advance(self) -> bool:
        if self._failure or self.done.done():
            return False
        started = time.monotonic()
        try:
            self.system.step()
            tel = self.system.telemetry()
        except CoupledSolverError as exc:
            self._fail(f"solver failure, holding the last good state (t = {self.system.time:.3f} s): {exc}")
            return False
        steps = round(self.system.time / self.dt)
        if not self._publish_state(tel, steps):
            return False
        if not self.fast:
            self.pacer.record(time.monotonic() - started)
        if steps % 50 == 0:
            self.wind.discard_before(self.system.time - 1.5 * self._max_x() / self.convection - 10.0)
        if self._finished():
            return False
        return True

    def _max_x(self) -> float:
        return max(abs(float(self.system.X[0])), self.x_hull)

    def _finished(self) -> bool:
        duration = self.settings["duration"]
        if duration > 0.0 and self.system.time >= duration - 1e-9 and not self.done.done():
            self._publish_diagnostics(self.system.telemetry())
            self.get_logger().info(f"simulated {self.system.time:.2f} s: done")
            self.done.set_result(0)
            return True
        return False

    def _publish_state(self, tel: Telemetry, steps: int) -> bool:
        wanted = []
        if steps % self.output_every == 0:
            wanted += _MAIN
        if steps % self.shape_every == 0:
            wanted.append("tether/shape")
        t_ns = self._time_ns(tel.time_s)
        try:
            messages = telemetry_messages(tel, t_ns, wanted)
        except NonFiniteError as exc:
            self._fail(f"non-finite state, nothing published: {exc}")
            return False
        for name, (_, fields) in messages.items():
            publisher = self._outputs[name]
            publisher.publish(fill(publisher.msg_type(), fields))
        load = load_status(tel, self.settings.params.tether.breaking_load)
        if load.level >= ERROR:
            self.get_logger().error(load.message, throttle_duration_sec=1.0)
        if steps % self.diagnostics_every == 0 or load.level >= ERROR or self._load_error:
            self._publish_diagnostics(tel, load)
        self._load_error = load.level >= ERROR
        return True

    def _fail(self, reason: str) -> None:
        self._failure = reason
        self.get_logger().error(reason)
        self._publish_diagnostics(self.system.telemetry())

    # -- diagnostics ---------------------------------------------------------------------------
    def _publish_diagnostics(self, tel: Telemetry, load: DiagnosticStatus | None = None) -> None:
        load = load or load_status(tel, self.settings.params.tether.breaking_load)
        stats = self.system.stats
        values = {
            "mode": self.settings["mode"],
            "time_s": f"{self.system.time:.3f}",
            "dt_s": f"{self.dt:g}",
            "newton_iterations": str(stats.newton_iterations),
            "subdivisions": str(stats.subdivisions),
        }
        if not self.fast:
            values.update(self.pacer.summary())
            level = WARN if self.pacer.overruns else OK
            message = f"real time, {self.pacer.overruns} overruns in {self.pacer.steps} steps"
        else:
            values["steps"] = str(round(self.system.time / self.dt))
            level, message = OK, "fast mode (simulated time on /clock)"
        if self._failure:
            level, message = ERROR, self._failure
        simulator = DiagnosticStatus(level, f"{NAME}: simulator", message, values=values)
        fresh = self._refused - self._refused_reported
        self._refused_reported = self._refused
        latest = self.wind.latest_time
        wind = DiagnosticStatus(
            WARN if fresh else OK,
            f"{NAME}: wind input",
            f"{fresh} /wind messages refused since the last report" if fresh else "ok",
            values={
                "received": str(self._received),
                "refused": str(self._refused),
                "last_refusal": self._last_refusal,
                "latest_sample_time_s": "none" if latest is None else f"{latest:.3f}",
            },
        )
        message = diagnostics_message(self._time_ns(self.system.time), [load, simulator, wind])
        self._diagnostics.publish(fill(DiagnosticArray(), message[1]))

    # -- inputs --------------------------------------------------------------------------------
    def _on_wind(self, msg: Vector3Stamped) -> None:
        self._received += 1
        t = (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec - self.origin_ns) * 1e-9
        try:
            wx, wz = check_wind(msg.header.frame_id, msg.vector.x, msg.vector.y, msg.vector.z,
                                self.settings["max_wind_speed"])
            if not self.wind.append(t, wx, wz):
                raise BadWindError(f"stamp {t:.3f} s is not after the last sample ({self.wind.latest_time:.3f} s)")
        except (BadWindError, ValueError) as exc:
            self._refused += 1
            self._last_refusal = str(exc)
            if math.isfinite(t):
                self._refused_until = max(self._refused_until, t)
            self.get_logger().warning(f"/wind refused, keeping the last good wind: {exc}", throttle_duration_sec=1.0)
        if self.fast:
            self._pump()

    def _shift_wind(self, shift: float) -> None:
        """Real time: step 0 is now; the samples received so far move to the new time axis (t - shift)."""
        fresh = self._new_wind()
        if len(self.wind):
            for t, wx, wz in zip(self.wind.time, self.wind.wind_x, self.wind.wind_z, strict=True):
                fresh.append(float(t) - shift, float(wx), float(wz))
        self.wind = fresh
        self.system.set_wind(fresh)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        del request
        try:
            if self._physics_changed:
                self._build(self.settings.params)
                self._physics_changed = False
            else:
                self.system.reset()
                if self.fast:  # the clock restarts at 0 and the gust node with it
                    self.wind = self._new_wind()
                    self.system.set_wind(self.wind)
                self._failure = ""
                self._refused_until = -math.inf
                self.pacer = RealTimePacer(self.dt, self.settings["max_catchup_steps"])
        except StartupError as exc:
            response.success = False
            response.message = str(exc)
            return response
        self._initial_published = False
        self._started = False
        response.success = True
        response.message = f"back to trim at t = 0 (top tension {self.system.trim.tension_top:.0f} N)"
        self.get_logger().info(response.message)
        return response


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``aerostat_node``."""
    return run_node(AerostatNode, NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
