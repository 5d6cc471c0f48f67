"""The one conversion from the model's axes to ROS conventions (REP 103 / REP 105).

Model (``tether_sim.hull``, ``tether_sim.telemetry``): ground frame ``X`` downwind, ``Z`` up, origin
at the anchor; body axes forward-right-down (FRD) at the mass centre; pitch ``theta`` positive
nose-up, 0 with the hull axis horizontal and the nose pointing upwind (ground ``-X``); so the nose
direction is ``(-cos theta, sin theta)`` in ground ``(X, Z)`` and body ``z`` (down) is
``(-sin theta, -cos theta)``.

ROS: ``map`` is the ground frame itself, with ``y = z x x`` pointing to the left of an observer
looking downwind; the motion lies in its x-z plane (``y = 0``). ``base_link`` is the hull body frame
in REP 103's forward-left-up (FLU) convention at the mass centre. Its axes in ``map``::

    x_b = (-cos theta, 0,  sin theta)    nose
    y_b = (0,         -1,  0)            the hull's left (it faces upwind, so map -y)
    z_b = ( sin theta, 0,  cos theta)    the hull's up

so the attitude is yaw = pi followed by a rotation of ``-theta`` about ``base_link``'s ``y``: a
nose-up pitch is a NEGATIVE rotation about ``base_link`` y. The quaternion (x, y, z, w) is
``(sin(theta/2), 0, cos(theta/2), 0)``. The pitch rate ``q`` (nose-up positive) is the angular
velocity ``(0, +q, 0)`` in ``map`` and ``(0, -q, 0)`` in ``base_link``; the model's body velocity
``(u, w)`` (forward, down) is ``(u, 0, -w)`` in ``base_link``.

Pure numbers in, pure numbers out; no ROS import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "RosPoseTwist",
    "base_link_axes",
    "pitch_from_quaternion",
    "pitch_to_quaternion",
    "ros_pose_twist",
]

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # x, y, z, w (ROS order)


@dataclass(frozen=True)
class RosPoseTwist:
    """The hull's pose and twist in ROS conventions (SI units, right-handed frames).

    ``position`` (m) and ``orientation`` (quaternion x, y, z, w of ``base_link`` in ``map``);
    ``linear_map``/``angular_map``: mass-centre velocity (m/s) and angular velocity (rad/s) expressed
    in ``map``; ``linear_base``/``angular_base``: the same two vectors expressed in ``base_link``.
    """

    position: Vector3
    orientation: Quaternion
    linear_map: Vector3
    angular_map: Vector3
    linear_base: Vector3
    angular_base: Vector3


def pitch_to_quaternion(pitch_rad: float) -> Quaternion:
    """Quaternion (x, y, z, w) of ``base_link`` in ``map`` for the model's pitch (rad, nose-up positive)."""
    half = 0.5 * float(pitch_rad)
    return (math.sin(half), 0.0, math.cos(half), 0.0)


def pitch_from_quaternion(q: Quaternion) -> float:
    """The model's pitch (rad, nose-up positive) from a ``base_link`` quaternion of the form above."""
    x, _, z, _ = q
    return 2.0 * math.atan2(x, z)


def base_link_axes(pitch_rad: float) -> NDArray[np.float64]:
    """Rotation matrix of ``base_link`` in ``map``: columns are x_b, y_b, z_b in map components."""
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.array([[-c, 0.0, s], [0.0, -1.0, 0.0], [s, 0.0, c]])


def ros_pose_twist(
    position_m: tuple[float, float],
    pitch_rad: float,
    ground_velocity_mps: tuple[float, float],
    body_velocity_mps: tuple[float, float],
    pitch_rate_radps: float,
) -> RosPoseTwist:
    """Model state (ground x-z position and velocity, pitch, body (u, w), pitch rate) -> ROS pose and twist.

    ``position_m`` and ``ground_velocity_mps`` are ground (X, Z); ``body_velocity_mps`` is the model's
    (u forward, w down) of the same mass-centre velocity; ``pitch_rate_radps`` is nose-up positive.
    """
    x, z = (float(v) for v in position_m)
    vx, vz = (float(v) for v in ground_velocity_mps)
    u, w = (float(v) for v in body_velocity_mps)
    q = float(pitch_rate_radps)
    return RosPoseTwist(
        position=(x, 0.0, z),
        orientation=pitch_to_quaternion(pitch_rad),
        linear_map=(vx, 0.0, vz),
        angular_map=(0.0, q, 0.0),
        linear_base=(u, 0.0, -w),
        angular_base=(0.0, -q, 0.0),
    )
