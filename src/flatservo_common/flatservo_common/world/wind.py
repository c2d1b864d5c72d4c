"""Wind: mean wind plus seeded gusts, turned into a drag force on the quadrotor. No ROS.

Gusts: on each axis a first-order Gauss-Markov process, i.e. the Dryden longitudinal
turbulence spectrum Phi(w) = sigma^2 2L/(pi V) / (1 + (L w / V)^2) with time constant
tau = L / V, discretised exactly:  g[k+1] = a g[k] + sigma sqrt(1 - a^2) n[k],  a = exp(-dt/tau),
n ~ N(0, 1) from numpy's PCG64 seeded generator. Stationary standard deviation is sigma.
Defaults (turbulence intensity 20 %, of the order of MIL-F-8785C's low-altitude light-to-moderate
turbulence): sigma_h = 0.2 |mean|, sigma_w = sigma_h / 2 vertically, tau = 2 s. No mean wind and
no explicit sigma means no gusts.

Force: quadratic drag on the velocity of the air relative to the airframe,
F = 0.5 rho CdA |w - v| (w - v), rho = 1.225 kg/m^3, CdA = 0.05 m^2 (a 450 mm frame seen
side-on, Cd ~ 1). At 5 m/s of relative wind that is 0.77 N, 0.5 m/s^2 on 1.5 kg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WindParams:
    mean: tuple = (0.0, 0.0, 0.0)  # m/s, world ENU (direction the air moves to)
    gusts: bool = False
    sigma_h: float | None = None  # m/s; None -> 0.2 |mean|
    sigma_w: float | None = None  # m/s; None -> sigma_h / 2
    tau: float = 2.0  # s
    rho: float = 1.225
    cda: float = 0.05

    @staticmethod
    def from_speed(speed: float, direction_deg: float = 0.0, gusts: bool = True) -> "WindParams":
        d = math.radians(direction_deg)
        return WindParams(mean=(speed * math.cos(d), speed * math.sin(d), 0.0), gusts=gusts)


class Wind:
    def __init__(self, params: WindParams, seed: int = 0):
        self.p = params
        self.rng = np.random.Generator(np.random.PCG64(seed))
        speed = math.hypot(*params.mean)
        sh = params.sigma_h if params.sigma_h is not None else 0.2 * speed
        sw = params.sigma_w if params.sigma_w is not None else sh / 2
        self.sigma = (sh, sh, sw) if params.gusts else (0.0, 0.0, 0.0)
        self.gust = [0.0, 0.0, 0.0]
        self._dt = None
        self._a = 0.0
        self._noise = iter(())

    def _normals(self):
        try:
            return next(self._noise)
        except StopIteration:  # draw in blocks: one numpy call per 4096 steps
            self._noise = iter(self.rng.standard_normal((4096, 3)).tolist())
            return next(self._noise)

    @property
    def active(self) -> bool:
        """False with no mean wind and no gusts: then no aerodynamic force at all, as in the
        paper's zero-drag model (K1..K6 = 0). With wind, the drag of the relative air velocity
        (which includes the quadrotor's own motion) applies."""
        return any(s > 0 for s in self.sigma) or any(abs(m) > 0 for m in self.p.mean)

    def step(self, dt: float) -> tuple:
        """Advance the gust process by dt; return the wind velocity [m/s]."""
        if self.p.gusts:
            if dt != self._dt:
                self._dt, self._a = dt, math.exp(-dt / self.p.tau)
            a = self._a
            b = math.sqrt(1 - a * a)
            n = self._normals()
            self.gust = [a * g + s * b * k for g, s, k in zip(self.gust, self.sigma, n)]
        m = self.p.mean
        return m[0] + self.gust[0], m[1] + self.gust[1], m[2] + self.gust[2]

    def force(self, wind_velocity, body_velocity) -> tuple:
        """Drag force [N] of the relative air velocity on the airframe."""
        rx = wind_velocity[0] - body_velocity[0]
        ry = wind_velocity[1] - body_velocity[1]
        rz = wind_velocity[2] - body_velocity[2]
        k = 0.5 * self.p.rho * self.p.cda * math.sqrt(rx * rx + ry * ry + rz * rz)
        return k * rx, k * ry, k * rz
