"""Wire layouts of the graph's own contracts, in one place (docs/topics.md). No ROS imports: the
functions take message objects (rclpy's or rosbags')."""
from __future__ import annotations


def command_to_accel(u, accel) -> None:
    """/controller/command (geometry_msgs/AccelStamped): u = (u1, u2, u3, u4) of eq. 1 into `accel`:
    linear.z = u1 (mass-normalised thrust [m/s^2]), angular.y = u2 = theta_dd, angular.x = u3 = phi_dd,
    angular.z = u4 = psi_dd [rad/s^2] (ZYX Euler accelerations, not body rates); linear.x = linear.y = 0."""
    (accel.linear.x, accel.linear.y, accel.linear.z), (accel.angular.x, accel.angular.y, accel.angular.z) = command_vectors(u)


def command_from_accel(accel) -> tuple[float, float, float, float]:
    """The inverse of command_to_accel: (u1, u2, u3, u4)."""
    a, w = accel.linear, accel.angular
    return command_from_vectors((a.x, a.y, a.z), (w.x, w.y, w.z))


def command_vectors(u) -> tuple[tuple, tuple]:
    """command_to_accel as (linear, angular) tuples, for the hand-encoded message (msg_cdr)."""
    u1, u2, u3, u4 = u
    return (0.0, 0.0, u1), (u3, u2, u4)


def command_from_vectors(linear, angular) -> tuple[float, float, float, float]:
    """command_from_accel on (linear, angular) tuples (msg_cdr.decode_accel_stamped)."""
    return linear[2], angular[1], angular[0], angular[2]
