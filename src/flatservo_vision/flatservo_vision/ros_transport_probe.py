"""Image transport probe for `scripts/bench.py transport`: one process publishes 640x480 rgb8
images at a fixed rate stamped with the wall clock, another measures publish stamp -> callback
latency and counts losses (sequence number in frame_id). Uses the project's QoS and transport
environment (the caller chooses whether the SHM profile is set).

    python -m flatservo_vision.ros_transport_probe pub --rate 30 --seconds 30
    python -m flatservo_vision.ros_transport_probe sub --expect 900 --out result.json
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("role", choices=("pub", "sub"))
    ap.add_argument("--rate", type=float, default=30.0)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--expect", type=int, default=0)
    ap.add_argument("--out", default="")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--plain", action="store_true", help="do not apply flatservo's transport defaults (baseline)")
    a = ap.parse_args(argv)
    if not a.plain:
        from flatservo_common.ros_process import apply_transport_defaults

        apply_transport_defaults()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image

    from flatservo_common.image_cdr import decode_image, encode_image
    from flatservo_common.ros_qos import qos

    rclpy.init()
    node = rclpy.create_node(f"transport_{a.role}")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        if a.role == "pub":
            pub = node.create_publisher(Image, "/probe/image", qos("image"))
            end = time.monotonic() + 30.0
            while pub.get_subscription_count() == 0 and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.05)
            time.sleep(0.5)
            rng = np.random.default_rng(0)
            n = int(round(a.rate * a.seconds))
            t0 = time.monotonic()
            for k in range(n):
                pixels = np.empty((a.height, a.width, 3), np.uint8)
                pixels[:] = rng.integers(0, 255, 3, dtype=np.uint8)
                delay = t0 + k / a.rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                sec, nsec = divmod(time.time_ns(), 1_000_000_000)  # the stamp includes encoding + publish
                pub.publish(encode_image(sec, nsec, f"seq:{k}", a.height, a.width, "rgb8", a.width * 3, pixels))
            time.sleep(1.0)
            print(json.dumps({"frames_sent": n}))
        else:
            lat, seqs = [], set()

            def cb(data):
                raw = decode_image(data)
                np.frombuffer(raw.data, np.uint8)  # what a consumer gets: a zero-copy array
                now = time.time_ns()
                lat.append((now - raw.stamp_ns) / 1e6)
                seqs.add(int(raw.frame_id.split(":")[1]))

            node.create_subscription(Image, "/probe/image", cb, qos("image"), raw=True)
            end = time.monotonic() + a.seconds + 60.0
            last = time.monotonic()
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.1)
                if lat and len(seqs) >= a.expect:
                    break
                if lat and time.monotonic() - last > 5.0 and len(lat) == getattr(cb, "_n", -1):
                    break  # no new frame for 5 s after the stream started
                if int(time.monotonic()) != int(last):
                    cb._n, last = len(lat), time.monotonic()
            res = {"frames_received": len(seqs), "latency_ms_median": float(np.median(lat)) if lat else None,
                   "latency_ms_p99": float(np.percentile(lat, 99)) if lat else None,
                   "latency_ms_max": float(np.max(lat)) if lat else None}
            if a.out:
                with open(a.out, "w") as f:
                    json.dump(res, f)
            print(json.dumps(res))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
