"""A nonholonomic target model for P: the coordinated-turn (constant turn rate and velocity) EKF.
No ROS imports. Compared with ibvs.TargetEstimator (constant acceleration) by
scripts/compare_target_models.py; the choice and its figures are in docs/results.md.

State (x, y, vx, vy, omega) of P in the world: P moves on a circle of constant speed and turn rate
omega (a car: omega = its yaw rate), perturbed by white acceleration (spectral density q_a
[m^2/s^3] per axis) and a white turn-rate acceleration (q_w [rad^2/s^3]). Cartesian velocity keeps
the model regular at standstill (no heading to lose when the car stops). Exact discretisation for a
given omega (s = sin(omega T), c = cos(omega T)):

    x' = x + (s / omega) vx - ((1 - c) / omega) vy        vx' = c vx - s vy
    y' = y + ((1 - c) / omega) vx + (s / omega) vy        vy' = s vx + c vy,   omega' = omega

with the Jacobian's omega column by central differences. P's acceleration is omega x v
(centripetal): a car's speed changes are left to the process noise.
"""
from __future__ import annotations

import math

import numpy as np


def _ct(state, T: float):
    x, y, vx, vy, w = state
    if abs(w) < 1e-6:
        s_w, c_w = T - w * w * T ** 3 / 6, w * T * T / 2
        s, c = math.sin(w * T), math.cos(w * T)
    else:
        s, c = math.sin(w * T), math.cos(w * T)
        s_w, c_w = s / w, (1 - c) / w
    return (x + s_w * vx - c_w * vy, y + c_w * vx + s_w * vy, c * vx - s * vy, s * vx + c * vy, w)


class TurnRateEstimator:
    """Same interface as ibvs.TargetEstimator: update(t, xy), at(t), position_var(t), r2, ready."""

    def __init__(self, accel_psd: float, turn_psd: float, meas_sigma_m: float, omega_max: float = 2.0):
        self.qa, self.qw, self.r2 = accel_psd, turn_psd, meas_sigma_m ** 2
        self.omega_max = omega_max
        self.t = None
        self.x = (0.0,) * 5
        self.P = None

    @property
    def ready(self) -> bool:
        return self.t is not None

    def _F(self, T: float) -> np.ndarray:
        x = self.x
        w = x[4]
        s, c = math.sin(w * T), math.cos(w * T)
        if abs(w) < 1e-6:
            s_w, c_w = T, w * T * T / 2
        else:
            s_w, c_w = s / w, (1 - c) / w
        F = np.array([[1, 0, s_w, -c_w, 0], [0, 1, c_w, s_w, 0], [0, 0, c, -s, 0], [0, 0, s, c, 0], [0, 0, 0, 0, 1]], float)
        h = 1e-5
        a = np.array(_ct((*x[:4], w + h), T))
        b = np.array(_ct((*x[:4], w - h), T))
        F[:, 4] = (a - b) / (2 * h)
        F[4, 4] = 1.0
        return F

    def _Q(self, T: float) -> np.ndarray:
        Q = np.zeros((5, 5))
        qa = self.qa
        for i in range(2):
            Q[i, i] = qa * T ** 3 / 3
            Q[i, i + 2] = Q[i + 2, i] = qa * T ** 2 / 2
            Q[i + 2, i + 2] = qa * T
        Q[4, 4] = self.qw * T
        return Q

    def update(self, t: float, xy) -> None:
        if self.t is None:
            self.t = t
            self.x = (float(xy[0]), float(xy[1]), 0.0, 0.0, 0.0)
            self.P = np.diag([self.r2, self.r2, 25.0, 25.0, 0.25])
            return
        if t > self.t:
            T = t - self.t
            F = self._F(T)
            self.x = _ct(self.x, T)
            self.P = F @ self.P @ F.T + self._Q(T)
            self.t = t
        P = self.P
        S = P[:2, :2] + self.r2 * np.eye(2)
        K = P[:, :2] @ np.linalg.inv(S)
        innov = np.array([xy[0] - self.x[0], xy[1] - self.x[1]])
        x = np.asarray(self.x) + K @ innov
        x[4] = max(-self.omega_max, min(self.omega_max, x[4]))
        self.x = tuple(float(a) for a in x)
        self.P = (np.eye(5) - K[:, :2] @ np.eye(2, 5)) @ P
        self.P = 0.5 * (self.P + self.P.T)

    def position_var(self, t: float) -> tuple:
        T = max(0.0, t - self.t)
        if T == 0.0:
            return float(self.P[0, 0]), float(self.P[1, 1])
        F = self._F(T)
        P = F @ self.P @ F.T + self._Q(T)
        return float(P[0, 0]), float(P[1, 1])

    def at(self, t: float):
        """Predicted position, velocity and acceleration (omega x v) of P at time t."""
        x, y, vx, vy, w = _ct(self.x, t - self.t) if t != self.t else self.x
        return (x, y), (vx, vy), (-w * vy, w * vx)
