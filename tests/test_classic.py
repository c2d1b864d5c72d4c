"""The classic IBVS baseline (flatservo_control.classic): its interaction matrix against the camera
model, the sign of its law, the velocity-tracking controller on the plant, and a closed loop (fast)."""
import math

import numpy as np
import pytest

from flatservo_control.classic import VelocityController, classic_screw, interaction_matrix
from flatservo_control.gains import AltitudeGains, ClassicGains, GainError
from flatservo_control.flatness import FlatReference
from flatservo_vision.camera import PinholeCamera


def camera_moved(pose, screw, dt):
    """The camera pose (x, y, z, psi) after moving dt with the screw (v_x, v_y, v_z, omega_z) given in
    its own frame (x forward, y right, z down)."""
    x, y, z, psi = pose
    vx, vy, vz, wz = screw
    c, s = math.cos(psi), math.sin(psi)
    return x + (vx * c + vy * s) * dt, y + (vx * s - vy * c) * dt, z - vz * dt, psi - wz * dt


@pytest.mark.parametrize("screw", [(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1), (0.3, -0.7, 0.2, -0.4)])
def test_interaction_matrix_predicts_the_image_motion_of_the_camera_model(screw):
    cam = PinholeCamera()
    pose = (1.0, -2.0, 6.0, 0.7)
    point = (3.1, -1.2, 0.8)
    u, v, depth = cam.project(point, pose)
    xm, ym = cam.pixel_to_metric(u, v)
    h = 1e-6
    u2, v2, _ = cam.project(point, camera_moved(pose, screw, h))
    u1, v1, _ = cam.project(point, camera_moved(pose, screw, -h))
    dx, dy = (np.array(cam.pixel_to_metric(u2, v2)) - np.array(cam.pixel_to_metric(u1, v1))) / (2 * h)
    L = np.array(interaction_matrix(xm, ym, depth))
    assert np.allclose(L @ np.array(screw, float), (dx, dy), atol=1e-6)


def test_the_screw_solves_the_law_with_the_least_norm():
    xm, ym, xs, ys, Z, lam, vz = 0.4, -0.25, 0.27, 0.0, 4.5, 3.0, 0.3
    V = np.array(classic_screw(xm, ym, xs, ys, Z, lam, vz))
    L = np.array(interaction_matrix(xm, ym, Z))
    L3, Lz = L[:, [0, 1, 3]], L[:, 2]
    rhs = -lam * np.array([xm - xs, ym - ys]) - Lz * vz
    assert np.allclose(L3 @ V, rhs, atol=1e-12)
    assert np.allclose(V, np.linalg.pinv(L3) @ rhs, atol=1e-12)  # the Moore-Penrose solution


def test_the_law_drives_the_image_error_to_zero_and_the_other_sign_diverges():
    """Sign test: a point ahead of and beside the desired one; integrate the image motion the screw
    causes (eq. 9): |e| decays at ~lambda; with the law's sign flipped it grows."""
    Z, lam, dt = 4.5, 2.0, 0.005
    xs, ys = 0.27, 0.0
    for sign, expect_decay in ((1.0, True), (-1.0, False)):
        xm, ym = 0.5, -0.2
        e0 = math.hypot(xm - xs, ym - ys)
        for _ in range(400):  # 2 s
            V = sign * np.array(classic_screw(xm, ym, xs, ys, Z, lam))
            L = np.array(interaction_matrix(xm, ym, Z))
            d = L @ np.array([V[0], V[1], 0.0, V[2]])
            xm, ym = xm + d[0] * dt, ym + d[1] * dt
        e = math.hypot(xm - xs, ym - ys)
        if expect_decay:
            assert e < e0 * math.exp(-lam * 2.0) * 1.5, (e, e0)
        else:
            assert e > e0, (e, e0)
    # a point ahead of the desired one (x_m > x*): the camera moves forward (+x of its frame)
    assert classic_screw(0.5, 0.0, xs, ys, Z, lam)[0] > 0


def test_gains_are_validated():
    with pytest.raises(GainError, match="lam < kv < w_att"):
        ClassicGains(lam=5.0, kv=4.0)
    with pytest.raises(GainError, match="lam"):
        ClassicGains(lam=-1.0)


def test_the_velocity_controller_brings_the_plant_to_the_demanded_velocity():
    from flatservo_common.world.vehicle import QuadrotorParams
    from flatservo_sim.quadrotor import Quadrotor

    p = QuadrotorParams()
    quad = Quadrotor(p)
    quad.state = [0.0, 0.0, 5.0, 0.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    ctrl = VelocityController(ClassicGains(), AltitudeGains(), a_max=5.66, g=p.g, u1_max=p.u1_max)
    u = ctrl.compute(quad.state, FlatReference((0, 0, 0, 0, 0), (0, 0, 0, 0, 0), (5, 0, 0, 0, 0), (0.6, 0, 0)), 0.005)
    assert u[0] == pytest.approx(p.g) and abs(u[1]) < 1e-12 and abs(u[2]) < 1e-12  # hover at rest
    ref = FlatReference((0, 2.0, 0, 0, 0), (0, -1.0, 0, 0, 0), (5, 0, 0, 0, 0), (0.6, 0.3, 0))
    for _ in range(600):  # 3 s at 200 Hz, plant at 1 kHz
        quad.step(ctrl.compute(quad.state, ref, 0.005), 0.001, steps=5)
    s = quad.state
    assert s[6] == pytest.approx(2.0, abs=0.02) and s[7] == pytest.approx(-1.0, abs=0.02)
    assert s[11] == pytest.approx(0.3, abs=0.02) and s[2] == pytest.approx(5.0, abs=0.02)


def test_classic_follows_paper_4_2_in_closed_loop():
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate, safety_violations
    from flatservo_sim.simulator import SimConfig, run

    log = run(load_scenario("paper-4.2"), SimConfig(mode="classic", duration=60.0))
    m = evaluate(log.frames, log.ticks, log.meta)
    assert m["controller"] == "classic"
    assert m["fov_fraction"] == 1.0
    assert m["pixel_rms_px"] < 1.0, m["pixel_rms_px"]     # measured 0.03 px (200 s, no wind)
    assert not safety_violations(m), safety_violations(m)


@pytest.mark.parametrize("mode", ["paper", "improved", "classic"])
def test_every_modes_controller_keeps_the_controller_contract(mode):
    """contract.Controller, the same checks for each mode's controller: it is one (runtime-checked Protocol), a hover
    reference at the hover state gives four finite inputs with u1 = g and no torque, a reference 1 m ahead in x moving at
    1 m/s (classic tracks the velocity, the others both) tilts towards it (pitch acceleration > 0, eq. 28:
    x_dd = G tan(theta) at psi = 0) and a reference far above clips u1
    (counted); state and reference are not changed."""
    from flatservo_common.world.vehicle import QuadrotorParams
    from flatservo_control.contract import Controller
    from flatservo_control.modes import mode_config

    p = QuadrotorParams()
    make = lambda: mode_config(mode).controller(u1_max=p.u1_max, g=p.g, vehicle=p)  # noqa: E731
    ctrl = make()
    assert isinstance(ctrl, Controller)
    hover = [0.0, 0.0, 5.0] + [0.0] * 9
    ref = FlatReference(z=(5.0, 0.0, 0.0, 0.0, 0.0))
    u = ctrl.compute(list(hover), ref, 0.005)
    assert len(u) == 4 and all(isinstance(a, float) and math.isfinite(a) for a in u)
    assert u[0] == pytest.approx(p.g, rel=1e-9) and max(abs(a) for a in u[1:]) < 1e-9
    state = list(hover)
    ahead = FlatReference(x=(1.0, 1.0, 0.0, 0.0, 0.0), z=(5.0, 0.0, 0.0, 0.0, 0.0))
    u = make().compute(state, ahead, 0.005)
    assert u[1] > 0 and state == hover and ahead.x == (1.0, 1.0, 0.0, 0.0, 0.0)
    far = make()
    u = far.compute(list(hover), FlatReference(z=(500.0, 0.0, 0.0, 0.0, 0.0)), 0.005)
    assert u[0] <= p.u1_max + 1e-9 and far.u1_clipped == 1
