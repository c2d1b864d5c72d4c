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

G = 9.81


@dataclass(frozen=True)
class QuadrotorParams:
    """Airframe parameters (symbols of eq. 1-2).

    Defaults: a 1.5 kg, 450 mm-class quadrotor (F450-type frame, 10" props), values of the
    order reported for such frames (e.g. the F450 identifications in the literature and the
    X4 data of Bouabdallah's thesis scaled to mass). They are documented in docs/conventions.md.

    mass m [kg], arm l [m] (effective moment arm of eq. 2), inertia (I1, I2, I3) [kg m^2],
    C [m] force-to-moment factor of eq. 2, per-rotor thrust limits [N] (thrust-to-weight 2.2),
    drag (K1..K6) of eq. 1 (default 0 as in the paper).
    """

    mass: float = 1.5
    arm: float = 0.225
    inertia: tuple = (0.029, 0.029, 0.055)
    moment_factor: float = 0.016
    thrust_min: float = 0.0
    thrust_max: float = 8.1
    drag: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    g: float = G

    def __post_init__(self) -> None:
        if not (self.mass > 0 and self.arm > 0 and self.moment_factor > 0):
            raise ValueError("mass, arm and moment_factor must be > 0")
        if len(self.inertia) != 3 or min(self.inertia) <= 0:
            raise ValueError(f"inertia must be three positive numbers, got {self.inertia}")
        if len(self.drag) != 6 or min(self.drag) < 0:
            raise ValueError(f"drag must be six non-negative numbers (K1..K6), got {self.drag}")
        if not (0 <= self.thrust_min < self.thrust_max):
            raise ValueError("need 0 <= thrust_min < thrust_max")
        if 4 * self.thrust_max <= self.mass * self.g:
            raise ValueError("4*thrust_max must exceed the weight, or the quadrotor cannot hover")

    @property
    def u1_max(self) -> float:
        return 4.0 * self.thrust_max / self.mass

    def mixer(self) -> np.ndarray:
        """eq. 2 as a matrix: u = M @ T."""
        m, l, C = self.mass, self.arm, self.moment_factor
        I1, I2, I3 = self.inertia
        return np.array([
            [1 / m, 1 / m, 1 / m, 1 / m],
            [-l / I1, -l / I1, l / I1, l / I1],
            [-l / I2, l / I2, l / I2, -l / I2],
            [C / I3, -C / I3, C / I3, -C / I3],
        ])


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
        self._unmix = np.linalg.inv(self._mix)
        self.sat = SaturationStats()
        self.last_thrusts = (0.0,) * 4
        self.last_u = (0.0,) * 4

    # ---- eq. 2 --------------------------------------------------------------------------
    def thrusts_for(self, u) -> np.ndarray:
        """Inverse of eq. 2: rotor thrusts T1..T4 that realise u (before clipping)."""
        return self._unmix @ np.asarray(u, dtype=float)

    def realisable(self, u) -> tuple[tuple, tuple, bool]:
        """Clip the thrusts for u to the rotor limits; return (u_applied, T, saturated)."""
        p = self.params
        T = self._unmix @ np.asarray(u, dtype=float)
        Tc = np.clip(T, p.thrust_min, p.thrust_max)
        saturated = bool(np.any(Tc != T))
        ua = self._mix @ Tc if saturated else np.asarray(u, dtype=float)
        return tuple(float(a) for a in ua), tuple(float(a) for a in Tc), saturated

    # ---- eq. 1 --------------------------------------------------------------------------
    def derivative(self, s, u, force) -> list:
        """eq. 1 right-hand side, plus an external force (wind) [N] in world axes."""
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
        f = self.derivative
        h2, h6 = dt / 2.0, dt / 6.0
        s = self.state
        for _ in range(steps):
            k1 = f(s, ua, force)
            k2 = f([a + h2 * b for a, b in zip(s, k1)], ua, force)
            k3 = f([a + h2 * b for a, b in zip(s, k2)], ua, force)
            k4 = f([a + dt * b for a, b in zip(s, k3)], ua, force)
            s = [a + h6 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
            if self.ground and s[2] < 0.0:
                s[2] = 0.0
                s[8] = max(s[8], 0.0)
        self.state = s

    # ---- helpers --------------------------------------------------------------------------
    @property
    def pose(self) -> tuple[float, float, float, float]:
        s = self.state
        return s[0], s[1], s[2], s[5]

    def tilt_deg(self) -> float:
        """Angle between body z and world z: acos(cos(theta) cos(phi))."""
        s = self.state
        return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(s[3]) * math.cos(s[4])))))
