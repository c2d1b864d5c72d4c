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
def _rk4(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, fx, fy, fz, dt, ground):
    """One RK4 step of eq. 1 from the 12-tuple s with inputs and external acceleration held; returns the 12-tuple."""
    x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = s
    h2, h6 = dt / 2.0, dt / 6.0
    # stage 1
    cth, sth, cph, sph, cps, sps = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph), math.cos(ps), math.sin(ps)
    a1x = u1 * (cps * sth * cph + sps * sph) - c1 * vx + fx
    a1y = u1 * (sps * sth * cph - cps * sph) - c2 * vy + fy
    a1z = u1 * cth * cph - c3 * vz + fz
    b1x, b1y, b1z = u2 - c4 * wth, u3 - c5 * wph, u4 - c6 * wps
    # stage 2
    vx2, vy2, vz2 = vx + h2 * a1x, vy + h2 * a1y, vz + h2 * a1z
    w2x, w2y, w2z = wth + h2 * b1x, wph + h2 * b1y, wps + h2 * b1z
    t, p, q = th + h2 * wth, ph + h2 * wph, ps + h2 * wps
    cth, sth, cph, sph, cps, sps = math.cos(t), math.sin(t), math.cos(p), math.sin(p), math.cos(q), math.sin(q)
    a2x = u1 * (cps * sth * cph + sps * sph) - c1 * vx2 + fx
    a2y = u1 * (sps * sth * cph - cps * sph) - c2 * vy2 + fy
    a2z = u1 * cth * cph - c3 * vz2 + fz
    b2x, b2y, b2z = u2 - c4 * w2x, u3 - c5 * w2y, u4 - c6 * w2z
    # stage 3
    vx3, vy3, vz3 = vx + h2 * a2x, vy + h2 * a2y, vz + h2 * a2z
    w3x, w3y, w3z = wth + h2 * b2x, wph + h2 * b2y, wps + h2 * b2z
    t, p, q = th + h2 * w2x, ph + h2 * w2y, ps + h2 * w2z
    cth, sth, cph, sph, cps, sps = math.cos(t), math.sin(t), math.cos(p), math.sin(p), math.cos(q), math.sin(q)
    a3x = u1 * (cps * sth * cph + sps * sph) - c1 * vx3 + fx
    a3y = u1 * (sps * sth * cph - cps * sph) - c2 * vy3 + fy
    a3z = u1 * cth * cph - c3 * vz3 + fz
    b3x, b3y, b3z = u2 - c4 * w3x, u3 - c5 * w3y, u4 - c6 * w3z
    # stage 4
    vx4, vy4, vz4 = vx + dt * a3x, vy + dt * a3y, vz + dt * a3z
    w4x, w4y, w4z = wth + dt * b3x, wph + dt * b3y, wps + dt * b3z
    t, p, q = th + dt * w3x, ph + dt * w3y, ps + dt * w3z
    cth, sth, cph, sph, cps, sps = math.cos(t), math.sin(t), math.cos(p), math.sin(p), math.cos(q), math.sin(q)
    a4x = u1 * (cps * sth * cph + sps * sph) - c1 * vx4 + fx
    a4y = u1 * (sps * sth * cph - cps * sph) - c2 * vy4 + fy
    a4z = u1 * cth * cph - c3 * vz4 + fz
    b4x, b4y, b4z = u2 - c4 * w4x, u3 - c5 * w4y, u4 - c6 * w4z
    # combine (position derivatives are the stage velocities)
    x += h6 * (vx + 2.0 * vx2 + 2.0 * vx3 + vx4)
    y += h6 * (vy + 2.0 * vy2 + 2.0 * vy3 + vy4)
    z += h6 * (vz + 2.0 * vz2 + 2.0 * vz3 + vz4)
    th += h6 * (wth + 2.0 * w2x + 2.0 * w3x + w4x)
    ph += h6 * (wph + 2.0 * w2y + 2.0 * w3y + w4y)
    ps += h6 * (wps + 2.0 * w2z + 2.0 * w3z + w4z)
    vx += h6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
    vy += h6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y)
    vz += h6 * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
    wth += h6 * (b1x + 2.0 * b2x + 2.0 * b3x + b4x)
    wph += h6 * (b1y + 2.0 * b2y + 2.0 * b3y + b4y)
    wps += h6 * (b1z + 2.0 * b2z + 2.0 * b3z + b4z)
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
def rk4_wind_steps(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, m, g, dt, ground, mean, gust, a, b, sigma, normals, k_drag):
    """len(normals) RK4 steps of dt in wind (flatservo_common.world.wind.Wind, one tick per row of normals):
    per step the gusts advance first-order Gauss-Markov, gust = a gust + sigma b n (a = exp(-dt / tau),
    b = sqrt(1 - a^2); a, b, sigma zero without gusts), the wind is mean + gust, and its drag
    F = k_drag |w - v| (w - v) (k_drag = rho CdA / 2) on the velocity at the step's start is held over the step
    (F / m on the mass m, -g on z).
    Returns (s, gust)."""
    gx, gy, gz = gust
    mx, my, mz = mean
    sx, sy, sz = sigma
    for i in range(normals.shape[0]):
        if b != 0.0 or a != 0.0:
            gx, gy, gz = gust_next(gx, gy, gz, a, b, sx, sy, sz, normals[i, 0], normals[i, 1], normals[i, 2])
        f0, f1, f2 = drag_force(k_drag, mx + gx, my + gy, mz + gz, s[6], s[7], s[8])
        s = _rk4(s, u1, u2, u3, u4, c1, c2, c3, c4, c5, c6, f0 / m, f1 / m, f2 / m - g, dt, ground)
    return s, (gx, gy, gz)
