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


from flatservo_common.kinematics import QuadState
from flatservo_common.world.vehicle import QuadrotorParams



@dataclass
class SaturationStats:
    steps: int = 0
    saturated_steps: int = 0

    @property
    def fraction(self) -> float:
        return self.saturated_steps / self.steps if self.steps else 0.0


@dataclass
class Quadrotor:
    """eq. 1 integrated with fixed-step RK4 (default 1 kHz); inputs held over a step."""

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

        Reference implementation; `step` integrates the same equations with an unrolled RK4.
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

    def step(self, u, dt: float, force=(0.0, 0.0, 0.0), steps: int = 1) -> None:
        """Apply the commanded u (clipped by the rotor limits) for `steps` RK4 steps of dt."""
        ua, T, saturated = self.realisable(u)
        self.last_u, self.last_thrusts = ua, T
        self.sat.steps += steps
        if saturated:
            self.sat.saturated_steps += steps
        p = self.params
        m = p.mass
        K1, K2, K3, K4, K5, K6 = p.drag
        I1, I2, I3 = p.inertia
        c1, c2, c3 = K1 / m, K2 / m, K3 / m
        c4, c5, c6 = p.arm * K4 / I1, p.arm * K5 / I2, K6 / I3
        fx, fy, fz = force[0] / m, force[1] / m, force[2] / m - p.g
        u1, u2, u3, u4 = ua
        cos, sin = math.cos, math.sin
        x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = self.state
        h2, h6 = dt / 2.0, dt / 6.0

        def acc(th, ph, ps, vx, vy, vz):
            cth, sth, cph, sph, cps, sps = cos(th), sin(th), cos(ph), sin(ph), cos(ps), sin(ps)
            return (u1 * (cps * sth * cph + sps * sph) - c1 * vx + fx,
                    u1 * (sps * sth * cph - cps * sph) - c2 * vy + fy,
                    u1 * cth * cph - c3 * vz + fz)

        for _ in range(steps):
            # stage 1
            a1 = acc(th, ph, ps, vx, vy, vz)
            b1 = (u2 - c4 * wth, u3 - c5 * wph, u4 - c6 * wps)
            # stage 2
            vx2, vy2, vz2 = vx + h2 * a1[0], vy + h2 * a1[1], vz + h2 * a1[2]
            w2 = (wth + h2 * b1[0], wph + h2 * b1[1], wps + h2 * b1[2])
            a2 = acc(th + h2 * wth, ph + h2 * wph, ps + h2 * wps, vx2, vy2, vz2)
            b2 = (u2 - c4 * w2[0], u3 - c5 * w2[1], u4 - c6 * w2[2])
            # stage 3
            vx3, vy3, vz3 = vx + h2 * a2[0], vy + h2 * a2[1], vz + h2 * a2[2]
            w3 = (wth + h2 * b2[0], wph + h2 * b2[1], wps + h2 * b2[2])
            a3 = acc(th + h2 * w2[0], ph + h2 * w2[1], ps + h2 * w2[2], vx3, vy3, vz3)
            b3 = (u2 - c4 * w3[0], u3 - c5 * w3[1], u4 - c6 * w3[2])
            # stage 4
            vx4, vy4, vz4 = vx + dt * a3[0], vy + dt * a3[1], vz + dt * a3[2]
            w4 = (wth + dt * b3[0], wph + dt * b3[1], wps + dt * b3[2])
            a4 = acc(th + dt * w3[0], ph + dt * w3[1], ps + dt * w3[2], vx4, vy4, vz4)
            b4 = (u2 - c4 * w4[0], u3 - c5 * w4[1], u4 - c6 * w4[2])
            # combine (position derivatives are the stage velocities)
            x += h6 * (vx + 2 * vx2 + 2 * vx3 + vx4)
            y += h6 * (vy + 2 * vy2 + 2 * vy3 + vy4)
            z += h6 * (vz + 2 * vz2 + 2 * vz3 + vz4)
            th += h6 * (wth + 2 * w2[0] + 2 * w3[0] + w4[0])
            ph += h6 * (wph + 2 * w2[1] + 2 * w3[1] + w4[1])
            ps += h6 * (wps + 2 * w2[2] + 2 * w3[2] + w4[2])
            vx += h6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
            vy += h6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
            vz += h6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2])
            wth += h6 * (b1[0] + 2 * b2[0] + 2 * b3[0] + b4[0])
            wph += h6 * (b1[1] + 2 * b2[1] + 2 * b3[1] + b4[1])
            wps += h6 * (b1[2] + 2 * b2[2] + 2 * b3[2] + b4[2])
            if self.ground and z < 0.0:
                z, vz = 0.0, max(vz, 0.0)
        self.state = [x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps]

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
