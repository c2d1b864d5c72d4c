"""Message <-> core conversions (numpy <-> sensor_msgs/Image by hand: cv_bridge is not available)."""
from __future__ import annotations

import array

import numpy as np

from .rotations import euler_from_quaternion


def yaw_from_quaternion(q) -> float:
    """ZYX yaw of a geometry_msgs/Quaternion."""
    return euler_from_quaternion(q.x, q.y, q.z, q.w)[2]


def odom_pose(msg) -> tuple[float, float, float, float]:
    """nav_msgs/Odometry -> (x, y, z, yaw)."""
    p = msg.pose.pose.position
    return p.x, p.y, p.z, yaw_from_quaternion(msg.pose.pose.orientation)


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp_type):
    s = stamp_type()
    s.sec, s.nanosec = divmod(int(ns), 1_000_000_000)
    return s


def new_image_buffer(height: int, width: int, channels: int):
    """An array.array('B') for Image.data plus a numpy view into it (render in place, no copy)."""
    buf = array.array("B", bytes(height * width * channels))
    view = np.frombuffer(buf, dtype=np.uint8)
    return buf, (view.reshape(height, width, channels) if channels > 1 else view.reshape(height, width))


def fill_image(msg, buf, height: int, width: int, channels: int, encoding: str) -> None:
    msg.height, msg.width, msg.encoding = height, width, encoding
    msg.is_bigendian = 0
    msg.step = width * channels
    msg.data = buf  # array.array('B'): assigned as is (no per-byte check)


def camera_info_msg(camera, header, msg_type):
    f = camera.camera_info_fields()
    m = msg_type()
    m.header = header
    m.width, m.height = f["width"], f["height"]
    m.distortion_model = f["distortion_model"]
    m.d, m.k, m.r, m.p = f["d"], f["k"], f["r"], f["p"]
    return m


def camera_from_info(msg):
    """sensor_msgs/CameraInfo -> PinholeCamera (ValueError for non-finite or invalid intrinsics)."""
    from .camera import PinholeCamera

    k = list(msg.k)
    return PinholeCamera(width=int(msg.width), height=int(msg.height), fx=float(k[0]), fy=float(k[4]),
                         cx=float(k[2]), cy=float(k[5]))
