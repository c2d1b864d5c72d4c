"""The hand-written CDR of the graph's 200 Hz messages (flatservo_common.msg_cdr) against rclpy's
typesupport: what we write, rclpy reads field for field; what rclpy writes, we read."""
import math
import random

import pytest

from flatservo_common import msg_cdr as mc
from flatservo_common.cdr import CdrError
from flatservo_common.wire import command_from_accel, command_from_vectors, command_to_accel, command_vectors

NS = 1_000_000_000


def _vals(rng, n):
    return [rng.uniform(-50, 50) for _ in range(n)]


@pytest.mark.parametrize("frame_id, child", [("world", "quad/base_link"), ("world", "car/base_link"), ("w", ""), ("abcd", "xyz")])
def test_odometry_both_ways(frame_id, child):
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message, serialize_message

    rng = random.Random(len(frame_id) + len(child))
    for _ in range(20):
        v, stamp = _vals(rng, 13), rng.randrange(0, 10**6) * 5_000_000 + rng.randrange(NS)
        m = deserialize_message(mc.OdometryCodec(frame_id, child).encode(stamp, v[:3], v[3:7], v[7:10], v[10:13]), Odometry)
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        assert (m.header.stamp.sec * NS + m.header.stamp.nanosec, m.header.frame_id, m.child_frame_id) == (stamp, frame_id, child)
        assert [p.x, p.y, p.z, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y,
                tw.angular.z] == v
        assert not any(m.pose.covariance) and not any(m.twist.covariance)
        m.pose.covariance[0] = 9.0  # rclpy's bytes (covariance set, its own padding) -> our reader
        t, pos, quat, lin, ang = mc.decode_odometry(serialize_message(m))
        assert (t, list(pos + quat + lin + ang)) == (stamp, v)


def test_accel_point_clock_both_ways():
    from geometry_msgs.msg import AccelStamped, PointStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock

    rng = random.Random(3)
    for frame_id in ("quad/base_link", "", "camera_optical"):
        v, stamp = _vals(rng, 6), 12 * NS + 345
        a = deserialize_message(mc.Vector6Codec(frame_id).encode(stamp, v[:3], v[3:]), AccelStamped)
        assert a.header.frame_id == frame_id and [a.accel.linear.x, a.accel.linear.y, a.accel.linear.z, a.accel.angular.x,
                                                  a.accel.angular.y, a.accel.angular.z] == v
        assert mc.decode_accel_stamped(serialize_message(a)) == (stamp, tuple(v[:3]), tuple(v[3:]))
        p = deserialize_message(mc.PointStampedCodec().encode(stamp, frame_id, (math.nan, 2.5, 30.0)), PointStamped)
        assert p.header.frame_id == frame_id and math.isnan(p.point.x) and (p.point.y, p.point.z) == (2.5, 30.0)
        t, (x, y, z) = mc.decode_point_stamped(serialize_message(p))
        assert t == stamp and math.isnan(x) and (y, z) == (2.5, 30.0)
    c = deserialize_message(mc.encode_clock(7 * NS + 9), Clock)
    assert (c.clock.sec, c.clock.nanosec) == (7, 9)


def test_reference_layout_both_ways_and_refusals():
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from flatservo_control.generator import REFERENCE_NAMES

    codec = mc.JointTrajectoryCodec("world", REFERENCE_NAMES)
    vals = [float(i) - 3.5 for i in range(len(REFERENCE_NAMES))]
    vals[5] = math.nan
    m = deserialize_message(codec.encode(NS + 2, vals), JointTrajectory)
    assert (m.header.frame_id, list(m.joint_names), len(m.points)) == ("world", list(REFERENCE_NAMES), 1)
    got = list(m.points[0].positions)
    assert math.isnan(got[5]) and got[:5] + got[6:] == vals[:5] + vals[6:]
    assert not m.points[0].velocities and (m.points[0].time_from_start.sec, m.points[0].time_from_start.nanosec) == (0, 0)
    t, pos = codec.decode(serialize_message(m))  # rclpy's bytes: its padding and trailing bytes are ignored
    assert t == NS + 2 and math.isnan(pos[5]) and list(pos[:5]) == vals[:5]
    other = JointTrajectory()
    other.header.frame_id, other.joint_names = "world", list(REFERENCE_NAMES)
    pt = JointTrajectoryPoint()
    pt.positions = vals
    for change in (lambda o: o.joint_names.__setitem__(3, "zz"), lambda o: setattr(o.header, "frame_id", "map"),
                   lambda o: setattr(o, "points", [pt, pt]), lambda o: setattr(o.points[0], "velocities", [1.0] * len(vals))):
        o = deserialize_message(serialize_message(other), JointTrajectory)
        o.points = [pt]
        change(o)
        with pytest.raises(CdrError):
            codec.decode(serialize_message(o))  # (the controller then takes the generic path and its checks)


def test_truncated_or_foreign_bytes_are_refused():
    odom = mc.OdometryCodec("world", "quad/base_link").encode(5, (1, 2, 3), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0))
    for bad in (b"", odom[:40], odom[:-1], b"\x01\x00\x00\x00" + odom[4:]):
        with pytest.raises(CdrError):
            mc.decode_odometry(bad)
    acc = mc.Vector6Codec("x").encode(5, (0, 0, 9.8), (0, 0, 0))
    for bad in (acc[:20], acc[:-8]):
        with pytest.raises(CdrError):
            mc.decode_accel_stamped(bad)


def test_camera_info_stamp_patch():
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import CameraInfo

    info = CameraInfo()
    info.header.frame_id, info.width, info.height, info.k = "camera_optical", 640, 480, [400.0, 0, 320, 0, 400, 240, 0, 0, 1]
    back = deserialize_message(mc.StampPatcher(serialize_message(info)).encode(3 * NS + 7), CameraInfo)
    assert (back.header.stamp.sec, back.header.stamp.nanosec, back.header.frame_id, back.width) == (3, 7, "camera_optical", 640)
    assert list(back.k) == list(info.k)


def test_command_vectors_are_the_wire_layout():
    from geometry_msgs.msg import AccelStamped

    u = (9.7, 0.1, -0.2, 0.3)
    m = AccelStamped()
    command_to_accel(u, m.accel)
    assert command_from_accel(m.accel) == u == command_from_vectors(*command_vectors(u))
    assert (m.accel.linear.z, m.accel.angular.y, m.accel.angular.x, m.accel.angular.z) == u


@pytest.mark.parametrize("frame_id", ["world", "ab", "abc", "w"])
@pytest.mark.parametrize("n", [0, 1, 3])
def test_pose_array_both_ways(frame_id, n):
    """/traffic/poses: our PoseArray bytes read by rclpy field for field (any frame id length: the count's and the
    doubles' alignment), rclpy's read by us; a truncated one refused."""
    from geometry_msgs.msg import Pose, PoseArray
    from rclpy.serialization import deserialize_message, serialize_message

    rng = random.Random(n * 31 + len(frame_id))
    poses = [tuple(_vals(rng, 7)) for _ in range(n)]
    stamp = rng.randrange(0, 10**6) * 5_000_000 + rng.randrange(NS)
    data = mc.PoseArrayCodec(frame_id).encode(stamp, poses)
    m = deserialize_message(data, PoseArray)
    assert (m.header.stamp.sec * NS + m.header.stamp.nanosec, m.header.frame_id) == (stamp, frame_id)
    got = [(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
           for p in m.poses]
    assert got == poses
    ref = PoseArray()
    ref.header = m.header
    for p in poses:
        q = Pose()
        q.position.x, q.position.y, q.position.z = p[:3]
        q.orientation.x, q.orientation.y, q.orientation.z, q.orientation.w = p[3:]
        ref.poses.append(q)
    theirs = serialize_message(ref)
    assert len(theirs) == len(data) and mc.decode_pose_array(theirs) == (stamp, [tuple(p) for p in poses])
    if n:
        with pytest.raises(CdrError):
            mc.decode_pose_array(data[:-8])
