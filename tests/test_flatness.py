"""Flat map (eq. 29-31), exact and paper controllers (eq. 35), altitude loop (eq. 3-5), gains."""
import math

import numpy as np
import pytest

from flatservo_control.flatness import (FlatnessController, FlatReference, altitude_thrust, flat_map)
from flatservo_control.gains import (AltitudeGains, FlatnessGains, GainError, IBVSGains, TABLE1,
                                     check_hurwitz)
from flatservo_control.reference import ReferenceSmoother, SmootherParams
from flatservo_sim.quadrotor import Quadrotor


def smooth_traj(t):
    """A smooth flat trajectory with turning yaw and varying altitude, analytic derivatives."""
    def sinus(a, w, ph, off=0.0, slope=0.0):
        return tuple([off + slope * t + a * math.sin(w * t + ph)]
                     + [(slope if n == 1 else 0.0) + a * w ** n * math.sin(w * t + ph + n * math.pi / 2) for n in range(1, 5)])
    x = sinus(2.0, 0.5, 0.3, 0.0, 1.5)
    y = sinus(1.5, 0.7, 1.0)
    z = sinus(0.3, 0.4, 0.0, 5.0)
    psi = sinus(0.8, 0.3, 0.2, 1.0)[:3]
    return FlatReference(x, y, z, psi)


def test_flat_map_matches_eq29():
    for t in np.linspace(0, 10, 23):
        r = smooth_traj(t)
        state, u = flat_map(r)
        psi, G = r.psi[0], r.z[2] + 9.81
        xdd, ydd = r.x[2], r.y[2]
        theta = math.atan((math.cos(psi) * xdd + math.sin(psi) * ydd) / G)                     # eq. 29
        phi = math.asin((math.sin(psi) * xdd - math.cos(psi) * ydd) / math.sqrt(xdd ** 2 + ydd ** 2 + G ** 2))
        assert state[3] == pytest.approx(theta, abs=1e-12) and state[4] == pytest.approx(phi, abs=1e-12)
        assert u[0] == pytest.approx(math.sqrt(xdd ** 2 + ydd ** 2 + G ** 2), rel=1e-12)
        assert u[3] == r.psi[2]


def test_flat_map_rates_and_inputs_are_time_derivatives():
    h = 1e-4
    for t in (1.0, 4.2, 7.7):
        s0, u0 = flat_map(smooth_traj(t))
        sp, up = flat_map(smooth_traj(t + h))
        sm, um = flat_map(smooth_traj(t - h))
        for i, j in ((3, 9), (4, 10)):  # theta_dot, phi_dot
            assert (sp[i] - sm[i]) / (2 * h) == pytest.approx(s0[j], rel=1e-6, abs=1e-9)
        # u2 = theta_dd, u3 = phi_dd (eq. 30)
        assert (sp[9] - sm[9]) / (2 * h) == pytest.approx(u0[1], rel=1e-5, abs=1e-8)
        assert (sp[10] - sm[10]) / (2 * h) == pytest.approx(u0[2], rel=1e-5, abs=1e-8)


def test_flatness_open_loop_round_trip_within_1um_over_10_s():
    """Smooth flat trajectory -> inputs by the flat map -> simulate eq. 1 -> trajectory back."""
    q = Quadrotor()
    q.state, _ = flat_map(smooth_traj(0.0))
    f = q.derivative
    dt, T = 1e-3, 10.0
    s = list(q.state)
    worst = 0.0
    for k in range(int(T / dt)):
        t = k * dt
        u = lambda tt: flat_map(smooth_traj(tt))[1]  # noqa: E731 - inputs at each RK4 stage time
        k1 = f(s, u(t), (0, 0, 0))
        k2 = f([a + dt / 2 * b for a, b in zip(s, k1)], u(t + dt / 2), (0, 0, 0))
        k3 = f([a + dt / 2 * b for a, b in zip(s, k2)], u(t + dt / 2), (0, 0, 0))
        k4 = f([a + dt * b for a, b in zip(s, k3)], u(t + dt), (0, 0, 0))
        s = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
        r = smooth_traj(t + dt)
        worst = max(worst, abs(s[0] - r.x[0]), abs(s[1] - r.y[0]), abs(s[2] - r.z[0]))
    assert worst < 1e-6, worst


def _closed_loop(variant, gains, ref_fn, T=20.0, offset=(0.5, -0.3, 0.2, 0.1), observer=None):
    q = Quadrotor()
    q.state, _ = flat_map(ref_fn(0.0))
    q.state[0] += offset[0]; q.state[1] += offset[1]; q.state[2] += offset[2]; q.state[5] += offset[3]
    c = FlatnessController(variant=variant, gains=gains, observer=observer)
    errs = []
    for k in range(int(T * 200)):
        t = k / 200
        r = ref_fn(t)
        errs.append((t, q.state[0] - r.x[0], q.state[1] - r.y[0], q.state[2] - r.z[0], q.state[5] - r.psi[0]))
        q.step(c.compute(q.state, r, 1 / 200), 1e-3, steps=5)
    return np.array(errs)


@pytest.mark.parametrize("variant", ["paper", "exact"])
def test_controllers_converge_on_a_turning_trajectory(variant):
    e = _closed_loop(variant, TABLE1, smooth_traj, T=25.0)
    assert np.max(np.abs(e[0, 1:])) > 0.09
    assert np.max(np.abs(e[-200:, 1:])) < 2e-3, np.max(np.abs(e[-200:, 1:]), axis=0)


def test_exact_controller_error_follows_designed_poles():
    """From a pure position offset the exact loop follows e(t) = e0 (1+pt+(pt)^2/2+(pt)^3/6) e^-pt."""
    p = 2.0
    hover = lambda t: FlatReference((0.0,) * 5, (0.0,) * 5, (5.0, 0, 0, 0, 0), (0.0, 0.0, 0.0))  # noqa: E731
    e = _closed_loop("exact", FlatnessGains.poles(p, 2.0), hover, T=6.0, offset=(0.4, 0, 0, 0))
    t = e[:, 0]
    pt = p * t
    model = 0.4 * (1 + pt + pt ** 2 / 2 + pt ** 3 / 6) * np.exp(-pt)
    assert np.max(np.abs(e[:, 1] - model)) < 0.004


def test_paper_correction_is_the_small_angle_limit_of_the_exact_one():
    """Near hover, at any yaw, the paper variant's (u2, u3) agree with the exact linearisation
    to first order: that pins the roll-sign and psi errata of eq. 33-35."""
    for psi in (0.0, 1.0, 2.5, -2.0):
        ref = FlatReference((0.0,) * 5, (0.0,) * 5, (5.0, 0, 0, 0, 0), (psi, 0.0, 0.0))
        state = [0.01, -0.02, 5.0, 0.0, 0.0, psi, 0.005, 0.003, 0.0, 0.0, 0.0, 0.0]
        up = FlatnessController(variant="paper").compute(state, ref, 0.005)
        ue = FlatnessController(variant="exact").compute(state, ref, 0.005)
        assert np.allclose(up, ue, atol=1e-6), (psi, up, ue)
        assert abs(up[1]) + abs(up[2]) > 1e-3


def test_altitude_loop_tracks_zd():
    zt = lambda t: FlatReference((0.0,) * 5, (0.0,) * 5,  # noqa: E731
                                 tuple([5 + 0.1 * math.sin(0.04 * math.pi * t)]
                                       + [0.1 * (0.04 * math.pi) ** n * math.sin(0.04 * math.pi * t + n * math.pi / 2)
                                          for n in range(1, 5)]),
                                 (0.0, 0.0, 0.0))
    e = _closed_loop("exact", TABLE1, zt, T=20.0, offset=(0, 0, -0.5, 0))
    assert abs(e[0, 3]) == pytest.approx(0.5)
    assert np.max(np.abs(e[e[:, 0] > 3, 3])) < 1e-3


def test_altitude_guard_keeps_u1_finite():
    assert math.isfinite(altitude_thrust(0.0, math.pi / 2, 0.0))
    assert altitude_thrust(0.0, 0.0, 0.0) == pytest.approx(9.81)


def test_gain_validation():
    with pytest.raises(GainError, match="x-channel gains"):
        FlatnessGains(kx=(4, 6, 4, -1))
    with pytest.raises(GainError, match="not asymptotically stable"):
        FlatnessGains(ky=(1, 1, 10, 1))  # positive but not Hurwitz
    with pytest.raises(GainError, match="yaw"):
        FlatnessGains(kpsi=(0, 1))
    with pytest.raises(GainError, match="altitude"):
        AltitudeGains(k11=-10)
    with pytest.raises(GainError, match="k1"):
        IBVSGains(k1=0)
    with pytest.raises(GainError, match="finite"):
        check_hurwitz("g", (float("nan"), 1))
    with pytest.raises(GainError, match="smoother"):
        SmootherParams(omega=12, k_v=40, k_p=10)
    check_hurwitz("table 1", TABLE1.kx)
    assert FlatnessGains.poles(1.0, 1.0) == TABLE1


def test_reference_derivatives_are_consistent_and_bounded():
    """x_d..x_d^(4), psi_d..psi_dd_d: each is the time derivative of the previous.

    The input has a velocity step (t = 2 s) and a heading step (t = 5 s), the only instants
    where the snap may jump; central differences are checked everywhere else, and the exact
    one-step relations (piecewise-constant snap) everywhere."""
    sm = ReferenceSmoother(SmootherParams(a_max=3.0, psi_dd_max=1.0))
    sm.reset(0.0, 0.0, 0.0)
    dt = 0.005
    out, ts = [], []
    for k in range(4000):
        t = k * dt
        v = (3.0 if t >= 2 else 0.0, 1.0 * math.sin(0.5 * t))
        pos = (v[0] * max(t - 2, 0), -2 * math.cos(0.5 * t) + 2)
        rx, ry, rp = sm.step(dt, pos, v, 2.0 if t >= 5 else 0.0, 0.0)
        out.append(list(rx) + list(ry) + list(rp))
        ts.append(t)
    a, ts = np.array(out), np.array(ts)
    smooth = (np.abs(ts[1:-1] - 2.0) > 2.5 * dt) & (np.abs(ts[1:-1] - 5.0) > 2.5 * dt)
    for base, top in ((0, 3), (5, 3), (10, 1)):  # top level: the exact relation below
        for n in range(top):
            fd = (a[2:, base + n] - a[:-2, base + n]) / (2 * dt)
            err = np.abs(fd - a[1:-1, base + n + 1])[smooth]
            scale = np.max(np.abs(a[:, base + n + 1]))
            assert scale > 0 and np.max(err) < 1e-2 * scale, (base, n, np.max(err), scale)
    for base in (0, 5):  # exact: the jerk integrates the (piecewise-constant) snap
        assert np.allclose(np.diff(a[:, base + 3]), a[:-1, base + 4] * dt, atol=1e-9)
    assert np.allclose(np.diff(a[:, 11]), a[:-1, 12] * dt, atol=1e-12)
    assert np.max(np.hypot(a[:, 2], a[:, 7])) <= 3.0 + 1e-9          # feasibility limit
    assert np.max(np.abs(a[:, 12])) <= 1.0 + 1e-12
    assert np.all(np.isfinite(a))
    assert a[-1, 1] == pytest.approx(3.0, abs=0.02)                   # follows the ramp
    assert a[-1, 10] == pytest.approx(2.0, abs=1e-3)
