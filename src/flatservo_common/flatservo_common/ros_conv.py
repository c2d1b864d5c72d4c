"""Message <-> core conversions shared by every package: stamps, odometry poses. No rclpy import
(the functions take message objects or their types)."""
from __future__ import annotations

from flatservo_common.frames import euler_from_quaternion


def pose_from_odometry_tuples(position, orientation) -> tuple[float, float, float, float]:
    """(x, y, z, yaw) from msg_cdr.decode_odometry's position and (x, y, z, w) orientation."""
    return position[0], position[1], position[2], euler_from_quaternion(*orientation)[2]


def planar_poses(pose_array) -> list[tuple[float, float, float]]:
    """(x, y, yaw) of every pose of a geometry_msgs/PoseArray message (rclpy's or rosbags'): /traffic/poses' cars."""
    return [(p.position.x, p.position.y, euler_from_quaternion(p.orientation.x, p.orientation.y, p.orientation.z,
                                                                p.orientation.w)[2]) for p in pose_array.poses]


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp_type):
    s = stamp_type()
    s.sec, s.nanosec = divmod(int(ns), 1_000_000_000)
    return s
