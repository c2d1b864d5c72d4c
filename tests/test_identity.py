"""flatservo_vision.identity.TargetLock on synthetic candidate streams: look-alikes crossing, side by side,
swapping sides, appearing during a loss -- the lock never switches to the wrong car."""
import math

import numpy as np
import pytest

from flatservo_vision.identity import AMBIGUOUS, COASTING, LOCKED, Candidate, LockParams, TargetLock

DT = 1 / 30


def blob(u, v, rng, area=13400.0, length=137.0, width=98.0):
    """A hood seen from 5 m (1.4 x 1.0 m at ~98 px/m) with the detector's point noise."""
    return Candidate(u + rng.normal(0, 0.3), v + rng.normal(0, 0.3), area * (1 + rng.normal(0, 0.02)), length, width)


def run(paths, frames, target=0, seed=0, hidden=lambda k, i: False, shuffle=True):
    """paths[i](k) -> (u, v) of car i at frame k (None: out of view); the lock acquires car `target` at
    frame 0. Returns per frame (status, the car the selection is, or None)."""
    rng = np.random.default_rng(seed)
    lock = TargetLock()
    out = []
    for k in range(frames):
        cars = [(i, p(k)) for i, p in enumerate(paths) if p(k) is not None and not hidden(k, i)]
        if shuffle:
            rng.shuffle(cars)  # the detector's order means nothing
        cands = [blob(u, v, rng) for _, (u, v) in cars]
        if k == 0:
            sel = lock.acquire(0.0, cands, paths[target](0))
        else:
            sel = lock.update(k * DT, cands)
        out.append((sel.status, None if sel.index is None else cars[sel.index][0]))
    return out, lock


def wrong(out, target=0):
    return [k for k, (_, car) in enumerate(out) if car is not None and car != target]


def test_a_look_alike_crossing_the_target_never_steals_the_lock():
    # an intersection: the look-alike crosses the target's path one car length (~400 px) ahead of it, fast,
    # while the target brakes
    target = lambda k: (428 - 0.01 * k * k, 240.0)  # noqa: E731
    other = lambda k: (28.0 + 0.0 * k, -200.0 + 8.0 * k) if -200.0 + 8.0 * k < 700 else None  # noqa: E731
    out, lock = run([target, other], 120)
    assert wrong(out) == [] and all(s == LOCKED for s, _ in out)


def test_two_plausible_candidates_make_it_hold_not_guess():
    """After a loss the gate is wide; two candidates both inside it near the prediction (a hood seen in two
    pieces, two cars overlapping in the image): no selection (AMBIGUOUS, the track predicts) until only
    one is plausible -- then that one."""
    target = lambda k: (300 + 1.0 * k, 240.0)  # noqa: E731
    other = lambda k: (300 + 1.0 * k, 262.0 + (0.0 if k < 60 else 4.0 * (k - 60))) if k >= 20 else None  # noqa: E731
    hidden = lambda k, i: 20 <= k < 50  # noqa: E731  (both under a bridge for 1 s)
    out, lock = run([target, other], 120, hidden=hidden)
    assert wrong(out) == []
    statuses = [s for s, _ in out]
    assert all(s == COASTING for s in statuses[21:50])
    assert AMBIGUOUS in statuses[50:70]
    assert all(x == (LOCKED, 0) for x in out[90:])


@pytest.mark.parametrize("seed", range(5))
def test_two_identical_cars_swapping_sides_never_make_it_switch(seed):
    # the next lane (250 px), the look-alike overtakes: from behind the target to ahead of it and back
    target = lambda k: (428.0 + 20 * math.sin(k / 40), 240.0)  # noqa: E731
    other = lambda k: (428.0 + 300 * math.cos(k * math.pi / 150), 490.0 - 250 * math.sin(k * math.pi / 300))  # noqa: E731
    out, lock = run([target, other], 300, seed=seed)
    assert wrong(out) == []
    assert sum(1 for s, _ in out if s == LOCKED) > 250


def test_a_look_alike_appearing_during_a_loss_is_never_taken():
    target = lambda k: (300 + 1.0 * k, 240.0)  # noqa: E731
    other = lambda k: (300 + 1.0 * k + 250, 240.0) if k >= 40 else None  # noqa: E731  (a car length behind)
    hidden = lambda k, i: i == 0 and 30 <= k < 75  # noqa: E731  (under a bridge for 1.5 s)
    out, lock = run([target, other], 120, hidden=hidden)
    assert wrong(out) == []
    assert all(s == COASTING for s, _ in out[31:75])
    assert out[80] == (LOCKED, 0)                     # re-locked on the target as it comes out


def test_size_and_shape_are_part_of_the_gate():
    rng = np.random.default_rng(1)
    lock = TargetLock()
    lock.acquire(0.0, [blob(300, 240, rng)], (300, 240))
    for k in range(1, 10):
        lock.update(k * DT, [blob(300 + k, 240, rng)])
    # at the predicted point: a blob twice the area (two cars merged), and a long thin one
    assert lock.update(10 * DT, [blob(310, 240, rng, area=26800.0)]).status == COASTING
    assert lock.update(11 * DT, [blob(311, 240, rng, length=220.0, width=60.0)]).status == COASTING
    assert lock.update(12 * DT, [blob(312, 240, rng)]).status == LOCKED


def test_acquisition_refuses_two_candidates_and_parameters_are_checked():
    rng = np.random.default_rng(2)
    lock = TargetLock()
    assert lock.acquire(0.0, [blob(300, 240, rng), blob(330, 245, rng)], (305, 242)).index is None
    assert lock.acquire(0.0, [blob(300, 240, rng), blob(550, 245, rng)], (305, 242)).index == 0
    with pytest.raises(RuntimeError):
        TargetLock().update(0.1, [])
    with pytest.raises(ValueError, match="gate_sigma"):
        LockParams(gate_sigma=0.0)


def test_the_detector_reports_every_hood_blob():
    import cv2

    from flatservo_vision.detector import HoodDetector, hood_candidates
    from flatservo_vision.scene import HOOD_RGB

    img = np.full((480, 640, 3), 90, np.uint8)
    cv2.rectangle(img, (100, 200), (236, 297), HOOD_RGB, -1)     # 137 x 98 px: a hood from 5 m
    cv2.rectangle(img, (400, 150), (535, 246), HOOD_RGB, -1)     # a look-alike, a little smaller
    cv2.rectangle(img, (600, 10), (603, 13), HOOD_RGB, -1)       # a speck below min_area_px
    c = hood_candidates(img)
    assert len(c) == 2 and c[0].area > c[1].area
    assert (c[0].u, c[0].v) == pytest.approx((168.0, 248.5)) and (c[1].u, c[1].v) == pytest.approx((467.5, 198.0))
    assert c[0].length == pytest.approx(137, abs=1.5) and c[0].width == pytest.approx(98, abs=1.5)
    best = HoodDetector().detect(img)  # the single-target detector: the largest blob, the same point
    assert (best.u, best.v) == pytest.approx((c[0].u, c[0].v))
    assert hood_candidates(np.full((48, 64, 3), 90, np.uint8)) == []


def run_near(paths, frames, near, hidden, seed=0, areas=None):
    """As run(), the expected image point `near` passed to every update (the long-loss re-acquisition);
    areas(k, i): a car's blob area at frame k (None: the default)."""
    rng = np.random.default_rng(seed)
    lock = TargetLock()
    out = []
    for k in range(frames):
        cars = [(i, p(k)) for i, p in enumerate(paths) if p(k) is not None and not hidden(k, i)]
        cands = [blob(u, v, rng, **({} if areas is None or areas(k, i) is None else {"area": areas(k, i)}))
                 for i, (u, v) in cars]
        sel = lock.acquire(0.0, cands, paths[0](0)) if k == 0 else lock.update(k * DT, cands, near)
        out.append((sel.status, None if sel.index is None else cars[sel.index][0]))
    return out, lock


def test_after_a_long_loss_it_relocks_where_the_flight_expects_the_target():
    """The car is hidden for 4 s and comes back 150 px from the expected point (the flight's prediction was
    off by ~1.5 m): far outside the coasting gate, inside the grown zone -- re-locked on steady frames."""
    p = LockParams()
    near = (428.0, 240.0)
    target = lambda k: (428.0, 240.0) if k < 30 else (578.0, 240.0)  # noqa: E731
    hidden = lambda k, i: 30 <= k < 150  # noqa: E731
    out, lock = run_near([target], 220, near, hidden)
    first = next(k for k in range(150, 220) if out[k][0] == LOCKED)
    zone_open = 30 + (p.relock_after_s + (150 - p.gate_sigma * p.max_gate_px) / p.relock_rate_px) / DT
    assert first <= max(150, zone_open) + p.relock_frames  # as soon as it is steady (and the zone reaches it)
    assert all(out[k] == (LOCKED, 0) for k in range(first, 220))
    assert lock.relocks == 1
    # without the expected point (update without near) the lock keeps coasting, as before
    out2, _ = run([target], 220, hidden=hidden)
    assert all(s == COASTING for s, _ in out2[150:])


def test_a_look_alike_outside_the_grown_zone_is_never_taken_and_two_in_it_are_not_guessed():
    near = (428.0, 240.0)
    # the twin 3 m aside at 8 m altitude (170 px) while the target is hidden 1.6 s (bridge-swap): inside the grown
    # zone, but in view beside the target before it hid -- another car's lineage, never taken
    target = lambda k: (428.0, 240.0)  # noqa: E731
    twin = lambda k: (428.0, 410.0)  # noqa: E731
    out, _ = run_near([target, twin], 100, near, lambda k, i: i == 0 and 20 <= k < 68)
    assert wrong(out) == [] and out[80] == (LOCKED, 0)
    # after 6 s both inside the zone, 40 px apart around the expected point: no re-lock on either
    a = lambda k: (428.0, 240.0) if k < 20 else (448.0, 300.0)  # noqa: E731
    b = lambda k: (448.0, 180.0) if k >= 20 else None  # noqa: E731
    out, lock = run_near([a, b], 260, near, lambda k, i: 20 <= k < 200)
    assert all(car is None for _, car in out[200:]) and lock.relocks == 0


def test_a_car_back_in_view_near_the_expected_point_is_relocked_though_the_coast_drifted_away():
    """Tuning world 149: the car, moving at 120 px/s in the image, goes under a gantry for 0.5 s and comes out
    14 px from the expected point (the flight flew its own prediction, which keeps P there), while the lock's
    image-space coast carried the old image velocity 60 px the other way (outside its 42 px gate). Re-locked
    on steady frames; before, the zone opened only 1 s into the loss at 42 px and grew at 50 px/s -- the car,
    drifting off as the flight coasted, was never in it, and the flight lost it for good."""
    p = LockParams()
    near = (428.0, 240.0)
    target = lambda k: (428.0 - 4.0 * (30 - k), 240.0) if k < 30 else (438.0, 250.0)  # noqa: E731
    out, lock = run_near([target], 90, near, lambda k, i: 30 <= k < 45)
    first = next(k for k in range(45, 90) if out[k][0] == LOCKED)
    assert first <= 45 + p.relock_frames and lock.relocks == 1 and wrong(out) == []
    assert all(out[k] == (LOCKED, 0) for k in range(first, 90))


def test_a_look_alike_in_view_beside_the_target_is_never_relocked_when_the_target_hides():
    """The twin 100 px from the expected point, in view beside the locked target, stays in view while the
    target is under a bridge for 4 s: it is inside the grown zone, alone, steady and hood-shaped -- and not the
    target's (its blob was there, not selected, while the target was locked: TargetLock._lineages). The target
    coming out at the expected point is re-locked."""
    near = (428.0, 240.0)
    target = lambda k: (428.0, 240.0)  # noqa: E731
    twin = lambda k: (428.0, 340.0)  # noqa: E731
    out, lock = run_near([target, twin], 200, near, lambda k, i: i == 0 and 20 <= k < 140)
    assert wrong(out) == [] and all(out[k][1] is None for k in range(21, 140))
    assert lock.relocks == 1 and out[199] == (LOCKED, 0)
    # the same twin appearing only after the target hid is a new blob: no lineage says whose it is -- taken
    # (the rule refuses only what it knows is another car's)
    late = lambda k: (428.0, 340.0) if k >= 40 else None  # noqa: E731
    out, lock = run_near([target, late], 140, near, lambda k, i: i == 0 and 20 <= k < 140)
    assert lock.relocks == 1 and wrong(out)


def test_an_image_velocity_that_jumps_keeps_the_lock_on_its_own_blob():
    """Eq. 38's step start: the hood, still, moves 10 px a frame at once -- far outside the motion gate (an
    acceleration of 9,000 px/s^2 in one frame), but 10 px from its own blob of the last frame and the only blob
    near it: the lock keeps it (TargetLock._continued; before, it coasted and the rendered paper-4.2 with the lock
    lost the car, fov 0.35). A twin 30 px beside the target, when the target hides, is not its continuation: it
    was there, nearer to its own last blob."""
    target = lambda k: (200.0, 240.0) if k < 30 else (200.0 + 10.0 * (k - 30), 240.0)  # noqa: E731
    out, lock = run([target], 60, shuffle=False)
    assert all(s == LOCKED and car == 0 for s, car in out) and lock.continued >= 1
    twin = lambda k: (230.0, 240.0) if k > 0 else None  # noqa: E731  (in view from the frame after the first lock)
    out, lock = run([lambda k: (200.0, 240.0), twin], 60, hidden=lambda k, i: i == 0 and k >= 30)
    assert wrong(out) == [] and lock.continued == 0


def test_a_hood_emerging_from_under_a_bridge_is_relocked_whole_not_as_its_sliver():
    """After a 4.3 s loss the car comes out 150 px from the expected point (outside the coasting gate, inside the
    grown zone); its blob grows 3x a frame as the hood comes out (495 -> 1500 -> 2650 -> ... px^2): not steady,
    not taken; once whole, re-locked and its area learnt whole."""
    near = (428.0, 240.0)
    target = lambda k: (428.0, 240.0) if k < 30 else (578.0, 240.0)  # noqa: E731
    grow = [495.0, 1500.0, 2650.0, 3800.0, 13400.0 * 0.9]
    areas = lambda k, i: grow[k - 160] if 160 <= k < 160 + len(grow) else None  # noqa: E731
    out, lock = run_near([target], 190, near, lambda k, i: 30 <= k < 160, areas=areas)
    first = next(k for k in range(160, 190) if out[k][0] == LOCKED)
    assert first == 160 + len(grow) - 1 + LockParams().relock_frames - 1  # the whole blob and two more, steady
    assert lock.relocks == 1 and lock.area > 0.85 * 13400.0


def test_the_long_loss_zone_never_grows_past_the_first_locks_reach_and_closes():
    """4 s into a loss the zone is the first lock's acquire_px (200 px), not the whole image: a lone look-alike
    335 px from the expected point (tuning world 78, before the cap) is not taken; 9.6 s into it one 198 px
    away (tuning world 11) is not either -- the zone has closed (relock_until_s)."""
    near = (428.0, 240.0)
    target = lambda k: (428.0, 240.0) if k < 30 else None  # noqa: E731
    other = lambda k: (173.0, 22.0) if k >= 150 else None  # noqa: E731
    out, lock = run_near([target, other], 250, near, lambda k, i: False)
    assert wrong(out) == [] and lock.relocks == 0
    late = lambda k: (326.0, 410.0) if k >= 318 else None  # noqa: E731
    out, lock = run_near([target, late], 400, near, lambda k, i: False)
    assert wrong(out) == [] and lock.relocks == 0
    early = lambda k: (326.0, 410.0) if k >= 150 else None  # noqa: E731  (the same car 4 s into it: taken)
    out, lock = run_near([target, early], 250, near, lambda k, i: False)
    assert lock.relocks == 1


def test_a_climb_that_shrinks_the_hood_keeps_the_lock_and_a_cut_hood_is_still_partial():
    """The camera climbs from 5.2 to 6.7 m in 1 s: the whole hood's blob shrinks by 40 % (length, width and area
    together). Measured on raw area, the shrinking blobs read as partial, taught nothing, and after 0.4 s the lock
    refused its own target (tuning world 133). The fill (area over length x width) says a climb from a cut."""
    rng = np.random.default_rng(3)
    lock = TargetLock()
    lock.acquire(0.0, [blob(300, 240, rng)], (300, 240))
    for k in range(1, 31):
        s = 5.2 / (5.2 + 1.5 * k / 30)  # the image scale
        c = blob(300 + k, 240, rng, area=13400.0 * s * s, length=137.0 * s, width=98.0 * s)
        sel = lock.update(k * DT, [c])
        assert sel.status == LOCKED, (k, sel)
    assert lock.size == pytest.approx(math.sqrt(137.0 * 98.0) * 5.2 / 6.7, rel=0.05)  # it followed the scale
    area, size = lock.area, lock.size
    # a bridge's edge over 20 % of the hood (the projection model's blob: the rectangle whole, the area cut): the
    # target's, taken as partial (it teaches neither the area nor the size)
    s = 5.2 / 6.7
    cut = blob(331, 240, rng, area=0.8 * 13400.0 * s * s, length=137.0 * s, width=98.0 * s)
    assert lock._partial(cut) and lock.update(31 * DT, [cut]).status == LOCKED
    assert (lock.area, lock.size) == (area, size)


def test_a_look_alike_that_drives_in_from_the_border_during_a_loss_is_never_relocked():
    """Tuning world 23: the target hidden, a look-alike enters the image at its border, far outside the long-loss
    zone, and drives into the zone (grown with the loss) before the target comes out. Born during the loss but
    not where the target could have come back into view: another car (before this rule: re-locked on it)."""
    p = LockParams()
    near = (428.0, 240.0)
    target = lambda k: (428.0, 240.0) if k < 20 else (440.0, 250.0)  # noqa: E731
    other = lambda k: (min(4.0 * (k - 40), 300.0), 240.0) if k >= 40 else None  # noqa: E731
    hidden = lambda k, i: i == 0 and 20 <= k < 150  # noqa: E731  (4.3 s under trees)
    out, lock = run_near([target, other], 200, near, hidden)
    assert wrong(out) == [], "re-locked on the look-alike that drove in"
    assert all(car is None for _, car in out[21:150])
    first = next(k for k in range(150, 200) if out[k][0] == LOCKED)
    assert first <= 150 + p.relock_frames and all(out[k] == (LOCKED, 0) for k in range(first, 200))


def test_the_lock_track_is_stone_soups_kalman_filter():
    """CVTrack (the lock's constant-velocity track, scalar arithmetic) against Stone Soup's KalmanPredictor over two
    ConstantVelocity models, its KalmanUpdater and its Mahalanobis measure -- the library the lock ran on before
    issue 34, kept as the reference: random stamps, measurements, noises and caps, 1e-9 relative."""
    import datetime

    from stonesoup.measures import Mahalanobis
    from stonesoup.models.measurement.linear import LinearGaussian
    from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel, ConstantVelocity
    from stonesoup.predictor.kalman import KalmanPredictor
    from stonesoup.types.array import StateVector
    from stonesoup.types.detection import Detection
    from stonesoup.types.hypothesis import SingleHypothesis
    from stonesoup.types.state import GaussianState
    from stonesoup.updater.kalman import KalmanUpdater

    from flatservo_vision.identity import CVTrack

    epoch = datetime.datetime(2000, 1, 1)
    rng = np.random.default_rng(7)
    q = 50000.0
    pred = KalmanPredictor(CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)]))

    def as_ss(tr):
        (a, b, c), (d, e, f) = tr.pu, tr.pv
        P = np.array([[a, b, 0, 0], [b, c, 0, 0], [0, 0, d, e], [0, 0, e, f]], dtype=float)
        return GaussianState(StateVector(list(tr.x)), P, timestamp=epoch + datetime.timedelta(seconds=tr.t))

    def close(tr, ss):
        P = np.asarray(ss.covar, dtype=float)
        ours = [*tr.x, tr.pu[0], tr.pu[1], tr.pu[2], tr.pv[0], tr.pv[1], tr.pv[2]]
        theirs = [*np.asarray(ss.state_vector, dtype=float).ravel(), P[0, 0], P[0, 1], P[1, 1], P[2, 2], P[2, 3], P[3, 3]]
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)
        assert math.isclose(P[0, 1], P[1, 0], rel_tol=1e-9) and abs(P[0, 2]) < 1e-9 and abs(P[1, 3]) < 1e-9  # never coupled

    tr = CVTrack.fresh(0.0, 320.0, 240.0, (rng.normal(0, 50), rng.normal(0, 50)), 0.25, 400.0)
    t = 0.0
    updates = coasts = 0
    for _ in range(300):
        t = round(t + rng.uniform(1 / 60, 0.2), 6)  # Stone Soup's stamps are datetimes: whole microseconds
        p_ours, p_ss = tr.predict(t, q), pred.predict(as_ss(tr), timestamp=epoch + datetime.timedelta(seconds=t))
        close(p_ours, p_ss)
        r = rng.choice([0.25, 625.0])
        z = (p_ours.x[0] + rng.normal(0, 30), p_ours.x[2] + rng.normal(0, 30))
        model = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(2) * r)
        det = Detection(StateVector(list(z)), timestamp=p_ss.timestamp, measurement_model=model)
        mp = KalmanUpdater(model).predict_measurement(p_ss, measurement_model=model)
        assert math.isclose(p_ours.distance(*z, r), Mahalanobis()(mp, det), rel_tol=1e-9)
        if rng.random() < 0.3:  # a coast: the position variance capped as the lock caps it
            cap = rng.uniform(1.0, 400.0)
            tr = p_ours.capped(cap)
            assert tr.pu[0] <= cap * (1 + 1e-12) and tr.pv[0] <= cap * (1 + 1e-12)
            coasts += 1
        else:
            tr = p_ours.update(*z, r)
            close(tr, KalmanUpdater(model).update(SingleHypothesis(p_ss, det)))
            updates += 1
    assert updates > 100 and coasts > 50
