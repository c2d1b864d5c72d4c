"""The camera and detector nodes as two processes in an isolated domain."""
import math
import time

import numpy as np
import pytest

from ros_helpers import NodeProcess, RosTestContext

pytestmark = pytest.mark.slow


@pytest.fixture()
def ros():
    ctx = RosTestContext()
    yield ctx
    ctx.close()


def odom(msg_type, stamp, x, y, z, yaw, frame="world"):
    from flatservo_common.frames import quaternion_from_euler

    m = msg_type()
    m.header.stamp = stamp
    m.header.frame_id = frame
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = float(x), float(y), float(z)
    q = quaternion_from_euler(0.0, 0.0, yaw)
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    return m


def test_renderer_and_detector_nodes(ros, tmp_path):
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Image

    from flatservo_vision.camera import PinholeCamera
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_common.ros_qos import qos
    from flatservo_common.ros_conv import ns_to_stamp, stamp_to_ns

    cam_node = NodeProcess("flatservo_vision.camera_node", ros.env, tmp_path)
    # the frames below are independent random poses (the per-frame geometry is what is checked), not a flight: the
    # one-car detector answers each on its own; the identity lock (the default) rightly refuses a hood that jumps
    det_node = NodeProcess("flatservo_vision.detector_node", ros.env, tmp_path, {"identity": "single"})
    try:
        n = ros.node
        pub_quad = n.create_publisher(Odometry, "/quad/odom", qos("state"))
        pub_car = n.create_publisher(Odometry, "/car/odom", qos("state"))
        pub_img = n.create_publisher(Image, "/camera/image_raw", qos("image"))
        from sensor_msgs.msg import CameraInfo

        targets, statuses, img_stamps, info_stamps = {}, {}, [], []
        subs = [
            n.create_subscription(Image, "/camera/image_raw",
                                  lambda m: img_stamps.append((stamp_to_ns(m.header.stamp), m.header.frame_id, m.encoding, m.step)),
                                  qos("image")),
            n.create_subscription(CameraInfo, "/camera/camera_info",
                                  lambda m: info_stamps.append((stamp_to_ns(m.header.stamp), m.header.frame_id, tuple(m.k))),
                                  qos("image")),
        ]
        subs += [
            n.create_subscription(PointStamped, "/vision/target", lambda m: targets.__setitem__(stamp_to_ns(m.header.stamp), m),
                                  qos("state")),
            n.create_subscription(DiagnosticArray, "/vision/status", lambda m: statuses.__setitem__(stamp_to_ns(m.header.stamp), m),
                                  qos("state")),
        ]
        # every endpoint matched (not just discovered) before the first pose is sent; the image
        # subscription also matches this test's own malformed-image publisher, hence >= 2
        ready = lambda: (pub_quad.get_subscription_count() and pub_car.get_subscription_count()  # noqa: E731
                         and pub_img.get_subscription_count() and subs[0].get_publisher_count() >= 2
                         and all(s.get_publisher_count() for s in subs[1:]))
        assert ros.spin_until(ready, 30.0), cam_node.text() + det_node.text()

        cam, car = PinholeCamera(), CarGeometry()
        rng = np.random.default_rng(4)
        period = 1_000_000_000 // 30
        errors = []

        def send(k, pose, carpose):
            stamp = ns_to_stamp(k * period, Time)
            pub_car.publish(odom(Odometry, stamp, carpose[0], carpose[1], 0.0, carpose[2]))
            pub_quad.publish(odom(Odometry, stamp, *pose))
            return k * period

        # A match is seen from one side only: the test sees its readers matched, not whether the
        # detector's reader has matched the camera's writer (or the detector's writer the test's
        # reader), and a reliable volatile writer drops what it sends before that. So probe frames,
        # each with a new stamp, go out until one comes back as a target; the checked frames follow.
        probe = (0.0, 0.0, 0.0)
        P0 = car.hood_point(probe)
        k0, deadline = 0, time.monotonic() + 30.0
        while True:
            k0 += 1
            t0 = send(k0, (P0[0], P0[1], 5.0, 0.0), probe)
            if ros.spin_until(lambda: targets, 1.0):
                break
            assert time.monotonic() < deadline, ("no target back from the camera and detector for 30 s of probe frames: "
                                                 + cam_node.text() + det_node.text())
        assert ros.spin_until(lambda: t0 in targets, 10.0), "the last probe frame's target"
        first = k0 + 1
        for k in range(first, first + 12):
            th = rng.uniform(-math.pi, math.pi)
            cp = (rng.uniform(-20, 20), rng.uniform(-20, 20), th)
            P = car.hood_point(cp)
            pose = (P[0] + rng.uniform(-1, 1), P[1] + rng.uniform(-1, 1), rng.uniform(4.5, 6.0), rng.uniform(-math.pi, math.pi))
            t = send(k, pose, cp)
            assert ros.spin_until(lambda: t in targets, 10.0), cam_node.text() + det_node.text()
            u, v, _ = cam.project(P, pose)
            m = targets[t]
            errors.append(math.hypot(m.point.x - u, m.point.y - v))
        assert max(errors) < 0.5, errors
        # image and camera_info carry the pose's stamp, the same frame_id, and the intrinsics
        checked = [k * period for k in range(first, first + 12)]
        img_checked = lambda: [s for s in img_stamps if s[0] >= checked[0]]  # noqa: E731
        info_checked = lambda: [s for s in info_stamps if s[0] >= checked[0]]  # noqa: E731
        assert ros.spin_until(lambda: len(img_checked()) >= 12 and len(info_checked()) >= 12, 10.0), (img_stamps, info_stamps)
        assert [s[0] for s in img_checked()[:12]] == [s[0] for s in info_checked()[:12]] == checked
        assert {s[1] for s in img_stamps} == {s[1] for s in info_stamps} == {"camera_optical_frame"}
        assert img_checked()[0][2:] == ("rgb8", 1920) and info_checked()[0][2] == (400.0, 0.0, 320.0, 0.0, 400.0, 240.0, 0.0, 0.0, 1.0)

        # a malformed image: rows shorter than width * 3
        bad = Image()
        bad.header.stamp = ns_to_stamp(100 * period, Time)
        bad.height, bad.width, bad.encoding, bad.step = 480, 640, "rgb8", 1000
        bad.data = bytes(480 * 1000)
        pub_img.publish(bad)
        t_bad = 100 * period
        assert ros.spin_until(lambda: t_bad in targets and t_bad in statuses, 10.0)
        assert math.isnan(targets[t_bad].point.x)
        st = statuses[t_bad].status[0]
        values = {kv.key: kv.value for kv in st.values}
        assert "rejected" in st.message and "step" in st.message and values.get("rejected_step") == "1"
        # ... and the node keeps answering good frames
        k = 101
        cp = (0.0, 0.0, 0.2)
        P = car.hood_point(cp)
        t = send(k, (P[0] - 1.0, P[1], 5.0, 0.2), cp)
        assert ros.spin_until(lambda: t in targets, 10.0)
        u, v, _ = cam.project(P, (P[0] - 1.0, P[1], 5.0, 0.2))
        assert math.hypot(targets[t].point.x - u, targets[t].point.y - v) < 0.5
        assert det_node.proc.poll() is None and cam_node.proc.poll() is None
    finally:
        rc = [cam_node.stop(), det_node.stop()]
    assert rc == [0, 0], (rc, cam_node.text(), det_node.text())


def test_bad_parameter_is_refused_at_start_up(ros, tmp_path):
    p = NodeProcess("flatservo_vision.camera_node", ros.env, tmp_path, {"rate": -5.0})
    p.proc.wait(30)
    assert p.proc.returncode == 2 and "parameter 'rate'" in p.text()
    p.stop()
