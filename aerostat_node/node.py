"""aerostat_node: the coupled aerostat-tether simulator, driven by /wind, publishing its state.

A thin translator: the simulation, the streamed wind and their policies are the core's
:class:`tether_sim.simulation.StreamedSimulation` (the anemometer wind of ``/wind``, measured at the
anchor, carried downwind to the hull and the tether nodes; the ground policy; a failure holds the
last good state). This node turns messages and parameters into its calls, and its state into the
topics of :data:`tether_sim.messages.TOPICS`. Two clocks (parameter ``mode``):

* ``realtime`` (default): steps paced to the wall clock (stamps are wall-clock time; step 0 is the
  start), latency and overruns reported on /diagnostics;
* ``fast``: as fast as the wind comes; announces each step's time on ``/clock`` and takes the step
  only once it holds the /wind sample stamped at (or after) that time, so a run is reproducible.

In real time the steps run in their own thread (:class:`tether_sim_ros.timing.RealTimeLoop`), which
also takes the ``/wind`` samples (non-blocking, before each step) and publishes every output as
CDR bytes (:mod:`tether_sim_ros.cdr`): the executor, whose every wake-up costs about a millisecond
of Python, serves only the parameters, ``~/reset`` and the wait for subscribers. In fast mode the
executor runs the ``/wind`` callback, which takes the steps that sample completes.

Service ``~/reset`` (std_srvs/Trigger) returns to trim at time 0. A parameter set at run time takes
effect at once or at the next ``~/reset``, as its descriptor says (the parameter table's, see
:mod:`tether_sim_ros.parameters` and docs/aerostat_node_parameters.md), or is refused with the reason;
``gust.*`` and ``turbulence.*`` are not this node's (its wind is ``/wind``: gust_node's). Bad /wind
messages are refused (the last good wind is kept); nothing non-finite is ever published. A failure
(the solver's, or any exception while stepping, taking the inputs or publishing, in either mode) holds
the last good state and is reported (log and /diagnostics ERROR with the reason) until ``~/reset``,
which resumes stepping.

The winch at the anchor (:mod:`tether_sim.winch`) takes reel-speed commands (m/s, + pays out) from
``/winch/command`` (std_msgs/Float64) and, in ros2_control's topic-based convention, from the
``velocity`` of the joint named ``winch`` in sensor_msgs/JointState on ``winch_joint_command_topic``.
They are taken like ``/wind``: by the stepping thread before each step in real time, by the executor
between steps in fast mode, so a command is applied at the next step boundary, stamped with the
simulation time of that boundary (its ``command_timeout`` runs in simulation time). A command beyond
``winch.max_speed`` is clipped, a non-finite one refused (the last valid one kept), each with a
throttled warning. One source holds the winch at a time (:mod:`tether_sim.winch`, "Command sources"):
the first to give a valid command, until it has given none for ``winch.command_timeout``; the other's
commands are refused meanwhile, with a throttled warning naming the source in force, which
/diagnostics shows (``winch_command_source``). The winch's state goes out as sensor_msgs/JointState on
``/winch/state`` and ``winch_joint_state_topic`` at the output rate, and as the status "aerostat_node:
winch" on /diagnostics.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger

from tether_sim.messages import (
    ERROR,
    WINCH_JOINT_COMMAND_TOPIC,
    WINCH_JOINT_STATE_TOPIC,
    BadWindError,
    DiagnosticStatus,
    check_telemetry,
    check_wind,
    clock_message,
    diagnostics_message,
    load_status,
    overloaded,
    stamp_ns,
)
from tether_sim.params import ParameterError
from tether_sim.simulation import StreamedSimulation
from tether_sim.statics import StaticsError
from tether_sim.system import TrimError
from tether_sim.telemetry import Telemetry
from tether_sim.winch import CommandSourceError, joint_command_speed
from tether_sim_ros.cdr import TelemetryEncoder
from tether_sim_ros.conversions import fill
from tether_sim_ros.inputs import TakenByTheStepThread, available, float64_value, vector3_stamped_fields, wind_fields
from tether_sim_ros.matching import MatchedEndpoints
from tether_sim_ros.node_help import help_text
from tether_sim_ros.parameters import NodeParameter, ParameterSet, StartupParameterError, applies_table
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.runner import StartupError, run_node
from tether_sim_ros.timing import RealTimeLoop, RealTimePacer

NAME = "aerostat_node"

PHYSICS = ("tether", "sim", "ground", "environment", "atmosphere", "wind", "hull", "aero", "winch")
"""The sections of the parameter table this node uses."""
ELSEWHERE = {"gust": "gust_node", "turbulence": "gust_node"}
"""The table's other sections: they shape the wind gust_node publishes (declared, refused at run time)."""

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
                  "subscribers (a recorder that must see everything)", kind=int, lo=0, hi=100, at_once=False),
    NodeParameter("max_catchup_steps", 3, "realtime: steps taken at once to catch up before the schedule slips",
                  kind=int, lo=1, hi=100),
    NodeParameter("winch_joint_command_topic", WINCH_JOINT_COMMAND_TOPIC, "sensor_msgs/JointState reel-speed "
                  "commands, ros2_control topic-based convention: the velocity (m/s, + pays out) of the joint "
                  "named 'winch'", kind=str, read_only=True),
    NodeParameter("winch_joint_state_topic", WINCH_JOINT_STATE_TOPIC, "sensor_msgs/JointState of the winch joint "
                  "(as /winch/state), ros2_control topic-based convention", kind=str, read_only=True),
)
WARN_EVERY_S = 3.0
"""At most one log line per this many seconds (wall time) for each kind of bad winch command."""

_OUTPUTS = {
    "aerostat/pose": PoseStamped,
    "aerostat/twist": TwistStamped,
    "aerostat/odom": Odometry,
    "tether/load": WrenchStamped,
    "winch/load": WrenchStamped,
    "winch/state": JointState,
    "tether/shape": Path,
    "tether/tension": Float64MultiArray,
}
_MAIN = [name for name in _OUTPUTS if name != "tether/shape"]
REMIND_AFTER_S = 3.0
"""Fast mode: with no /wind for this long (wall time), the clock is announced again (same stamp)."""


class AerostatNode(Node):
    """The simulator node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=PHYSICS, on_change=self._on_parameters,
                                     elsewhere=ELSEWHERE, reset=True)
        self.fast = self.settings["mode"] == "fast"
        self.done = Future()
        self._phase = "starting"  # what the node is doing, for the reason of an unexpected exception
        # No QoS-event handlers on the publishers: each would be one more entity the executor polls at
        # every wake-up (50 a second at sim.dt 0.02); the outputs' QoS is fixed and documented instead.
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        # the outputs that wait_for_subscribers does not wait for first, the topic table's last: a recorder that
        # finds topics by discovery, and sees the table's outputs (whose subscribers start the run), then sees these
        try:
            self._joint_state = self.create_publisher(JointState, self.settings["winch_joint_state_topic"],
                                                      OUTPUT_QOS, event_callbacks=quiet)
        except InvalidTopicNameException as exc:
            raise StartupParameterError(f"winch_joint_state_topic: {exc}") from None
        self._clock_publisher = (self.create_publisher(Clock, "clock", OUTPUT_QOS, event_callbacks=quiet)
                                 if self.fast else None)
        self._outputs = {name: self.create_publisher(cls, name, OUTPUT_QOS, event_callbacks=quiet)
                         for name, cls in _OUTPUTS.items()}
        self._diagnostics = self.create_publisher(DiagnosticArray, "diagnostics", OUTPUT_QOS, event_callbacks=quiet)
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
            **self._outputs, "joint_state": self._joint_state,
            "winch/command": self._winch_command, "joint_command": self._joint_command,
        })
        # fast mode; real time: until the start. Created before the trim: a timer's first call comes one period
        # (sim.dt) after its creation, which the trim outlasts, so the first tick (and with it step 0 and the first
        # pose) comes at the executor's first spin instead of a period after the trim
        self._tick = self.create_timer(self.settings.params.sim.dt, self._guarded("waiting to step", self._on_tick))
        # the trim after the endpoints exist: DDS discovers them (its own threads) while the trim is computed, so
        # a subscriber already up has matched by the time the first pose goes out (no callback runs before
        # __init__ returns and the executor spins)
        self._build(self.settings.params)
        self._encoder = TelemetryEncoder()
        self.create_service(Trigger, "~/reset", self._on_reset)
        self._started = False
        self._reported_failure = ""
        self._announced, self._announced_at = 0.0, float("inf")
        self._load_error = False
        self._lock = threading.RLock()  # the core, between the executor's callbacks and the real-time thread
        self._realtime = RealTimeLoop(lambda: self.pacer, self._lock, lambda: self._started and not self._stopped(),
                                      self._take_step, self._report_failure, self.context.ok,
                                      before=self._drain_inputs, failed=lambda exc: self._fail(self._phase, exc))
        self._log_trim()

    def _log_trim(self) -> None:
        trim = self.core.simulation.trim
        self.get_logger().info(
            f"{self.settings['mode']} mode, step {self.dt:g} s, trimmed at x = {self.core.x_hull:.1f} m, "
            f"z = {trim.hull_state[1]:.1f} m, top tension {trim.tension_top:.0f} N; "
            f"a gust at the anchor reaches the hull {self.core.x_hull / self.core.convection_speed:.1f} s later"
        )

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
        def every(rate: float) -> int:
            return 1 if rate <= 0.0 else max(1, round(1.0 / (rate * self.dt)))

        self.output_every = every(self.settings["output_rate"])
        self.shape_every = every(self.settings["shape_rate"])
        self.diagnostics_every = every(self.settings["diagnostics_rate"])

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
        return all(p.get_subscription_count() >= wanted for p in [*self._outputs.values(), self._diagnostics])

    def _on_tick(self) -> None:
        if not self._started:
            if not self.fast:
                with self._lock:
                    self._drain_inputs()  # until the stepping thread starts: the record before step 0
            if self._subscribers_ready():
                self._start()
            return
        if self.fast:
            self._pump()
            if time.monotonic() - self._announced_at > REMIND_AFTER_S and not self._stopped():
                hint = "is gust_node running with use_sim_time:=true?"
                self.get_logger().warning(f"waiting for /wind stamped {self._announced:.3f} s ({hint})",
                                          throttle_duration_sec=5.0)
                self._announce(self._announced)  # the one message that can differ between two runs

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
        assert self._clock_publisher is not None
        self._announced, self._announced_at = t, time.monotonic()
        self._clock_publisher.publish(fill(Clock(), clock_message(stamp_ns(t, self.origin_ns))[1]))

    def _pump(self) -> None:
        if self._started and not self._stopped():
            self.core.pump(self._publish, self._announce, self._finished)
            self._report_failure()

    def _stopped(self) -> bool:
        return bool(self.core.failure) or self.done.done()

    def _finished(self) -> bool:
        duration = self.settings["duration"]
        if duration > 0.0 and self.core.time >= duration - 1e-9 and not self.done.done():
            self._publish_diagnostics(self.core.simulation.telemetry())
            self.get_logger().info(f"simulated {self.core.time:.2f} s: done")
            self.done.set_result(0)
        return self.done.done()

    # -- outputs -------------------------------------------------------------------------------
    def _publish(self, telemetry: Telemetry, steps: int) -> bool:
        """Publish the state of step ``steps`` (its outputs at their rates); False after a failure."""
        if self._report_failure():
            return False
        self._phase = "publishing"
        if steps == 0:
            check_telemetry(telemetry)  # later steps were checked by the core (Simulation.advance)
        if self.fast:  # real time: one endpoint at every wake-up (_drain_inputs)
            self._matched.refresh_unmatched()
            self._matched.refresh()
        matched = self._matched.matched
        # only what someone hears (MatchedEndpoints); /winch/state is also the ros2_control joint state
        wanted = [name for name in [*(_MAIN if steps % self.output_every == 0 else []),
                                    *(["tether/shape"] if steps % self.shape_every == 0 else [])]
                  if matched[name] or (name == "winch/state" and matched["joint_state"])]
        # CDR bytes packed directly (tether_sim_ros.cdr): the same messages without building rclpy objects
        encoded = self._encoder.encode(telemetry, stamp_ns(telemetry.time_s, self.origin_ns), wanted)
        for name, data in encoded.items():
            if matched[name]:
                self._outputs[name].publish(data)
        winch_state = encoded.get("winch/state")
        if winch_state is not None and matched["joint_state"]:  # the ros2_control topic-based state
            self._joint_state.publish(winch_state)
        breaking_load = self.settings.params.tether.breaking_load
        # the largest tension decides the load status (load_status); its text is only built when it is sent
        over = overloaded(telemetry, breaking_load)
        load = load_status(telemetry, breaking_load) if over else None
        if load is not None and load.level >= ERROR:
            self.get_logger().error(load.message, throttle_duration_sec=1.0)
        if steps % self.diagnostics_every == 0 or over or self._load_error:
            self._publish_diagnostics(telemetry, load)
        self._load_error = over
        return not self._finished()

    def _report_failure(self) -> bool:
        """Log and publish a new failure of the core once; True while the simulation is failed."""
        failure = self.core.failure
        if failure and failure != self._reported_failure:
            self._reported_failure = failure
            self.get_logger().error(failure)
            self._publish_diagnostics(self.core.simulation.telemetry())
        return bool(failure)

    def _publish_diagnostics(self, telemetry: Telemetry, load: DiagnosticStatus | None = None) -> None:
        load = load or load_status(telemetry, self.settings.params.tether.breaking_load)
        pacing = None if self.fast else self.pacer.summary()
        statuses = self.core.statuses(NAME, self.settings["mode"], pacing, self.pacer.overruns)
        message = diagnostics_message(stamp_ns(self.core.time, self.origin_ns), [load, *statuses])
        self._diagnostics.publish(fill(DiagnosticArray(), message[1]))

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
            try:
                stamp, frame_id, x, y, z = (vector3_stamped_fields(message) if isinstance(message, Vector3Stamped)
                                            else wind_fields(message))
            except ValueError as exc:
                self._refuse_wind(float("nan"), str(exc))
                return
            t = (stamp - self.origin_ns) * 1e-9
            try:
                self.core.receive(t, *check_wind(frame_id, x, y, z, self.settings["max_wind_speed"]))
            except (BadWindError, ValueError) as exc:
                self._refuse_wind(t, str(exc))
            if self.fast:
                self._pump()

    def _refuse_wind(self, t: float, reason: str) -> None:
        self.core.refuse(t, reason)
        self.get_logger().warning(f"/wind refused, keeping the last good wind: {reason}", throttle_duration_sec=1.0)

    def _on_winch_command(self, data: bytes) -> None:
        """/winch/command (std_msgs/Float64, raw CDR): a reel-speed command in m/s, + pays out."""
        try:
            value = float64_value(data)
        except ValueError as exc:
            self.get_logger().warning(f"/winch/command refused: {exc}", throttle_duration_sec=WARN_EVERY_S)
            return
        self._command_winch(value, "/winch/command")

    def _on_joint_command(self, msg: JointState) -> None:
        """A ros2_control topic-based command (:func:`tether_sim.winch.joint_command_speed`); other joints ignored."""
        topic = self.settings["winch_joint_command_topic"]
        try:
            speed = joint_command_speed(msg.name, msg.position, msg.velocity, msg.effort)
        except ValueError as exc:
            self.get_logger().warning(f"{topic}: {exc}", throttle_duration_sec=WARN_EVERY_S)
            return
        if speed is not None:
            self._command_winch(speed, topic)

    def _command_winch(self, value: float, source: str) -> None:
        """Apply a reel-speed command (m/s) from ``source`` at the current step boundary (the caller holds the
        step's thread: the stepping thread in real time, the executor in fast mode)."""
        with self._lock:
            try:
                result = self.core.command_winch(value, source)
            except CommandSourceError as exc:
                self.get_logger().warning(str(exc), throttle_duration_sec=WARN_EVERY_S)
                return
            except ValueError as exc:
                self.get_logger().warning(f"{source} refused: {exc}", throttle_duration_sec=WARN_EVERY_S)
                return
            if result.clipped:
                winch = self.core.simulation.winch
                self.get_logger().warning(
                    f"{source} {value:g} m/s clipped to {result.speed_mps:+g} m/s (allowed "
                    f"[-{winch.params.max_speed:g}, {winch.params.max_speed:g}] m/s, winch.max_speed); "
                    f"{winch.clipped_commands} commands clipped so far", throttle_duration_sec=WARN_EVERY_S)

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
        """Back to trim at t = 0; the changes that wait for a reset (ParameterSet.pending) rebuild the simulator."""
        pending = self.settings.pending
        try:
            if pending:
                self._build(self.settings.params)
                self.settings.take_pending()
            else:
                self.core.reset(restart_wind=self.fast)  # fast: the clock restarts at 0, the gust node with it
                self.pacer = RealTimePacer(self.dt, self.settings["max_catchup_steps"])
        except StartupError as exc:
            response.success, response.message = False, f"{exc}; still at the last good state"
            return response
        self._reported_failure = ""
        self._started = False
        applied = ", ".join(f"{name} = {value!r}" for name, value in pending.items())
        response.success = True
        response.message = (f"back to trim at t = 0{f' with {applied}' if applied else ''} "
                            f"(top tension {self.core.simulation.trim.tension_top:.0f} N)")
        self.get_logger().info(response.message)
        if pending:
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
