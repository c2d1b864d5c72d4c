"""Renderer and hood detector: accuracy against the exact projection, status, bad input."""
import math

import numpy as np
import pytest

from flatservo_vision.accuracy import measure, random_views
from flatservo_vision.camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry
from flatservo_vision.detector import NOT_VISIBLE, PARTIAL, VISIBLE, HoodDetector, ImageError, image_from_fields
from flatservo_vision.scene import RenderParams, SceneRenderer

CAM, CAR = PinholeCamera(), CarGeometry()


@pytest.fixture(scope="module")
def renderer():
    return SceneRenderer(CAM, CAR, RenderParams(seed=3))


def hood_point(car):
    return CAR.hood_point(car)


def test_centroid_matches_exact_projection_over_1000_random_poses(renderer):
    m = measure(renderer, HoodDetector(), 1000, seed=11)
    assert m["n"] == 1000 and m["all_visible"], m["statuses"]
    assert m["median_px"] <= 0.3 and m["max_px"] <= 1.5, m


def test_with_noise_and_blur_the_detector_still_finds_the_hood():
    r = SceneRenderer(CAM, CAR, RenderParams(noise_sigma=8.0, motion_blur_px=3, seed=5))
    det = HoodDetector()
    errs = []
    for pose, car, P in random_views(r, 60, seed=2):
        d = det.detect(r.render(pose, car))
        assert d.visible
        u, v, _ = CAM.project(P, pose)
        errs.append(math.hypot(d.u - u, d.v - v))
    assert np.median(errs) < 2.0  # blur along u shifts the centroid by at most half the kernel


def test_status_partial_and_not_visible(renderer):
    det = HoodDetector()
    car = (0.0, 0.0, 0.0)
    P = hood_point(car)
    # hood straddling the right border of the image
    u_off = (CAM.width - CAM.cx) * (5.0 - 0.9) / CAM.fx
    d = det.detect(renderer.render((P[0] - u_off, P[1], 5.0, 0.0), car))
    assert d.status == PARTIAL and d.area_px > 0
    # hood far outside the view
    d = det.detect(renderer.render((P[0] + 30, P[1], 5.0, 0.0), car))
    assert d.status == NOT_VISIBLE and math.isnan(d.u)
    # fully in view
    assert det.detect(renderer.render((P[0] - 1.0, P[1], 5.0, 0.0), car)).status == VISIBLE


def test_encodings(renderer):
    car = (0.0, 0.0, 0.5)
    pose = (0.4, 0.5, 5.0, 0.5)
    rgb = renderer.render(pose, car)
    bgr = SceneRenderer(CAM, CAR, RenderParams(seed=3, encoding="bgr8")).render(pose, car)
    mono = SceneRenderer(CAM, CAR, RenderParams(seed=3, encoding="mono8")).render(pose, car)
    assert rgb.shape == (480, 640, 3) and np.array_equal(bgr, rgb[..., ::-1]) and mono.shape == (480, 640)
    det = HoodDetector()
    a, b = det.detect(rgb, "rgb8"), det.detect(bgr, "bgr8")
    assert a.visible and (a.u, a.v) == (b.u, b.v)
    with pytest.raises(ImageError, match="mono8"):
        det.detect(mono, "mono8")
    with pytest.raises(ValueError, match="encoding"):
        RenderParams(encoding="yuv422")


def test_render_is_deterministic_for_a_seed():
    a = SceneRenderer(CAM, CAR, RenderParams(seed=1, noise_sigma=4)).render((1, 2, 5, 0.3), (0, 0, 0))
    b = SceneRenderer(CAM, CAR, RenderParams(seed=1, noise_sigma=4)).render((1, 2, 5, 0.3), (0, 0, 0))
    c = SceneRenderer(CAM, CAR, RenderParams(seed=2, noise_sigma=4)).render((1, 2, 5, 0.3), (0, 0, 0))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_image_fields_validation_and_padded_rows(renderer):
    img = renderer.render((0.4, 0.5, 5.0, 0.5), (0.0, 0.0, 0.5))
    h, w = img.shape[:2]
    padded = np.zeros((h, w * 3 + 16), np.uint8)
    padded[:, : w * 3] = img.reshape(h, -1)
    view = image_from_fields(h, w, "rgb8", w * 3 + 16, padded.tobytes())
    assert np.array_equal(view, img)
    assert HoodDetector().detect(view).u == HoodDetector().detect(img).u
    for args, needle in [((h, w, "bayer_rggb8", w * 3, b""), "unsupported encoding"),
                         ((0, w, "rgb8", w * 3, b""), "zero-size"),
                         ((h, w, "rgb8", w * 3 - 1, bytes(h * (w * 3 - 1))), "step"),
                         ((h, w, "rgb8", w * 3, bytes(10)), "data length")]:
        with pytest.raises(ImageError, match=needle):
            image_from_fields(*args)
