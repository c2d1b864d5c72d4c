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
