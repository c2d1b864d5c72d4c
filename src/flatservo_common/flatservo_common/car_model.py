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
