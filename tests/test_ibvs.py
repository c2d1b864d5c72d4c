"""Dynamic IBVS generator (eq. 6-17), loop closure and target-motion compensation."""
import math

import numpy as np
import pytest

from flatservo_control.gains import IBVSGains
from flatservo_control.ibvs import DynamicIBVS, IBVSParams, TargetEstimator
from flatservo_vision.camera import PinholeCamera

CAM = PinholeCamera()
Z_D, H_P = 5.0, 0.9


def drive(gen, target_fn, T, dt=0.005, frame_dt=1 / 30, quad_pose_fn=None):
    """Run the generator against a target moving as target_fn(t) (world XY of P)."""
    log = []
    next_frame = 0.0
    for k in range(int(round(T / dt))):
        t = k * dt
        if t >= next_frame - 1e-12:
            pose = quad_pose_fn(t, gen) if quad_pose_fn else (gen.x, gen.y, Z_D, gen.psi)
            u, v, _ = CAM.project((*target_fn(t), H_P), pose)
            gen.measure(t, u, v, pose)
            next_frame += frame_dt
        out = gen.step(t, dt, Z_D)
        log.append((t, out.x_m, out.y_m, out.v_r, out.omega_r, out.x, out.y, out.psi))
    return np.array(log)


@pytest.mark.parametrize("dt, expected", [
    (0.005, lambda e0, t, dt: e0 * (1 - 28 * dt) ** round(t / dt)),   # the 200 Hz discrete law
    (0.0002, lambda e0, t, dt: e0 * math.exp(-28 * t)),               # e_dot = -k e (eq. 15-17)
])
def test_static_target_image_error_decays_at_rate_k(dt, expected):
    gen = DynamicIBVS(CAM, IBVSParams(), (0.0, 0.0, 0.0))
    log = drive(gen, lambda t: (1.6, 0.4), 1.0, dt=dt)
    x_star, y_star = gen.x_star, gen.y_star
    e0 = np.hypot(log[0, 1] - x_star, log[0, 2] - y_star)
    i = np.searchsorted(log[:, 0], 0.1 - 1e-9)
    e = np.hypot(log[i, 1] - x_star, log[i, 2] - y_star)
    assert e0 > 0.05
    assert e == pytest.approx(expected(e0, log[i, 0], dt), rel=0.05)
    assert np.hypot(log[-1, 1] - x_star, log[-1, 2] - y_star) < 1e-6


def test_proportional_law_trails_moving_target_compensation_removes_it():
    V = 3.0
    target = lambda t: (V * t + 1.107, 0.0)  # noqa: E731  - P ahead of the camera, car at 3 m/s
    res = {}
    for comp in (False, True):
        gen = DynamicIBVS(CAM, IBVSParams(compensate=comp, hold_between_frames=not comp), (0.0, 0.0, 0.0))
        log = drive(gen, target, 8.0)
        tail = log[log[:, 0] > 6]
        pose_err_px = []
        for t, *_r, x, y, psi in tail:  # true image error of P seen from the generated pose
            u, v, _ = CAM.project((*target(t), H_P), (x, y, Z_D, psi))
            pose_err_px.append(u - 428.0)
        res[comp] = np.mean(np.abs(pose_err_px))
    predicted = CAM.fx * V / ((Z_D - H_P) * 28)           # f v / (Z k) pixels
    assert res[False] == pytest.approx(predicted, rel=0.6)  # plus the per-frame hold lag
    assert res[False] > 8.0
    assert res[True] < 0.05


def test_generator_closes_on_measured_pose_not_on_its_own():
    """Virtual-camera closure: a quadrotor lagging 0.5 m behind the generated pose does not
    change what the generator converges to."""
    target = lambda t: (2.0, 0.3)  # noqa: E731
    lag = lambda t, g: (g.x - 0.5, g.y + 0.2, Z_D + 0.1, g.psi + 0.05)  # noqa: E731
    a = DynamicIBVS(CAM, IBVSParams(), (0.0, 0.0, 0.0))
    b = DynamicIBVS(CAM, IBVSParams(), (0.0, 0.0, 0.0))
    la, lb = drive(a, target, 2.0), drive(b, target, 2.0, quad_pose_fn=lag)
    assert np.allclose(la[-1, 5:], lb[-1, 5:], atol=1e-6)


def test_invalid_measurements_are_rejected_and_counted():
    gen = DynamicIBVS(CAM, IBVSParams(), (0.0, 0.0, 0.0))
    assert not gen.measure(0.0, math.nan, 100, (0, 0, 5, 0))
    assert not gen.measure(0.0, 100, 100, (0, 0, 0.5, 0))  # camera below the hood
    assert gen.rejected == 2
    out = gen.step(0.0, 0.005, Z_D)
    assert not out.has_target and out.v_r == 0.0 and out.omega_r == 0.0


def test_desired_point_must_not_be_on_the_vertical_axis():
    with pytest.raises(ValueError, match="x\\* != 0"):
        DynamicIBVS(CAM, IBVSParams(desired_px=(320.0, 200.0)), (0, 0, 0))
    with pytest.raises(ValueError):
        IBVSParams(gains=IBVSGains(k1=-1.0))


def test_estimator_tracks_accelerating_target():
    est = TargetEstimator(jerk_psd=2.0, meas_sigma_m=0.005, estimate_velocity=True)
    for k in range(300):
        t = k / 30
        est.update(t, (1.0 + 2.0 * t + 0.25 * t * t, -0.5 * t))
    p, v, a = est.at(10.0)
    assert v[0] == pytest.approx(2.0 + 0.5 * 10.0, abs=0.02) and a[0] == pytest.approx(0.5, abs=0.02)
    assert v[1] == pytest.approx(-0.5, abs=0.02) and p[1] == pytest.approx(-5.0, abs=0.01)


def test_reference_packing_round_trips_with_the_measurement_stamp_and_target_state():
    from flatservo_control.flatness import FlatReference
    from flatservo_control.generator import REFERENCE_NAMES, pack_reference, unpack_reference
    from flatservo_control.ibvs import IBVSOutput
    import dataclasses

    ref = FlatReference(tuple(range(5)), tuple(range(5, 10)), tuple(range(10, 15)), (15.0, 16.0, 17.0))
    fields = [f.name for f in dataclasses.fields(IBVSOutput)]
    out = IBVSOutput(**{f: float(20 + i) for i, f in enumerate(fields)})
    out = dataclasses.replace(out, target_state=1, target_sigma=0.25)
    values = pack_reference(ref, out, 3.5)
    assert len(values) == len(REFERENCE_NAMES) and REFERENCE_NAMES[-3:] == ("t_meas", "target_state", "target_sigma")
    r = unpack_reference(values)
    assert r.flat == FlatReference(*(tuple(float(a) for a in x) for x in (ref.x, ref.y, ref.z, ref.psi)))
    assert r.gen == (out.x, out.y, out.psi, out.v_r, out.omega_r, out.x_m, out.y_m) and r.t_meas == 3.5
    assert r.target_state == 1 and r.target_sigma == 0.25
    with pytest.raises(ValueError):
        unpack_reference(values[:-1])
    with pytest.raises(ValueError, match="target_state"):
        unpack_reference(values[:-2] + [7.0, 0.0])


def test_a_blob_a_little_smaller_than_this_tracks_whole_hoods_is_refused_as_partial():
    """Whole hoods of a rendered run show ~1.013 of the geometric area (anti-aliasing). A blob cut by 11 % (a
    bridge's edge: 3.5 px of centroid at 8 m) is above the geometric floor (0.9) but below the learnt share by
    more than area_tolerance + the half-pixel band: refused. A whole one is still taken; without a learnt
    share (the first detections) only the floor applies."""
    from flatservo_control.modes import mode_config

    params = mode_config("improved").ibvs_params()
    gen = DynamicIBVS(CAM, params, (0.0, 0.0, 0.0))
    pose = (0.0, 0.0, 8.0, 0.0)
    expected = CAM.fx * CAM.fy * params.hood_area / (8.0 - params.hood_height) ** 2
    u, v = gen.desired_px
    assert gen.measure(0.0, u, v, pose, area=0.92 * expected)          # nothing learnt: the floor only
    for k in range(1, 60):
        assert gen.measure(k / 30, u, v, pose, area=1.013 * expected * (1 + 0.004 * math.sin(k)))
    assert abs(gen.area_share - 1.013) < 0.01
    assert not gen.measure(60 / 30, u, v, pose, area=0.89 * 1.013 * expected)
    assert gen.rejections["partial"] == 1
    assert gen.measure(61 / 30, u, v, pose, area=0.985 * 1.013 * expected)  # noise-sized: taken
    floor = 1.013 * (1 - params.area_tolerance - 2 / math.sqrt(expected))
    assert 0.9 < floor < 0.97
