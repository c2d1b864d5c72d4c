"""Images as cameras send them (flatservo_vision.encodings, image_cdr's CompressedImage): every accepted
raw encoding gives the hood detector the same point; JPEG / PNG round trips; the hand-written
CompressedImage CDR against rclpy's typesupport; malformed input is a named error, never a crash."""
import math

import cv2
import numpy as np
import pytest

from flatservo_common.cdr import CdrError
from flatservo_common.image_cdr import decode_compressed_image, encode_compressed_image
from flatservo_vision.camera import PinholeCamera
from flatservo_vision.detector import HoodDetector, ImageError, image_from_fields
from flatservo_vision.encodings import EncodingError, colour_image, compressed_kind, decode_compressed, encode_compressed, grey_image
from flatservo_vision.scene import RenderParams, SceneRenderer

NS = 1_000_000_000


@pytest.fixture(scope="module")
def frame():
    """A rendered frame (rgb8) with the hood in view, and the exact projection of P."""
    from flatservo_common.world.car_model import CarGeometry

    cam = PinholeCamera()
    r = SceneRenderer(cam, params=RenderParams(encoding="rgb8", noise_sigma=2.0, seed=3))
    quad, car = (0.4, -0.3, 5.0, 0.2), (0.0, 0.0, 0.1)
    u, v, _ = cam.project(CarGeometry().hood_point(car), quad)
    return np.array(r.render(quad, car), dtype=np.uint8).reshape(cam.height, cam.width, 3), (u, v)


def _yuy2(rgb):
    """rgb8 -> yuv422_yuy2 bytes (Y0 U Y1 V) as a UVC camera sends them (BT.601, OpenCV's coefficients)."""
    yuv = cv2.cvtColor(rgb, cv2.COLOR_RGB2YUV).astype(np.int32)
    y, u, v = yuv[..., 0], yuv[..., 1], yuv[..., 2]
    uu = (u[:, 0::2] + u[:, 1::2] + 1) // 2
    vv = (v[:, 0::2] + v[:, 1::2] + 1) // 2
    out = np.empty((rgb.shape[0], rgb.shape[1], 2), np.uint8)
    out[:, 0::2, 0], out[:, 1::2, 0] = y[:, 0::2], y[:, 1::2]
    out[:, 0::2, 1], out[:, 1::2, 1] = uu, vv
    return out


def test_every_raw_encoding_gives_the_same_hood_point(frame):
    rgb, (u, v) = frame
    det = HoodDetector()
    ref = det.detect(rgb, "rgb8")
    assert ref.visible and math.hypot(ref.u - u, ref.v - v) < 0.5, (ref, u, v)
    bgr = det.detect(np.ascontiguousarray(rgb[..., ::-1]), "bgr8")
    assert (bgr.u, bgr.v, bgr.area_px) == (ref.u, ref.v, ref.area_px)
    yuy2 = _yuy2(rgb)
    h, w = rgb.shape[:2]
    img = image_from_fields(h, w, "yuv422_yuy2", w * 2, yuy2.tobytes())
    got = det.detect(img, "yuv422_yuy2")
    assert got.visible and math.hypot(got.u - ref.u, got.v - ref.v) < 0.3, (got, ref)  # chroma subsampled 2:1
    uyvy = np.empty_like(yuy2)  # U Y0 V Y1: the same samples, chroma first
    uyvy[:, :, 1], uyvy[:, :, 0] = yuy2[:, :, 0], yuy2[:, :, 1]
    got2 = det.detect(image_from_fields(h, w, "yuv422", w * 2, uyvy.tobytes()), "yuv422")
    assert (got2.u, got2.v) == (got.u, got.v)
    with pytest.raises(ImageError) as e:
        det.detect(grey_image(rgb, "rgb8"), "mono8")
    assert e.value.kind == "encoding" and "mono8" in str(e.value)
    with pytest.raises(ImageError) as e:
        image_from_fields(h, w, "bayer_rggb8", w, bytes(h * w))
    assert e.value.kind == "encoding" and "bayer_rggb8" in str(e.value)
    with pytest.raises(ImageError) as e:
        image_from_fields(h, w, "yuv422_yuy2", w, bytes(h * w))  # one byte a pixel: step too small
    assert e.value.kind == "step"


def test_grey_of_every_encoding():
    rgb = np.random.default_rng(1).integers(0, 256, (8, 12, 3), dtype=np.uint8)
    g = grey_image(rgb, "rgb8")
    assert np.array_equal(grey_image(np.ascontiguousarray(rgb[..., ::-1]), "bgr8"), g)
    assert grey_image(g, "mono8") is g
    yuy2 = _yuy2(rgb)
    assert np.abs(grey_image(yuy2, "yuv422_yuy2").astype(int) - g).max() <= 1
    with pytest.raises(EncodingError):
        colour_image(g, "rgba16")


@pytest.mark.parametrize("kind, quality, tol", [("jpeg", 90, 0.3), ("jpeg", 50, 0.6), ("png", 90, 0.0)])
def test_compressed_round_trip_keeps_the_hood_point(frame, kind, quality, tol):
    rgb, _ = frame
    det = HoodDetector()
    ref = det.detect(rgb, "rgb8")
    fmt, payload = encode_compressed(rgb, "rgb8", kind, quality)
    assert fmt == f"rgb8; {kind} compressed bgr8" and compressed_kind(fmt) == kind
    assert len(payload) < rgb.nbytes / (1 if kind == "png" else 8)  # (grey-level noise: PNG gains little)
    img, enc = decode_compressed(fmt, payload)
    assert enc == "bgr8" and img.shape == rgb.shape
    got = det.detect(img, enc)
    assert got.visible and math.hypot(got.u - ref.u, got.v - ref.v) <= tol + 1e-12, (got, ref)
    grey_fmt, grey_payload = encode_compressed(grey_image(rgb, "rgb8"), "mono8", kind, quality)
    assert decode_compressed(grey_fmt, grey_payload)[1] == "mono8"
    for bare in ("jpeg", "png"):  # older drivers: the bare format name
        if bare == kind:
            assert decode_compressed(bare, payload)[1] == "bgr8"


def test_malformed_compressed_images_are_named_errors(frame):
    rgb, _ = frame
    fmt, payload = encode_compressed(rgb, "rgb8", "jpeg", 90)
    for bad_fmt, bad in ((fmt, payload[:200]), (fmt, b""), (fmt, b"\x00" * 500), ("rgb8; webp compressed", payload),
                         ("theora", payload)):
        with pytest.raises(EncodingError):
            decode_compressed(bad_fmt, bad)
    with pytest.raises(EncodingError):
        encode_compressed(rgb, "rgb8", "jpeg", 0)
    with pytest.raises(EncodingError):
        encode_compressed(rgb, "yuv422", "jpeg", 90)


def test_compressed_image_cdr_both_ways():
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import CompressedImage

    rng = np.random.default_rng(5)
    for frame_id, fmt, n in (("camera_optical_frame", "rgb8; jpeg compressed bgr8", 1001), ("c", "png", 0),
                             ("uav1/camera_optical_frame", "jpeg", 7)):
        data = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        stamp = int(rng.integers(0, 10**6)) * 5_000_000 + 123
        sec, nsec = divmod(stamp, NS)
        ours = encode_compressed_image(sec, nsec, frame_id, fmt, data)
        m = deserialize_message(ours, CompressedImage)
        assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.format, bytes(m.data)) == (sec, nsec, frame_id, fmt, data)
        theirs = serialize_message(m)
        assert 0 <= len(theirs) - len(ours) <= 12  # the same layout (rclpy appends up to 12 bytes, leaves padding unset)
        back = decode_compressed_image(theirs)
        assert (back.stamp_ns, back.frame_id, back.format, bytes(back.data)) == (stamp, frame_id, fmt, data)
    good = encode_compressed_image(1, 2, "f", "jpeg", b"abc")
    for bad in (good[:10], b"\x01\x00" + good[2:], good[:-2]):
        with pytest.raises(CdrError):
            decode_compressed_image(bad)
    with pytest.raises(CdrError):  # a string that is not UTF-8
        decode_compressed_image(good[:12] + b"\xff" + good[13:])


def test_the_video_shows_raw_and_compressed_frames_alike(frame):
    """bag.py video's camera panel (video._image_bgr) takes either stream of a bag, by the detector's path."""
    from flatservo_common.image_cdr import encode_image
    from flatservo_experiments.video import _image_bgr

    rgb, _ = frame
    h, w = rgb.shape[:2]
    raw = encode_image(3, 0, "camera_optical_frame", h, w, "rgb8", w * 3, rgb)
    fmt, payload = encode_compressed(rgb, "rgb8", "jpeg", 90)
    jpeg = encode_compressed_image(3, 0, "camera_optical_frame", fmt, payload)
    a, b = _image_bgr(raw), _image_bgr(jpeg, compressed=True)
    assert np.array_equal(a, rgb[..., ::-1])
    assert b.shape == a.shape and np.abs(b.astype(int) - a).mean() < 3.0
    assert _image_bgr(jpeg[:40], compressed=True) is None and _image_bgr(raw, compressed=True) is None
