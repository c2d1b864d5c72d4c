"""An outside camera for `run_graph.py --external-camera` tests: replays a bag's /camera/image_raw and
/camera/camera_info (CDR bytes as recorded, stamps included) into the graph's domain, once the graph's
detector has matched the image publisher, then writes {"stamps": [...]} of the images it published to
`out` once every subscriber has acknowledged them. Usage: python camera_replay.py BAG OUT [TIMEOUT_S]"""
import json
import sys
import time
from pathlib import Path

from flatservo_common.ros_process import apply_transport_defaults

apply_transport_defaults()
import rclpy  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image  # noqa: E402

from flatservo_common.cdr import header_stamp_ns  # noqa: E402
from flatservo_common.ros_qos import qos  # noqa: E402


def main():
    bag, out = Path(sys.argv[1]), Path(sys.argv[2])
    timeout = float(sys.argv[3]) if len(sys.argv) > 3 else 60.0
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic in ("/camera/image_raw", "/camera/camera_info")]
        msgs = [(c.topic, bytes(raw)) for c, _, raw in r.messages(connections=conns)]
    images = [m for t, m in msgs if t == "/camera/image_raw"]
    if not images:
        raise SystemExit(f"{bag}: no /camera/image_raw to replay")
    first, last = header_stamp_ns(images[0]), header_stamp_ns(images[-1])
    infos = [m for t, m in msgs if t == "/camera/camera_info" and first <= header_stamp_ns(m) <= last]
    rclpy.init()
    node = rclpy.create_node("camera_replay")
    pub_img = node.create_publisher(Image, "/camera/image_raw", qos("image"))
    pub_info = node.create_publisher(CameraInfo, "/camera/camera_info", qos("image"))
    end = time.monotonic() + timeout
    # the graph's detector (images) and detector, ibvs and recorder (camera_info) matched: nothing sent is lost
    # (volatile QoS: a reader that matches later never gets what was sent before -- the ibvs node's start-up check
    # does not wait for an outside camera, so this waits for it; seen in CI: 2 of 3 matched, the ibvs node missed
    # every camera_info and published no reference)
    while not (pub_img.get_subscription_count() >= 1 and pub_info.get_subscription_count() >= 3):
        if time.monotonic() > end:
            raise SystemExit(f"the graph's detector, ibvs node and recorder did not match within {timeout:g} s "
                             f"(images {pub_img.get_subscription_count()}/1, camera_info {pub_info.get_subscription_count()}/3)")
        rclpy.spin_once(node, timeout_sec=0.1)
    by_stamp = {header_stamp_ns(m): m for m in infos}
    sent = []
    for img in images:  # camera_info first, as a camera driver: the ibvs node needs the intrinsics
        t = header_stamp_ns(img)
        if t in by_stamp:
            pub_info.publish(by_stamp[t])
        pub_img.publish(img)
        sent.append(t)
    if not (pub_img.wait_for_all_acked(Duration(seconds=timeout)) and pub_info.wait_for_all_acked(Duration(seconds=timeout))):
        raise SystemExit(f"the graph did not acknowledge the replayed frames within {timeout:g} s")
    out.write_text(json.dumps({"stamps": sent}))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
