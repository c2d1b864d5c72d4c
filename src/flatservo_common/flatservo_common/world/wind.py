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

from flatservo_common.jit import kernel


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


@kernel
def gust_next(gx, gy, gz, a, b, sx, sy, sz, n0, n1, n2):
    """One step of the gusts' Gauss-Markov process: g' = a g + sigma b n per axis (module docstring)."""
    return a * gx + sx * b * n0, a * gy + sy * b * n1, a * gz + sz * b * n2


@kernel
def drag_force(k_drag, wx, wy, wz, vx, vy, vz):
    """Quadratic drag [N] of the air's velocity w relative to the airframe's v: k_drag |w - v| (w - v),
    k_drag = rho CdA / 2."""
    rx, ry, rz = wx - vx, wy - vy, wz - vz
    k = k_drag * math.sqrt(rx * rx + ry * ry + rz * rz)
    return k * rx, k * ry, k * rz


class Wind:
    """The wind of one run: its gusts' state and their seeded normal draws (one row of three a plant step, drawn
    from PCG64 in blocks of 4096 rows). `step`/`force` go one plant step at a time; the plant's compiled
    integrator (flatservo_sim.plant_kernels.rk4_wind_steps) runs the same kernels over `normals(k)`."""

    BLOCK = 4096

    def __init__(self, params: WindParams, seed: int = 0):
        self.p = params
        self.rng = np.random.Generator(np.random.PCG64(seed))
        speed = math.hypot(*params.mean)
        sh = params.sigma_h if params.sigma_h is not None else 0.2 * speed
        sw = params.sigma_w if params.sigma_w is not None else sh / 2
        self.sigma = (float(sh), float(sh), float(sw)) if params.gusts else (0.0, 0.0, 0.0)
        self.mean = tuple(float(m) for m in params.mean)  # [m/s], as the plant's kernel takes it
        self.gust = (0.0, 0.0, 0.0)
        self.k_drag = 0.5 * params.rho * params.cda
        self._dt = None
        self._ab = (0.0, 0.0)
        self._block = np.zeros((0, 3))
        self._i = 0

    def normals(self, k: int) -> np.ndarray:
        """The next k rows of the gusts' normal draws, (k, 3), the same stream whatever the k's."""
        rows = []
        while k > 0:
            if self._i == len(self._block):  # draw in blocks: one numpy call per 4096 steps
                self._block, self._i = self.rng.standard_normal((self.BLOCK, 3)), 0
            take = min(k, len(self._block) - self._i)
            rows.append(self._block[self._i:self._i + take])
            self._i += take
            k -= take
        return rows[0] if len(rows) == 1 else np.concatenate(rows) if rows else np.zeros((0, 3))

    def coefficients(self, dt: float) -> tuple[float, float]:
        """(a, b) of the gust process for a step dt: a = exp(-dt / tau), b = sqrt(1 - a^2); (0, 0) without gusts."""
        if not self.p.gusts:
            return 0.0, 0.0
        if dt != self._dt:
            a = math.exp(-dt / self.p.tau)
            self._dt, self._ab = dt, (a, math.sqrt(1 - a * a))
        return self._ab

    @property
    def active(self) -> bool:
        """False with no mean wind and no gusts: then no aerodynamic force at all, as in the
        paper's zero-drag model (K1..K6 = 0). With wind, the drag of the relative air velocity
        (which includes the quadrotor's own motion) applies."""
        return any(s > 0 for s in self.sigma) or any(abs(m) > 0 for m in self.p.mean)

    def step(self, dt: float) -> tuple:
        """Advance the gust process by dt; return the wind velocity [m/s]."""
        if self.p.gusts:
            a, b = self.coefficients(dt)
            n = self.normals(1)[0]
            self.gust = gust_next(*self.gust, a, b, *self.sigma, float(n[0]), float(n[1]), float(n[2]))
        m = self.mean
        return m[0] + self.gust[0], m[1] + self.gust[1], m[2] + self.gust[2]

    def force(self, wind_velocity, body_velocity) -> tuple:
        """Drag force [N] of the relative air velocity on the airframe."""
        return drag_force(self.k_drag, *(float(w) for w in wind_velocity), *(float(v) for v in body_velocity))
