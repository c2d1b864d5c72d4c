"""A user's slow extra subscriber (like a `ros2 topic echo` on a slow terminal): subscribes the given
topics with rclpy's default QoS (reliable, keep last 10), spends `delay` seconds of wall time in each
callback (time.sleep stands for the slow work), and on SIGINT writes {topic: messages received} to
`out`. Usage: python slow_subscriber.py OUT DELAY_S TOPIC:TYPE [TOPIC:TYPE ...]"""
import json
import signal
import sys
import time

from flatservo_common.ros_process import apply_transport_defaults

apply_transport_defaults()
import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402

from flatservo_common.ros_introspect import message_class  # noqa: E402


def main():
    out, delay, specs = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
    rclpy.init()
    node = rclpy.create_node("slow_extra_subscriber")
    got = {}

    def callback(_msg, topic):
        got[topic] = got.get(topic, 0) + 1
        time.sleep(delay)

    for spec in specs:
        topic, mtype = spec.split(":")
        got[topic] = 0
        node.create_subscription(message_class(mtype), topic, lambda m, t=topic: callback(m, t), 10)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    with open(out, "w") as f:
        json.dump(got, f)


if __name__ == "__main__":
    main()
