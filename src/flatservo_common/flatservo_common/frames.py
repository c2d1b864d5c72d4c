"""The coordinate frames of a run as a transform tree (docs/conventions.md, REP 103/105), for /tf in the
bag. No ROS.

    world -> base_link                  the quadrotor's odometry pose (world: the fixed ENU frame, z up,
                                        the scenario's origin; R = Rz(psi) Ry(theta) Rx(phi))
    base_link -> camera_link            the gimbal: it cancels roll and pitch, so camera_link is level,
                                        x along the heading, y left, z up, at the quadrotor's position
    camera_link -> camera_optical_frame static (/tf_static): pi about x -- REP 103's optical frame of the
                                        facing-down camera: z forward along the optical axis (down), x right
                                        in the image (along the heading), y down in the image (to the right
                                        of the heading); the camera pose the renderer and eq. 8 use
                                        (camera.PinholeCamera.world_to_camera)
    world -> car/base_link              the car's odometry pose

Under a namespace (run_graph --namespace uav1) every frame but world is prefixed: uav1/base_link,
uav1/camera_link, uav1/camera_optical_frame, uav1/car/base_link (named(frame, namespace)).

Quaternions are (x, y, z, w), as geometry_msgs. This module is also the one home of the rotation math:
ZYX Euler angles <-> unit quaternions (R = Rz(yaw) Ry(pitch) Rx(roll)), the rotation matrix R of eq. 1,
quaternion product, conjugate and rotation of a vector -- used by the odometry conversions, the nodes,
the renderer and the bag reader.
"""
from __future__ import annotations

import math


# ---- rotations -----------------------------------------------------------------------------
def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def euler_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a unit quaternion."""
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rotation(phi: float, theta: float, psi: float):
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return ((cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
            (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
            (-st, ct * sf, ct * cf))


# ---- the transform tree ----------------------------------------------------------------------
WORLD, QUAD_BASE, GIMBAL, CAMERA_OPTICAL, CAR_BASE = "world", "base_link", "camera_link", "camera_optical_frame", "car/base_link"
"""(QUAD_BASE is REP 105's base_link; GIMBAL the camera_link the gimbal stabilises.)"""


def named(frame: str, namespace: str = "") -> str:
    """The frame's id in a namespaced graph: prefixed by the namespace (tf_prefix style), world shared."""
    ns = namespace.strip("/")
    return frame if not ns or frame == WORLD else f"{ns}/{frame}"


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
    """Orientation of camera_optical_frame in world: yaw of the body, then z down (the gimbal cancels roll, pitch)."""
    return quat_mul(level_in_world(q_body), _FLIP_X)


def level_in_world(q_body):
    """Orientation of camera_link in world: the body's yaw alone."""
    yaw = euler_from_quaternion(*q_body)[2]
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def gimbal_rotation(q_body):
    """base_link -> camera_link: the rotation that takes the body's attitude to the level, heading-aligned frame."""
    return quat_mul(quat_conj(q_body), level_in_world(q_body))


def static_transforms(namespace: str = ""):
    """(parent, child, translation, rotation) of /tf_static."""
    return [(named(GIMBAL, namespace), named(CAMERA_OPTICAL, namespace), (0.0, 0.0, 0.0), _FLIP_X)]


def quad_transforms(position, q_body, namespace: str = ""):
    """(parent, child, translation, rotation) of /tf for one quadrotor odometry sample."""
    base = named(QUAD_BASE, namespace)
    return [(WORLD, base, tuple(position), tuple(q_body)), (base, named(GIMBAL, namespace), (0.0, 0.0, 0.0), gimbal_rotation(q_body))]


def car_transforms(position, q, namespace: str = ""):
    return [(WORLD, named(CAR_BASE, namespace), tuple(position), tuple(q))]


def traffic_transforms(name: str, position, q, namespace: str = ""):
    """/tf of a look-alike car of the scenario's traffic: world -> traffic/NAME/base_link."""
    return [(WORLD, named(f"traffic/{name}/base_link", namespace), tuple(position), tuple(q))]
