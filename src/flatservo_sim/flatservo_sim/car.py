"""The target car: kinematic model eq. 36 driven by wheel speeds (eq. 37 / eq. 38). No ROS.

(x_v, y_v) is the middle of the driving (rear) axle, theta_v the heading (world ENU).
eq. 36 with r the wheel DIAMETER (as the paper states):  v_v = r/4 (w1 + w2),
omega_v = r/(2R) (w2 - w1), i.e. the usual differential drive with wheel radius r/2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .profiles import WheelProfile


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


@dataclass
class Car:
    """eq. 36 integrated with RK4 at a fixed internal step (default 5 ms), on demand."""

    wheels: WheelProfile
    geometry: CarGeometry = field(default_factory=CarGeometry)
    pose: tuple = (0.0, 0.0, 0.0)
    t: float = 0.0
    dt: float = 0.005

    def velocities(self, t: float) -> tuple[float, float]:
        """eq. 36: (v_v, omega_v) from the wheel speeds at t (r is a diameter)."""
        w1, w2 = self.wheels(t)
        g = self.geometry
        return g.r / 4.0 * (w1 + w2), g.r / (2.0 * g.R) * (w2 - w1)

    def _f(self, t, th):
        v, w = self.velocities(t)
        return v * math.cos(th), v * math.sin(th), w

    def advance_to(self, t_end: float) -> tuple:
        x, y, th = self.pose
        t = self.t
        while t < t_end - 1e-12:
            h = min(self.dt, t_end - t)
            a = self._f(t, th)
            b = self._f(t + h / 2, th + h / 2 * a[2])
            c = self._f(t + h / 2, th + h / 2 * b[2])
            d = self._f(t + h, th + h * c[2])
            x += h / 6 * (a[0] + 2 * b[0] + 2 * c[0] + d[0])
            y += h / 6 * (a[1] + 2 * b[1] + 2 * c[1] + d[1])
            th += h / 6 * (a[2] + 2 * b[2] + 2 * c[2] + d[2])
            t += h
        self.pose, self.t = (x, y, th), t_end
        return self.pose

    def hood_point(self) -> tuple[float, float, float]:
        """World coordinates of P, the centre of the hood."""
        x, y, th = self.pose
        d = self.geometry.hood_offset
        return x + d * math.cos(th), y + d * math.sin(th), self.geometry.hood_height
