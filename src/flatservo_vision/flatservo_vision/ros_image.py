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
    image_cdr.CdrError for bytes that are not the message, detector.ImageError ('encoding', 'size', 'step',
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
