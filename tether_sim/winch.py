"""The winch at the anchor: a reel-speed command in, the deployed length and reel speed out (docs/model.md §1.5).

The drum's exit point is the tether's anchor. The winch pays tether out (positive reel speed) or hauls
it in (negative), in unstretched metres per second; the box scheme takes the resulting deployed length
``L(t)`` and its rate ``L_dot(t)`` as the moving boundary of the tether (:mod:`tether_sim.cable`). The
winch is driven by its command only, not by the tension (a speed-controlled drive holds its speed
against any load within its rating): its motion over a step is known before the tether is solved,
which keeps the coupled step one Newton system.

Per step ``t_old -> t_new`` (:meth:`Winch.motion`), in this order:

1. **Target.** The last valid command (:meth:`Winch.command`: clipped to ``±max_speed``, refused if not
   finite), or 0 once it is older than ``command_timeout`` (a lost controller: decelerate to rest,
   then brake).
2. **Drive.** ``ideal``: the reference is the target; ``first_order``: the reference follows the target
   through ``r_dot = (target - r)/time_constant``, integrated exactly over the step.
3. **Acceleration limit.** The reel speed moves towards the reference by at most ``max_acceleration dt``.
4. **Length limits.** The speed is capped so that the winch can still stop before the limit it moves
   towards with ``max_acceleration`` (the discrete stopping distance of the ramp, below); the last
   0.1 mm (:data:`LIMIT_REACHED_M`) counts as the limit itself: there the winch stops and brakes.
5. **Length.** ``L_new = L_old + dt (v_old + v_new)/2``: the speed is piecewise linear in time and the
   length its exact integral, the same trapezoid the box scheme's boundary sees, so the mass that
   crossed the drum is ``m (L_new - L_old)`` to round-off.
6. **Brake.** Engaged whenever the drum stands still with nothing to do (target 0, timed out, or held
   at the limit it is commanded towards); it holds the drum at speed 0 and is released by a command that
   the winch can follow.

Command sources. A winch may be commanded from more than one place (the node's ``/winch/command`` and
its ros2_control joint command topic); one source is in force at a time. Each command names its source
(:meth:`Winch.command`); the rule:

* the first source to give a valid command holds the winch;
* it holds it as long as its last valid command is within ``command_timeout`` (the winch has not timed
  out on it): a command from another source meanwhile is refused (:class:`CommandSourceError`, counted
  in :attr:`Winch.foreign_commands`) and changes nothing;
* once the source in force has been silent (no valid command) for ``command_timeout``, the winch times
  out on it (decelerates and brakes, step 1), and the next valid command from any source takes over;
* a reset forgets the source with the command.

Stopping distance. Decelerating from ``v`` by ``a dt`` per step, the trapezoid covers
``sum_k dt (v_k + v_{k+1})/2 <= v^2/(2a) + v dt/2``; step 4 keeps ``D_after >= v_new^2/(2a) + v_new dt/2``
(``D_after`` the distance left after the step), so the winch never passes a limit.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .params import WinchParams

Array = NDArray[np.float64]

LIMIT_REACHED_M = 1.0e-4
"""Closer than this (m) to a length limit the winch is at it: it stops and brakes. The stopping-distance
cap alone would approach the limit geometrically (each step halving the distance left)."""


@dataclass(frozen=True)
class WinchState:
    """The winch at one time: what its sensors report, and what its logic remembers."""

    time_s: float  # s, the simulation time of this state
    length_m: float  # m, deployed unstretched length
    speed_mps: float  # m/s, reel speed (+ pays out)
    reference_mps: float  # m/s, the drive's speed reference (first_order: the lagged target)
    brake: bool  # the brake holds the drum
    timed_out: bool  # no valid command for longer than command_timeout
    limit: str  # '' or 'min' / 'max': held at that length limit


@dataclass(frozen=True)
class CommandResult:
    """What :meth:`Winch.command` made of a command: the speed it will follow and whether it was clipped."""

    speed_mps: float
    clipped: bool


WINCH_JOINT = "winch"
"""The winch's joint name in sensor_msgs/JointState (ros2_control's topic-based commands and states)."""


def joint_command_speed(names: Sequence[str], positions: Sequence[float], velocities: Sequence[float],
                        efforts: Sequence[float]) -> float | None:
    """The reel-speed command (m/s, + pays out) in a ros2_control topic-based JointState command, or None.

    None when the message does not name :data:`WINCH_JOINT` (a command for other joints). The winch is
    speed-controlled, and ros2_control fills only a joint's command interfaces, so a command for it must
    carry one velocity per name; otherwise (a position or effort command) ValueError says what came.
    """
    names = list(names)
    if WINCH_JOINT not in names:
        return None
    if len(velocities) != len(names):
        raise ValueError(
            f"refused a command for '{WINCH_JOINT}' with {len(positions)} position, {len(velocities)} velocity, "
            f"{len(efforts)} effort values for {len(names)} names: the winch is speed-controlled (expected one "
            "velocity per name, m/s, + pays out)"
        )
    return float(velocities[names.index(WINCH_JOINT)])


class CommandSourceError(ValueError):
    """A command from a source other than the one in force (module docstring, "Command sources")."""


class Winch:
    """The winch's state and logic (module docstring). Starts braked at ``length`` (m) at ``time`` (s).

    A ``length`` outside ``[min_length, max_length]`` (a study of a shorter or longer tether) is allowed:
    the winch then moves only towards that range.

    :meth:`command` takes a reel-speed command; :meth:`motion` gives the state at the end of a step
    without changing the winch (a coupled step may fail and be retried); :meth:`accept` adopts it.
    """

    def __init__(self, params: WinchParams, length: float, time: float = 0.0) -> None:
        if not (math.isfinite(length) and length > 0.0):
            raise ValueError(f"winch length = {length!r} m: expected a positive deployed length")
        self.params = params
        self.state = WinchState(float(time), float(length), 0.0, 0.0, True, False, "")
        self.commanded_mps = 0.0  # the last valid command, clipped
        self.command_time_s = -math.inf  # when it was given (s); -inf: never
        self.clipped_commands = 0
        self.refused_commands = 0
        self.source = ""  # the source of the last valid command ('' before the first)
        self.foreign_commands = 0  # commands refused because another source was in force

    # -- input ------------------------------------------------------------------------------
    def command(self, speed_mps: float, time_s: float, source: str = "") -> CommandResult:
        """Reel-speed command ``speed_mps`` (m/s, + pays out) from ``source`` at simulation time ``time_s`` (s).

        Beyond ``±max_speed`` it is clipped (``clipped`` in the result, counted in
        :attr:`clipped_commands`). NaN or infinity raises ValueError and changes nothing: the last valid
        command stays in force and its timeout keeps running (a stream of bad commands ends in the brake).
        A command from another source than the one in force (:meth:`source_in_force`) raises
        :class:`CommandSourceError` and changes nothing (module docstring, "Command sources").
        """
        holder = self.source_in_force(time_s)
        if holder and source != holder:
            self.foreign_commands += 1
            raise CommandSourceError(
                f"winch command from {source or 'an unnamed source'} refused: the winch follows {holder} "
                f"(its last valid command {time_s - self.command_time_s:.2f} s ago); another source takes over "
                f"once {holder} has given none for {self.params.command_timeout:g} s (winch.command_timeout)"
            )
        speed = float(speed_mps)
        if not math.isfinite(speed):
            self.refused_commands += 1
            raise ValueError(
                f"winch command {speed_mps!r} m/s: expected a finite reel speed within "
                f"[-{self.params.max_speed:g}, {self.params.max_speed:g}] m/s (the last valid command is kept)"
            )
        limit = self.params.max_speed
        clipped = abs(speed) > limit
        if clipped:
            self.clipped_commands += 1
            speed = math.copysign(limit, speed)
        self.commanded_mps = speed
        self.command_time_s = float(time_s)
        self.source = source
        return CommandResult(speed, clipped)

    def source_in_force(self, time_s: float) -> str:
        """The source that holds the winch at ``time_s`` (s): that of the last valid command, while it is within
        ``command_timeout``; '' when none does (never commanded, or timed out)."""
        if not math.isfinite(self.command_time_s) or self.timed_out(time_s):
            return ""
        return self.source

    def timed_out(self, time_s: float) -> bool:
        """True when a command was given once and the last valid one is older than ``command_timeout`` at ``time_s``."""
        return math.isfinite(self.command_time_s) and time_s - self.command_time_s > self.params.command_timeout

    # -- motion -----------------------------------------------------------------------------
    def motion(self, t_new: float) -> WinchState:
        """The winch's state at ``t_new`` (s) from its state now, under the command in force now (the winch
        is not changed: :meth:`accept` the result once the step it belongs to has been taken)."""
        p = self.params
        s = self.state
        dt = float(t_new) - s.time_s
        if not dt > 0.0:
            raise ValueError(f"winch step to t = {t_new!r} s: expected a time after {s.time_s!r} s")
        timed_out = self.timed_out(s.time_s)
        target = 0.0 if timed_out else self.commanded_mps
        if p.drive == "first_order":
            reference = target + (s.reference_mps - target) * math.exp(-dt / p.time_constant)
        else:
            reference = target
        step = p.max_acceleration * dt
        speed = min(max(reference, s.speed_mps - step), s.speed_mps + step)
        if target == 0.0 and abs(s.speed_mps) <= step:
            speed = 0.0  # told to stop and able to within the step: at rest (a lag alone would never get there)
        # length limits: keep the stopping distance of the ramp from the new speed inside what is left
        to_max = p.max_length - s.length_m
        to_min = s.length_m - p.min_length
        if speed > 0.0:
            speed = min(speed, self._stoppable_speed(to_max, s.speed_mps, dt))
        elif speed < 0.0:
            speed = -min(-speed, self._stoppable_speed(to_min, -s.speed_mps, dt))
        speed += 0.0  # no negative zero in what the sensors report
        length = s.length_m + 0.5 * dt * (s.speed_mps + speed)
        limit = ""
        if speed == 0.0 and target > 0.0 and p.max_length - length <= LIMIT_REACHED_M:
            limit = "max"
        elif speed == 0.0 and target < 0.0 and length - p.min_length <= LIMIT_REACHED_M:
            limit = "min"
        brake = speed == 0.0 and (target == 0.0 or limit != "")
        if brake:
            reference = 0.0
        return WinchState(float(t_new), length, speed, reference, brake, timed_out, limit)

    def _stoppable_speed(self, distance: float, speed_old: float, dt: float) -> float:
        """The largest speed (m/s, >= 0) at the end of a step that starts at ``speed_old`` (towards a limit
        ``distance`` m away) and still lets the ramp-down stop before it: ``D - dt (v_old + v)/2 >=
        v^2/(2a) + v dt/2``; 0 within :data:`LIMIT_REACHED_M` of it."""
        a = self.params.max_acceleration
        left = distance - 0.5 * dt * speed_old
        if distance <= LIMIT_REACHED_M or left <= 0.0:
            return 0.0
        # v^2/(2a) + v dt + (dt v_old/2 - D) <= 0
        return max(0.0, a * (-dt + math.sqrt(dt * dt + 2.0 * left / a)))

    def accept(self, state: WinchState) -> None:
        """Adopt ``state`` (from :meth:`motion`) as the winch's state."""
        self.state = state

    def reset(self, length: float, time: float) -> None:
        """Back to rest at ``length`` (m), braked, at ``time`` (s); the command is forgotten."""
        self.state = replace(self.state, time_s=float(time), length_m=float(length), speed_mps=0.0,
                             reference_mps=0.0, brake=True, timed_out=False, limit="")
        self.commanded_mps = 0.0
        self.command_time_s = -math.inf
        self.source = ""


@dataclass(frozen=True)
class WinchProfile:
    """A scripted reel-speed command against time (offline runs): linear between the points, held before the
    first and after the last. ``times_s`` strictly increasing, ``speeds_mps`` finite (m/s, + pays out)."""

    times_s: Array
    speeds_mps: Array

    def __post_init__(self) -> None:
        t, v = np.asarray(self.times_s, dtype=float), np.asarray(self.speeds_mps, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size < 1:
            raise ValueError(f"winch profile: expected matching time and speed columns, got {t.shape} and {v.shape}")
        bad = np.flatnonzero(~np.isfinite(t) | ~np.isfinite(v))
        if bad.size:
            row = bad[0]
            raise ValueError(f"winch profile row {row + 1}: time {float(t[row])!r} s, speed {float(v[row])!r} m/s: "
                             "expected finite numbers")
        back = np.flatnonzero(np.diff(t) <= 0.0)
        if back.size:
            raise ValueError(f"winch profile row {back[0] + 2}: time {float(t[back[0] + 1])!r} s after "
                             f"{float(t[back[0]])!r} s: "
                             "expected strictly increasing times")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "speeds_mps", v)

    @classmethod
    def from_csv(cls, path: str | Path) -> WinchProfile:
        """Read a CSV with a header ``t_s,speed_mps`` (more columns are ignored); ValueError names a bad row."""
        with open(path, newline="") as handle:
            rows = list(csv.DictReader(handle))
        if not rows or not {"t_s", "speed_mps"} <= set(rows[0]):
            raise ValueError(f"{path}: expected a CSV with the columns t_s and speed_mps")
        times, speeds = [], []
        for number, row in enumerate(rows, start=1):
            try:
                times.append(float(row["t_s"]))
                speeds.append(float(row["speed_mps"]))
            except (TypeError, ValueError):
                raise ValueError(f"{path} row {number}: t_s = {row['t_s']!r}, speed_mps = {row['speed_mps']!r}: "
                                 "expected numbers") from None
        return cls(np.array(times), np.array(speeds))

    def speed_at(self, t: float) -> float:
        """The commanded reel speed (m/s) at ``t`` (s)."""
        return float(np.interp(t, self.times_s, self.speeds_mps))


def winch_motions(winch: Winch, profile: WinchProfile, step_ends: Array) -> tuple[Array, Array, list[WinchState]]:
    """Drive ``winch`` by ``profile`` over the steps ending at ``step_ends`` (s): commanded at each step's
    start, as a controller sampling at the step rate would. Returns the deployed lengths (m) and reel
    speeds (m/s) at every step end, and the states; the winch is left at the last one.

    The winch does not depend on the tether (module docstring), so an offline run knows its whole motion
    before it steps the tether.
    """
    lengths, speeds, states = np.empty(len(step_ends)), np.empty(len(step_ends)), []
    for k, t_new in enumerate(step_ends):
        winch.command(profile.speed_at(winch.state.time_s), winch.state.time_s)
        state = winch.motion(float(t_new))
        winch.accept(state)
        lengths[k], speeds[k] = state.length_m, state.speed_mps
        states.append(state)
    return lengths, speeds, states


__all__ = [
    "LIMIT_REACHED_M",
    "WINCH_JOINT",
    "CommandResult",
    "CommandSourceError",
    "Winch",
    "WinchProfile",
    "WinchState",
    "joint_command_speed",
    "winch_motions",
]
