"""One source per contract (fast): the scenario's camera block, the desired image point derived from
the camera, and the in-process loop using both."""
import pytest
import yaml

from flatservo_common.world.scenario import ScenarioError, load_scenario, parse_scenario
from flatservo_control.ibvs import DESIRED_XM, desired_px
from flatservo_vision.camera import PinholeCamera

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "tests" / "data" / "camera-320x240.yaml"


def test_the_desired_point_follows_the_camera():
    assert desired_px(PinholeCamera()) == (428.0, 240.0)  # bit-exact: the golden bags' value
    assert desired_px(PinholeCamera(width=320, height=240, fx=250.0, fy=250.0, cx=160.0, cy=120.0)) == (160 + DESIRED_XM * 250, 120.0)


def test_a_scenario_camera_block_reaches_the_camera_model():
    sc = load_scenario(str(SMALL))
    assert sc.camera_params() == {"width": 320, "height": 240, "fx": 250.0, "fy": 250.0, "rate": 30.0}
    cam = PinholeCamera.from_params(sc.camera_params())
    assert (cam.width, cam.height, cam.fx, cam.cx, cam.cy) == (320, 240, 250.0, 160.0, 120.0)
    assert load_scenario("paper-4.2").camera_params() == {}


@pytest.mark.parametrize("block, needle", [({"width": 320.5}, "camera.width"), ({"fx": -1}, "camera.fx"),
                                           ({"focal": 3}, "unknown key")])
def test_bad_camera_blocks_are_refused(block, needle):
    data = yaml.safe_load((ROOT / "scenarios" / "paper-4.2.yaml").read_text())
    data["camera"] = block
    with pytest.raises(ScenarioError, match=needle):
        parse_scenario(data, "x.yaml")


def test_the_in_process_loop_uses_the_scenario_camera():
    import subprocess
    import sys
    import json

    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), "--scenario", str(SMALL),
                        "--quiet", "--summary-json", "/dev/stdout"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout[r.stdout.index("\n{") + 1:r.stdout.rindex("}") + 1])
    # the desired point of a 320-px-wide image is u* = 227.5 px: with the 640-px default (428) P would leave the image
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 2.0, m
