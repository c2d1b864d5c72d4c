#!/usr/bin/env python3
"""Topic inspection for the pip-only install, shaped like `ros2 topic` (on a full ROS 2 Jazzy
install, the real `ros2 topic list|echo|hz` works against the graph as well).

    python3 scripts/topic.py list [-t] [--domain-id N]
    python3 scripts/topic.py echo TOPIC [--once] [--field a.b] [--domain-id N]
    python3 scripts/topic.py hz TOPIC [--window N] [--duration S] [--domain-id N]

The domain is --domain-id, else ROS_DOMAIN_ID (run_graph.py prints it).
"""
import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--domain-id", type=int, default=None, help="ROS domain of the graph (default: $ROS_DOMAIN_ID)")
    sub = p.add_subparsers(dest="cmd", required=True)
    ls = sub.add_parser("list")
    ls.add_argument("-t", "--show-types", action="store_true", help="also print each topic's message type")
    ls.add_argument("--spin-time", type=float, default=2.0, metavar="S",
                    help="how long to let discovery fill the graph before listing, as ros2 topic list's (default: %(default)s)")
    ec = sub.add_parser("echo")
    ec.add_argument("topic", help="topic name, e.g. /vision/target")
    ec.add_argument("--once", action="store_true", help="print one message and exit")
    ec.add_argument("--field", default=None, help="print only this field (dotted path, e.g. pose.pose.position)")
    hz = sub.add_parser("hz")
    hz.add_argument("topic", help="topic name, e.g. /quad/odom")
    hz.add_argument("--window", type=int, default=10000, help="messages in the rate window (default: %(default)s)")
    hz.add_argument("--duration", type=float, default=None, help="stop after S seconds (default: Ctrl-C)")
    for sp in (ls, ec, hz):
        sp.add_argument("--domain-id", type=int, default=None, dest="domain_id_sub",
                        help="ROS domain of the graph (default: $ROS_DOMAIN_ID)")
    a = p.parse_args(argv)
    domain = a.domain_id_sub if a.domain_id_sub is not None else a.domain_id
    if domain is not None:
        if not 0 <= domain <= 232:
            print(f"topic.py: error: --domain-id must be in 0..232, got {domain}", file=sys.stderr)
            return 2
        os.environ["ROS_DOMAIN_ID"] = str(domain)
    from flatservo_common.ros_process import apply_transport_defaults

    apply_transport_defaults()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from flatservo_common.ros_introspect import field, message_class, to_yaml

    rclpy.init()
    node = rclpy.create_node("flatservo_topic_tool")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        if a.cmd == "list":
            end = time.monotonic() + max(0.0, a.spin_time)  # let discovery fill the graph (no end to wait on: a list)
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.1)
            for name, types in sorted(node.get_topic_names_and_types()):
                print(f"{name} [{', '.join(types)}]" if a.show_types else name)
            return 0
        end = time.monotonic() + 10.0
        types = []
        while not types and time.monotonic() < end:
            types = dict(node.get_topic_names_and_types()).get(a.topic, [])
            ex.spin_once(timeout_sec=0.1)
        if not types:
            print(f"topic.py: error: no publisher of {a.topic} found within 10 s (domain {os.environ.get('ROS_DOMAIN_ID', '0')})",
                  file=sys.stderr)
            return 2
        try:
            cls = message_class(types[0])
        except ValueError as exc:
            print(f"topic.py: error: {exc}", file=sys.stderr)
            return 2
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)  # matches any publisher
        if a.cmd == "echo":
            done = []

            def show(msg):
                try:
                    out = to_yaml(msg) if a.field is None else str(field(msg, a.field))
                except ValueError as exc:
                    print(f"topic.py: error: {exc}", file=sys.stderr)
                    done.append(2)
                    return
                print(out + "\n---", flush=True)
                if a.once:
                    done.append(0)

            node.create_subscription(cls, a.topic, show, qos)
            while not done:
                ex.spin_once(timeout_sec=0.1)
            return done[0]
        stamps = []
        node.create_subscription(cls, a.topic, lambda _m: stamps.append(time.monotonic()), qos, raw=True)
        t0 = last = time.monotonic()
        while a.duration is None or time.monotonic() - t0 < a.duration:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() - last >= 1.0 and len(stamps) > 1:
                last = time.monotonic()
                w = stamps[-a.window:]
                d = [b - c for b, c in zip(w[1:], w[:-1])]
                mean = sum(d) / len(d)
                sd = (sum((x - mean) ** 2 for x in d) / len(d)) ** 0.5
                print(f"average rate: {1.0 / mean:.3f}\n\tmin: {min(d):.3f}s max: {max(d):.3f}s std dev: {sd:.5f}s window: {len(w)}",
                      flush=True)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
