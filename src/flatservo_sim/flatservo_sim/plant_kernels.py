"""The plant's compiled kernels: eq. 1 integrated by RK4, with and without wind. No ROS imports.

Compiled by flatservo_common.jit.kernel (its cache keyed by this file and the wind module's, whose
gust and drag kernels it calls). Quadrotor.step / step_wind (quadrotor.py) are the only callers; they hold the
state as a 12-tuple in eq. 1's order (x, y, z, theta, phi, psi, x_dot, y_dot, z_dot, theta_dot,
phi_dot, psi_dot) and apply the rotor-limited inputs u = (u1, u2, u3, u4) of eq. 2.

Coefficients (`c`): c1..c3 = K1..K3 / m (translational drag), c4 = l K4 / I1, c5 = l K5 / I2,
c6 = K6 / I3 (rotational drag); (fx, fy, fz) the external acceleration, wind force / m with -g on z.
The arithmetic is written in the order of the textbook RK4 on eq. 1 (Quadrotor.derivative /
step_reference), operation for operation, so compiled and interpreted runs agree bit for bit.
"""
from __future__ import annotations

import math

from flatservo_common.jit import kernel
from flatservo_common.world.wind import drag_force, gust_next


@kernel
def _acc(th, ph, ps, vx, vy, vz, u1, c1, c2, c3, fx, fy, fz):
    """eq. 1's translational accelerations at attitude (theta, phi, psi) and velocity v."""
    cth, sth, cph, sph, cps, sps = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph), math.cos(ps), math.sin(ps)
    return (u1 * (cps * sth * cph + sps * sph) - c1 * vx + fx,
            u1 * (sps * sth * cph - cps * sph) - c2 * vy + fy,
            u1 * cth * cph - c3 * vz + fz)


@kernel
def _rk4(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, fx, fy, fz, dt, ground):
    """One RK4 step of eq. 1 from the 12-tuple s with inputs and external acceleration held; returns the 12-tuple."""
    x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = s
    h2, h6 = dt / 2.0, dt / 6.0
    # stage 1
    a1 = _acc(th, ph, ps, vx, vy, vz, u1, c1, c2, c3, fx, fy, fz)
    b1 = (u2 - c4 * wth, u3 - c5 * wph, u4 - c6 * wps)
    # stage 2
    v2 = (vx + h2 * a1[0], vy + h2 * a1[1], vz + h2 * a1[2])
    w2 = (wth + h2 * b1[0], wph + h2 * b1[1], wps + h2 * b1[2])
    a2 = _acc(th + h2 * wth, ph + h2 * wph, ps + h2 * wps, v2[0], v2[1], v2[2], u1, c1, c2, c3, fx, fy, fz)
    b2 = (u2 - c4 * w2[0], u3 - c5 * w2[1], u4 - c6 * w2[2])
    # stage 3
    v3 = (vx + h2 * a2[0], vy + h2 * a2[1], vz + h2 * a2[2])
    w3 = (wth + h2 * b2[0], wph + h2 * b2[1], wps + h2 * b2[2])
    a3 = _acc(th + h2 * w2[0], ph + h2 * w2[1], ps + h2 * w2[2], v3[0], v3[1], v3[2], u1, c1, c2, c3, fx, fy, fz)
    b3 = (u2 - c4 * w3[0], u3 - c5 * w3[1], u4 - c6 * w3[2])
    # stage 4
    v4 = (vx + dt * a3[0], vy + dt * a3[1], vz + dt * a3[2])
    w4 = (wth + dt * b3[0], wph + dt * b3[1], wps + dt * b3[2])
    a4 = _acc(th + dt * w3[0], ph + dt * w3[1], ps + dt * w3[2], v4[0], v4[1], v4[2], u1, c1, c2, c3, fx, fy, fz)
    b4 = (u2 - c4 * w4[0], u3 - c5 * w4[1], u4 - c6 * w4[2])
    # combine (position derivatives are the stage velocities)
    x += h6 * (vx + 2.0 * v2[0] + 2.0 * v3[0] + v4[0])
    y += h6 * (vy + 2.0 * v2[1] + 2.0 * v3[1] + v4[1])
    z += h6 * (vz + 2.0 * v2[2] + 2.0 * v3[2] + v4[2])
    th += h6 * (wth + 2.0 * w2[0] + 2.0 * w3[0] + w4[0])
    ph += h6 * (wph + 2.0 * w2[1] + 2.0 * w3[1] + w4[1])
    ps += h6 * (wps + 2.0 * w2[2] + 2.0 * w3[2] + w4[2])
    vx += h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
    vy += h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
    vz += h6 * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
    wth += h6 * (b1[0] + 2.0 * b2[0] + 2.0 * b3[0] + b4[0])
    wph += h6 * (b1[1] + 2.0 * b2[1] + 2.0 * b3[1] + b4[1])
    wps += h6 * (b1[2] + 2.0 * b2[2] + 2.0 * b3[2] + b4[2])
    if ground and z < 0.0:  # z >= 0 contact; `0.0 > vz` is Python's max(vz, 0.0) exactly (keeps -0.0 and NaN)
        z = 0.0
        if 0.0 > vz:
            vz = 0.0
    return (x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps)


@kernel
def rk4_steps(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, fx, fy, fz, dt, steps, ground):
    """`steps` RK4 steps of dt with everything held (no wind: the external acceleration is constant)."""
    for _ in range(steps):
        s = _rk4(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, fx, fy, fz, dt, ground)
    return s


@kernel
def rk4_wind_steps(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, m, g, dt, steps, ground, mean, gust, a, b, sigma, normals,
                   k_drag):
    """`steps` RK4 steps of dt in wind (flatservo_common.world.wind.Wind; with gusts, row i of normals is step i's
    draw): per step the gusts advance first-order Gauss-Markov, gust = a gust + sigma b n (a = exp(-dt / tau),
    b = sqrt(1 - a^2); a = b = 0 and no rows without gusts), the wind is mean + gust, and its drag
    F = k_drag |w - v| (w - v) (k_drag = rho CdA / 2) on the velocity at the step's start is held over the step
    (F / m on the mass m, -g on z).
    Returns (s, gust)."""
    gx, gy, gz = gust
    mx, my, mz = mean
    sx, sy, sz = sigma
    for i in range(steps):
        if b != 0.0 or a != 0.0:
            gx, gy, gz = gust_next(gx, gy, gz, a, b, sx, sy, sz, normals[i, 0], normals[i, 1], normals[i, 2])
        f0, f1, f2 = drag_force(k_drag, mx + gx, my + gy, mz + gz, s[6], s[7], s[8])
        s = _rk4(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, f0 / m, f1 / m, f2 / m - g, dt, ground)
    return s, (gx, gy, gz)
