"""Wire layouts of the graph's own contracts, in one place (docs/topics.md). No ROS imports: the
functions take message objects (rclpy's or rosbags')."""
from __future__ import annotations


def command_to_accel(u, accel) -> None:
    """/controller/command (geometry_msgs/AccelStamped): u = (u1, u2, u3, u4) of eq. 1 into `accel`:
    linear.z = u1 (mass-normalised thrust [m/s^2]), angular.y = u2 = theta_dd, angular.x = u3 = phi_dd,
    angular.z = u4 = psi_dd [rad/s^2] (ZYX Euler accelerations, not body rates); linear.x = linear.y = 0."""
    accel.linear.z, accel.angular.y, accel.angular.x, accel.angular.z = u


def command_from_accel(accel) -> tuple[float, float, float, float]:
    """The inverse of command_to_accel: (u1, u2, u3, u4)."""
    return accel.linear.z, accel.angular.y, accel.angular.x, accel.angular.z
