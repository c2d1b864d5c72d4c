"""sensor_msgs/Image and sensor_msgs/CompressedImage <-> CDR bytes by hand, for the image hot path. No ROS imports.

rclpy's generic conversion (Python message -> C struct -> CDR and back) costs about 0.7 ms to
serialise and 0.5 ms to deserialise a 640x480 rgb8 image here; publishing pre-serialised bytes
(`Publisher.publish(bytes)`) and subscribing with `raw=True` replaces it with one copy on the
publishing side and a zero-copy numpy view on the receiving side. The wire format is the
standard one (XCDR1 little-endian, what rmw_fastrtps_cpp writes), so a full ROS install's
`ros2 topic echo /camera/image_raw` and rosbag2 see ordinary messages.

Layout after the 4-byte encapsulation header (alignment is relative to the byte after it):
    int32 sec, uint32 nanosec, string frame_id, uint32 height, uint32 width, string encoding,
    uint8 is_bigendian, [pad to 4] uint32 step, uint32 len(data), uint8 data[len]
where a string is uint32 length (including the trailing NUL), the bytes, NUL.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from .cdr import ENCAPSULATION_LE, CdrError, align_pad, encode_string, read_string


def encode_image(sec: int, nanosec: int, frame_id: str, height: int, width: int, encoding: str,
                 step: int, data) -> bytes:
    """CDR bytes of a sensor_msgs/Image (data: any buffer of height*step bytes)."""
    mv = memoryview(data).cast("B")
    parts, off = [struct.pack("<iI", sec, nanosec)], 8
    b, off = encode_string(frame_id, off)
    parts.append(b)
    parts.append(b"\x00" * align_pad(off, 4)); off += align_pad(off, 4)
    parts.append(struct.pack("<II", height, width)); off += 8
    b, off = encode_string(encoding, off)
    parts.append(b)
    parts.append(b"\x00"); off += 1                     # is_bigendian = 0
    parts.append(b"\x00" * align_pad(off, 4)); off += align_pad(off, 4)
    parts.append(struct.pack("<II", step, len(mv)))
    return b"".join([ENCAPSULATION_LE] + parts + [mv])


@dataclass
class _Stamped:
    sec: int
    nanosec: int

    @property
    def stamp_ns(self) -> int:
        return self.sec * 1_000_000_000 + self.nanosec


@dataclass
class RawImage(_Stamped):
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: memoryview  # zero-copy view into the received buffer


def decode_image(buf) -> RawImage:
    """Parse CDR bytes of a sensor_msgs/Image; the data field is a view (no copy)."""
    mv = memoryview(buf).cast("B")
    if len(mv) < 4 or bytes(mv[:2]) not in (b"\x00\x01",):
        raise CdrError("not a little-endian CDR sensor_msgs/Image (bad encapsulation header)")
    body = mv[4:]
    try:
        sec, nanosec = struct.unpack_from("<iI", body, 0)
        off = 8

        frame_id, off = read_string(body, off)
        off += align_pad(off, 4)
        height, width = struct.unpack_from("<II", body, off)
        off += 8
        encoding, off = read_string(body, off)
        is_be = body[off]
        off += 1
        off += align_pad(off, 4)
        step, n = struct.unpack_from("<II", body, off)
        off += 8
    except struct.error:
        raise CdrError("truncated sensor_msgs/Image") from None
    except UnicodeDecodeError:
        raise CdrError("sensor_msgs/Image: a string is not UTF-8") from None
    if off + n > len(body):
        raise CdrError(f"data length {n} exceeds the message ({len(body) - off} bytes left)")
    return RawImage(sec, nanosec, frame_id, height, width, encoding, is_be, step, body[off:off + n])


def encode_compressed_image(sec: int, nanosec: int, frame_id: str, fmt: str, data) -> bytes:
    """CDR bytes of a sensor_msgs/CompressedImage: int32 sec, uint32 nanosec, string frame_id, string format,
    uint32 len(data), uint8 data[len] (byte-identical to the typesupport's, tests/test_encodings.py)."""
    mv = memoryview(data).cast("B")
    parts, off = [struct.pack("<iI", sec, nanosec)], 8
    for text in (frame_id, fmt):
        b, off = encode_string(text, off)
        parts.append(b)
    parts.append(b"\x00" * align_pad(off, 4) + struct.pack("<I", len(mv)))
    return b"".join([ENCAPSULATION_LE] + parts + [mv])


@dataclass
class RawCompressedImage(_Stamped):
    frame_id: str
    format: str
    data: memoryview  # zero-copy view into the received buffer


def decode_compressed_image(buf) -> RawCompressedImage:
    """Parse CDR bytes of a sensor_msgs/CompressedImage; the data field is a view (no copy)."""
    mv = memoryview(buf).cast("B")
    if len(mv) < 4 or bytes(mv[:2]) != b"\x00\x01":
        raise CdrError("not a little-endian CDR sensor_msgs/CompressedImage (bad encapsulation header)")
    body = mv[4:]
    try:
        sec, nanosec = struct.unpack_from("<iI", body, 0)
        frame_id, off = read_string(body, 8)
        fmt, off = read_string(body, off)
        off += align_pad(off, 4)
        (n,) = struct.unpack_from("<I", body, off)
        off += 4
    except struct.error:
        raise CdrError("truncated sensor_msgs/CompressedImage") from None
    except UnicodeDecodeError:
        raise CdrError("sensor_msgs/CompressedImage: a string is not UTF-8") from None
    if off + n > len(body):
        raise CdrError(f"data length {n} exceeds the message ({len(body) - off} bytes left)")
    return RawCompressedImage(sec, nanosec, frame_id, fmt, body[off:off + n])
