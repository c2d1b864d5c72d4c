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
