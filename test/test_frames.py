"""The one conversion from the model's axes to ROS conventions (tether_sim.frames)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tether_sim.frames import base_link_axes, pitch_from_quaternion, pitch_to_quaternion, ros_pose_twist
from tether_sim.hull import body_to_ground


def rotation_from_quaternion(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_multiply(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


@pytest.mark.parametrize("pitch", [-0.6, -0.1, 0.0, 0.104, 0.3, 1.2])
def test_quaternion_is_the_hull_attitude(pitch):
    q = pitch_to_quaternion(pitch)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
    R = rotation_from_quaternion(q)
    np.testing.assert_allclose(R, base_link_axes(pitch), atol=1e-12)
    # base_link x is the nose: the model's body x axis in ground (X, Z), at y = 0
    nose_x, nose_z = body_to_ground(pitch, 1.0, 0.0)
    np.testing.assert_allclose(R[:, 0], [nose_x, 0.0, nose_z], atol=1e-12)
    # base_link z (up) is minus the model's body z (down)
    down_x, down_z = body_to_ground(pitch, 0.0, 1.0)
    np.testing.assert_allclose(R[:, 2], [-down_x, 0.0, -down_z], atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert pitch_from_quaternion(q) == pytest.approx(pitch, abs=1e-12)


def test_nose_up_pitch_is_a_negative_rotation_about_base_link_y():
    """q = q_yaw(pi) * q_y(-theta): yaw pi, then -theta about base_link's own y axis."""
    theta = 0.25
    yaw_pi = (0.0, 0.0, 1.0, 0.0)
    about_y = (0.0, math.sin(-theta / 2), 0.0, math.cos(-theta / 2))
    expected = quaternion_multiply(yaw_pi, about_y)
    np.testing.assert_allclose(pitch_to_quaternion(theta), expected, atol=1e-12)
    # and the nose rises: its map z component is sin(theta) > 0
    assert base_link_axes(theta)[2, 0] == pytest.approx(math.sin(theta))


def test_twist_in_both_frames():
    pitch, q_rate = 0.2, 0.03
    v_ground = (1.5, -0.4)
    u, w = body_to_ground(pitch, *v_ground, inverse=True)
    rt = ros_pose_twist((500.0, 800.0), pitch, v_ground, (float(u), float(w)), q_rate)
    R = base_link_axes(pitch)
    assert rt.position == (500.0, 0.0, 800.0)
    np.testing.assert_allclose(rt.linear_base, R.T @ np.array(rt.linear_map), atol=1e-12)
    np.testing.assert_allclose(rt.angular_base, R.T @ np.array(rt.angular_map), atol=1e-12)
    assert rt.linear_base == pytest.approx((u, 0.0, -w))
    # angular velocity: dR/dt = [omega]x R, checked by a finite difference of the attitude
    h = 1e-6
    dR = (base_link_axes(pitch + q_rate * h) - base_link_axes(pitch - q_rate * h)) / (2 * h)
    omega = np.array(rt.angular_map)
    skew = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
    np.testing.assert_allclose(dR, skew @ R, atol=1e-8)
    assert rt.angular_map == (0.0, q_rate, 0.0)
    assert rt.angular_base == (0.0, -q_rate, 0.0)
