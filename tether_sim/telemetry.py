"""What the simulator reports at one instant, in plain numbers (no message types).

The ROS nodes and the offline bag writer translate a :class:`Telemetry` into messages; the CSV
writer of the command line prints the same numbers. Frame: the ground frame of the model, x
downwind, z up, origin at the tether anchor, which is REP 105's ``map`` with the motion in its
x-z plane (``map`` y points to the left of an observer looking downwind). Pitch follows the model:
positive nose-up. :mod:`tether_sim.frames` converts attitude and rates to REP 103 ``base_link``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Telemetry:
    """The state of the coupled aerostat and tether at ``time_s`` (SI units, ground frame x-z)."""

    time_s: float
    hull_position_m: tuple[float, float]  # mass centre (x, z)
    pitch_rad: float  # nose-up positive; 0 = hull axis horizontal, nose pointing upwind (-x)
    hull_velocity_mps: tuple[float, float]  # mass-centre velocity (x, z)
    pitch_rate_radps: float  # nose-up positive
    body_velocity_mps: tuple[float, float]  # (u, w): body axes forward, down
    alpha_deg: float  # angle of attack
    confluence_point_m: tuple[float, float]  # tether attachment on the hull (x, z)
    tether_force_on_hull_N: tuple[float, float]  # force of the tether on the hull, at the confluence point
    tether_force_on_anchor_N: tuple[float, float]  # force of the tether on the anchor/winch, at (0, 0)
    tension_top_N: float
    tension_ground_N: float
    node_positions_m: Array  # (N, 2), anchor first
    node_tensions_N: Array  # (N,), anchor first
    wind_at_hull_mps: tuple[float, float]
    wind_at_anchor_mps: tuple[float, float]
    tether_length_m: float = 0.0  # deployed unstretched length (the winch's; 0: not given)
    reel_speed_mps: float = 0.0  # the winch's reel speed, + pays out
