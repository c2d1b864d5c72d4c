"""Quadrotor plant: eq. 1 (dynamics) with the rotor mapping eq. 2. No ROS imports.

State vector (12), ordered as eq. 1:
    s = (x, y, z, theta, phi, psi, x_dot, y_dot, z_dot, theta_dot, phi_dot, psi_dot)
theta = pitch, phi = roll, psi = yaw (ZYX Euler, R = Rz(psi) Ry(theta) Rx(phi)); world ENU.
Inputs u = (u1, u2, u3, u4): u1 mass-normalised total thrust [m/s^2], u2..u4 the Euler
accelerations of eq. 1 [rad/s^2]. The real actuators are the rotor thrusts T1..T4 (eq. 2);
the plant converts u -> T, clips each T to [T_min, T_max] (saturation is counted) and applies
the u that the clipped thrusts produce.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


import numpy as np

from flatservo_common.kinematics import QuadState
from flatservo_common.world.vehicle import QuadrotorParams

from .plant_kernels import rk4_steps, rk4_wind_steps

_NO_DRAWS = np.zeros((0, 3))


@dataclass
class SaturationStats:
    steps: int = 0
    saturated_steps: int = 0

    @property
    def fraction(self) -> float:
        return self.saturated_steps / self.steps if self.steps else 0.0


@dataclass
class Quadrotor:
    """eq. 1 integrated with fixed-step RK4 (default 1 kHz); inputs held over a step. The state is a plain list in
    eq. 1's order; params are read once (a changed params object needs a new Quadrotor)."""

    params: QuadrotorParams = field(default_factory=QuadrotorParams)
    state: list = field(default_factory=lambda: [0.0] * 12)
    ground: bool = True  # z >= 0 contact (only matters for take-off from the ground)

    def __post_init__(self) -> None:
        self._mix = self.params.mixer()
        self._mix_rows = [tuple(float(a) for a in row) for row in self._mix]
        self.sat = SaturationStats()
        self.last_thrusts = (0.0,) * 4
        self.last_u = (0.0,) * 4
        self._realised = None  # (command object, realisable result) of the held command
        self._c = None  # plant_kernels' drag coefficients (_coefficients)

    # ---- eq. 2 --------------------------------------------------------------------------
    def realisable(self, u) -> tuple[tuple, tuple, bool]:
        """Clip the thrusts for u to the rotor limits; return (u_applied, T, saturated).
        The last result is reused while the same command object is applied (zero-order hold)."""
        if self._realised is not None and self._realised[0] is u:
            return self._realised[1]
        result = self._realise(u)
        self._realised = (u, result)
        return result

    def _realise(self, u) -> tuple[tuple, tuple, bool]:
        lo, hi = self.params.thrust_min, self.params.thrust_max
        T = self.params.thrusts_for(u)
        Tc = tuple(lo if x < lo else hi if x > hi else x for x in T)
        if Tc == T:
            return tuple(float(a) for a in u), T, False
        ua = tuple(sum(m * x for m, x in zip(row, Tc)) for row in self._mix_rows)
        return ua, Tc, True

    # ---- eq. 1 --------------------------------------------------------------------------
    def derivative(self, s, u, force) -> list:
        """eq. 1 right-hand side, plus an external force (wind) [N] in world axes.

        Reference implementation; `step` integrates the same equations with the compiled unrolled RK4
        (plant_kernels), operation for operation as `step_reference` on this.
        """
        p = self.params
        m = p.mass
        K1, K2, K3, K4, K5, K6 = p.drag
        I1, I2, I3 = p.inertia
        _, _, _, th, ph, ps, vx, vy, vz, wth, wph, wps = s
        u1, u2, u3, u4 = u
        cth, sth = math.cos(th), math.sin(th)
        cph, sph = math.cos(ph), math.sin(ph)
        cps, sps = math.cos(ps), math.sin(ps)
        return [
            vx, vy, vz, wth, wph, wps,
            u1 * (cps * sth * cph + sps * sph) - K1 * vx / m + force[0] / m,
            u1 * (sps * sth * cph - cps * sph) - K2 * vy / m + force[1] / m,
            u1 * (cth * cph) - p.g - K3 * vz / m + force[2] / m,
            u2 - p.arm * K4 * wth / I1,
            u3 - p.arm * K5 * wph / I2,
            u4 - K6 * wps / I3,
        ]

    def _apply(self, u, steps: int) -> tuple:
        """The rotor-limited u for the next `steps` steps (eq. 2), with the saturation bookkeeping."""
        ua, T, saturated = self.realisable(u)
        self.last_u, self.last_thrusts = ua, T
        self.sat.steps += steps
        if saturated:
            self.sat.saturated_steps += steps
        return ua  # floats (_realise)

    def _coefficients(self) -> tuple:
        """(c1..c6) of plant_kernels: K1..K3 / m, l K4 / I1, l K5 / I2, K6 / I3."""
        if self._c is None:
            p = self.params
            m = p.mass
            K1, K2, K3, K4, K5, K6 = p.drag
            I1, I2, I3 = p.inertia
            self._c = (K1 / m, K2 / m, K3 / m, p.arm * K4 / I1, p.arm * K5 / I2, K6 / I3)
        return self._c

    def step(self, u, dt: float, force=(0.0, 0.0, 0.0), steps: int = 1) -> None:
        """Apply the commanded u (clipped by the rotor limits) for `steps` RK4 steps of dt with a constant external
        force [N] (plant_kernels.rk4_steps, compiled)."""
        ua = self._apply(u, steps)
        p = self.params
        m = p.mass
        fx, fy, fz = force[0] / m, force[1] / m, force[2] / m - p.g
        s = rk4_steps(tuple(map(float, self.state)), *ua, *self._coefficients(), fx, fy, fz, float(dt), int(steps), self.ground)
        self.state = list(s)

    def step_wind(self, u, dt: float, wind, steps: int = 1) -> None:
        """Apply u for `steps` RK4 steps of dt in `wind` (a world.wind.Wind, advanced by one gust step a plant step;
        its drag on the velocity at each step's start held over the step): plant_kernels.rk4_wind_steps, compiled."""
        ua = self._apply(u, steps)
        a, b = wind.coefficients(dt)
        normals = wind.normals(steps) if wind.p.gusts else _NO_DRAWS  # no gusts: the kernel draws nothing
        p = self.params
        s, wind.gust = rk4_wind_steps(tuple(map(float, self.state)), *ua, *self._coefficients(), float(p.mass), float(p.g), float(dt),
                                      int(steps), self.ground, wind.mean, wind.gust, a, b, wind.sigma, normals, wind.k_drag)
        self.state = list(s)

    @staticmethod
    def warm_up() -> None:
        """Load the compiled kernels (flatservo_common.jit) now, on a scratch plant in a scratch wind, so that the first
        real step does not pay it (a node calls this at start: otherwise its first step takes ~0.2 s longer)."""
        from flatservo_common.world.wind import Wind, WindParams

        q = Quadrotor()
        q.step((q.params.g, 0.0, 0.0, 0.0), 1e-3, steps=2)
        q.step_wind((q.params.g, 0.0, 0.0, 0.0), 1e-3, Wind(WindParams.from_speed(3.0, gusts=True)), steps=2)

    def step_reference(self, u, dt: float, force=(0.0, 0.0, 0.0)) -> None:
        """One textbook RK4 step on `derivative` (used by tests to check `step`)."""
        ua = self.realisable(u)[0]
        f, s, h2 = self.derivative, self.state, dt / 2.0
        k1 = f(s, ua, force)
        k2 = f([a + h2 * b for a, b in zip(s, k1)], ua, force)
        k3 = f([a + h2 * b for a, b in zip(s, k2)], ua, force)
        k4 = f([a + dt * b for a, b in zip(s, k3)], ua, force)
        self.state = [a + dt / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]

    # ---- helpers --------------------------------------------------------------------------
    @property
    def quad_state(self) -> QuadState:
        """The state as the named type of the module boundaries (self.state stays a plain list for RK4)."""
        return QuadState(*self.state)

    @property
    def velocity(self) -> tuple[float, float, float]:
        """World velocity (x_dot, y_dot, z_dot), read straight from the state list (called every RK4 step
        with wind: no QuadState built there)."""
        s = self.state
        return s[6], s[7], s[8]  # QuadState order

    @property
    def pose(self) -> tuple[float, float, float, float]:
        return self.quad_state.pose

    def tilt_deg(self) -> float:
        """Angle between body z and world z: acos(cos(theta) cos(phi))."""
        return self.quad_state.tilt_deg()
