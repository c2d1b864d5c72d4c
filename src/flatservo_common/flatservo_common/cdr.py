"""The generic pieces of hand-written CDR (XCDR1 little-endian, what rmw_fastrtps_cpp writes), shared by the
image codecs (image_cdr) and the message codecs (msg_cdr). No ROS imports.

Alignment is relative to the byte after the 4-byte encapsulation header; a string is a uint32 length
(including the trailing NUL), the bytes, NUL.
"""
from __future__ import annotations

import struct

ENCAPSULATION_LE = b"\x00\x01\x00\x00"


class CdrError(ValueError):
    pass


def align_pad(n: int, align: int) -> int:
    return (-n) % align


def encode_string(s: str, offset: int) -> tuple[bytes, int]:
    b = s.encode() + b"\x00"
    pre = b"\x00" * align_pad(offset, 4)
    out = pre + struct.pack("<I", len(b)) + b
    return out, offset + len(out)


def read_string(body, off: int) -> tuple[str, int]:
    """A CDR string at body offset `off` (4-aligned length with the NUL, the bytes): (text, offset after)."""
    off += align_pad(off, 4)
    (n,) = struct.unpack_from("<I", body, off)
    off += 4
    if n == 0 or off + n > len(body):
        raise CdrError("string length out of range")
    return bytes(body[off:off + n - 1]).decode(), off + n


def skip_string(body, off: int) -> int:
    off += align_pad(off, 4)
    (n,) = struct.unpack_from("<I", body, off)
    if n == 0 or off + 4 + n > len(body):
        raise CdrError("string length out of range")
    return off + 4 + n


def header_stamp_ns(buf) -> int:
    """Stamp [ns] of CDR bytes of any message that starts with a std_msgs/Header (or is a
    rosgraph_msgs/Clock): the first 8 bytes after the encapsulation header. Lets raw
    subscribers look at a stamp without deserialising the message."""
    if len(buf) < 12 or buf[0] != 0 or buf[1] not in (0, 1):
        raise CdrError("not a CDR message with a header stamp")
    sec, nanosec = struct.unpack_from("<iI" if buf[1] == 1 else ">iI", buf, 4)
    return sec * 1_000_000_000 + nanosec
