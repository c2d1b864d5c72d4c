"""The target car's motion: eq. 36 driven by wheel speeds (eq. 37 / eq. 38), integrated. No ROS.

Shared by the plant (flatservo_sim.car re-exports it), the scenario checks (plausibility.py) and the
world generator (generate.py): one integrator of the car for all of them.

(x_v, y_v) is the middle of the driving axle, theta_v the heading (world ENU).
eq. 36 with r the wheel DIAMETER (as the paper states):  v_v = r/4 (w1 + w2),
omega_v = r/(2R) (w2 - w1), i.e. the usual differential drive with wheel radius r/2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .car_model import CarGeometry
from .profiles import WheelProfile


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
        return self.geometry.hood_point(self.pose)
