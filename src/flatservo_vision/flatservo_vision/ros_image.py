"""Camera message <-> core conversions (numpy <-> sensor_msgs/Image by hand: cv_bridge is not
available; CameraInfo <-> PinholeCamera)."""
from __future__ import annotations

import array

import numpy as np



def new_image_buffer(height: int, width: int, channels: int):
    """An array.array('B') for Image.data plus a numpy view into it (render in place, no copy)."""
    buf = array.array("B", bytes(height * width * channels))
    view = np.frombuffer(buf, dtype=np.uint8)
    return buf, (view.reshape(height, width, channels) if channels > 1 else view.reshape(height, width))


def fill_image(msg, buf, height: int, width: int, channels: int, encoding: str) -> None:
    msg.height, msg.width, msg.encoding = height, width, encoding
    msg.is_bigendian = 0
    msg.step = width * channels
    msg.data = buf  # array.array('B'): assigned as is (no per-byte check)


def camera_info_msg(camera, header, msg_type):
    f = camera.camera_info_fields()
    m = msg_type()
    m.header = header
    m.width, m.height = f["width"], f["height"]
    m.distortion_model = f["distortion_model"]
    m.d, m.k, m.r, m.p = f["d"], f["k"], f["r"], f["p"]
    return m


def camera_from_info(msg):
    """sensor_msgs/CameraInfo -> PinholeCamera (ValueError for non-finite or invalid intrinsics)."""
    from .camera import PinholeCamera

    k = list(msg.k)
    return PinholeCamera(width=int(msg.width), height=int(msg.height), fx=float(k[0]), fy=float(k[4]),
                         cx=float(k[2]), cy=float(k[5]))


class RepeatedMessage:
    """A raw-subscribed message that comes again and again the same but for its header stamp
    (/camera/camera_info with every frame): seen(data) tells whether its CDR bytes after the stamp are
    the ones last kept (keep(data)), so a node deserialises and checks it only when it changes."""

    def __init__(self):
        self._tail = None

    def seen(self, data) -> bool:
        return self._tail is not None and len(data) > 12 and data[12:] == self._tail

    def keep(self, data) -> None:
        self._tail = bytes(data[12:])

    def forget(self) -> None:
        self._tail = None


def image_view(raw) -> np.ndarray:
    """Validated numpy view of a decoded image (detector.ImageError if malformed)."""
    from .detector import image_from_fields

    return image_from_fields(raw.height, raw.width, raw.encoding, raw.step, raw.data)


def decode_frame(data, compressed: bool):
    """CDR bytes of a sensor_msgs/Image (compressed=False) or CompressedImage -> (stamp_ns, frame_id, pixels,
    encoding): the one path from the wire to pixels (the detector node, the video). Raises
    cdr.CdrError for bytes that are not the message, detector.ImageError ('encoding', 'size', 'step',
    'length') for an image that cannot be used -- with the header it did read (exc.stamp_ns, exc.frame_id)."""
    from flatservo_common.image_cdr import decode_compressed_image, decode_image

    from .detector import ImageError
    from .encodings import EncodingError, decode_compressed

    msg = decode_compressed_image(data) if compressed else decode_image(data)
    try:
        if not compressed:
            return msg.stamp_ns, msg.frame_id, image_view(msg), msg.encoding
        try:
            img, encoding = decode_compressed(msg.format, msg.data)
        except EncodingError as exc:
            raise ImageError("encoding", str(exc)) from None
        return msg.stamp_ns, msg.frame_id, img, encoding
    except ImageError as exc:
        exc.stamp_ns, exc.frame_id = msg.stamp_ns, msg.frame_id
        raise


CANDIDATE_FIELDS = ("u", "v", "area", "length", "width", "selected")
"""/vision/candidates (sensor_msgs/PointCloud2, one point per hood blob of the frame, float32 little-endian):
u, v [px] the blob's centroid, area [px^2], length and width [px] of its minimum-area rectangle, selected 1.0 for
the blob the detector answered on /vision/target (else 0.0)."""
CANDIDATE_DTYPE = np.dtype([(n, "<f4") for n in CANDIDATE_FIELDS])


class CandidateCloud:
    """Every candidate of a frame as CDR bytes of a sensor_msgs/PointCloud2 (height 1, width = the candidates)."""

    def __init__(self):
        from sensor_msgs.msg import PointCloud2, PointField

        self._msg = PointCloud2()
        self._msg.height = 1
        self._msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                            for i, n in enumerate(CANDIDATE_FIELDS)]
        self._msg.is_bigendian = False
        self._msg.point_step = CANDIDATE_DTYPE.itemsize
        self._msg.is_dense = True

    def encode(self, stamp_ns: int, frame_id: str, candidates, selected) -> bytes:
        from rclpy.serialization import serialize_message

        a = np.zeros(len(candidates), CANDIDATE_DTYPE)
        for i, c in enumerate(candidates):
            a[i] = (c.u, c.v, c.area, c.length, c.width, 1.0 if i == selected else 0.0)
        m = self._msg
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        m.header.frame_id = frame_id
        m.width = len(candidates)
        m.row_step = m.point_step * m.width
        m.data = a.tobytes()
        return serialize_message(m)


def candidates_from_cloud(data, fields) -> np.ndarray:
    """The candidates of a /vision/candidates cloud (its data bytes and field names) as a CANDIDATE_DTYPE array
    (ValueError for a cloud of other fields)."""
    if tuple(fields) != CANDIDATE_FIELDS:
        raise ValueError(f"/vision/candidates fields {tuple(fields)}, expected {CANDIDATE_FIELDS}")
    return np.frombuffer(bytes(data), CANDIDATE_DTYPE)
