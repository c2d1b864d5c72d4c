"""The projection model's visible part of the hood (flatservo_sim.visible_part): the polygon algebra, the
exact image of P when nothing clips the hood, and agreement with the renderer + detector on occluded and
border-clipped hoods."""
import math

import numpy as np
import pytest

from flatservo_common.world.car_model import CarGeometry
from flatservo_common.world.occlusion import Occluder
from flatservo_sim.visible_part import (MIN_AREA_PX, area_centroid, blobs_of, ccw, clip_convex, subtract_convex,
                                        visible_blobs, visible_fraction)
from flatservo_vision.camera import PinholeCamera


def square(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def test_area_centroid_and_orientation():
    a, cu, cv = area_centroid(square(0, 0, 4, 2))
    assert (a, cu, cv) == (8.0, 2.0, 1.0)
    a2, *_ = area_centroid(square(0, 0, 4, 2)[::-1])
    assert a2 == 8.0
    assert np.array_equal(ccw(square(0, 0, 1, 1)[::-1]), square(0, 0, 1, 1))


def test_clip_and_subtract_give_disjoint_pieces_that_add_up():
    hood = square(0, 0, 10, 6)
    assert area_centroid(clip_convex(hood, square(5, -1, 20, 20)))[:2] == (30.0, 7.5)
    # a hole in the middle: the ring around it, its centroid the hood's by symmetry
    pieces = subtract_convex(hood, square(3, 2, 7, 4))
    assert sum(area_centroid(p)[0] for p in pieces) == pytest.approx(60 - 8)
    blobs = blobs_of(pieces)
    assert len(blobs) == 1
    assert blobs[0][1:] == pytest.approx((5.0, 3.0))
    # a strip across it: two blobs, the larger first
    two = blobs_of(subtract_convex(hood, square(6, -5, 7, 20)))
    assert [round(b[0], 9) for b in two] == [36.0, 18.0]
    assert two[0][1:] == pytest.approx((3.0, 3.0)) and two[1][1:] == pytest.approx((8.5, 3.0))
    # a hole that covers it all, and one beside it
    assert subtract_convex(hood, square(-1, -1, 11, 7)) == []
    assert area_centroid(subtract_convex(hood, square(20, 0, 30, 6))[0])[0] == 60.0


CAM, GEOM = PinholeCamera(), CarGeometry()
CAR = (3.0, -1.0, 0.4)
P = GEOM.hood_point(CAR)
QUAD = (P[0] + 0.3, P[1] - 0.2, 6.0, 0.7)


def test_nothing_in_the_way_is_the_exact_image_of_p_bit_for_bit():
    u, v, _ = CAM.project(P, QUAD)
    far = (Occluder(P[0] + 40, P[1], 10.0, 3.0, 4.0, 0.3),)
    for occ in ((), far, (Occluder(P[0], P[1], 10.0, 3.0, 0.5),), (Occluder(P[0], P[1], 10.0, 3.0, 7.0),)):
        (b,) = visible_blobs(CAM, GEOM, occ, QUAD, CAR, exact_uv=(u, v))  # below the hood, above the camera: no effect
        assert (b.u, b.v, b.fraction) == (u, v, 1.0)
    # and the closed form agrees with P's image (a horizontal rectangle under a nadir camera maps to a rectangle)
    (b,) = visible_blobs(CAM, GEOM, far, (QUAD[0], QUAD[1], QUAD[2], QUAD[3]), CAR, exact_uv=None)
    assert (b.u, b.v) == pytest.approx((u, v), abs=1e-9)
    assert b.area == pytest.approx(CAM.fx * CAM.fy * GEOM.hood_area / (QUAD[2] - GEOM.hood_height) ** 2, rel=1e-12)


def test_an_edge_sliding_over_the_hood_moves_the_centroid_away_from_it_and_the_hood_stays_seen_past_p():
    """A bridge at 40 deg to the car, moved across the hood: the fraction falls monotonically, the centroid moves
    away from the edge, and the hood is still detected after P is covered (the old model lost it there)."""
    from flatservo_common.world.occlusion import hidden

    u, v, _ = CAM.project(P, QUAD)
    fractions, seen_past_p = [], False
    direction = np.array([math.cos(CAR[2] + 0.7), math.sin(CAR[2] + 0.7)])
    for s in np.linspace(-4.0, 2.0, 25):
        c = np.array(P[:2]) + direction * s
        occ = (Occluder(c[0] - direction[0] * 3, c[1] - direction[1] * 3, 6.0, 30.0, 3.0, CAR[2] + 0.7),)
        blobs = [b for b in visible_blobs(CAM, GEOM, occ, QUAD, CAR, exact_uv=(u, v)) if b.area >= MIN_AREA_PX]
        fractions.append(visible_fraction(blobs))
        if blobs and hidden(QUAD[:3], P, occ):
            seen_past_p = True
    assert all(a >= b - 1e-12 for a, b in zip(fractions, fractions[1:])), fractions
    assert fractions[0] == 1.0 and fractions[-1] == 0.0 and any(0.05 < f < 0.95 for f in fractions)
    assert seen_past_p


@pytest.mark.parametrize("case", range(40))
def test_agrees_with_the_renderer_and_detector(case):
    """Random occluders at random angles over the hood and hoods cut by the image border: the largest visible
    blob's centroid within 1.5 px of the rendered detector's (the median is ~0.4 px: edge pixels and the
    renderer's noise) and its area within 8 % + 40 px^2 whenever the detector's blob is over 1,000 px^2 (a sliver a few
    pixels wide loses its anti-aliased edge pixels to the colour threshold: 306 px^2 detected of 348, 5 px off); both
    see a blob whenever either sees one over 300 px^2."""
    from flatservo_vision.detector import HoodDetector
    from flatservo_vision.scene import RenderParams, SceneRenderer

    rng = np.random.default_rng(1000 + case)
    car = (0.0, 0.0, rng.uniform(-math.pi, math.pi))
    p = GEOM.hood_point(car)
    occ = (Occluder(p[0] + rng.uniform(-1.5, 1.5), p[1] + rng.uniform(-1.5, 1.5), 30.0, rng.uniform(0.3, 2.5),
                    rng.uniform(2.5, 4.5), rng.uniform(-1.3, 1.3)),)
    if case % 4 == 3:  # the hood at the image border instead
        occ, quad = (), (p[0] + rng.uniform(3.6, 4.6), p[1] + rng.uniform(-1, 1), 6.0, 0.0)
    else:
        quad = (p[0] + rng.uniform(-1, 1), p[1] + rng.uniform(-1, 1), rng.uniform(5, 8), rng.uniform(-3, 3))
    d = HoodDetector().detect(SceneRenderer(CAM, GEOM, RenderParams(seed=0), occ).render(quad, car))
    blobs = [b for b in visible_blobs(CAM, GEOM, occ, quad, car, exact_uv=CAM.project(p, quad)[:2]) if b.area >= MIN_AREA_PX]
    if d.visible and d.area_px > 300:
        assert blobs, (d, case)
    if d.visible and d.area_px > 1000:
        assert math.hypot(d.u - blobs[0].u, d.v - blobs[0].v) < 1.5, (d, blobs[0])
        assert abs(d.area_px - blobs[0].area) < 0.08 * d.area_px + 40, (d, blobs[0])
    if blobs and blobs[0].area > 300:
        assert d.visible, (blobs[0], case)
