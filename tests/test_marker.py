"""The marker target (car_model.TargetSpec kind "marker"): an AprilTag 36h11 on the hood, rendered by the
scene and found by detector.MarkerDetector; P is the tag's centre."""
import math

import numpy as np
import pytest
import yaml

from flatservo_common.world.car_model import CarGeometry, TargetSpec
from flatservo_common.world.scenario import ScenarioError, SCENARIO_DIR, parse_scenario
from flatservo_vision.accuracy import measure
from flatservo_vision.detector import NOT_VISIBLE, HoodDetector, ImageError, MarkerDetector, make_detector
from flatservo_vision.encodings import grey_image
from flatservo_vision.scene import RenderParams, SceneRenderer

MARKER = TargetSpec("marker", 7, 0.6)


@pytest.mark.parametrize("params, median, worst", [
    (RenderParams(seed=0), 0.1, 0.5),
    (RenderParams(seed=1, noise_sigma=8.0), 0.1, 0.6),
    (RenderParams(seed=2, motion_blur_px=3.0), 0.15, 0.6),
])
def test_the_tag_centre_is_p(params, median, worst):
    r = SceneRenderer(params=params, target=MARKER)
    m = measure(r, MarkerDetector(7), 60, seed=4)
    assert m["all_visible"], m["statuses"]
    assert m["median_px"] <= median and m["max_px"] <= worst, m


def test_the_tag_is_the_only_target_and_other_ids_are_ignored():
    quad, car = (0.3, -0.2, 5.0, 0.3), (0.0, 0.0, 0.5)
    img = SceneRenderer(params=RenderParams(seed=0), target=MARKER).render(quad, car)
    assert HoodDetector().detect(img).status == NOT_VISIBLE  # no orange hood on a car with a tag
    assert MarkerDetector(8).detect(img).status == NOT_VISIBLE  # a tag that is not ours
    d = MarkerDetector(7)
    got = d.detect(img)
    grey = d.detect(grey_image(img, "rgb8"), "mono8")  # a grey camera sees it as well
    assert got.visible and (grey.u, grey.v) == (got.u, got.v)
    # the corners: top edge towards the car's front; the tag's area as the ibvs node expects it
    r = SceneRenderer(params=RenderParams(seed=0), target=MARKER)
    exact = r.marker_corners_px(quad, car)
    assert np.abs(d.last_corners - exact).max() < 0.75  # each corner: less exact than the centre they give
    cam = r.camera
    depth = quad[2] - CarGeometry().hood_height
    expected = cam.fx * cam.fy * MARKER.area_m2(CarGeometry()) / depth ** 2  # within the ibvs check (modes.MIN_AREA_RATIO)
    assert 0.93 * expected <= got.area_px <= 1.03 * expected, (got.area_px, expected)
    hood_img = SceneRenderer(params=RenderParams(seed=0)).render(quad, car)
    assert d.detect(hood_img).status == NOT_VISIBLE and make_detector("hood").detect(hood_img).visible
    with pytest.raises(ImageError):
        d.detect(np.zeros((4, 6, 2), np.uint8), "bayer_rggb8")


def test_target_in_the_scenario_schema():
    base = yaml.safe_load((SCENARIO_DIR / "paper-4.2.yaml").read_text())
    assert parse_scenario(base).target == TargetSpec()
    sc = parse_scenario(dict(base, target={"kind": "marker", "id": 12, "size_m": 0.5}))
    assert sc.target == TargetSpec("marker", 12, 0.5) and sc.with_target("hood").target == TargetSpec()
    assert parse_scenario(base).with_target("marker").target == TargetSpec("marker")
    for bad, needle in (({"kind": "tag"}, "target.kind"), ({"kind": "marker", "id": 587}, "0..586"),
                        ({"kind": "marker", "size_m": 0.9}, "size_m"), ({"kind": "marker", "id": 1.5}, "target.id"),
                        ({"kind": "marker", "colour": "red"}, "unknown key")):
        with pytest.raises(ScenarioError, match=needle):
            parse_scenario(dict(base, target=bad))


def test_in_process_marker_run_equals_the_hood_run_in_projection():
    """P is the tag's centre: without rendering, a marker scenario flies exactly as the hood one."""
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate
    from flatservo_sim.simulator import SimConfig, run

    sc = load_scenario("paper-4.2")
    a = evaluate(*_fl(run(sc, SimConfig(duration=3.0))))
    b = evaluate(*_fl(run(sc.with_target("marker"), SimConfig(duration=3.0))))
    assert a["pixel_rms_px"] == b["pixel_rms_px"] and math.isfinite(a["pixel_rms_px"])


def _fl(log):
    return log.frames, log.ticks, log.meta


def test_look_alikes_carry_other_tags_and_the_target_s_is_found():
    """A marker target among look-alikes: each twin carries its own tag (the scenario's traffic_marker_ids), so the
    target's id is its identity -- the detector of id 0 finds the target's P, the twin's id its P, and the hood
    colour is on none of them."""
    from flatservo_vision.camera import PinholeCamera

    cam, geom = PinholeCamera(), CarGeometry()
    r = SceneRenderer(cam, geom, target=TargetSpec("marker", 0), traffic_marker_ids=(7,))
    quad, car, twin = (1.1, 1.3, 8.0, 0.0), (0.0, 0.0, 0.0), (0.0, 3.0, 0.0)
    img = r.render(quad, car, [twin])
    for mid, pose in ((0, car), (7, twin)):
        d = MarkerDetector(mid).detect(img, "rgb8")
        u, v, _ = cam.project(geom.hood_point(pose), quad)
        assert d.visible and math.hypot(d.u - u, d.v - v) < 0.5, (mid, d, (u, v))
    assert not HoodDetector().detect(img, "rgb8").visible
    assert parse_scenario(yaml.safe_load((SCENARIO_DIR / "bridge-swap.yaml").read_text()) | {"target": {"kind": "marker", "id": 5}},
                          "x").traffic_marker_ids() == (6,)
