"""The transform tree of /tf (flatservo_common.frames) against the camera model the renderer uses, and
the /tf the recorder derives into a bag (check_bag_tf, called by the graph test that records one).
REP 103/105 names: base_link, camera_link, camera_optical_frame, prefixed under a namespace."""
import math
from pathlib import Path

import numpy as np
import pytest

from flatservo_common import frames
from flatservo_common.frames import quaternion_from_euler
from flatservo_vision.camera import PinholeCamera


def compose(chain):
    """(translation, rotation) of the last child in the first parent, for [(t, q), ...] parent to child."""
    t, q = (0.0, 0.0, 0.0), frames.IDENTITY
    for ti, qi in chain:
        r = frames.rotate(q, ti)
        t, q = (t[0] + r[0], t[1] + r[1], t[2] + r[2]), frames.quat_mul(q, qi)
    return t, q


def camera_coords(t, q, p):
    d = (p[0] - t[0], p[1] - t[1], p[2] - t[2])
    return frames.rotate(frames.quat_conj(q), d)


def chain_of(pos, q_body):
    tf = {(a, b): (t, r) for a, b, t, r in frames.quad_transforms(pos, q_body) + frames.static_transforms()}
    return [tf[(frames.WORLD, frames.QUAD_BASE)], tf[(frames.QUAD_BASE, frames.GIMBAL)], tf[(frames.GIMBAL, frames.CAMERA_OPTICAL)]]


@pytest.mark.parametrize("seed", range(20))
def test_the_chain_to_camera_optical_is_the_renderers_camera(seed):
    rng = np.random.default_rng(seed)
    roll, pitch = rng.uniform(-0.6, 0.6, 2)
    yaw = rng.uniform(-math.pi, math.pi)
    pos = tuple(rng.uniform(-20, 20, 3))
    t, q = compose(chain_of(pos, quaternion_from_euler(roll, pitch, yaw)))
    for p in rng.uniform(-30, 30, (5, 3)):
        expect = PinholeCamera.world_to_camera(p, (pos[0], pos[1], pos[2], yaw))
        assert np.allclose(camera_coords(t, q, p), expect, atol=1e-9)


def check_bag_tf(bag, image_stamps=5):
    """The bag's /tf: one TFMessage per odometry message (same stamps), readable with rosbags, and at
    image stamps the chain camera_optical -> world reproduces the camera pose of that stamp's odometry
    (the pose the renderer used) within 1e-9. Returns the number of /tf messages."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    tf, odom, images, static = {}, {}, [], []
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for conn, t, raw in r.messages():
            if conn.topic in ("/tf", "/tf_static"):
                m = r.deserialize(raw, conn.msgtype)
                for ts in m.transforms:
                    s = ts.header.stamp.sec * 10**9 + ts.header.stamp.nanosec
                    tr, ro = ts.transform.translation, ts.transform.rotation
                    entry = ((ts.header.frame_id, ts.child_frame_id), ((tr.x, tr.y, tr.z), (ro.x, ro.y, ro.z, ro.w)))
                    (static if conn.topic == "/tf_static" else tf.setdefault(s, [])).append(entry)
            elif conn.topic == "/quad/odom":
                m = r.deserialize(raw, conn.msgtype)
                p, o = m.pose.pose.position, m.pose.pose.orientation
                odom[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = ((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
            elif conn.topic in ("/camera/image_raw", "/camera/image_raw/compressed"):  # (golden bags: raw)
                images.append(t)
    assert static == [((frames.GIMBAL, frames.CAMERA_OPTICAL), ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)))]  # pi about x
    assert set(odom) <= set(tf)  # every odometry stamp has its transforms
    from flatservo_common.frames import euler_from_quaternion

    checked = 0
    for s in images[:: max(1, len(images) // image_stamps)]:
        links = dict(tf[s])
        links[(frames.GIMBAL, frames.CAMERA_OPTICAL)] = static[0][1]
        chain = [links[(frames.WORLD, frames.QUAD_BASE)], links[(frames.QUAD_BASE, frames.GIMBAL)],
                 links[(frames.GIMBAL, frames.CAMERA_OPTICAL)]]
        t, q = compose(chain)
        pos, qb = odom[s]
        yaw = euler_from_quaternion(*qb)[2]
        for p in ((pos[0] + 3.0, pos[1] - 1.0, 0.5), (pos[0] - 2.0, pos[1] + 4.0, 0.0)):
            assert np.allclose(camera_coords(t, q, p), PinholeCamera.world_to_camera(p, (pos[0], pos[1], pos[2], yaw)), atol=1e-9)
        checked += 1
    assert checked >= min(image_stamps, len(images))
    return sum(len(v) for v in tf.values())


def test_the_foxglove_layout_names_real_topics_and_fields():
    import json
    import re

    from flatservo_common.graph_table import GRAPH_TOPICS
    from flatservo_control.generator import REFERENCE_NAMES

    text = (Path(__file__).resolve().parents[1] / "docs" / "foxglove-layout.json").read_text()
    layout = json.loads(text)
    topics = {t for t, *_ in GRAPH_TOPICS}
    used = set(re.findall(r'"(/[a-z_]+/[a-z_]+)', text))
    assert used and used <= topics, used - topics
    assert layout["configById"]["3D!scene"]["followTf"] == frames.QUAD_BASE
    assert "/ibvs/reference.points[0].positions[%d]" % REFERENCE_NAMES.index("z") in text


def test_frame_names_follow_rep_105_and_take_the_namespace():
    assert (frames.QUAD_BASE, frames.GIMBAL, frames.CAMERA_OPTICAL) == ("base_link", "camera_link", "camera_optical_frame")
    assert frames.named(frames.QUAD_BASE, "/uav1") == "uav1/base_link" and frames.named(frames.WORLD, "uav1") == "world"
    assert frames.named(frames.CAMERA_OPTICAL, "") == "camera_optical_frame"
    tf = frames.quad_transforms((1.0, 2.0, 5.0), frames.IDENTITY, "uav2") + frames.static_transforms("uav2")
    assert [(a, b) for a, b, _, _ in tf] == [("world", "uav2/base_link"), ("uav2/base_link", "uav2/camera_link"),
                                           ("uav2/camera_link", "uav2/camera_optical_frame")]
    # the optical frame: z along the optical axis (down), x along the heading (image right)
    q = frames.camera_in_world(frames.IDENTITY)
    assert np.allclose(frames.rotate(q, (0.0, 0.0, 1.0)), (0.0, 0.0, -1.0))
    assert np.allclose(frames.rotate(q, (1.0, 0.0, 0.0)), (1.0, 0.0, 0.0))
