"""Renderer + detector as one measurement function (in-process parity with the camera and
detector nodes: the same libraries, without the middleware). No ROS imports."""
from __future__ import annotations

import math

from .camera import PinholeCamera
from flatservo_common.car_model import CarGeometry
from .detector import HoodDetector, make_detector
from .scene import RenderParams, SceneRenderer


class RenderedMeasurement:
    """Callable (t, quad_pose, car_pose) -> detected (u, v, blob area [px]) of P, NaN when not visible.

    Counts frames by detector status in `.status_counts`.
    """

    def __init__(self, camera: PinholeCamera, car: CarGeometry, params: RenderParams | None = None,
                 detector: HoodDetector | None = None, occluders=(), target=None):
        """target: what marks P (car_model.TargetSpec: the orange hood by default, or an AprilTag, with the
        detector of its kind unless `detector` is given)."""
        self.renderer = SceneRenderer(camera, car, params or RenderParams(), occluders, target)
        t = self.renderer.target
        self.detector = detector or make_detector(t.kind, t.marker_id)
        self.status_counts = {}

    def __call__(self, t, quad_pose, car_pose):
        img = self.renderer.render(quad_pose, car_pose)
        det = self.detector.detect(img, self.renderer.p.encoding)
        self.status_counts[det.status] = self.status_counts.get(det.status, 0) + 1
        if not det.visible:
            return math.nan, math.nan, math.nan
        return det.u, det.v, det.area_px
