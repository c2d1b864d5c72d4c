"""The coordinate frames of a run as a transform tree (docs/conventions.md), for /tf in the bag. No ROS.

    world -> quad/base_link          the quadrotor's odometry pose (ENU, R = Rz(psi) Ry(theta) Rx(phi))
    quad/base_link -> quad/gimbal    static, identity (the gimbal's mount; /tf_static)
    quad/gimbal -> camera_optical    the gimbal: it cancels roll and pitch, so camera_optical is x along the
                                     heading, y to its right, z down, at the quadrotor's position -- the camera
                                     pose the renderer and eq. 8 use (camera.PinholeCamera.world_to_camera)
    world -> car/base_link           the car's odometry pose

Quaternions are (x, y, z, w), as geometry_msgs.
"""
from __future__ import annotations

import math

from .rotations import euler_from_quaternion

WORLD, QUAD_BASE, GIMBAL, CAMERA_OPTICAL, CAR_BASE = "world", "quad/base_link", "quad/gimbal", "camera_optical", "car/base_link"
IDENTITY = (0.0, 0.0, 0.0, 1.0)
_FLIP_X = (1.0, 0.0, 0.0, 0.0)  # pi about x: a level frame with z down, y to the right


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def quat_conj(q):
    return (-q[0], -q[1], -q[2], q[3])


def rotate(q, v):
    """v rotated by the unit quaternion q."""
    x, y, z, _ = quat_mul(quat_mul(q, (v[0], v[1], v[2], 0.0)), quat_conj(q))
    return x, y, z


def camera_in_world(q_body):
    """Orientation of camera_optical in world: yaw of the body, then z down (the gimbal cancels roll, pitch)."""
    yaw = euler_from_quaternion(*q_body)[2]
    return quat_mul((0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)), _FLIP_X)


def gimbal_rotation(q_body):
    """quad/gimbal -> camera_optical: the rotation that takes the body's attitude to the camera's."""
    return quat_mul(quat_conj(q_body), camera_in_world(q_body))


def static_transforms():
    """(parent, child, translation, rotation) of /tf_static."""
    return [(QUAD_BASE, GIMBAL, (0.0, 0.0, 0.0), IDENTITY)]


def quad_transforms(position, q_body):
    """(parent, child, translation, rotation) of /tf for one quadrotor odometry sample."""
    return [(WORLD, QUAD_BASE, tuple(position), tuple(q_body)), (GIMBAL, CAMERA_OPTICAL, (0.0, 0.0, 0.0), gimbal_rotation(q_body))]


def car_transforms(position, q):
    return [(WORLD, CAR_BASE, tuple(position), tuple(q))]
