"""Camera geometry: eq. 8, projection, eq. 10-14 against finite differences."""
import math

import numpy as np
import pytest

from flatservo_vision.camera import (PinholeCamera, interaction_matrix, interaction_matrix_planar,
                                     interaction_matrix_planar_inverse)

CAM = PinholeCamera()
RNG = np.random.default_rng(1)


def rot(axis, a):
    c, s = math.cos(a), math.sin(a)
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_eq8_roundtrip_and_principal_point():
    assert CAM.pixel_to_metric(320, 240) == (0.0, 0.0)
    for u, v in RNG.uniform(0, 640, (20, 2)):
        assert np.allclose(CAM.metric_to_pixel(*CAM.pixel_to_metric(u, v)), (u, v))
    assert CAM.pixel_to_metric(720, 240) == pytest.approx((1.0, 0.0))


def test_projection_axes_follow_conventions():
    # heading psi = 0 (east): a point ahead appears right of centre (u > cx), a point to the
    # vehicle's right (south, -y) appears below centre (v > cy)
    pose = (0.0, 0.0, 5.0, 0.0)
    u, v, z = CAM.project((1.0, 0.0, 0.0), pose)
    assert u > CAM.cx and v == pytest.approx(CAM.cy) and z == 5.0
    u, v, _ = CAM.project((0.0, -1.0, 0.0), pose)
    assert v > CAM.cy and u == pytest.approx(CAM.cx)
    # rotate the vehicle by +90 deg (heading north): the point north is now ahead
    u, v, _ = CAM.project((0.0, 1.0, 0.0), (0, 0, 5.0, math.pi / 2))
    assert u == pytest.approx(CAM.cx + 80.0) and v == pytest.approx(CAM.cy)
    assert math.isnan(CAM.project((0, 0, 6.0), pose)[0])  # behind the camera


def test_backprojection_inverts_projection():
    for _ in range(50):
        pose = (*RNG.uniform(-10, 10, 2), RNG.uniform(3, 8), RNG.uniform(-4, 4))
        P = (*RNG.uniform(-3, 3, 2) + np.array(pose[:2]), 0.9)
        u, v, _ = CAM.project(P, pose)
        assert np.allclose(CAM.backproject_to_height(u, v, pose, 0.9), P[:2], atol=1e-9)
    with pytest.raises(ValueError):
        CAM.backproject_to_height(1, 1, (0, 0, 0.5, 0), 0.9)


def test_project_many_matches_project():
    pts = np.column_stack([RNG.uniform(-3, 3, (30, 2)), np.full(30, 0.5)])
    pose = (0.3, -0.2, 5.0, 0.7)
    many = CAM.project_many(pts, pose)
    for p, row in zip(pts, many):
        assert np.allclose(CAM.project(p, pose), row)


def test_interaction_matrix_eq10_matches_finite_differences():
    dt = 1e-6
    for _ in range(25):
        X = np.array([*RNG.uniform(-2, 2, 2), RNG.uniform(2, 8)])  # point in the camera frame
        V = RNG.uniform(-1, 1, 6)                                  # (v, omega) in the camera frame
        s0 = X[:2] / X[2]
        # camera moves by v dt and rotates by omega dt: point coordinates in the new frame
        R = rot(0, V[3] * dt) @ rot(1, V[4] * dt) @ rot(2, V[5] * dt)
        X1 = R.T @ (X - V[:3] * dt)
        s1 = X1[:2] / X1[2]
        fd = (s1 - s0) / dt
        L = interaction_matrix(s0[0], s0[1], X[2])
        assert np.allclose(fd, L @ V, atol=1e-4), (fd, L @ V)


def test_planar_eq12_sign_convention_omega_r_is_minus_psidot():
    """eq. 12 with the robot of eq. 6 moving in a Z-up world: omega_r = -psi_dot."""
    dt = 1e-6
    for _ in range(25):
        x, y, psi = *RNG.uniform(-5, 5, 2), RNG.uniform(-3, 3)
        z, hP = 5.0, 0.9
        P = (x + RNG.uniform(0.5, 2), y + RNG.uniform(-1, 1), hP)
        v_r, psi_dot = RNG.uniform(-2, 2), RNG.uniform(-1, 1)
        s0 = np.array(CAM.pixel_to_metric(*CAM.project(P, (x, y, z, psi))[:2]))
        pose1 = (x + v_r * math.cos(psi) * dt, y + v_r * math.sin(psi) * dt, z, psi + psi_dot * dt)
        s1 = np.array(CAM.pixel_to_metric(*CAM.project(P, pose1)[:2]))
        fd = (s1 - s0) / dt
        L = interaction_matrix_planar(s0[0], s0[1], z - hP)
        assert np.allclose(fd, L @ [v_r, -psi_dot], atol=1e-4)
        assert not np.allclose(fd, L @ [v_r, psi_dot], atol=1e-3) or abs(psi_dot) < 1e-3


def test_eq14_inverts_eq12():
    for _ in range(50):
        xm, ym, Z = RNG.uniform(0.05, 0.8) * RNG.choice([-1, 1]), RNG.uniform(-0.6, 0.6), RNG.uniform(1, 10)
        assert np.allclose(interaction_matrix_planar_inverse(xm, ym, Z) @ interaction_matrix_planar(xm, ym, Z), np.eye(2))
    with pytest.raises(ZeroDivisionError):
        interaction_matrix_planar_inverse(0.0, 0.1, 4.0)


def test_camera_info_fields_and_validation():
    f = CAM.camera_info_fields()
    assert f["k"] == [400.0, 0, 320.0, 0, 400.0, 240.0, 0, 0, 1]
    assert f["p"][:3] == [400.0, 0.0, 320.0] and len(f["p"]) == 12 and len(f["d"]) == 5
    assert (f["width"], f["height"]) == (640, 480)
    with pytest.raises(ValueError, match="fx"):
        PinholeCamera(fx=float("nan"))
    with pytest.raises(ValueError, match="focal"):
        PinholeCamera(fx=-1)
    with pytest.raises(ValueError, match="size"):
        PinholeCamera(width=0)


def test_padded_ground_matches_the_wrapped_tile():
    """The renderer's fast path (a wrapped margin around the texture, no border handling) draws the
    ground the tile with BORDER_WRAP draws: within one grey level (the interpolation's rounding of a
    shifted coordinate), on at most 1 % of the pixels; above the margin's reach it is the wrap path."""
    import cv2

    from flatservo_vision.scene import WRAP_MARGIN_PX, SceneRenderer

    r = SceneRenderer(PinholeCamera(640, 480, 400, 400, 320, 240))
    cam, rng = r.camera, np.random.default_rng(5)
    out, ref = np.empty((480, 640, 3), np.uint8), np.empty((480, 640, 3), np.uint8)
    for z in list(rng.uniform(0.5, 14.0, 40)) + [40.0]:
        x, y, psi = rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(-4, 4)
        r._ground((x, y, z, psi), out)
        c, s, m = math.cos(psi), math.sin(psi), r.p.texture_m_per_px
        x, y, a = x % r._tile_m, y % r._tile_m, z / cam.fx
        M = np.array([[a * c / m, a * s / m, (x - a * cam.cx * c - a * cam.cy * s) / m],
                      [a * s / m, -a * c / m, (y - a * cam.cx * s + a * cam.cy * c) / m]])
        cv2.warpAffine(r.texture, M, (640, 480), dst=ref, flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                       borderMode=cv2.BORDER_WRAP)
        d = np.abs(out.astype(int) - ref)
        assert d.max() <= 1 and (d.max(axis=2) > 0).mean() < 0.01, (z, d.max(), (d.max(axis=2) > 0).mean())
        if z * 400 / cam.fx / m > WRAP_MARGIN_PX + 400:  # footprint beyond the margin: the exact wrap path
            assert d.max() == 0
