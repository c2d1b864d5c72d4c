"""Target loss as a mode (flatservo_control.target_loss): the state machine, the gate, the bounded
prediction, the search climb and confirmed re-acquisition, in milliseconds (no plant)."""
import math

import numpy as np
import pytest

from flatservo_control.generator import TrajectoryGenerator
from flatservo_control.ibvs import TargetEstimator
from flatservo_control.target_models import IMMTargetEstimator
from flatservo_control.modes import mode_config
from flatservo_control.target_loss import (PREDICTING, SEARCHING, TRACKING, AltitudeOffset, LossPolicy,
                                           LossPolicyError, TargetTracker)
from flatservo_vision.camera import PinholeCamera

RATE = 30.0


def tracker(**kw):
    return TargetTracker(LossPolicy(**kw), lambda: TargetEstimator(30.0, 0.005, True), latency_s=0.005)


def feed(tr, t0, t1, path, rate=RATE):
    """Detections of P on path(t) at `rate` on [t0, t1); returns the results."""
    out = []
    for k in range(int(round((t1 - t0) * rate))):
        t = t0 + k / rate
        out.append(tr.measure(t, path(t)))
    return out


def straight(t):
    return (4.0 * t, 0.0)


@pytest.mark.parametrize("kw", [{"track_timeout_s": 0}, {"predict_horizon_s": -1}, {"gate_chi2": math.nan},
                                {"confirm_frames": 0}, {"confirm_frames": 2.5}, {"fov_guard_on": 0.4},
                                {"search_ceiling_m": True}])
def test_bad_policies_are_refused_naming_the_parameter(kw):
    with pytest.raises(LossPolicyError, match=next(iter(kw))):
        LossPolicy(**kw)


def test_nothing_is_tracked_before_confirm_frames_consistent_detections():
    tr = tracker()
    res = feed(tr, 0.0, 4 / RATE, straight)
    assert res == ["candidate"] * 3 + ["accepted"]
    assert tr.step(4 / RATE)[0] == TRACKING


def test_tracking_predicting_searching_by_the_age_of_the_last_detection():
    p = LossPolicy()
    tr = tracker()
    feed(tr, 0.0, 2.0, straight)
    assert tr.counts["acquisitions"] == 1 and tr.counts["candidates"] == 4 and tr.counts["accepted"] == 57
    t_last = 2.0 - 1 / RATE
    lat = 0.005
    assert tr.step(t_last + lat + p.track_timeout_s - 1e-3)[0] == TRACKING
    state, pva, sigma = tr.step(t_last + lat + p.track_timeout_s + 0.01)
    assert state == PREDICTING and sigma > 0
    # coasting on the model: the prediction follows the straight line
    t = t_last + lat + p.track_timeout_s + p.predict_horizon_s - 0.01
    state, (pos, vel, _), sigma_late = tr.step(t)
    assert state == PREDICTING and pos[0] == pytest.approx(4.0 * t, abs=0.05) and sigma_late > sigma
    state, (pos, vel, acc), _ = tr.step(t + 0.05)
    # on along the straight road, slowing (drift_tau_s): the acceleration is the velocity's own decay, no turn
    assert state == SEARCHING and acc[0] == pytest.approx(-vel[0] / p.drift_tau_s) and abs(acc[1]) < 1e-9
    assert [s for _, _, s in tr.transitions][-3:] == [TRACKING, PREDICTING, SEARCHING]


def test_the_search_follows_the_road_of_a_car_that_kept_turning():
    """A car on a 20 m circle at 5 m/s (0.25 rad/s) goes under a bridge: the search's point keeps turning with it
    (3 s later it is 3 m from the car, the straight line 7 m), its speed decaying, its acceleration the derivative
    of its velocity."""
    p = LossPolicy()
    tr = tracker()
    w, r = 0.25, 20.0

    def circle(t):
        return (r * math.sin(w * t), r * (1 - math.cos(w * t)))

    feed(tr, 0.0, 4.0, circle)
    t_s = 4.0 - 1 / RATE + 0.005 + p.track_timeout_s + p.predict_horizon_s
    t = t_s + 3.0
    state, (pos, vel, acc), _ = tr.step(t)
    truth = circle(t - 0.005)
    assert state == SEARCHING and math.dist(pos, truth) < 3.0, (pos, truth)
    # the straight line from where the coasting ended is much farther off
    p_end, v_end = tr.hold[1], tr.hold[2]
    straight_line = (p_end[0] + v_end[0] * 3.0, p_end[1] + v_end[1] * 3.0)
    assert math.dist(straight_line, truth) > 2 * math.dist(pos, truth)
    h = 1e-4
    _, (p2, v2, _), _ = tr.step(t + h)
    assert [(b - a) / h for a, b in zip(pos, p2)] == pytest.approx(list(vel), abs=1e-3)
    assert [(b - a) / h for a, b in zip(vel, v2)] == pytest.approx(list(acc), abs=1e-3)


def test_searching_never_extrapolates_without_bound():
    """Hours without a detection: the held point moves at most |v| tau past where the coasting ended."""
    p = LossPolicy()
    tr = tracker()
    feed(tr, 0.0, 2.0, straight)
    t_s = 2.0 - 1 / RATE + 0.005 + p.track_timeout_s + p.predict_horizon_s
    far = [tr.step(t)[1][0][0] for t in (t_s + 1.0, t_s + 60.0, t_s + 3600.0)]
    end = 4.0 * t_s
    assert far[0] < far[1] <= far[2] <= end + 4.0 * p.drift_tau_s + 0.1
    assert abs(tr.step(t_s + 3600.0)[1][1][0]) < 1e-6  # the velocity has decayed


def test_a_detection_300_px_away_is_not_followed():
    """A jump of 300 px (~3 m at the nominal depth) is outside the gate while TRACKING; if the jumped
    point persists, the track times out and the new point is confirmed through SEARCHING."""
    tr = tracker()
    feed(tr, 0.0, 2.0, straight)
    jumped = lambda t: (4.0 * t, 3.0)  # noqa: E731
    res = feed(tr, 2.0, 2.3, jumped)
    assert set(res) == {"gated"}
    for k in range(int(2.0 * 200)):  # the loop runs at 200 Hz meanwhile
        tr.step(2.0 + k / 200)
    assert tr.state == SEARCHING
    res = feed(tr, 4.0, 4.5, jumped)
    assert "accepted" in res and tr.step(4.5)[0] == TRACKING


def test_random_pixels_never_confirm_a_track():
    rng = np.random.default_rng(1)
    tr = tracker()
    for k in range(3000):  # 100 s of random points over a 15 m x 11 m footprint
        tr.measure(k / RATE, (float(rng.uniform(-7.5, 7.5)), float(rng.uniform(-5.5, 5.5))))
    assert tr.counts["acquisitions"] == 0 and tr.est is None


def test_reacquisition_from_predicting_needs_confirmation_and_resumes_the_track():
    p = LossPolicy()
    tr = tracker()
    feed(tr, 0.0, 2.0, straight)
    t = 2.0 + p.track_timeout_s + 0.1
    assert tr.step(t)[0] == PREDICTING
    res = feed(tr, t, t + p.confirm_frames / RATE, straight)
    assert res[:-1] == ["candidate"] * (p.confirm_frames - 1) and res[-1] == "accepted"
    assert tr.counts["acquisitions"] == 2  # the first acquisition and this one
    state, (pos, vel, _), _ = tr.step(t + p.confirm_frames / RATE)
    assert state == TRACKING and vel[0] == pytest.approx(4.0, abs=0.2)  # the velocity history survived


def test_paper_policy_takes_everything_and_holds_forever():
    tr = TargetTracker(LossPolicy(enabled=False), lambda: TargetEstimator(2.0, 0.005, False))
    assert tr.measure(0.0, (1.0, 2.0)) == "accepted"
    assert tr.measure(0.1, (50.0, 2.0)) == "accepted"  # no gate
    state, (pos, vel, _), _ = tr.step(1000.0)
    assert state == PREDICTING and pos == (50.0, 2.0) and vel == (0.0, 0.0)
    assert tr.climb_target(5.0) == 0.0


def test_search_climb_is_smooth_bounded_and_comes_back_exactly():
    """The altitude offset: derivatives consistent (each the time derivative of the one before),
    climb rate and accelerations within their limits, and exactly 0 again after the descent."""
    off = AltitudeOffset(climb_rate=3.0, descend_rate=1.0)
    dt = 0.005
    rows = [off.step(dt, 5.0) for _ in range(int(8 / dt))] + [off.step(dt, 0.0) for _ in range(int(30 / dt))]
    assert rows[-1] == (0.0,) * 5  # within 1 mm it snaps back onto z_d(t) exactly
    a = np.array(rows)
    assert a[:, 0].min() >= -1e-6 and a[:, 0].max() <= 5.0 + 0.05
    # rates within their limits (the critically damped stage overshoots a rate command by a few %)
    assert a[:, 1].max() <= 3.0 * 1.1 and a[:, 1].min() >= -1.0 * 1.1
    assert a[:, 2].max() <= 4.0 + 1e-6 and a[:, 2].min() >= -1.2 - 1e-6
    live = np.flatnonzero(np.any(a != 0, axis=1))[-1]  # up to the snap onto z_d
    for i in range(3):  # finite differences of derivative i match derivative i + 1
        fd = np.diff(a[:live, i]) / dt
        mid = 0.5 * (a[1:live, i + 1] + a[:live - 1, i + 1])
        assert np.max(np.abs(fd - mid)) < 0.02 * max(1.0, np.max(np.abs(a[:, i + 1])))
    assert a[-1].tolist() == [0.0] * 5 and not off.active
    # the linear part of the chain (w, k_v, k_p) is Hurwitz
    w, kv, kp = off.w, off.k_v, off.k_p
    roots = np.roots([1, 2 * w, w * w, w * w * kv, w * w * kv * kp])
    assert max(r.real for r in roots) < 0


def test_the_generator_climbs_while_searching_and_returns_to_z_d():
    cam = PinholeCamera()
    gen = TrajectoryGenerator(cam, mode_config("improved"), (0.0, 0.0, 0.0), 0.9, latency_s=0.005)
    zd = (5.0, 0.0, 0.0, 0.0, 0.0)
    z = []
    for k in range(int(40 * 200)):
        t = k / 200
        if k % 7 == 0 and (t < 2.0 or t > 10.0):  # P seen, then lost for 8 s, then seen again
            gen.measure(t, cam.cx + 108.0, cam.cy, (0.0, 0.0, 5.0, 0.0))
        ref, out = gen.step(t, 0.005, zd)
        z.append(ref.z[0])
    z = np.array(z)
    assert z[:300].max() == pytest.approx(5.0, abs=0.05)   # tracking: z_d
    p = LossPolicy()
    assert z[int(9.5 * 200)] > p.guard_ceiling_m              # searching: climbing past the guard's ceiling ...
    assert z.max() <= p.search_ceiling_m + 1e-6               # ... never past the search's
    peak = int(np.argmax(z))                                  # seen again at 10 s: the climb brakes (a_down) ...
    assert 10.0 <= peak / 200 <= 13.0 and np.all(np.diff(z[peak:]) <= 1e-9)  # ... and descends, monotonically ...
    assert z[-1] == pytest.approx(5.0, abs=0.01)              # ... back to z_d


def test_predicting_coasts_on_a_decaying_bounded_acceleration_not_the_filters_cubic():
    """A track whose last detection was biased (a hood sliding under a bridge's edge: the estimate brakes at
    -9 m/s^2 with a jerk) coasts with that acceleration clamped at target_accel_max_mps2 and decaying with
    coast_accel_tau_s, no jerk: over the prediction horizon its speed changes by at most a_max tau, where the
    filter's own extrapolation reverses the car."""
    p = LossPolicy()
    est = IMMTargetEstimator(0.005)
    tr = TargetTracker(p, lambda: est, latency_s=0.0)
    feed(tr, 0.0, 2.0, straight)
    tr.measure(2.0, (8.0 - 0.035, 0.0))   # one biased detection, 3.5 cm behind (3.5 px at 1 cm/px)
    _, _, a, *_ = est.at(2.0)
    t_end = 2.0 + p.track_timeout_s + p.predict_horizon_s
    cubic = est.at(t_end)[1][0]
    state, (P, v, a_c, *rest), _ = tr.step(t_end - 1e-3)
    assert state == PREDICTING
    assert abs(v[0] - est.at(2.0)[1][0]) <= p.target_accel_max_mps2 * p.coast_accel_tau_s + 1e-9
    assert abs(a_c[0]) <= p.target_accel_max_mps2 * math.exp(-(t_end - 1e-3 - 2.0) / p.coast_accel_tau_s) + 1e-9
    assert all(x == (0.0, 0.0) for x in rest)          # no jerk: nothing for the feed-forward to extrapolate
    assert a[0] < -1.0 and cubic < v[0] - 1.0           # the biased point did brake the filter, its cubic more


def test_a_new_track_starts_from_the_noise_the_last_track_learnt():
    """The detector's noise outlives a loss: a track confirmed after SEARCHING starts from the measurement
    noise its predecessor learnt from the innovations, not from the nominal one (which made a re-acquired
    track read 1.2 px detections as clean and give the reference its fast gains: generated world hard:1171)."""
    p = LossPolicy()
    rng = np.random.default_rng(7)
    noisy = lambda t: (4.0 * t + rng.normal(0.0, 0.03), rng.normal(0.0, 0.03))  # noqa: E731  6x the nominal 5 mm
    tr = TargetTracker(p, lambda: IMMTargetEstimator(0.005), latency_s=0.0)
    feed(tr, 0.0, 8.0, noisy)
    first = tr.est
    learnt = first.r2
    assert learnt > 10 * first.r2_nominal          # the running estimate found the noise
    t = 8.0 + p.track_timeout_s + p.predict_horizon_s + 0.5
    assert tr.step(t)[0] == SEARCHING
    res = feed(tr, t, t + 1.0, noisy)
    assert "accepted" in res and tr.est is not first and tr.counts["acquisitions"] == 2
    assert tr.est.r2 >= 0.5 * learnt               # the new track kept it (nominal: 1/36 of the noise variance)
