"""The hand-written sensor_msgs/Image CDR codec against rclpy's serializer."""
import numpy as np
import pytest

from flatservo_common.cdr import CdrError
from flatservo_common.image_cdr import decode_image, encode_image


@pytest.mark.parametrize("frame_id, enc, w, h, ch", [("camera_optical", "rgb8", 640, 480, 3), ("c", "mono8", 33, 7, 1),
                                                     ("", "bgr8", 5, 3, 3), ("abcdefg", "rgb8", 1, 1, 3)])
def test_codec_matches_rclpy(frame_id, enc, w, h, ch):
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Image

    from flatservo_vision.ros_image import fill_image, new_image_buffer

    buf, view = new_image_buffer(h, w, ch)
    view[...] = np.random.default_rng(w).integers(0, 255, view.shape)
    m = Image()
    fill_image(m, buf, h, w, ch, enc)
    m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec = frame_id, 1234, 567890
    ours = encode_image(1234, 567890, frame_id, h, w, enc, w * ch, view)
    assert len(ours) == len(serialize_message(m))
    back = deserialize_message(ours, Image)            # rclpy reads what we write
    assert (back.header.frame_id, back.header.stamp.sec, back.header.stamp.nanosec) == (frame_id, 1234, 567890)
    assert (back.height, back.width, back.encoding, back.step) == (h, w, enc, w * ch) and bytes(back.data) == bytes(buf)
    raw = decode_image(serialize_message(m))           # we read what rclpy writes
    assert (raw.frame_id, raw.sec, raw.nanosec, raw.height, raw.width, raw.encoding, raw.step) == (frame_id, 1234, 567890, h, w,
                                                                                                   enc, w * ch)
    assert bytes(raw.data) == bytes(buf)


def test_truncated_or_foreign_bytes_are_refused():
    good = encode_image(1, 2, "f", 4, 4, "rgb8", 12, bytes(48))
    for bad in (b"", b"\x01\x00\x00\x00" + good[4:], good[:30], good[:-1]):
        with pytest.raises(CdrError):
            decode_image(bad)


def test_header_stamp_from_raw_bytes_of_several_types():
    from geometry_msgs.msg import AccelStamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from flatservo_common.cdr import header_stamp_ns

    for m, stamp in ((Odometry(), lambda m: m.header.stamp), (AccelStamped(), lambda m: m.header.stamp), (Clock(), lambda m: m.clock)):
        s = stamp(m)
        s.sec, s.nanosec = 77, 123456789
        assert header_stamp_ns(serialize_message(m)) == 77_123_456_789
    with pytest.raises(CdrError):
        header_stamp_ns(b"\x00\x01\x00\x00abc")


def test_odometry_pose_and_tf_message_match_the_standard_serialisation():
    import random

    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from rosbags.typesys import Stores, get_typestore

    from flatservo_common import frames
    from flatservo_common.msg_cdr import encode_tf_message
    from flatservo_common.msg_cdr import decode_odometry

    rnd = random.Random(4)
    ts = get_typestore(Stores.ROS2_JAZZY)
    for frame_id, child in (("world", "quad/base_link"), ("", "x"), ("abc", "")):
        m = Odometry()
        m.header.frame_id, m.child_frame_id = frame_id, child
        m.header.stamp.sec, m.header.stamp.nanosec = 12, 345
        p, o = m.pose.pose.position, m.pose.pose.orientation
        p.x, p.y, p.z, o.x, o.y, o.z, o.w = (rnd.uniform(-9, 9) for _ in range(7))
        assert decode_odometry(serialize_message(m))[1:3] == ((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
        tfs = frames.quad_transforms((p.x, p.y, p.z), (o.x, o.y, o.z, o.w)) + [(frame_id, child, (1.0, 2.0, 3.0), frames.IDENTITY)]
        raw = encode_tf_message(12_000_000_345, tfs)
        back = ts.deserialize_cdr(raw, "tf2_msgs/msg/TFMessage")
        assert bytes(ts.serialize_cdr(back, "tf2_msgs/msg/TFMessage")) == raw  # byte-identical round trip
        got = [(x.header.frame_id, x.child_frame_id, (x.transform.translation.x, x.transform.translation.y, x.transform.translation.z),
                (x.transform.rotation.x, x.transform.rotation.y, x.transform.rotation.z, x.transform.rotation.w)) for x in back.transforms]
        assert got == [(a, b, tuple(t), tuple(q)) for a, b, t, q in tfs]
        assert all(x.header.stamp.sec == 12 and x.header.stamp.nanosec == 345 for x in back.transforms)
    with pytest.raises(CdrError):
        decode_odometry(b"\x00\x01\x00\x00\x01")
