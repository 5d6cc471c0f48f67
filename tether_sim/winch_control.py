"""A constant-tension winch controller: PI on the drum tension, with anti-windup (no ROS import).

The reference law behind ``winch_controller`` (the ROS node is a thin translator around it), kept here
so that the same code is tuned and tested offline against :class:`tether_sim.simulation.Simulation`.

Sign convention: the error is ``e = T - T_set`` (N, tension at the drum minus the set point) and the
output is the reel-speed command (m/s, + pays out). A tension above the set point pays out, which
lets the hull drift downwind along the tether and relieves it; a tension below hauls in:

    u = clamp(kp e + I, -max_speed, max_speed),   dI/dt = ki e   (I kept within +-max_speed)

Anti-windup by clamping the integral: it grows only until the output reaches the speed limit (and
the saturation never pushes it back), so a long saturation (a set point the winch cannot reach at
its speed limit) does not wind it up, and the output leaves the limit as soon as the error falls.

Plant, measured offline on the KARI 32 m aerostat at trim in the 20 m/s steady wind (test/test_winch_control.py):
hauling in at 1 m/s raises the drum tension by about 900 N within 2 s (the hull's relative wind), paying
out at 1 m/s lowers it by as much; the static effect of the length itself is slow (about 2 N per metre
of tether). The default gains below settle a +-800 N set-point step within 5 % in about 4 s of simulated
time, and still do with three steps (0.3 s) of extra loop delay (and with ten); three times the
integral gain (1.2e-3) no longer settles with that delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["DEFAULT_KI", "DEFAULT_KP", "TensionController"]

DEFAULT_KP = 2.0e-4
"""Proportional gain (m/s per N): 1000 N of excess tension -> pay out at 0.2 m/s."""

DEFAULT_KI = 4.0e-4
"""Integral gain (m/s per N s)."""


@dataclass
class TensionController:
    """PI drum-tension controller (see the module docstring).

    ``setpoint_N`` (N), ``kp`` (m/s per N), ``ki`` (m/s per N s), ``max_speed`` (m/s, the winch's
    ``winch.max_speed``). :meth:`update` takes a tension measured at a time and returns the command.
    """

    setpoint_N: float
    kp: float = DEFAULT_KP
    ki: float = DEFAULT_KI
    max_speed: float = 1.5
    integral_mps: float = 0.0  # m/s, the integral term I
    last_time_s: float | None = None  # s, the time of the last update

    def __post_init__(self) -> None:
        for label, value, lo in (("tension_setpoint", self.setpoint_N, 0.0), ("kp", self.kp, 0.0),
                                 ("ki", self.ki, 0.0), ("max_speed", self.max_speed, 0.0)):
            if not (math.isfinite(value) and value >= lo):
                raise ValueError(f"{label} = {value!r}: expected a finite number >= {lo:g}")

    def update(self, tension_N: float, time_s: float) -> float:
        """The reel-speed command (m/s, + pays out) for the drum tension ``tension_N`` (N) measured at
        ``time_s`` (s). The integral advances by the time since the previous update (none at the first
        or when time goes back, e.g. after a reset). Raises ValueError for a non-finite tension or time
        (the controller is unchanged)."""
        if not (math.isfinite(tension_N) and math.isfinite(time_s)):
            raise ValueError(f"tension {tension_N!r} N at t = {time_s!r} s: expected finite numbers")
        error = float(tension_N) - self.setpoint_N
        dt = 0.0 if self.last_time_s is None else max(0.0, float(time_s) - self.last_time_s)
        self.last_time_s = float(time_s)
        limit = self.max_speed
        old = self.integral_mps
        candidate = old + self.ki * error * dt
        # the integral grows only until the output reaches the limit, and saturation never pushes it back
        if error > 0.0:
            candidate = min(candidate, max(old, limit - self.kp * error))
        elif error < 0.0:
            candidate = max(candidate, min(old, -limit - self.kp * error))
        self.integral_mps = min(max(candidate, -limit), limit)
        return min(max(self.kp * error + self.integral_mps, -limit), limit)

    def reset(self) -> None:
        """Forget the integral and the time (a new run)."""
        self.integral_mps = 0.0
        self.last_time_s = None
