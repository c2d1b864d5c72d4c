"""Truncated Taylor series ("jets") and the virtual robot's trajectory as one. No ROS imports.

A jet of order n is the list [f, f', f''/2!, ..., f^(n)/n!] of a function's normalised Taylor
coefficients at one instant; products, quotients, sin and cos of jets are jets (the Cauchy product and
the standard recurrences of automatic Taylor expansion), and an ODE y' = F(y, t) is expanded order by
order (`trailer`).

Used for the feed-forward of the improved reference (reference.py): the time derivatives, up to the
4th, of the camera position that keeps P at the desired image point while the camera moves as the
paper's differential-drive robot (eq. 6) -- the "trailer" the converged Dynamic IBVS law (eq. 16-17 with
e = 0) produces. With the desired point at (x*, y*) = (x*, 0) in the image (eq. 8) and depth
Z(t) = z_d(t) - hood height, P sits d(t) = x* Z(t) ahead of the camera along its heading psi:

    P = c + d h(psi),   h = (cos psi, sin psi),   n = dh/dpsi = (-sin psi, cos psi)
    c_dot = v_r h  (eq. 6)   =>   v_r = P_dot . h - d_dot,   psi_dot = (P_dot . n) / d

(the second is eq. 16's omega_r = -psi_dot with the image error at zero: the robot turns so that P
stays on its axis). Given P's derivatives (the target estimator's prediction) and z_d's, this expands
psi(t) and c(t) = P - d h(psi) as jets, so c's velocity, acceleration, jerk and snap and psi's rate
and acceleration are exact derivatives of one trajectory.
"""
from __future__ import annotations

import math

import numpy as np

from flatservo_common.jit import kernel


def trailer(p_ders, d_ders, psi0: float, order: int = 4):
    """The camera trajectory of the converged Dynamic IBVS robot (module docstring).

    p_ders: ((x, y), (vx, vy), (ax, ay), ...) derivatives of P at this instant (missing ones zero);
    d_ders: (d, d_dot, ...) of d = x* Z; psi0: the robot's heading now.
    Returns (c_ders, psi_ders): c_ders[k] = (x, y) of c's k-th derivative (k = 0..order) and
    psi_ders[k] of psi's (k = 0..order).

    The expansion is incremental (per control step, so it is written out): at order k the heading's
    coefficient psi[k+1] follows from psi_dot = (P_dot . n) / d with the sin / cos jets known up to k,
    which then gain their order k + 1 (the recurrences of `sincos`, one coefficient at a time); compiled
    (_trailer, a flatservo_common.jit kernel)."""
    cx, cy, psi = _trailer_ders(*_padded(p_ders, d_ders, order), float(psi0), order)
    return list(zip(cx.tolist(), cy.tolist())), psi.tolist()


def trailer_feedforward(p_ders, d_ders, psi0: float):
    """The feed-forward ibvs.DynamicIBVS.step takes from `trailer` (order 4): c's acceleration, jerk and snap and
    psi's acceleration, ((ax, ay), (jx, jy), (sx, sy), psi_dd)."""
    cx, cy, psi = _trailer_ders(*_padded(p_ders, d_ders, 4), float(psi0), 4)
    return (float(cx[2]), float(cy[2])), (float(cx[3]), float(cy[3])), (float(cx[4]), float(cy[4])), float(psi[2])


def _padded(p_ders, d_ders, order: int):
    """P's x and y derivatives and d's, each a tuple of order + 1 floats (missing ones zero; extra ones dropped)."""
    pad = (0.0,) * (order + 1)
    px = (*(float(p[0]) for p in p_ders[:order + 1]), *pad)[:order + 1]
    py = (*(float(p[1]) for p in p_ders[:order + 1]), *pad)[:order + 1]
    d = (*(float(a) for a in d_ders[:order + 1]), *pad)[:order + 1]
    return px, py, d


@kernel
def _trailer_ders(px_d, py_d, d_d, psi0, order):
    """trailer on derivatives: the jets of P's x and y and of d from their derivatives (f^(k) / k!), the
    expansion (_trailer), and c's and psi's derivatives back (k! a_k); tuples of order + 1 floats in."""
    n = order + 1
    px, py, d = np.empty(n), np.empty(n), np.empty(n)
    f = 1.0
    for k in range(n):
        if k:
            f *= k
        px[k], py[k], d[k] = px_d[k] / f, py_d[k] / f, d_d[k] / f
    cx, cy, psi = _trailer(px, py, d, psi0, order)
    f = 1.0
    for k in range(n):
        if k:
            f *= k
        psi[k] = psi[k] * f
    return cx, cy, psi


@kernel
def _trailer(px, py, d, psi0, order):
    """trailer's expansion on the jets px, py, d (arrays of order + 1 normalised coefficients): returns
    (cx, cy, psi), c's derivatives 0..order and psi's normalised coefficients 0..order."""
    vx = np.empty(order)
    vy = np.empty(order)
    for k in range(order):
        vx[k] = (k + 1) * px[k + 1]
        vy[k] = (k + 1) * py[k + 1]
    psi = np.empty(order + 1)
    S = np.empty(order + 1)
    C = np.empty(order + 1)
    R = np.empty(order)
    psi[0], S[0], C[0] = psi0, math.sin(psi0), math.cos(psi0)
    d0 = d[0]
    for k in range(order):
        acc = 0.0
        for j in range(k + 1):                        # (P_dot . n)_k, n = (-sin, cos)
            acc += vy[j] * C[k - j] - vx[j] * S[k - j]
        for j in range(1, k + 1):                     # (.. / d)_k
            acc -= d[j] * R[k - j]
        r = acc / d0
        R[k] = r
        psi[k + 1] = r / (k + 1)
        m = k + 1                                     # sin / cos gain their order m
        sm = cm = 0.0
        for j in range(1, m + 1):
            w = j * psi[j]
            sm += w * C[m - j]
            cm -= w * S[m - j]
        S[m] = sm / m
        C[m] = cm / m
    cx = np.empty(order + 1)
    cy = np.empty(order + 1)
    f = 1.0
    for k in range(order + 1):
        if k:
            f *= k
        x, y = px[k], py[k]
        for j in range(k + 1):
            x -= d[j] * C[k - j]
            y -= d[j] * S[k - j]
        cx[k], cy[k] = x * f, y * f
    return cx, cy, psi
