"""Quadrotor eq. 1-2, car eq. 36, wind."""
import math

import numpy as np
import pytest

from flatservo_common.world.car_model import CarGeometry

from flatservo_sim.car import Car
from flatservo_common.world.profiles import SineTerm, SinusoidSum, WheelProfile, Window
from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_sim.quadrotor import Quadrotor
from flatservo_common.world.wind import Wind, WindParams


def test_unrolled_rk4_equals_reference_rk4_with_drag_and_force():
    p = QuadrotorParams(drag=(0.1, 0.2, 0.3, 0.01, 0.02, 0.03))
    a, b = Quadrotor(p), Quadrotor(p)
    a.state = [1, 2, 5, 0.1, -0.2, 0.5, 1, -1, 0.3, 0.5, -0.3, 0.2]
    b.state = list(a.state)
    for _ in range(500):
        a.step((10.5, 3, -2, 1), 0.001, (0.3, -0.2, 0.1))
        b.step_reference((10.5, 3, -2, 1), 0.001, (0.3, -0.2, 0.1))
    assert np.allclose(a.state, b.state, atol=1e-12)


def test_eq1_translational_accel_is_thrust_along_body_z():
    q = Quadrotor()
    th, ph, ps = 0.2, -0.1, 0.7
    d = q.derivative([0, 0, 0, th, ph, ps, 0, 0, 0, 0, 0, 0], (12.0, 0, 0, 0), (0, 0, 0))
    # R = Rz(psi) Ry(theta) Rx(phi); body z in world = third column
    c, s = math.cos, math.sin
    Rz = np.array([[c(ps), -s(ps), 0], [s(ps), c(ps), 0], [0, 0, 1]])
    Ry = np.array([[c(th), 0, s(th)], [0, 1, 0], [-s(th), 0, c(th)]])
    Rx = np.array([[1, 0, 0], [0, c(ph), -s(ph)], [0, s(ph), c(ph)]])
    b = (Rz @ Ry @ Rx)[:, 2]
    assert np.allclose(d[6:9], 12.0 * b - np.array([0, 0, 9.81]))


def test_eq2_mixer_roundtrip_hover_and_saturation():
    q = Quadrotor()
    p = q.params
    T = q.params.thrusts_for((p.g, 0, 0, 0))
    assert np.allclose(T, p.mass * p.g / 4)
    u = (11.0, 2.0, -1.0, 0.5)
    ua, Tc, sat = q.realisable(u)
    assert not sat and np.allclose(ua, u)
    assert np.allclose(q._mix @ np.array(q.params.thrusts_for(u)), u)
    ua, Tc, sat = q.realisable((p.g, 0, 0, 100.0))  # far beyond the yaw authority
    assert sat and min(Tc) >= p.thrust_min and max(Tc) <= p.thrust_max
    q.state[2] = 5
    q.step((p.g, 0, 0, 100.0), 0.001, steps=10)
    assert q.sat.saturated_steps == 10 and q.sat.fraction == 1.0


def test_free_fall_and_ground_contact():
    q = Quadrotor()
    q.state[2] = 10.0
    q.step((0, 0, 0, 0), 0.001, steps=1000)
    assert q.state[2] == pytest.approx(10.0 - 9.81 / 2, abs=1e-9)
    q.step((0, 0, 0, 0), 0.001, steps=2000)
    assert q.state[2] == 0.0 and q.state[8] >= 0.0


def test_params_validation():
    with pytest.raises(ValueError, match="hover"):
        QuadrotorParams(thrust_max=1.0)
    with pytest.raises(ValueError, match="drag"):
        QuadrotorParams(drag=(0, 0, 0))


def test_car_eq36_uses_wheel_diameter():
    g = CarGeometry(r=0.3, R=1.5)
    const = WheelProfile(windows=(Window(0, 100, SinusoidSum(20.0), SinusoidSum(20.0)),))
    car = Car(const, g)
    assert car.velocities(1.0) == pytest.approx((0.3 / 4 * 40, 0.0))
    car.advance_to(10.0)
    assert car.pose == pytest.approx((30.0, 0.0, 0.0))
    # turning: omega_v = r/(2R)(w2 - w1), circle of radius v/omega
    turn = WheelProfile(windows=(Window(0, 100, SinusoidSum(18.0), SinusoidSum(22.0)),))
    car = Car(turn, g)
    v, w = car.velocities(0.0)
    assert w == pytest.approx(0.3 / 3.0 * 4)
    car.advance_to(2 * math.pi / w)
    assert np.allclose(car.pose[:2], (0, 0), atol=1e-6) and car.pose[2] == pytest.approx(2 * math.pi)
    # P is the hood centre, L_P ahead of the axle
    car.pose = (1.0, 2.0, math.pi / 2)
    assert car.hood_point() == pytest.approx((1.0, 2.0 + g.hood_offset, g.hood_height))


def test_profiles_eq37_eq38_and_table():
    s = SinusoidSum(20.0, (SineTerm(20.0, 0.00026 * math.pi),))
    assert s.value(100.0) == pytest.approx(20 * math.sin(0.026 * math.pi) + 20)
    d = s.derivatives(3.0, 4)
    h = 1e-3
    for n in range(4):  # each derivative is the derivative of the previous
        fd = (SinusoidSum(20.0, s.terms).derivatives(3 + h, 4)[n] - SinusoidSum(20.0, s.terms).derivatives(3 - h, 4)[n]) / (2 * h)
        assert fd == pytest.approx(d[n + 1], rel=1e-5, abs=1e-12)
    tab = WheelProfile(table=((0, 0, 0), (10, 10, 20)))
    assert tab(5) == (5, 10) and tab(-1) == (0, 0) and tab(20) == (10, 20)
    assert tab.first_motion_time() == 0  # interpolated: the wheels turn from the still sample at t = 0 on
    assert WheelProfile(table=((0, 0, 0), (5, 0, 0), (7, 2, 2))).first_motion_time() == 5
    w = WheelProfile(windows=(Window(20, 200, SinusoidSum(1.0), SinusoidSum(1.0)),))
    assert w(10) == (0, 0) and w(30) == (1, 1) and w.first_motion_time() == 20


def test_wind_seeded_and_statistics():
    p = WindParams.from_speed(5.0, 0.0, gusts=True)
    a, b = Wind(p, seed=3), Wind(p, seed=3)
    xa = np.array([a.step(0.01) for _ in range(20000)])
    xb = np.array([b.step(0.01) for _ in range(20000)])
    assert np.array_equal(xa, xb)
    assert xa[:, 0].mean() == pytest.approx(5.0, abs=0.3)
    assert xa[2000:, 0].std() == pytest.approx(1.0, rel=0.25)  # sigma_h = 0.2 * 5
    c = Wind(p, seed=4)
    assert not np.array_equal(xa[:100], np.array([c.step(0.01) for _ in range(100)]))
    assert not Wind(WindParams()).active
    f = Wind(p).force((5.0, 0, 0), (0, 0, 0))
    assert f[0] == pytest.approx(0.5 * 1.225 * 0.05 * 25)
