"""Renderer + detector as one measurement function (in-process parity with the camera and
detector nodes: the same libraries, without the middleware). No ROS imports."""
from __future__ import annotations

import math

from .camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry
from .detector import HoodDetector, make_detector, select_hood
from .identity import SINGLE, STATUS_CODES, TargetLock, make_selector
from .scene import RenderParams, SceneRenderer


class RenderedMeasurement:
    """Callable (t, quad_pose, car_pose[, traffic poses]) -> detected (u, v, blob area [px], lock code) of P,
    NaN when not visible (or, among look-alikes, when the lock selects none).

    With look-alike traffic and the hood target, every hood blob is a candidate and `lock`
    (identity.TargetLock, acquiring at `acquire_at`, the expected image point) selects the target's, as the
    detector node does; a marker target is told from the look-alikes by its tag id. Counts frames by
    detector status in `.status_counts`.
    """

    def __init__(self, camera: PinholeCamera, car: CarGeometry, params: RenderParams | None = None,
                 detector: HoodDetector | None = None, occluders=(), target=None, traffic_marker_ids=(),
                 lock: TargetLock | None = None, acquire_at=None):  # lock: any identity selector
        """target: what marks P (car_model.TargetSpec: the orange hood by default, or an AprilTag, with the
        detector of its kind unless `detector` is given); traffic_marker_ids: the tags of the look-alikes."""
        self.renderer = SceneRenderer(camera, car, params or RenderParams(), occluders, target, traffic_marker_ids)
        t = self.renderer.target
        self.detector = detector or make_detector(t.kind, t.marker_id)
        self.lock = lock if t.kind == "hood" else None
        self.acquire_at = tuple(acquire_at) if acquire_at is not None else (camera.cx, camera.cy)
        self.status_counts = {}

    @classmethod
    def for_scenario(cls, scenario, camera: PinholeCamera, car: CarGeometry, params: RenderParams | None = None,
                     acquire_at=None, identity: str = "lock"):
        """The scenario's scene: its occluders, target and look-alike traffic, and the candidates' selector of
        `identity` (identity.DETECTOR_MODES: a selector for a hood target, traffic or not, and for a marker with
        look-alikes; `single`: the one-car detector)."""
        return cls(camera, car, params, occluders=scenario.occluders, target=scenario.target,
                   traffic_marker_ids=scenario.traffic_marker_ids(),
                   lock=(make_selector(identity) if identity != SINGLE and (scenario.traffic or scenario.target.kind == "hood")
                         else None), acquire_at=acquire_at)

    def __call__(self, t, quad_pose, car_pose, traffic=()):
        img = self.renderer.render(quad_pose, car_pose, traffic)
        enc = self.renderer.p.encoding
        if self.lock is not None:
            cands, sel = select_hood(self.lock, img, enc, self.detector, t, self.acquire_at)
            status = "visible" if sel.index is not None else sel.status
            self.status_counts[status] = self.status_counts.get(status, 0) + 1
            code = STATUS_CODES[sel.status]
            if sel.index is None:
                return math.nan, math.nan, math.nan, code
            c = cands[sel.index]
            return c.u, c.v, c.area, code
        det = self.detector.detect(img, enc)
        self.status_counts[det.status] = self.status_counts.get(det.status, 0) + 1
        if not det.visible:
            return math.nan, math.nan, math.nan
        return det.u, det.v, det.area_px
