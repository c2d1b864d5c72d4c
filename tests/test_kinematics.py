"""Odometry <-> state conversions (flatservo_common.kinematics) and the named state."""
import math

import numpy as np
import pytest

from flatservo_common.kinematics import odometry_to_state, state_to_odometry
from flatservo_sim.quadrotor import Quadrotor


def test_state_odometry_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = list(rng.uniform(-1, 1, 12))
        s[3], s[4] = rng.uniform(-1.2, 1.2, 2)
        s[5] = rng.uniform(-20, 20)  # unwrapped yaw
        back = odometry_to_state(*state_to_odometry(s), psi_hint=s[5])
        assert np.allclose(back, s, atol=1e-9)


def test_body_rates_match_rotation_derivative():
    """omega_body^ = R^T R_dot, with R from the plant's Euler angles."""
    from flatservo_common.frames import rotation
    q = Quadrotor()
    q.state = [0, 0, 5, 0.3, -0.2, 0.7, 0, 0, 0, 0.4, -0.5, 0.9]
    _, _, _, w = state_to_odometry(q.state)
    R0 = np.array(rotation(q.state[4], q.state[3], q.state[5]))
    dt = 1e-6
    s1 = list(q.state)
    s1[3] += dt * s1[9]; s1[4] += dt * s1[10]; s1[5] += dt * s1[11]
    R1 = np.array(rotation(s1[4], s1[3], s1[5]))
    W = R0.T @ (R1 - R0) / dt
    assert np.allclose([W[2, 1], W[0, 2], W[1, 0]], w, atol=1e-5)


def test_the_named_state_is_the_boundary_type():
    """odometry_to_state returns a QuadState whose fields are eq. 1's order (theta before phi)."""
    from flatservo_common.kinematics import QuadState, odometry_to_state, state_to_odometry

    s = [1.0, -2.0, 5.0, 0.1, -0.05, 0.7, 0.3, -0.2, 0.05, 0.01, -0.02, 0.03]
    back = odometry_to_state(*state_to_odometry(s))
    assert isinstance(back, QuadState)
    assert back.theta == pytest.approx(0.1) and back.phi == pytest.approx(-0.05) and back.psi == pytest.approx(0.7)
    assert back.pose == pytest.approx((1.0, -2.0, 5.0, 0.7)) and back.velocity == pytest.approx((0.3, -0.2, 0.05))
    assert back.tilt_deg() == pytest.approx(math.degrees(math.acos(math.cos(0.1) * math.cos(-0.05))))
