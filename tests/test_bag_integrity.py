"""The recorder node killed with SIGKILL: bag.py reindex recovers its bag and loses at most the chunk
the recorder was filling (slow tier: the recorder runs as its own process in a leased domain)."""
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ros_helpers import NodeProcess, RosTestContext

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
CHUNK = 2**20  # rosbags closes a chunk once it holds more than 1 MiB (uncompressed)


def test_sigkilled_recorder_bag_is_recovered_by_reindex(tmp_path):
    import numpy as np
    from nav_msgs.msg import Odometry
    from rclpy.duration import Duration
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Image

    from flatservo_common.ros_qos import qos

    ros = RosTestContext()
    bag = tmp_path / "bag"
    rec = NodeProcess("flatservo_bags.recorder_node", ros.env, tmp_path,
                      {"bag": str(bag), "run_metadata": json.dumps(json.dumps({"seed": 11})), "record_raw": "true"})
    try:
        odom_pub = ros.node.create_publisher(Odometry, "/quad/odom", qos("state"))
        img_pub = ros.node.create_publisher(Image, "/camera/image_raw", qos("image"))
        from diagnostic_msgs.msg import DiagnosticArray

        written = {}  # the recorder's own count of what it wrote, from its /diagnostics 'bag' status

        def on_diag(msg):
            for st in msg.status:
                if st.name.endswith(": bag"):
                    written.update({kv.key: kv.value for kv in st.values})

        ros.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos("diagnostics"))
        assert ros.spin_until(lambda: odom_pub.get_subscription_count() and img_pub.get_subscription_count(), 60), rec.text()
        rng = np.random.default_rng(0)
        sent = {"/quad/odom": [], "/camera/image_raw": []}
        for i in range(4000):  # 20 s of 200 Hz odometry with a 640x480 image every 40 steps
            t = 1_000_000_000 + i * 5_000_000
            m = Odometry()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
            m.header.frame_id = "world"
            m.pose.pose.position.x = float(i)
            m.pose.pose.orientation.w = 1.0
            odom_pub.publish(m)
            sent["/quad/odom"].append(m)
            if i % 40 == 0:
                im = Image()
                im.header.stamp = m.header.stamp
                im.height, im.width, im.encoding, im.step = 480, 640, "rgb8", 1920
                im.data = rng.integers(0, 255, 480 * 640 * 3, dtype=np.uint8).tobytes()
                img_pub.publish(im)
                sent["/camera/image_raw"].append(im)
        assert odom_pub.wait_for_all_acked(Duration(seconds=30)) and img_pub.wait_for_all_acked(Duration(seconds=30))
        # acked = in the recorder's DDS reader: wait until its callbacks have written them (its 1 Hz status says)
        done = lambda: (written.get("/quad/odom messages") == str(len(sent["/quad/odom"]))  # noqa: E731
                        and written.get("/camera/image_raw messages") == str(len(sent["/camera/image_raw"])))
        assert ros.spin_until(done, 60), ("the recorder writing every message sent", written, rec.text())
        assert rec.proc.poll() is None, rec.text()
        rec.stop(signal.SIGKILL)
    finally:
        rec.stop()
        ros.close()
    bagpy = [sys.executable, str(ROOT / "scripts" / "bag.py")]
    r = subprocess.run(bagpy + ["info", str(bag)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "reindex" in r.stderr and "Traceback" not in r.stderr, r.stdout + r.stderr
    r = subprocess.run(bagpy + ["reindex", str(bag)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from rosbags.highlevel import AnyReader

    got = {k: [] for k in sent}
    types = {"/quad/odom": Odometry, "/camera/image_raw": Image}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in sent]  # (not the /tf the recorder derives)
        for c, _, raw in reader.messages(connections=conns):  # compared as messages: CDR padding bytes are not defined
            got[c.topic].append(deserialize_message(bytes(raw), types[c.topic]))
    lost_bytes = 0
    for topic in sent:  # each topic: exactly the first messages sent, unchanged
        assert got[topic] == sent[topic][:len(got[topic])], topic
        lost_bytes += sum(len(serialize_message(m)) + 31 for m in sent[topic][len(got[topic]):])
    assert len(got["/quad/odom"]) > 0.5 * len(sent["/quad/odom"])
    print(f"recovered {len(got['/quad/odom'])}/{len(sent['/quad/odom'])} odometry, {len(got['/camera/image_raw'])}/"
          f"{len(sent['/camera/image_raw'])} images; lost {lost_bytes} bytes")
    assert lost_bytes <= CHUNK + 480 * 640 * 3 + 1000, lost_bytes  # at most the unfinished chunk
    r = subprocess.run(bagpy + ["info", str(bag)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and f"Topic: /quad/odom | Type: nav_msgs/msg/Odometry | Count: {len(got['/quad/odom'])} |" in r.stdout
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert json.loads(meta["custom_data"]["flatservo"]) == {"seed": 11}  # run metadata survives the kill
