"""A rogue writer of /controller/command, as an attacker would write one (tests/test_command_attacks.py,
tests/test_graph_hosts.py). Every sample it sends is a thrust cut (u1 = 0) unless it replays the
controller's own. Modes:

  flood        thrust cuts at --rate Hz, stamped with the newest odometry it heard, each with a well-formed
               but made-up auth suffix (a sequence number far ahead of the controller's, a random tag)
  mimic        for every controller sample it hears: the same stamp and the same frame_id (tag copied), thrust cut
  replay-live  every controller sample it hears, byte for byte, --delay seconds later
  replay-bag   the /controller/command samples of a recorded bag (--bag), byte for byte, at --rate Hz

It sends for --duration wall seconds once its writer has matched --readers readers and, with --go FILE, FILE
exists: from the first odometry it hears then (flood), from the first controller sample it hears then (mimic,
replay-live: a window that starts at go time can pass while its reader is still behind, on a busy core), or
from then (replay-bag),
waits until every sample is acknowledged by the readers, and prints one JSON line:
{"sent": N, "rate_hz": achieved rate, "mode": ...}.

Usage: python rogue_commander.py MODE [--rate HZ] [--duration S] [--delay S] [--bag DIR] [--name NODE] [--ns NS]"""
import argparse
import collections
import json
import os
import secrets
import time

from flatservo_common.ros_process import apply_transport_defaults

apply_transport_defaults()
import rclpy  # noqa: E402
import rclpy.duration  # noqa: E402
from geometry_msgs.msg import AccelStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from flatservo_common.command_auth import MARK  # noqa: E402
from flatservo_common.msg_cdr import AccelStampedCodec, decode_accel_stamped_frame  # noqa: E402
from flatservo_common.ros_qos import qos  # noqa: E402


def bag_commands(bag):
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        conns = [c for c in r.connections if c.topic.endswith("/controller/command")]
        return [bytes(raw) for _, _, raw in r.messages(connections=conns)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=("flood", "mimic", "replay-live", "replay-bag"))
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--delay", type=float, default=1.0)
    ap.add_argument("--bag", default=None)
    ap.add_argument("--name", default="rogue")
    ap.add_argument("--ns", default="")
    ap.add_argument("--readers", type=int, default=2,
                    help="send only once its writer has matched this many readers (the plant and the recorder): a "
                         "sample sent before a reader matched never reaches it, and the counts must be exact")
    ap.add_argument("--go", default=None, help="start sending only once this file exists (phases of an attack)")
    ap.add_argument("--timeout", type=float, default=300.0, help="give up after this many wall seconds")
    a = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node(a.name, namespace=a.ns or None)
    topic = (f"/{a.ns}" if a.ns else "") + "/controller/command"
    pub = node.create_publisher(AccelStamped, topic, qos("state"))
    codec = AccelStampedCodec()
    print(json.dumps({"ready": a.name}), flush=True)  # its writer exists (the test may start the graph now)
    latest = [None]     # newest odometry stamp [ns]
    delayed = collections.deque()
    sent = [0]
    started = [None]
    to_send = bag_commands(a.bag) if a.mode == "replay-bag" else None

    failed = [0]

    def send(data) -> None:
        """Publish, counting a sample only if it went out: a reliable keep-all writer whose readers lag (the plant,
        the recorder) refuses a publish after its blocking time, and that sample was never sent."""
        try:
            pub.publish(data)
            sent[0] += 1
        except Exception:  # rclpy's RCLError (publish timed out): not sent
            failed[0] += 1

    def may_start() -> bool:
        return pub.get_subscription_count() >= a.readers and (not a.go or os.path.exists(a.go))

    def on_odom(m):
        latest[0] = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        if started[0] is None and a.mode == "flood" and may_start():
            started[0] = time.monotonic()

    def on_cmd(data):
        if started[0] is None and not may_start():
            return  # (not decoded: a reader behind a flood's backlog catches up cheaply)
        if started[0] is not None and time.monotonic() - started[0] > a.duration:
            return
        t, frame, v = decode_accel_stamped_frame(data)
        if v[2] == 0.0:  # a rogue's own thrust cut (ours or another rogue's): not the controller's
            return
        if started[0] is None:
            started[0] = time.monotonic()
        if a.mode == "mimic":
            send(codec.encode(t, frame, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        elif a.mode == "replay-live":
            delayed.append((time.monotonic() + a.delay, bytes(data)))

    subs = [node.create_subscription(Odometry, (f"/{a.ns}" if a.ns else "") + "/quad/odom", on_odom, qos("state"))]
    if a.mode in ("mimic", "replay-live"):  # (its own reader counts in --readers: it matches its own writer)
        # best effort: a reliable keep-all reader that falls behind (at nice 19, on a busy core) would throttle every
        # reliable writer of the topic -- another rogue's flood, and the controller itself
        listen = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                            durability=DurabilityPolicy.VOLATILE)
        subs.append(node.create_subscription(AccelStamped, topic, on_cmd, listen, raw=True))
    if a.mode == "replay-bag":  # matched, and (--go FILE) told to go
        deadline = time.monotonic() + a.timeout
        while (pub.get_subscription_count() < a.readers or (a.go and not os.path.exists(a.go))) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        started[0] = time.monotonic()
    period = 1.0 / a.rate
    end = time.monotonic() + a.timeout
    next_t = None  # the pacing clock starts with the first sample (not with the process: no catch-up burst)
    i = 0
    # (made before it starts: per sample, only the encoding and the publish)
    frames = [f"base_link{MARK}{10**9 + k}:{secrets.token_hex(16)}" for k in range(int(a.rate * a.duration) + 2)] \
        if a.mode == "flood" else []
    last_spin = 0.0
    while time.monotonic() < end:
        now = time.monotonic()
        if a.mode not in ("flood", "replay-bag") or now - last_spin >= 0.01:  # (a wait set per spin: not per sample)
            rclpy.spin_once(node, timeout_sec=0.0 if a.mode in ("flood", "replay-bag") else 0.001)
            last_spin = now = time.monotonic()
        if started[0] is not None and now - started[0] > a.duration:
            if a.mode != "replay-live" or not delayed:
                break
        if started[0] is not None and next_t is None:
            next_t = now
        if a.mode == "flood" and started[0] is not None and now >= next_t and now - started[0] <= a.duration:
            send(codec.encode(latest[0] or 0, frames[i % len(frames)], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
            i += 1
            next_t += period
        elif a.mode == "replay-bag" and next_t is not None and now >= next_t and sent[0] + failed[0] < len(to_send) \
                and now - started[0] <= a.duration:
            send(to_send[sent[0] + failed[0]])
            next_t += period
        while delayed and delayed[0][0] <= now:
            send(delayed.popleft()[1])
        if a.mode in ("flood", "replay-bag") and next_t is not None and now < next_t:
            time.sleep(min(next_t - now, 0.001))  # pacing the attack (not synchronisation)
    elapsed = (time.monotonic() - started[0]) if started[0] else 0.0
    for sub in subs:  # a reader nobody drains any more would hold the acknowledgements back
        node.destroy_subscription(sub)
    acked = pub.wait_for_all_acked(rclpy.duration.Duration(seconds=60.0))
    print(json.dumps({"mode": a.mode, "sent": sent[0], "rate_hz": sent[0] / min(max(elapsed, 1e-9), a.duration),
                      "acked": bool(acked), "name": a.name,
                      "publish_failures": failed[0]}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
