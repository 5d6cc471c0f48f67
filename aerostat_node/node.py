"""aerostat_node: the coupled aerostat-tether simulator, driven by /wind, publishing its state.

A translator between ROS and the core. The simulation, the streamed wind (measured at the anchor,
carried downwind to the hull and the tether nodes) and their policies are
:class:`tether_sim.simulation.StreamedSimulation`; the node's own decisions (output rates,
/diagnostics, the duration, failure reports, the fast clock, the reset) :mod:`tether_sim.node_policy`;
the inputs :mod:`tether_sim_ros.simulator_inputs`, the outputs :mod:`tether_sim_ros.telemetry_outputs`.
Two clocks (parameter ``mode``):

* ``realtime`` (default): steps paced to the wall clock (stamps are wall-clock time; step 0 is the
  start) in their own thread (:class:`tether_sim_ros.timing.RealTimeLoop`), which also takes the
  inputs (:mod:`tether_sim_ros.inputs`) and publishes the outputs; the executor serves only the
  parameters, ``~/reset`` and the wait for subscribers (docs/performance.md says why);
* ``fast``: as fast as the wind comes; announces each step's time on ``/clock`` and takes the step
  only once it holds the /wind sample stamped at (or after) that time, so a run is reproducible.

``~/reset`` (std_srvs/Trigger) returns to trim at time 0. A parameter set at run time takes effect at
once or at the next ``~/reset`` (docs/aerostat_node_parameters.md), or is refused with the reason.
Bad /wind messages are refused (the last good wind kept); nothing non-finite is published. A failure
(the solver's, or any exception while stepping, taking the inputs or publishing) holds the last good
state and is reported (log, /diagnostics ERROR) until ``~/reset``. The winch at the anchor
(:mod:`tether_sim.winch`) takes reel-speed commands (m/s, + pays out) from ``/winch/command``
(std_msgs/Float64) and from the joint ``winch`` of sensor_msgs/JointState on
``winch_joint_command_topic`` (ros2_control's topic-based convention), one source at a time.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from aerostat_node.parameters import ELSEWHERE, PARAMETERS, PHYSICS
from tether_sim.messages import DiagnosticStatus, check_telemetry, check_wind, load_status, stamp_ns
from tether_sim.node_policy import FailureReport, duration_reached, plan_reset
from tether_sim.params import ParameterError
from tether_sim.simulation import StreamedSimulation
from tether_sim.statics import StaticsError
from tether_sim.system import TrimError
from tether_sim.telemetry import Telemetry
from tether_sim_ros.diagnostics import publish_diagnostics
from tether_sim_ros.fast_clock import ClockAnnouncer
from tether_sim_ros.inputs import TakenByTheStepThread, available
from tether_sim_ros.matching import MatchedEndpoints
from tether_sim_ros.node_help import help_text
from tether_sim_ros.parameters import ParameterSet, StartupParameterError, applies_table
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.runner import StartupError, run_node
from tether_sim_ros.simulator_inputs import WinchCommandInput, WindInput
from tether_sim_ros.telemetry_outputs import TelemetryPublishers
from tether_sim_ros.timing import RealTimeLoop, RealTimePacer

NAME = "aerostat_node"


class AerostatNode(Node):
    """The simulator node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=PHYSICS, on_change=self._on_parameters,
                                     elsewhere=ELSEWHERE, reset=True)
        self.fast = self.settings["mode"] == "fast"
        self.done = Future()
        self._phase = "starting"  # what the node is doing, for the reason of an unexpected exception
        quiet = PublisherEventCallbacks(use_default_callbacks=False)  # no QoS-event entities (TelemetryPublishers)
        # /clock before the telemetry: a recorder that finds topics by discovery, and sees the outputs whose
        # subscribers start a run, sees it too
        clock = self.create_publisher(Clock, "clock", OUTPUT_QOS, event_callbacks=quiet) if self.fast else None
        try:
            self._telemetry = TelemetryPublishers(self, self.settings["winch_joint_state_topic"], quiet)
        except InvalidTopicNameException as exc:
            raise StartupParameterError(f"winch_joint_state_topic: {exc}") from None
        self._diagnostics = self.create_publisher(DiagnosticArray, "diagnostics", OUTPUT_QOS, event_callbacks=quiet)
        self._fast_clock = ClockAnnouncer(clock, self.get_logger()) if clock is not None else None
        # fast mode: each /wind message may complete a step, so the executor runs the callbacks (the lockstep
        # protocol); real time: the stepping thread takes the inputs (tether_sim_ros.inputs), raw /wind included
        group = None if self.fast else TakenByTheStepThread()
        self._wind: Subscription = self.create_subscription(
            Vector3Stamped, "wind", self._guarded("taking /wind", self._on_wind), OUTPUT_QOS, callback_group=group,
            raw=not self.fast)
        self._winch_command: Subscription = self.create_subscription(
            Float64, "winch/command", self._guarded("taking /winch/command", self._on_winch_command), OUTPUT_QOS,
            callback_group=group, raw=True)
        topic = self.settings["winch_joint_command_topic"]
        try:
            self._joint_command: Subscription = self.create_subscription(
                JointState, topic, self._guarded(f"taking {topic}", self._on_joint_command), OUTPUT_QOS,
                callback_group=group)
        except InvalidTopicNameException as exc:
            raise StartupParameterError(f"winch_joint_command_topic: {exc}") from None
        self._matched = MatchedEndpoints({
            **self._telemetry.endpoints(), "winch/command": self._winch_command, "joint_command": self._joint_command,
        })
        # the check passed in by name: the wind input calls this module's check_wind (a test wraps it here)
        self._wind_input = WindInput(self.get_logger(), check_wind)
        self._winch_input = WinchCommandInput(self.get_logger(), topic)
        self._failures = FailureReport()
        # fast mode; real time: until the start. Created before the trim: a timer's first call comes one period
        # (sim.dt) after its creation, which the trim outlasts, so the first tick (and with it step 0 and the first
        # pose) comes at the executor's first spin instead of a period after the trim
        self._tick = self.create_timer(self.settings.params.sim.dt, self._guarded("waiting to step", self._on_tick))
        # the trim after the endpoints exist: DDS discovers them (its own threads) while the trim is computed, so
        # a subscriber already up has matched by the time the first pose goes out (no callback runs before
        # __init__ returns and the executor spins)
        self._build(self.settings.params)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self._started = False
        self._lock = threading.RLock()  # the core, between the executor's callbacks and the real-time thread
        self._realtime = RealTimeLoop(lambda: self.pacer, self._lock, lambda: self._started and not self._stopped(),
                                      self._take_step, self._report_failure, self.context.ok,
                                      before=self._drain_inputs, failed=lambda exc: self._fail(self._phase, exc))
        self._log_trim()

    def _log_trim(self) -> None:
        self.get_logger().info(f"{self.settings['mode']} mode, step {self.dt:g} s, {self.core.trim_summary()}")

    def _build(self, params: Any) -> None:
        try:
            self.core = StreamedSimulation(params)
        except (TrimError, StaticsError, ParameterError, ValueError) as exc:
            raise StartupError(f"cannot trim the aerostat: {exc}") from None
        self.dt = params.sim.dt
        self.origin_ns = 0 if self.fast else time.time_ns()
        self.pacer = RealTimePacer(self.dt, self.settings["max_catchup_steps"])
        self._set_rates()

    def _set_rates(self) -> None:
        self._telemetry.schedule.set_rates(self.dt, self.settings["output_rate"], self.settings["shape_rate"],
                                           self.settings["diagnostics_rate"])

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        with self._lock:
            self._set_rates()
            self.pacer.max_catchup = self.settings["max_catchup_steps"]
        for name, value in changes.items():
            self.get_logger().info(f"{name} = {value!r}: takes effect {self.settings.applies(name)}")

    # -- faults --------------------------------------------------------------------------------
    def _guarded(self, phase: str, callback: Callable[[Any], None] | Callable[[], None]) -> Callable[..., None]:
        """``callback`` for the executor: an exception in it becomes a simulator failure (:meth:`_fail`)."""
        def run(*args: Any) -> None:
            try:
                self._phase = phase
                callback(*args)
            except Exception as exc:  # any fault: reported and held, never a dead or silent node
                with self._lock:
                    self._fail(self._phase, exc)
        return run

    def _fail(self, phase: str, exc: Exception) -> None:
        """An exception while ``phase``: a failure of the simulator, held and reported until ``~/reset``."""
        self.get_logger().error(f"while {phase}: {''.join(traceback.format_exception(exc)).rstrip()}")
        self.core.fail(phase, exc)
        try:
            self._report_failure()
        except Exception as again:  # the report itself failed (a broken publisher): the log has it
            self.get_logger().error(f"cannot publish the failure on /diagnostics: {again!r}")

    # -- the clock -----------------------------------------------------------------------------
    def _subscribers_ready(self) -> bool:
        wanted = self.settings["wait_for_subscribers"]
        publishers = [*self._telemetry.publishers.values(), self._diagnostics]
        return all(p.get_subscription_count() >= wanted for p in publishers)

    def _on_tick(self) -> None:
        if not self._started:
            if not self.fast:
                with self._lock:
                    self._drain_inputs()  # until the stepping thread starts: the record before step 0
            if self._subscribers_ready():
                self._start()
            return
        if self._fast_clock is not None:  # fast mode
            self._pump()
            if not self._stopped():
                self._fast_clock.remind(self.origin_ns)  # the one message that can differ between two runs

    def _take_step(self) -> bool:
        self._phase = "stepping"
        telemetry = self.core.advance()
        return telemetry is not None and self._publish(telemetry, self.core.simulation.steps)

    def close(self) -> None:
        """Stop the real-time thread (the runner calls this before the node is destroyed)."""
        self._realtime.stop()

    def _start(self) -> None:
        self._started = True
        self._matched.refresh_all()
        if self.fast:
            self.origin_ns = 0
            self._announce(0.0)
            self._pump()
            return
        with self._lock:
            self._drain_inputs()
            origin = time.time_ns()
            self.core.shift_origin((origin - self.origin_ns) * 1e-9)
            self.origin_ns = origin
            self._tick.cancel()  # the stepping thread takes over
            self.pacer.start()
            self._publish(self.core.simulation.telemetry(), 0)
        self._realtime.start()  # real-time steps in their own thread, from now on

    def _announce(self, t: float) -> None:
        assert self._fast_clock is not None
        self._fast_clock.announce(t, self.origin_ns)

    def _pump(self) -> None:
        if self._started and not self._stopped():
            self.core.pump(self._publish, self._announce, self._finished)
            self._report_failure()

    def _stopped(self) -> bool:
        return bool(self.core.failure) or self.done.done()

    def _finished(self) -> bool:
        if duration_reached(self.core.time, self.settings["duration"]) and not self.done.done():
            self._publish_diagnostics(self.core.simulation.telemetry())
            self.get_logger().info(f"simulated {self.core.time:.2f} s: done")
            self.done.set_result(0)
        return self.done.done()

    # -- outputs -------------------------------------------------------------------------------
    def _publish(self, telemetry: Telemetry, steps: int) -> bool:
        """Publish the state of step ``steps`` (its outputs at their rates); False after a failure or the end."""
        if self._report_failure():
            return False
        self._phase = "publishing"
        if steps == 0:
            check_telemetry(telemetry)  # later steps were checked by the core (Simulation.advance)
        if self.fast:  # real time: one endpoint at every wake-up (_drain_inputs)
            self._matched.refresh_unmatched()
            self._matched.refresh()
        self._telemetry.publish(telemetry, steps, stamp_ns(telemetry.time_s, self.origin_ns), self._matched.matched)
        load, due = self._telemetry.schedule.diagnostics(steps, telemetry, self.settings.params.tether.breaking_load)
        if load is not None:  # overloaded: an ERROR
            self.get_logger().error(load.message, throttle_duration_sec=1.0)
        if due:
            self._publish_diagnostics(telemetry, load)
        return not self._finished()

    def _report_failure(self) -> bool:
        """Log and publish a new failure of the core once; True while the simulation is failed."""
        failure = self.core.failure
        if self._failures.is_new(failure):
            self.get_logger().error(failure)
            self._publish_diagnostics(self.core.simulation.telemetry())
        return bool(failure)

    def _publish_diagnostics(self, telemetry: Telemetry, load: DiagnosticStatus | None = None) -> None:
        load = load or load_status(telemetry, self.settings.params.tether.breaking_load)
        pacing = None if self.fast else self.pacer.summary()
        statuses = self.core.statuses(NAME, self.settings["mode"], pacing, self.pacer.overruns)
        publish_diagnostics(self._diagnostics, stamp_ns(self.core.time, self.origin_ns), [load, *statuses])

    # -- inputs --------------------------------------------------------------------------------
    def _drain_inputs(self) -> None:
        """Real time: take the /wind samples and the winch commands that have arrived (non-blocking)."""
        if self.fast:
            return
        self._phase = "taking the inputs"
        matched = self._matched
        matched.refresh()
        for message in available(self._wind):  # always: a gust node that has just matched must not wait its turn
            self._on_wind(message)
        for name, command in (("winch/command", self._winch_command), ("joint_command", self._joint_command)):
            if matched.matched[name]:
                for message in available(command):
                    command.callback(message)

    def _on_wind(self, message: bytes | Vector3Stamped) -> None:
        """A /wind sample: raw CDR bytes in real time (rclpy's message objects cost far more), fast mode a message."""
        with self._lock:
            self._wind_input.take(self.core, message, self.origin_ns, self.settings["max_wind_speed"])
            if self.fast:
                self._pump()

    def _on_winch_command(self, data: bytes) -> None:
        with self._lock:
            self._winch_input.take_float64(self.core, data)

    def _on_joint_command(self, msg: JointState) -> None:
        with self._lock:
            self._winch_input.take_joint_state(self.core, msg)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        del request
        with self._lock:
            try:
                response = self._reset(response)
            except Exception as exc:  # a reset that cannot be made is refused, never the end of the node
                self.get_logger().error(f"~/reset: {''.join(traceback.format_exception(exc)).rstrip()}")
                response.success = False
                response.message = f"reset refused ({type(exc).__name__}: {exc}); still at the last good state"
                return response
        if not self.fast:
            self._tick.reset()  # wait for the subscribers and start again
        return response

    def _reset(self, response: Trigger.Response) -> Trigger.Response:
        """Back to trim at t = 0 (:func:`tether_sim.node_policy.plan_reset`: rebuilt for changes that wait)."""
        plan = plan_reset(self.settings.pending, self.fast)
        try:
            if plan.rebuild:
                self._build(self.settings.params)
                self.settings.take_pending()
            else:
                self.core.reset(restart_wind=plan.restart_wind)
                self.pacer = RealTimePacer(self.dt, self.settings["max_catchup_steps"])
        except StartupError as exc:
            response.success, response.message = False, f"{exc}; still at the last good state"
            return response
        self._failures.clear()
        self._started = False
        response.success, response.message = True, plan.message(self.core.simulation.trim.tension_top)
        self.get_logger().info(response.message)
        if plan.rebuild:
            self._log_trim()
        return response


def usage() -> str:
    """``aerostat_node --help``: every node's help (:func:`tether_sim_ros.node_help.help_text`), then every
    parameter with when a change at run time applies."""
    return (help_text(sys.modules[__name__], NAME) + "\nWhen a change at run time applies (at once, at ~/reset, "
            "or refused with the reason; docs/aerostat_node_parameters.md):\n\n"
            + applies_table(PARAMETERS, PHYSICS, ELSEWHERE))


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``aerostat_node``."""
    return run_node(AerostatNode, NAME, args, usage=usage)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
