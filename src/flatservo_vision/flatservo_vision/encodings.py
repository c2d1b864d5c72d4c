"""Images as cameras send them -> what the detectors segment. No ROS imports.

Raw `sensor_msgs/Image` encodings (REP 104 / sensor_msgs/image_encodings.hpp names):
    rgb8, bgr8        3 bytes per pixel, used as they are (a zero-copy view; the hood detector swaps its
                      thresholds for bgr8 instead of the pixels)
    mono8             1 byte per pixel (grey: the marker detector; the hood detector needs colour)
    yuv422_yuy2       2 bytes per pixel, Y0 U Y1 V (most USB/UVC cameras): converted to rgb8
    yuv422            2 bytes per pixel, U Y0 V Y1 (UYVY; what ROS calls "yuv422"): converted to rgb8
`sensor_msgs/CompressedImage` as image_transport's `compressed` plugin writes it on `<image>/compressed`:
format "<raw encoding>; jpeg compressed bgr8" (or "... png compressed ..."; a bare "jpeg" / "png" is
accepted as older drivers send it); the payload is decoded with OpenCV (cv2.imdecode) to bgr8 or, for a
grey JPEG/PNG, mono8.

`colour_image(img, encoding)` -> (H x W x 3 array, "rgb8" | "bgr8"); `grey_image(img, encoding)` -> H x W.
`encode_compressed(pixels, encoding, quality)` -> (format, bytes): what the camera node publishes.
"""
from __future__ import annotations

import cv2
import numpy as np

BYTES_PER_PIXEL = {"rgb8": 3, "bgr8": 3, "mono8": 1, "yuv422_yuy2": 2, "yuv422": 2}
"""The raw encodings the detectors accept, and their bytes per pixel (a row is width * this, or more)."""
_YUV_TO_RGB = {"yuv422_yuy2": cv2.COLOR_YUV2RGB_YUY2, "yuv422": cv2.COLOR_YUV2RGB_UYVY}
COMPRESSED_FORMATS = ("jpeg", "png")


class EncodingError(ValueError):
    """An image whose encoding or compressed payload cannot be used (the detector counts it as `encoding`)."""


def colour_image(img: np.ndarray, encoding: str) -> tuple[np.ndarray, str]:
    """A 3-channel view or conversion of an image of `encoding`, and its channel order ("rgb8" | "bgr8")."""
    if encoding in ("rgb8", "bgr8"):
        return img, encoding
    if encoding in _YUV_TO_RGB:
        return cv2.cvtColor(np.ascontiguousarray(img), _YUV_TO_RGB[encoding]), "rgb8"
    if encoding == "mono8":
        raise EncodingError("a mono8 image has no colour (the hood detector segments colour; use a colour encoding "
                            "or the marker target)")
    raise EncodingError(f"unsupported encoding {encoding!r} (supported: {', '.join(BYTES_PER_PIXEL)})")


def grey_image(img: np.ndarray, encoding: str) -> np.ndarray:
    """The luminance of an image of `encoding` (H x W uint8; a view for mono8)."""
    if encoding == "mono8":
        return img
    if encoding == "rgb8":
        return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    if encoding == "bgr8":
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if encoding in _YUV_TO_RGB:  # Y is every other byte: YUY2 the even ones, UYVY the odd ones
        return np.ascontiguousarray(img[:, :, 0] if encoding == "yuv422_yuy2" else img[:, :, 1])
    raise EncodingError(f"unsupported encoding {encoding!r} (supported: {', '.join(BYTES_PER_PIXEL)})")


def compressed_kind(fmt: str) -> str:
    """'jpeg' or 'png' from a CompressedImage format ("rgb8; jpeg compressed bgr8", "jpeg", "png", ...)."""
    text = fmt.lower()
    for kind in COMPRESSED_FORMATS:
        if kind in text or (kind == "jpeg" and "jpg" in text):
            return kind
    raise EncodingError(f"unsupported compressed format {fmt!r} (supported: jpeg, png)")


def decode_compressed(fmt: str, data) -> tuple[np.ndarray, str]:
    """A CompressedImage's payload -> (pixels, "bgr8" | "mono8"). EncodingError for an unknown format or a
    payload OpenCV cannot decode (truncated, not an image)."""
    compressed_kind(fmt)
    buf = np.frombuffer(data, dtype=np.uint8)
    if buf.size == 0:
        raise EncodingError("empty compressed image")
    img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise EncodingError(f"compressed image ({fmt}, {buf.size} bytes) could not be decoded")
    if img.dtype != np.uint8:
        raise EncodingError(f"compressed image of {img.dtype} pixels (8-bit only)")
    if img.ndim == 2:
        return img, "mono8"
    if img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR), "bgr8"
    return img, "bgr8"


def encode_compressed(pixels: np.ndarray, encoding: str, kind: str = "jpeg", quality: int = 90) -> tuple[str, bytes]:
    """(format, payload) of a CompressedImage as image_transport's compressed plugin makes it: the payload
    in bgr8 (or mono8) order, format "<encoding>; jpeg compressed bgr8". quality: JPEG 1..100; PNG ignores it
    (level 1: fast)."""
    if kind not in COMPRESSED_FORMATS:
        raise EncodingError(f"unsupported compressed format {kind!r} (supported: jpeg, png)")
    if encoding == "rgb8":
        src, out = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR), "bgr8"
    elif encoding in ("bgr8", "mono8"):
        src, out = pixels, encoding
    else:
        raise EncodingError(f"cannot compress {encoding!r} images (rgb8, bgr8 or mono8)")
    if kind == "jpeg":
        if not 1 <= int(quality) <= 100:
            raise EncodingError(f"JPEG quality must be in 1..100, got {quality}")
        ok, buf = cv2.imencode(".jpg", src, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    else:
        ok, buf = cv2.imencode(".png", src, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise EncodingError(f"OpenCV could not encode the image as {kind}")
    return f"{encoding}; {kind} compressed {out}", buf.tobytes()
