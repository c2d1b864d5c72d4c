"""CDR bytes by hand for the graph's 200 Hz messages (nav_msgs/Odometry, geometry_msgs/AccelStamped,
trajectory_msgs/JointTrajectory, geometry_msgs/PointStamped, geometry_msgs/PoseArray, rosgraph_msgs/Clock,
tf2_msgs/TFMessage) and a stamp patcher for constant messages (sensor_msgs/CameraInfo). No ROS imports.

Why: in the lockstep graph every control step moves five of these messages, and rclpy's generic
conversion (build the Python message, convert to C, serialise; and back) cost more than the control
law itself: measured here, Odometry() + field sets + publish 35 us, deserialising one 37 us, a
JointTrajectory 25 us each way -- 5-10x what struct.pack / unpack_from take. Publishing bytes
(`Publisher.publish(bytes)`) and subscribing raw removes it; the wire format is the standard one
(XCDR1 little-endian, what rmw_fastrtps_cpp writes), byte-identical to the typesupport's
serialisation (tests/test_msg_cdr.py), so `ros2 topic echo`, rosbag2 and any other subscriber see
ordinary messages.

Readers accept bytes after the message's end (rclpy's serialiser appends up to 12 of them, seen here)
and ignore padding bytes (which it leaves unset). Alignment is relative to the byte after the 4-byte
encapsulation header; a string is uint32 length
(with the NUL), the bytes, NUL; a sequence is uint32 count then the elements (doubles 8-aligned).
"""
from __future__ import annotations

import math
import struct

from .cdr import ENCAPSULATION_LE, CdrError, align_pad, encode_string, read_string, skip_string

_NS = 1_000_000_000
_STAMP = struct.Struct("<iI")
_D3, _D4, _D6, _D7 = (struct.Struct(f"<{n}d") for n in (3, 4, 6, 7))
_U32 = struct.Struct("<I")


def _check_le(buf, what: str) -> memoryview:
    mv = memoryview(buf).cast("B")
    if len(mv) < 12 or bytes(mv[:2]) != b"\x00\x01":
        raise CdrError(f"not a little-endian CDR {what}")
    return mv[4:]


def _stamp_bytes(stamp_ns: int) -> bytes:
    sec, nsec = divmod(int(stamp_ns), _NS)
    return _STAMP.pack(sec, nsec)


def _strings_after_stamp(*strings: str) -> tuple[bytes, int]:
    """The bytes of consecutive strings starting at body offset 8 (after a stamp), and the offset after."""
    parts, off = [], 8
    for s in strings:
        b, off = encode_string(s, off)
        parts.append(b)
    return b"".join(parts), off


def _fixed_prefix(strings) -> tuple[bytes, int]:
    """Strings after the stamp, padded to 8 (the doubles that follow)."""
    mid, off = _strings_after_stamp(*strings)
    pad = align_pad(off, 8)
    return mid + b"\x00" * pad, off + pad


# ---- nav_msgs/Odometry ---------------------------------------------------------------------------
_ZERO_COV = bytes(8 * 36)


class OdometryCodec:
    """nav_msgs/Odometry with fixed frame ids: encode(stamp_ns, position, orientation (x, y, z, w),
    linear, angular) -> CDR bytes (both covariances zero, as our plant publishes them)."""

    def __init__(self, frame_id: str, child_frame_id: str):
        self._mid, _ = _fixed_prefix((frame_id, child_frame_id))

    def encode(self, stamp_ns: int, position, orientation, linear, angular) -> bytes:
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), self._mid, _D7.pack(*position, *orientation),
                         _ZERO_COV, _D6.pack(*linear, *angular), _ZERO_COV))


def decode_odometry(buf) -> tuple[int, tuple, tuple, tuple, tuple]:
    """(stamp_ns, position, orientation (x, y, z, w), twist linear, twist angular) of CDR bytes of a
    nav_msgs/Odometry (any frame ids). CdrError when it is not one."""
    body = _check_le(buf, "nav_msgs/Odometry")
    try:
        sec, nsec = _STAMP.unpack_from(body, 0)
        off = skip_string(body, 8)
        off = skip_string(body, off)
        off += align_pad(off, 8)
        pose = _D7.unpack_from(body, off)
        tw = _D6.unpack_from(body, off + 56 + 288)
    except struct.error:
        raise CdrError("truncated nav_msgs/Odometry") from None
    if off + 56 + 288 + 48 + 288 > len(body):  # (serialisers may append padding: longer is fine)
        raise CdrError(f"nav_msgs/Odometry of {len(body)} bytes, expected {off + 680}")
    return sec * _NS + nsec, pose[:3], pose[3:], tw[:3], tw[3:]


# ---- geometry_msgs/AccelStamped, PointStamped ------------------------------------------------------
class Vector6Codec:
    """geometry_msgs/AccelStamped (linear, angular) with a fixed frame id."""

    def __init__(self, frame_id: str):
        self._mid, _ = _fixed_prefix((frame_id,))

    def encode(self, stamp_ns: int, linear, angular) -> bytes:
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), self._mid, _D6.pack(*linear, *angular)))


class AccelStampedCodec:
    """geometry_msgs/AccelStamped with a frame id per message (the command's, which carries its auth tag:
    command_auth)."""

    def encode(self, stamp_ns: int, frame_id: str, linear, angular) -> bytes:
        mid, _ = _fixed_prefix((frame_id,))
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), mid, _D6.pack(*linear, *angular)))


def decode_accel_stamped_frame(buf) -> tuple[int, str, tuple]:
    """(stamp_ns, frame_id, the six doubles: linear then angular) of CDR bytes of a geometry_msgs/AccelStamped."""
    body = _check_le(buf, "geometry_msgs/AccelStamped")
    try:
        sec, nsec = _STAMP.unpack_from(body, 0)
        frame, off = read_string(body, 8)
        off += align_pad(off, 8)
        v = _D6.unpack_from(body, off)
    except (struct.error, UnicodeDecodeError):
        raise CdrError("truncated geometry_msgs/AccelStamped") from None
    return sec * _NS + nsec, frame, v


def _stamped_doubles(buf, what: str, fmt: struct.Struct) -> tuple[int, tuple]:
    """(stamp_ns, the doubles) of a Header-then-doubles message (AccelStamped, PointStamped)."""
    body = _check_le(buf, what)
    try:
        sec, nsec = _STAMP.unpack_from(body, 0)
        off = skip_string(body, 8)
        off += align_pad(off, 8)
        v = fmt.unpack_from(body, off)
    except struct.error:
        raise CdrError(f"truncated {what}") from None
    return sec * _NS + nsec, v


def decode_accel_stamped(buf) -> tuple[int, tuple, tuple]:
    """(stamp_ns, linear, angular) of CDR bytes of a geometry_msgs/AccelStamped."""
    t, v = _stamped_doubles(buf, "geometry_msgs/AccelStamped", _D6)
    return t, v[:3], v[3:]


class PointStampedCodec:
    """geometry_msgs/PointStamped; the frame id is per message (the image's)."""

    def __init__(self):
        self._cache = {}

    def encode(self, stamp_ns: int, frame_id: str, point) -> bytes:
        mid = self._cache.get(frame_id)
        if mid is None:
            mid = self._cache[frame_id] = _fixed_prefix((frame_id,))[0]
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), mid, _D3.pack(*point)))


def decode_point_stamped(buf) -> tuple[int, tuple]:
    """(stamp_ns, (x, y, z)) of CDR bytes of a geometry_msgs/PointStamped."""
    return _stamped_doubles(buf, "geometry_msgs/PointStamped", _D3)


# ---- geometry_msgs/PoseArray ----------------------------------------------------------------------
class PoseArrayCodec:
    """geometry_msgs/PoseArray with a fixed frame id: encode(stamp_ns, poses) with poses a sequence of
    (x, y, z, qx, qy, qz, qw) (the look-alike cars on /traffic/poses)."""

    def __init__(self, frame_id: str):
        mid, off = _strings_after_stamp(frame_id)
        pad = align_pad(off, 4)
        self._mid, self._off = mid + b"\x00" * pad, off + pad + 4  # (the offset after the count)

    def encode(self, stamp_ns: int, poses) -> bytes:
        pad = b"\x00" * align_pad(self._off, 8) if len(poses) else b""
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), self._mid, _U32.pack(len(poses)), pad,
                         *(_D7.pack(*p) for p in poses)))


def decode_pose_array(buf) -> tuple[int, list]:
    """(stamp_ns, [(x, y, z, qx, qy, qz, qw), ...]) of CDR bytes of a geometry_msgs/PoseArray."""
    body = _check_le(buf, "geometry_msgs/PoseArray")
    try:
        sec, nsec = _STAMP.unpack_from(body, 0)
        off = skip_string(body, 8)
        off += align_pad(off, 4)
        (n,) = _U32.unpack_from(body, off)
        off += 4
        if n:
            off += align_pad(off, 8)
        if off + 56 * n > len(body):
            raise CdrError(f"geometry_msgs/PoseArray of {n} poses in {len(body)} bytes")
        poses = [_D7.unpack_from(body, off + 56 * i) for i in range(n)]
    except struct.error:
        raise CdrError("truncated geometry_msgs/PoseArray") from None
    return sec * _NS + nsec, poses


# ---- rosgraph_msgs/Clock ------------------------------------------------------------------------
def encode_clock(stamp_ns: int) -> bytes:
    return ENCAPSULATION_LE + _stamp_bytes(stamp_ns)


# ---- trajectory_msgs/JointTrajectory (one point, positions only) -----------------------------------
class JointTrajectoryCodec:
    """trajectory_msgs/JointTrajectory with a fixed frame id and joint names and one point that has
    positions only (velocities, accelerations, effort empty; time_from_start 0) -- the layout of
    /ibvs/reference. decode() refuses (CdrError) a message in any other layout (other joint names or
    frame id, several points, velocities ...): the caller may then deserialise it generically.
    Padding bytes are written as zeros and ignored when reading (rmw_fastrtps leaves them unset)."""

    def __init__(self, frame_id: str, names):
        self.names = tuple(names)
        n = len(self.names)
        parts, mask, off = [_STAMP.pack(0, 0)], [b"\x00" * 8], 8  # body from offset 0 (the stamp is not compared)

        def put(b, padding=False):
            nonlocal off
            parts.append(b)
            mask.append((b"\x00" if padding else b"\xff") * len(b))
            off += len(b)

        def string(s):
            put(b"\x00" * align_pad(off, 4), True)
            b = s.encode() + b"\x00"
            put(_U32.pack(len(b)) + b)

        string(frame_id)
        put(b"\x00" * align_pad(off, 4), True)
        put(_U32.pack(n))
        for s in self.names:
            string(s)
        put(b"\x00" * align_pad(off, 4), True)
        put(_U32.pack(1))          # one point
        put(_U32.pack(n))          # positions: n doubles
        put(b"\x00" * align_pad(off, 8), True)
        head, m = b"".join(parts), b"".join(mask)
        self._head = head[8:]                      # body bytes 8 .. the first position
        self._mask = int.from_bytes(m, "little")
        self._want = int.from_bytes(head, "little") & self._mask
        self._n_head = len(head)
        self._pos = struct.Struct(f"<{n}d")
        self._tail = _U32.pack(0) * 3 + _STAMP.pack(0, 0)  # velocities, accelerations, effort empty; time_from_start
        self._size = len(head) + 8 * n + len(self._tail)

    def encode(self, stamp_ns: int, positions) -> bytes:
        return b"".join((ENCAPSULATION_LE, _stamp_bytes(stamp_ns), self._head, self._pos.pack(*positions), self._tail))

    def decode(self, buf) -> tuple[int, tuple]:
        """(stamp_ns, positions) of a message in exactly this layout; CdrError otherwise."""
        body = _check_le(buf, "trajectory_msgs/JointTrajectory")
        end = self._n_head + self._pos.size
        if (len(body) < self._size or body[end:end + len(self._tail)] != self._tail
                or int.from_bytes(body[:self._n_head], "little") & self._mask != self._want):
            raise CdrError("not in the /ibvs/reference layout (joint names, frame id or shape differ)")
        sec, nsec = _STAMP.unpack_from(body, 0)
        return sec * _NS + nsec, self._pos.unpack_from(body, self._n_head)


# ---- constant messages ----------------------------------------------------------------------------
class StampPatcher:
    """A message that is the same every time but for its header stamp (sensor_msgs/CameraInfo):
    serialised once (`template`: CDR bytes of any Header-first message), each copy with the stamp
    written into bytes 4..12."""

    def __init__(self, template: bytes):
        if len(template) < 12 or template[:2] != b"\x00\x01":
            raise CdrError("template: not little-endian CDR")
        self._tail = bytes(template[12:])

    def encode(self, stamp_ns: int) -> bytes:
        return ENCAPSULATION_LE + _stamp_bytes(stamp_ns) + self._tail


def finite_or_nan(values):
    """NaN for every non-finite value (inf -> nan), as the reference publishes them."""
    return [a if math.isfinite(a) else math.nan for a in values]


def encode_tf_message(stamp_ns: int, transforms) -> bytes:
    """CDR bytes of a tf2_msgs/TFMessage: every transform (parent, child, (x, y, z), (qx, qy, qz, qw))
    stamped stamp_ns. Byte-identical to the standard serialisation (tested against rosbags')."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    out = [struct.pack("<I", len(transforms))]
    off = 4
    for parent, child, t, q in transforms:
        out.append(struct.pack("<iI", sec, nanosec))  # offset is 4-aligned here
        off += 8
        for s in (parent, child):
            b, off2 = encode_string(s, off)
            out.append(b)
            off = off2
        pad = align_pad(off, 8)
        out.append(b"\x00" * pad + struct.pack("<7d", *t, *q))
        off += pad + 56
    return ENCAPSULATION_LE + b"".join(out)
