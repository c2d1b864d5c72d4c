"""State <-> odometry conventions (REP-105: twist in the body frame). No ROS imports.

ZYX Euler angles (phi roll, theta pitch, psi yaw), R = Rz(psi) Ry(theta) Rx(phi) (frames.rotation). Body angular
velocity (p, q, r) from the Euler rates of eq. 1:
    p = phi_dot - psi_dot sin(theta)
    q = theta_dot cos(phi) + psi_dot cos(theta) sin(phi)
    r = -theta_dot sin(phi) + psi_dot cos(theta) cos(phi)
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .frames import euler_from_quaternion, quaternion_from_euler, rotation

__all__ = ["QuadState", "euler_rates_to_body", "body_to_euler_rates", "state_to_odometry", "odometry_to_state"]


class QuadState(NamedTuple):
    """The 12-state of eq. 1, in the paper's order -- note theta (pitch) before phi (roll):
    world position [m], ZYX Euler angles [rad], world velocity [m/s], Euler rates [rad/s].
    The type at the module boundaries (odometry conversions, plant, evaluation); a tuple, so the
    unrolled RK4 (flatservo_sim.quadrotor) keeps working on plain locals."""
    x: float
    y: float
    z: float
    theta: float
    phi: float
    psi: float
    x_dot: float
    y_dot: float
    z_dot: float
    theta_dot: float
    phi_dot: float
    psi_dot: float

    @property
    def pose(self) -> tuple[float, float, float, float]:
        """(x, y, z, psi): what the camera geometry needs."""
        return self.x, self.y, self.z, self.psi

    @property
    def velocity(self) -> tuple[float, float, float]:
        """World velocity (x_dot, y_dot, z_dot) [m/s] (the wind model's relative airspeed uses it)."""
        return self.x_dot, self.y_dot, self.z_dot

    def tilt_deg(self) -> float:
        """Angle between body z and world z: acos(cos(theta) cos(phi))."""
        return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(self.theta) * math.cos(self.phi)))))


def euler_rates_to_body(phi, theta, phi_d, theta_d, psi_d):
    return (phi_d - psi_d * math.sin(theta),
            theta_d * math.cos(phi) + psi_d * math.cos(theta) * math.sin(phi),
            -theta_d * math.sin(phi) + psi_d * math.cos(theta) * math.cos(phi))


def body_to_euler_rates(phi, theta, p, q, r):
    """Inverse of euler_rates_to_body (singular at theta = +-90 deg)."""
    sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
    return p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct


def state_to_odometry(s):
    """12-state of eq. 1 (a QuadState or any sequence in its order) -> (position, quaternion xyzw,
    body linear velocity, body angular velocity)."""
    x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = s
    R = rotation(ph, th, ps)
    v_body = tuple(R[0][i] * vx + R[1][i] * vy + R[2][i] * vz for i in range(3))  # R^T v
    return (x, y, z), quaternion_from_euler(ph, th, ps), v_body, euler_rates_to_body(ph, th, wph, wth, wps)


def odometry_to_state(position, quat, v_body, w_body, psi_hint: float | None = None) -> QuadState:
    """Inverse of state_to_odometry. psi is unwrapped towards psi_hint when given."""
    ph, th, ps = euler_from_quaternion(*quat)
    if psi_hint is not None:
        ps += 2 * math.pi * round((psi_hint - ps) / (2 * math.pi))
    R = rotation(ph, th, ps)
    v = tuple(R[i][0] * v_body[0] + R[i][1] * v_body[1] + R[i][2] * v_body[2] for i in range(3))
    wph, wth, wps = body_to_euler_rates(ph, th, *w_body)
    return QuadState(position[0], position[1], position[2], th, ph, ps, v[0], v[1], v[2], wth, wph, wps)
