"""Geometry of the target car, shared by the plant (eq. 36), the renderer and the evaluation.
No ROS imports."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CarGeometry:
    """Geometry of the differential-drive car of Fig. 4 (documented in docs/conventions.md).

    r: wheel diameter [m] (eq. 36); R: distance between the driving wheels [m].
    r = 0.3 m and R = 1.5 m give about 3 m/s with eq. 38's 20-40 rad/s wheel speeds.
    Body: 4.2 m x 1.8 m, the driving axle at mid-length (rear_overhang = 2.1 m), so the car's
    reference point (x_v, y_v) is the middle of the body.
    Hood: from 0.607 m to 1.607 m ahead of the axle, 1.4 m wide, at height 0.9 m; its centre P
    is L_P = 1.107 m ahead of (x_v, y_v). With the default desired image (u* = c_u + 108 px,
    x* = 0.27) at the nominal 5 m altitude (depth 4.1 m), x* Z = L_P: the desired image puts the
    camera exactly above (x_v, y_v), so the generator's virtual robot reproduces the car's own
    motion (x_v, y_v, theta_v) (Sec. 4.1's claim) instead of trailing P at another distance.
    """

    r: float = 0.3
    R: float = 1.5
    length: float = 4.2
    width: float = 1.8
    rear_overhang: float = 2.1
    hood_start: float = 0.607
    hood_end: float = 1.607
    hood_width: float = 1.4
    hood_height: float = 0.9
    roof_height: float = 1.45

    @property
    def hood_offset(self) -> float:
        """Distance of P (hood centre) ahead of (x_v, y_v)."""
        return 0.5 * (self.hood_start + self.hood_end)

    @property
    def hood_area(self) -> float:
        """Area of the hood rectangle [m^2] (what the detector's blob area is checked against)."""
        return (self.hood_end - self.hood_start) * self.hood_width

    def hood_point(self, pose) -> tuple[float, float, float]:
        """World coordinates of P, the hood centre, for the car pose (x_v, y_v, theta_v)."""
        x, y, th = pose
        return x + self.hood_offset * math.cos(th), y + self.hood_offset * math.sin(th), self.hood_height

    def body_to_world(self, pose, pts_body: np.ndarray) -> np.ndarray:
        """(N,2) points in the car frame (x forward from the rear axle, y left) -> world XY."""
        x, y, th = pose
        c, s = math.cos(th), math.sin(th)
        p = np.asarray(pts_body, dtype=float)
        return np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]], axis=1)

    def hood_corners(self, pose) -> np.ndarray:
        """(4,3) world corners of the hood rectangle."""
        hw = self.hood_width / 2
        xy = self.body_to_world(pose, np.array([[self.hood_start, -hw], [self.hood_end, -hw],
                                                [self.hood_end, hw], [self.hood_start, hw]]))
        return np.column_stack([xy, np.full(4, self.hood_height)])


TARGET_KINDS = ("hood", "marker")
MARKER_ID_MAX = 586  # AprilTag 36h11 has 587 codes (cv2.aruco.DICT_APRILTAG_36h11)
MARKER_SIZE_MAX_M = 0.8  # the tag and its one-cell white quiet zone (10/8 of the tag) fit the 1.0 m long hood


@dataclass(frozen=True)
class TargetSpec:
    """What marks the target car's point P (the hood centre) for the camera.

    kind "hood": the orange hood (HOOD_RGB), found by colour (flatservo_vision.detector.HoodDetector).
    kind "marker": an AprilTag 36h11 of id `marker_id` and side `size_m` [m] (the black square; a white quiet
    zone of one cell around it) lying on the hood, centred on P and aligned with the car (the tag's top edge
    towards the car's front), the hood painted the body's colour: P is the tag's centre, so the point the
    paper tracks, the desired image and the controller are those of the hood
    (flatservo_vision.detector.MarkerDetector). The scenario key `target:` sets it."""

    kind: str = "hood"
    marker_id: int = 0
    size_m: float = 0.6

    def __post_init__(self):
        if self.kind not in TARGET_KINDS:
            raise ValueError(f"target kind must be one of {', '.join(TARGET_KINDS)}, got {self.kind!r}")
        if isinstance(self.marker_id, bool) or not isinstance(self.marker_id, int) or not 0 <= self.marker_id <= MARKER_ID_MAX:
            raise ValueError(f"marker id must be an integer in 0..{MARKER_ID_MAX} (AprilTag 36h11), got {self.marker_id!r}")
        if not (math.isfinite(self.size_m) and 0.1 <= self.size_m <= MARKER_SIZE_MAX_M):
            raise ValueError(f"marker size_m must be in [0.1, {MARKER_SIZE_MAX_M}] m (it lies on the 1.0 m hood with its "
                             f"quiet zone), got {self.size_m!r}")

    def look_alike_id(self, i: int) -> int:
        """The tag of look-alike car i (a marker target's twins carry other tags): the target's id + 1 + i, mod 587."""
        return (self.marker_id + 1 + int(i)) % (MARKER_ID_MAX + 1)

    def area_m2(self, geom: "CarGeometry") -> float:
        """The area [m^2] whose image the detector reports as its blob area: the hood's, or the tag's square."""
        return geom.hood_area if self.kind == "hood" else self.size_m ** 2

    def corners(self, geom: "CarGeometry", pose, side_m: float | None = None) -> np.ndarray:
        """(4, 3) world corners of the tag (its black square; side_m: a concentric square of that side, e.g.
        the quiet zone's) in the order the AprilTag detector reports them (top-left, top-right, bottom-right,
        bottom-left of the tag image; top = the car's front)."""
        h = (self.size_m if side_m is None else side_m) / 2
        c = geom.hood_offset
        # tag image: x right, y down; on the car (seen from above, front up): right = -y_car, down = -x_car
        body = np.array([[c + h, h], [c + h, -h], [c - h, -h], [c - h, h]])
        return np.column_stack([geom.body_to_world(pose, body), np.full(4, geom.hood_height)])
