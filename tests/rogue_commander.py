"""A rogue on the ground (tests/test_graph_hosts.py): publishes /controller/command -- thrust cut, stamped with
every odometry it hears, a race with the vehicle's own controller -- until SIGTERM; prints how many it sent.
Usage: python rogue_commander.py [TIMEOUT_S]"""
import signal
import sys
import time

from flatservo_common.ros_process import apply_transport_defaults

apply_transport_defaults()
import rclpy  # noqa: E402
from geometry_msgs.msg import AccelStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402

from flatservo_common.ros_qos import qos  # noqa: E402


def main():
    timeout = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    rclpy.init()
    node = rclpy.create_node("rogue")
    pub = node.create_publisher(AccelStamped, "/controller/command", qos("state"))
    sent = [0]

    def on_odom(m):
        c = AccelStamped()
        c.header.stamp, c.header.frame_id = m.header.stamp, "base_link"
        c.accel.linear.z = 0.0  # u1 = 0: no thrust
        pub.publish(c)
        sent[0] += 1

    node.create_subscription(Odometry, "/quad/odom", on_odom, qos("state"))
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    end = time.monotonic() + timeout
    while not stop and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f"rogue sent {sent[0]}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
