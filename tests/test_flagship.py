"""The improved mode's pieces (issue: the flagship controller), each on its own (fast tier): the IMM
target estimator (manoeuvre vs noise, noise estimate, the same filter as filterpy's), the trailer
feed-forward (taylor.py), the depth-rate term of the compensated law, the noise schedule, the rotor
budget and the tilt barrier."""
import math

import numpy as np
import pytest

from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_control.flatness import FlatReference, RotorBudget
from flatservo_control.gains import GainError
from flatservo_control.ibvs import DynamicIBVS
from flatservo_control.modes import mode_config
from flatservo_control.reference import NoiseSchedule, SmootherParams
from flatservo_control.taylor import trailer
from flatservo_control.target_models import IMMTargetEstimator
from flatservo_vision.camera import PinholeCamera

RATE = 30.0


def feed(est, points, noise, seed=0):
    """Feed (t, x, y) samples with Gaussian noise [m]; -> per frame (t, mode probabilities)."""
    rng = np.random.default_rng(seed)
    out = []
    for t, x, y in points:
        est.update(t, (x + rng.normal(0, noise), y + rng.normal(0, noise)))
        out.append((t, est.mode_probabilities))
    return out


def straight_then_turn(t_turn=10.0, T=16.0, v=5.0, a_lat=4.0):
    """P at 5 m/s along x, then a constant lateral acceleration of 4 m/s^2 from t_turn (a turn's onset)."""
    for k in range(int(T * RATE)):
        t = k / RATE
        y = 0.5 * a_lat * (t - t_turn) ** 2 if t > t_turn else 0.0
        yield t, v * t, y


def test_imm_a_noise_only_stream_stays_constant_velocity():
    """1 px of noise (1 cm at 4 m) on a straight, steady car: the CV model keeps the probability (no
    manoeuvre is seen in the noise) and the estimator learns the noise (within 30 %)."""
    est = IMMTargetEstimator(0.0002, *mode_config("improved").ibvs_params().imm_q, p_stay=0.99)
    log = feed(est, straight_then_turn(t_turn=1e9, T=20.0), noise=0.01)
    after = [mu for t, mu in log if t > 5.0]
    share = np.mean([mu["cv"] > 0.5 for mu in after])
    assert share > 0.95, share
    assert math.sqrt(est.r2) == pytest.approx(0.01, rel=0.3)


def test_imm_a_manoeuvre_switches_the_models_within_a_bounded_time():
    """Clean detections (0.05 px): a 4 m/s^2 lateral acceleration begins at t = 10 s. The acceleration
    models take the probability from the constant-velocity one within 1.5 s (measured 1.13 s with IMM_Q
    (0.1, 10, 1000): the low-q CA/CJ models predict one frame tighter than CV, so the first centimetres of
    a turn look like CV; the lower q is what keeps 1 px of noise out of the reference) and keep it on
    at least 97 % of the frames after that; the estimate's acceleration is within 10 % of the truth
    at the end."""
    est = IMMTargetEstimator(0.0002, *mode_config("improved").ibvs_params().imm_q, p_stay=0.99)
    pts = list(straight_then_turn())
    before = feed(est, [p for p in pts if p[0] < 10.0], noise=0.0005)
    assert abs(est.at(10.0 - 1 / RATE)[2][1]) < 0.5  # no lateral acceleration (an eighth of the turn's) on the straight
    log = before + feed(est, [p for p in pts if p[0] >= 10.0], noise=0.0005, seed=1)
    after = [(t, mu["cv"] < 0.5) for t, mu in log if t >= 10.0]
    # the first frame from which the acceleration models hold the probability for 0.3 s (9 frames) running
    switched = next(t for i, (t, _) in enumerate(after) if all(ok for _, ok in after[i:i + 9]))
    assert switched - 10.0 <= 1.5, switched
    kept = [ok for t, ok in after if t > switched]
    assert np.mean(kept) >= 0.97, np.mean(kept)
    _, _, a, _ = est.at(16.0 - 1 / RATE)
    assert a[1] == pytest.approx(4.0, rel=0.1)


def test_imm_noise_estimate_ignores_a_step_but_follows_persistent_noise():
    """A velocity step (0 -> 3 m/s at once) moves the noise estimate little (its innovations are
    clipped); noise that stays is learnt within a few seconds."""
    est = IMMTargetEstimator(0.0002, *mode_config("improved").ibvs_params().imm_q)
    pts = [(k / RATE, 0.0 if k / RATE < 5 else 3.0 * (k / RATE - 5), 0.0) for k in range(int(8 * RATE))]
    feed(est, pts, noise=0.0)
    assert math.sqrt(est.r2) < 5 * 0.0002
    est = IMMTargetEstimator(0.0002, *mode_config("improved").ibvs_params().imm_q)
    feed(est, [(k / RATE, 0.0, 0.0) for k in range(int(4 * RATE))], noise=0.03)
    assert math.sqrt(est.r2) == pytest.approx(0.03, rel=0.3)


def test_imm_is_the_same_filter_as_filterpys():
    """The written-out IMM (all models and axes in one array) against filterpy.kalman.IMMEstimator with
    the same models, switching matrix and fixed noise, on a manoeuvring, noisy stream. Ours keeps the
    two axes apart: it drops the cross-axis terms that the mixing spread adds to filterpy's joint
    covariance, through which filterpy lets one axis' innovation correct the other's derivatives.
    Positions and velocities stay within 3 % of filterpy's (relative, 0.1 floor) and the model
    probabilities within 0.03; the accelerations and jerks differ more in the manoeuvre's transient
    (measured: up to 14 % and 41 %, printed)."""
    filterpy = pytest.importorskip("filterpy.kalman")
    from flatservo_control.target_models import _kinematic

    q, p_stay, sigma = (0.5, 30.0, 400.0), 0.97, 0.01
    ours = IMMTargetEstimator(sigma, *q, p_stay=p_stay, adapt_noise=False)
    ours.MU_MIN = 0.0
    filters = []
    for _ in q:
        kf = filterpy.KalmanFilter(dim_x=8, dim_z=2)
        kf.H = np.zeros((2, 8))
        kf.H[0, 0] = kf.H[1, 4] = 1.0
        kf.R = np.eye(2) * sigma ** 2
        filters.append(kf)
    imm = None
    dx = dmu = 0.0
    rng = np.random.default_rng(3)
    for k, (t, x, y) in enumerate(straight_then_turn(t_turn=3.0, T=6.0)):
        z = np.array([x + rng.normal(0, sigma), y + rng.normal(0, sigma)])
        ours.update(t, z)
        if k == 0:
            for kf in filters:
                kf.x = np.zeros(8)
                kf.x[0], kf.x[4] = z
                kf.P = np.diag([sigma ** 2, 25.0, 25.0, 25.0] * 2)
            imm = filterpy.IMMEstimator(filters, np.full(3, 1 / 3), ours.Pi)
            continue
        for order, (kf, qq) in enumerate(zip(filters, q), start=1):
            F1, Q1 = _kinematic(order, 1 / RATE, qq)
            kf.F, kf.Q = np.kron(np.eye(2), F1), np.kron(np.eye(2), Q1)
        imm.predict()
        imm.update(z)
        x_ours, _ = ours.combined()
        err = np.abs(x_ours.reshape(-1) - imm.x.reshape(-1)) / (np.abs(imm.x.reshape(-1)) + 0.1)
        dx = np.maximum(dx, err)
        dmu = max(dmu, float(np.max(np.abs(ours.mu - imm.mu))))
    print("max relative differences (x, vx, ax, jx, y, vy, ay, jy):", np.round(dx, 4), "mu", round(dmu, 4))
    assert max(dx[[0, 1, 4, 5]]) < 0.03 and dmu < 0.03, (dx, dmu)


def test_trailer_derivatives_are_those_of_the_integrated_robot():
    """taylor.trailer against the trailer ODE psi_dot = (P_dot . n) / d integrated numerically, and
    c = P - d h(psi) differentiated by a polynomial fit: velocity, acceleration and jerk agree."""
    def P(t, k):
        return [np.array([3 * t + 0.5 * np.sin(1.3 * t), 2 * np.sin(0.7 * t) + 0.1 * t * t]),
                np.array([3 + 0.65 * np.cos(1.3 * t), 1.4 * np.cos(0.7 * t) + 0.2 * t]),
                np.array([-0.845 * np.sin(1.3 * t), -0.98 * np.sin(0.7 * t) + 0.2]),
                np.array([-1.0985 * np.cos(1.3 * t), -0.686 * np.cos(0.7 * t)])][k]

    def d(t, k):
        return [1.1 + 0.05 * np.sin(0.4 * t), 0.02 * np.cos(0.4 * t), -0.008 * np.sin(0.4 * t), -0.0032 * np.cos(0.4 * t)][k]

    t0, psi0, h = 0.3, 0.4, 1e-4
    ts = t0 + h * np.arange(-6, 7)
    psi = [psi0]
    for t in np.arange(t0, ts[-1] - 1e-12, h):  # RK4 forward ...
        f = lambda tt, p: P(tt, 1) @ np.array([-np.sin(p), np.cos(p)]) / d(tt, 0)  # noqa: E731
        p = psi[-1]
        k1 = f(t, p); k2 = f(t + h / 2, p + h / 2 * k1); k3 = f(t + h / 2, p + h / 2 * k2); k4 = f(t + h, p + h * k3)
        psi.append(p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    back = [psi0]
    for t in np.arange(t0, ts[0] + 1e-12, -h):  # ... and backward
        f = lambda tt, p: P(tt, 1) @ np.array([-np.sin(p), np.cos(p)]) / d(tt, 0)  # noqa: E731
        p = back[-1]
        k1 = f(t, p); k2 = f(t - h / 2, p - h / 2 * k1); k3 = f(t - h / 2, p - h / 2 * k2); k4 = f(t - h, p - h * k3)
        back.append(p - h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    psis = np.array(back[:0:-1] + psi)
    c = np.array([P(t, 0) - d(t, 0) * np.array([np.cos(p), np.sin(p)]) for t, p in zip(ts, psis)])
    c_ders, psi_ders = trailer([P(t0, k) for k in range(4)], [d(t0, k) for k in range(4)], psi0)
    for k, tol in ((1, 1e-6), (2, 1e-4), (3, 2e-2)):
        fit = [np.polyder(np.poly1d(np.polyfit(ts - t0, c[:, i], 8)), k)(0.0) for i in range(2)]
        np.testing.assert_allclose(c_ders[k], fit, atol=tol)
    assert psi_ders[1] == pytest.approx(np.polyder(np.poly1d(np.polyfit(ts - t0, psis, 8)), 1)(0.0), abs=1e-6)


def test_the_compensated_law_holds_the_image_point_while_the_camera_climbs():
    """improved: with the virtual camera climbing at 1 m/s above a still P, the law's depth-rate term keeps
    x_m at x* (without it, x_m would drift by x* Z_dot / (Z k) = 0.27 * 1 / (4.1 * 28), 0.9 px)."""
    cam = PinholeCamera()
    gen = DynamicIBVS(cam, mode_config("improved").ibvs_params(hood_height=0.9), (0.0, 0.0, 0.0))
    P = (1.3, 0.0)
    dt = 0.005
    worst = 0.0
    for k in range(400):
        t = k * dt
        z, zdot = 5.0 + t, 1.0
        if k % 7 == 0:
            pose = (gen.x, gen.y, z, gen.psi)
            u, v, _ = cam.project((*P, 0.9), pose)
            gen.measure(t, u, v, pose)
        out = gen.step(t, dt, (z, zdot, 0.0, 0.0, 0.0))
        if t > 1.0:
            worst = max(worst, abs(out.x_m - gen.x_star) * cam.fx)
    assert worst < 0.1, worst


def test_noise_schedule_moves_from_clean_to_noisy_and_checks_every_set():
    s = mode_config("improved").smoother_schedule()
    ends = [(s.params_for(x).omega, s.params_for(x).k_v, s.params_for(x).cj, s.params_for(x).s_max) for x in (0.01, 5.0)]
    assert ends == [(s.clean.omega, s.clean.k_v, s.clean.cj, s.clean.s_max), (s.noisy.omega, s.noisy.k_v, s.noisy.cj, s.noisy.s_max)]
    omegas = [s.params_for(x).omega for x in np.geomspace(0.1, 2.0, 30)]
    assert all(a >= b for a, b in zip(omegas, omegas[1:]))
    assert s.feedforward_weight(0.01) == 1.0 and s.feedforward_weight(5.0) == 0.0
    with pytest.raises(GainError):
        NoiseSchedule(SmootherParams(), SmootherParams(), 1.0, 0.5)
    assert mode_config("paper").smoother_schedule() is None


def test_rotor_budget_gives_up_yaw_first_then_tilt_acceleration():
    p = QuadrotorParams()
    b = RotorBudget(p)
    assert b.fit(9.81, 1.0, -2.0, 0.5) == (9.81, 1.0, -2.0, 0.5) and b.last_scaled == 0
    u = b.fit(9.81, 5.0, 0.0, 50.0)            # yaw beyond the authority: u4 cut, u2 kept
    assert u[1] == 5.0 and 0 < u[3] < 50.0 and b.last_scaled == 1
    u = b.fit(12.0, 150.0, 30.0, 3.0)          # pitch and roll beyond: scaled together, yaw dropped
    assert u[3] == 0.0 and u[1] / u[2] == pytest.approx(5.0) and u[1] < 150.0
    for cmd in ((12.0, 150.0, 30.0, 3.0), (30.0, 0.0, 0.0, 0.0), (2.0, -80.0, 80.0, -9.0)):
        T = p.thrusts_for(b.fit(*cmd))
        assert min(T) >= p.thrust_min and max(T) <= p.thrust_max


def _fly_sideways(ctrl, steps: int, z_ref=None) -> float:
    """The worst tilt [deg] of a quadrotor under `ctrl` whose reference asks for 9 m/s^2 sideways (ramped in
    over 0.5 s) -- impossible within the tilt cap -- at 5 m, or at the altitude z_ref(t) -> (z, 4 derivatives)."""
    from flatservo_sim.quadrotor import Quadrotor

    quad = Quadrotor(QuadrotorParams())
    quad.state = [0.0, 0.0, 5.0] + [0.0] * 9
    worst = 0.0
    for k in range(steps):
        t = k * 0.005
        a = 9.0 * min(1.0, t / 0.5)
        z = (5.0, 0.0, 0.0, 0.0, 0.0) if z_ref is None else z_ref(t)
        ref = FlatReference((0.0,) * 5, (a * t * t / 2, a * t, a, 0.0, 0.0), z, (0.0, 0.0, 0.0))
        u = ctrl.compute(quad.state, ref, 0.005)
        quad.step(quad.realisable(u)[0], 0.001, steps=5)
        s = quad.state
        worst = max(worst, math.degrees(math.acos(math.cos(s[3]) * math.cos(s[4]))))
    return worst


def test_tilt_barrier_keeps_the_tilt_under_its_cap_against_an_impossible_reference():
    """A reference that asks for 9 m/s^2 sideways (42.5 deg): the improved controller tilts to its cap
    (modes.TILT_CAP_DEG, + 1 deg for the discrete steps), not beyond; without the cap it goes past it."""
    from flatservo_control.modes import TILT_CAP_DEG

    p = QuadrotorParams()
    capped = _fly_sideways(mode_config("improved").controller(u1_max=p.u1_max, g=p.g, vehicle=p), 400)
    import dataclasses
    uncapped = _fly_sideways(dataclasses.replace(mode_config("improved"), adaptive=False).controller(u1_max=p.u1_max, g=p.g), 400)
    assert capped <= TILT_CAP_DEG + 1.0 < uncapped, (capped, uncapped)


def test_tilt_barrier_holds_the_cap_while_the_vertical_thrust_eases_off():
    """The same impossible sideways demand (9 m/s^2) under an altitude reference that climbs and brakes
    (z_dd swinging +-2.5 m/s^2, so the vertical thrust G rises and falls): the barrier on |r| alone lets
    the tilt pass the cap as G falls (past the safety envelope's 38 deg); with the guard band
    (modes.TILT_GUARD_DEG: the barrier on the tilt itself, allowing for G's motion) it stays within
    0.5 deg of the cap."""
    import dataclasses

    from flatservo_control.modes import TILT_CAP_DEG
    from flatservo_experiments.evaluation import SAFETY_ENVELOPE

    w, amp = 2 * math.pi / 4.0, 1.0

    def climb_and_brake(t):
        s, c = math.sin(w * t), math.cos(w * t)
        return 5.0 + amp * s, amp * w * c, -amp * w ** 2 * s, -amp * w ** 3 * c, amp * w ** 4 * s

    p = QuadrotorParams()
    ctrl = mode_config("improved").controller(u1_max=p.u1_max, g=p.g, vehicle=p)
    guarded = _fly_sideways(ctrl, 800, climb_and_brake)
    unguarded = _fly_sideways(dataclasses.replace(mode_config("improved").controller(u1_max=p.u1_max, g=p.g, vehicle=p),
                                                  tilt_guard_deg=math.inf), 800, climb_and_brake)
    envelope = next(b for m, _, b in SAFETY_ENVELOPE if m == "max_tilt_deg")
    assert ctrl.tilt_bound_active > 0
    assert guarded <= TILT_CAP_DEG + 0.5 < envelope < unguarded, (guarded, unguarded)
