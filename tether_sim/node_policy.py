"""The simulator node's decisions that are not ROS translation: which outputs a step publishes, when
``/diagnostics`` goes out, when a run is over, when a failure is reported, when fast mode announces
its clock again, and what ``~/reset`` rebuilds.

ROS-free (``aerostat_node`` holds one of each and asks it; ``test/test_node_policy.py`` tests them
without ROS). Times are simulated seconds unless named wall-clock; rates are Hz of simulated time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .messages import DiagnosticStatus, load_status, overloaded
from .telemetry import Telemetry

__all__ = [
    "DURATION_TOLERANCE_S",
    "REMIND_AFTER_S",
    "ClockReminder",
    "FailureReport",
    "OutputSchedule",
    "ResetPlan",
    "duration_reached",
    "every_steps",
    "plan_reset",
]

DURATION_TOLERANCE_S = 1e-9
"""A run of ``duration`` s ends at the step whose time is within this of it: the time is steps * dt, whose
rounding (about 1e-16 relative, so 1e-10 s after 1e6 s) must not cost one step more."""
REMIND_AFTER_S = 3.0
"""Fast mode: with no /wind for this long (wall-clock s), the clock is announced again (same stamp)."""


def every_steps(rate_hz: float, dt: float) -> int:
    """The decimation of an output at ``rate_hz`` from steps of ``dt`` s: publish every this many steps
    (the nearest whole number, at least 1; a rate of 0 or less: every step)."""
    return 1 if rate_hz <= 0.0 else max(1, round(1.0 / (rate_hz * dt)))


class OutputSchedule:
    """Which topics step ``steps`` publishes, and whether ``/diagnostics`` goes out with it.

    ``main`` topics go out every ``output_every`` steps, ``shape`` every ``shape_every``, each only when
    someone hears it (``matched``, by topic; ``also_on`` names a second endpoint carrying the same message,
    e.g. ``/winch/state`` as the ros2_control joint state). ``/diagnostics`` goes out every
    ``diagnostics_every`` steps, at every step while the tether is overloaded (:func:`overloaded`, the
    ERROR at once), and at the first step after, which reports the load back to OK.
    """

    def __init__(self, main: Sequence[str], shape: str, also_on: Mapping[str, str] | None = None) -> None:
        self.main = list(main)
        self.shape = shape
        self.also_on = dict(also_on or {})
        self.output_every = self.shape_every = self.diagnostics_every = 1
        self._was_overloaded = False

    def set_rates(self, dt: float, output_rate: float, shape_rate: float, diagnostics_rate: float) -> None:
        """The rates (Hz, simulated time; :func:`every_steps`) of the main outputs, the shape and /diagnostics
        for steps of ``dt`` s."""
        self.output_every = every_steps(output_rate, dt)
        self.shape_every = every_steps(shape_rate, dt)
        self.diagnostics_every = every_steps(diagnostics_rate, dt)

    def topics(self, steps: int, matched: Mapping[str, bool]) -> list[str]:
        """The topics due at step ``steps`` that someone hears (``matched``: endpoint name -> has a peer)."""
        due = [*(self.main if steps % self.output_every == 0 else []),
               *([self.shape] if steps % self.shape_every == 0 else [])]
        also_on = self.also_on
        return [name for name in due if matched[name] or (name in also_on and matched[also_on[name]])]

    def diagnostics(self, steps: int, telemetry: Telemetry, breaking_load: float
                    ) -> tuple[DiagnosticStatus | None, bool]:
        """(the load status while overloaded, else None; whether /diagnostics goes out at this step).

        The status's text is only built when overloaded: the common step pays for the one comparison.
        """
        over = overloaded(telemetry, breaking_load)
        due = steps % self.diagnostics_every == 0 or over or self._was_overloaded
        self._was_overloaded = over
        return (load_status(telemetry, breaking_load) if over else None), due


def duration_reached(time_s: float, duration_s: float) -> bool:
    """True when a run limited to ``duration_s`` (0: unlimited) is over at ``time_s``."""
    return duration_s > 0.0 and time_s >= duration_s - DURATION_TOLERANCE_S


class FailureReport:
    """A failure is reported (logged, an ERROR on /diagnostics) once, when it first appears; another failure
    after a reset is reported again."""

    def __init__(self) -> None:
        self.reported = ""

    def is_new(self, failure: str) -> bool:
        """True (and booked) when ``failure`` is a failure not reported yet; False for none ("") or the same."""
        if failure and failure != self.reported:
            self.reported = failure
            return True
        return False

    def clear(self) -> None:
        """After a reset: the next failure is new, even with the same text."""
        self.reported = ""


class ClockReminder:
    """Fast mode's clock bookkeeping: the last announced step time and when (wall clock) it went out.

    A gust node that started late, or restarted, missed the announcement it must answer; with no /wind
    for :data:`REMIND_AFTER_S` the same time is announced again (the one message that can differ
    between two runs, so the run stays reproducible).
    """

    def __init__(self, after_s: float = REMIND_AFTER_S) -> None:
        self.after_s = after_s
        self.time_s = 0.0
        self._at = math.inf

    def announced(self, time_s: float, wall_s: float) -> None:
        """The clock ``time_s`` (simulated) went out at ``wall_s`` (monotonic wall clock)."""
        self.time_s, self._at = time_s, wall_s

    def due(self, wall_s: float) -> bool:
        """True when the last announcement is more than ``after_s`` old at ``wall_s`` (never before the first)."""
        return wall_s - self._at > self.after_s


@dataclass(frozen=True)
class ResetPlan:
    """What ``~/reset`` does: ``rebuild`` the simulator from the parameters (changes waiting for a reset:
    a new trim), else return the same one to trim; ``restart_wind``: forget the wind record too (fast mode,
    whose clock restarts at 0 with the gust node's); ``applied``: the waiting changes, for the reply."""

    rebuild: bool
    restart_wind: bool
    applied: str

    def message(self, top_tension_n: float) -> str:
        """The service's reply once done, with the new trim's top tension (N)."""
        applied = f" with {self.applied}" if self.applied else ""
        return f"back to trim at t = 0{applied} (top tension {top_tension_n:.0f} N)"


def plan_reset(pending: Mapping[str, Any], fast: bool) -> ResetPlan:
    """The reset for the parameter changes waiting for one (``pending``: name -> value) in fast or real-time mode."""
    applied = ", ".join(f"{name} = {value!r}" for name, value in pending.items())
    return ResetPlan(rebuild=bool(pending), restart_wind=fast, applied=applied)
