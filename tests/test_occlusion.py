"""Occluders and camera faults (flatservo_common.world.occlusion): the projection-only model and the
renderer agree on when P is hidden; frame drops are a deterministic function of the stamp."""
import math

import numpy as np
import pytest

from flatservo_vision.camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry
from flatservo_vision.detector import NOT_VISIBLE, HoodDetector
from flatservo_common.world.occlusion import CameraFaults, Occluder, hidden, occluders_from_flat
from flatservo_vision.scene import SceneRenderer


def test_hidden_is_the_ray_crossing_the_rectangle():
    bridge = Occluder(x=10.0, y=0.0, length=4.0, width=20.0, height=3.5)
    cam = (0.0, 0.0, 5.0)
    # the ray from (0, 0, 5) to P crosses z = 3.5 at 1.5/4.1 of the way
    s = 1.5 / 4.1
    assert hidden(cam, (8.0 / s, 0.0, 0.9), [bridge])           # crossing at x = 8: the bridge's edge
    assert not hidden(cam, (7.9 / s, 0.0, 0.9), [bridge])
    assert not hidden((0.0, 0.0, 3.0), (30.0, 0.0, 0.9), [bridge])  # camera below the deck
    assert not hidden(cam, (10.0, 11.0 / s, 0.9), [bridge])      # beside it
    yawed = Occluder(x=0.0, y=0.0, length=10.0, width=1.0, height=3.0, yaw=math.pi / 2)
    assert yawed.contains_xy(0.0, 4.9) and not yawed.contains_xy(4.9, 0.0)


def test_rendered_occlusion_agrees_with_the_projection_model():
    """The car drives under a bridge: the detector loses the hood exactly when the projection model
    says P is hidden (up to the partially covered frames at the edges of the deck)."""
    cam, geom = PinholeCamera(), CarGeometry()
    bridge = Occluder(x=0.0, y=0.0, length=3.0, width=20.0, height=3.5, kind="bridge")
    r = SceneRenderer(cam, geom, occluders=[bridge])
    det = HoodDetector()
    agree = disagree = 0
    for x in np.arange(-6.0, 6.0, 0.1):
        car = (x, 0.0, 0.0)
        quad = (x, 0.0, 5.0, 0.0)  # above the axle, as while tracking
        p = geom.hood_point(car)
        d = det.detect(r.render(quad, car))
        h = hidden(quad[:3], p, [bridge])
        if h:
            assert d.status == NOT_VISIBLE or d.area_px < 0.9 * cam.fx * cam.fy * geom.hood_area / 4.1 ** 2
        full = d.status != NOT_VISIBLE and d.area_px >= 0.9 * cam.fx * cam.fy * geom.hood_area / 4.1 ** 2
        agree += (not h) == full
        disagree += (not h) != full
    assert agree >= 100 and disagree <= 16  # edges: the hood (1 m) is partly under the deck for ~0.6 m of travel


def test_frame_drops_are_deterministic_and_at_the_rate():
    f = CameraFaults(drop_rate=0.3, bursts=((10.0, 11.0),), seed=7)
    stamps = [k * 33_333_333 for k in range(9000)]
    a = [f.dropped(t) for t in stamps]
    assert a == [CameraFaults(0.3, ((10.0, 11.0),), 7).dropped(t) for t in stamps]
    burst = [d for t, d in zip(stamps, a) if 10e9 <= t < 11e9]
    assert all(burst) and len(burst) == 30
    rest = [d for t, d in zip(stamps, a) if not 10e9 <= t < 11e9]
    assert np.mean(rest) == pytest.approx(0.3, abs=0.02)
    assert a != [CameraFaults(0.3, ((10.0, 11.0),), 8).dropped(t) for t in stamps]
    assert not any(CameraFaults().dropped(t) for t in stamps)


def test_flat_parameter_forms_round_trip_and_refuse_bad_input():
    occ = [Occluder(1, 2, 3, 4, 5, 0.5, "trees"), Occluder(6, 7, 8, 9, 1.5)]
    back = occluders_from_flat([v for o in occ for v in o.as_list()], "trees,bridge")
    assert back == tuple(occ)
    with pytest.raises(ValueError, match="6 numbers"):
        occluders_from_flat([1.0, 2.0])
    with pytest.raises(ValueError, match="kinds"):
        occluders_from_flat(occ[0].as_list(), "trees,bridge")
    with pytest.raises(ValueError, match="kind"):
        Occluder(0, 0, 1, 1, 1, kind="cloud")
    with pytest.raises(ValueError, match="drop_rate"):
        CameraFaults(drop_rate=1.0)
    f = CameraFaults.from_flat(0.2, [1.0, 2.0, 5.0, 6.0], 3)
    assert f.bursts == ((1.0, 2.0), (5.0, 6.0)) and f.bursts_flat() == [1.0, 2.0, 5.0, 6.0]


def _occlusion_run(in_view, tracking, occluders):
    """A 10 s run at 30 Hz: the car drives along x at 2 m/s (P 1.5 m ahead of its axle, under a 4 m bridge across
    x = 6..10 m from 2.5 s to 4.5 s); in_view(t), tracking(t) -> bool."""
    t = np.arange(300) / 30.0
    geom = CarGeometry()
    cx = 2.0 * t + 1.0 - geom.hood_offset
    frames = {"t": t, "car_x": cx, "car_y": np.zeros_like(t), "car_theta": np.zeros_like(t),
              "in_view": np.array([1.0 if in_view(x) else 0.0 for x in t])}
    tt = np.arange(2000) / 200.0
    ticks = {"t": tt, "target_state": np.array([0 if tracking(x) else 1 for x in tt])}
    meta = {"occluders": [o.as_list() + [o.kind] for o in occluders]}
    return frames, ticks, meta


def test_the_occlusion_rule_forgives_a_car_lost_under_a_bridge_and_nothing_else():
    """evaluation.occlusion_metrics / success: P may leave the image while it is under an occluder; it must be in
    the image on every other frame except the 2 s after the occlusion ends, and the flight TRACKING within them."""
    from flatservo_experiments.evaluation import occlusion_metrics, strict_success, success

    bridge = [Occluder(8.0, 0.0, 4.0, 12.0, 5.0, 0.0)]
    # P under the bridge from t = 2.5 s (P at x = 6 m) to 4.5 s (x = 10 m)
    ok = lambda t: not 3.0 <= t < 5.0  # noqa: E731  (out of the image 3-5 s: under the bridge, and 0.5 s after)
    m = occlusion_metrics(*_occlusion_run(ok, ok, bridge))
    assert m["occlusions"] == 1 and m["longest_occlusion_s"] == pytest.approx(2.0, abs=0.05)
    assert m["lost_while_visible_s"] == 0 and m["late_reacquisitions"] == 0
    figures = dict(m, fov_fraction=0.8, max_tilt_deg=20.0, rotor_saturation_fraction=0.0, min_altitude_m=5.0,
                   max_speed_mps=3.0)
    assert success(figures) and not strict_success(figures)
    # out of the image until 7 s: 2.5 s after the bridge -- lost while not under it, and not re-acquired in 2 s
    late = lambda t: not 3.0 <= t < 7.0  # noqa: E731
    m = occlusion_metrics(*_occlusion_run(late, late, bridge))
    assert m["lost_while_visible_s"] == pytest.approx(0.5, abs=0.05) and m["late_reacquisitions"] == 1
    assert not success(dict(figures, **m))
    # in the image throughout, but the flight not tracking until 7 s: late
    m = occlusion_metrics(*_occlusion_run(lambda t: True, late, bridge))
    assert m["lost_while_visible_s"] == 0 and m["late_reacquisitions"] == 1
    # no occluder: every frame counts -- the fov_fraction = 1 rule
    m = occlusion_metrics(*_occlusion_run(ok, ok, []))
    assert m["occlusions"] == 0 and m["lost_while_visible_s"] == pytest.approx(2.0, abs=0.05)
    # a low gantry the car does not pass under (below the hood) covers nothing
    m = occlusion_metrics(*_occlusion_run(ok, ok, [Occluder(8.0, 0.0, 4.0, 12.0, 0.5, 0.0)]))
    assert m["occlusions"] == 0
