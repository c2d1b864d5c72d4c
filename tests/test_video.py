"""`bag.py video` (flatservo_experiments.video): a video from a bag alone, read back with cv2.VideoCapture (fast)."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flatservo_experiments.video import VideoError, write_video

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"


def read_back(path):
    import cv2

    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    return frames


def blank(panel) -> bool:
    """The 'no camera image' panel: flat grey 40 except the text and the markers drawn on it."""
    return float(np.mean(np.all(np.abs(panel.astype(float) - 40) < 10, axis=2))) > 0.9


def test_video_of_the_golden_bag_has_the_expected_frames_and_size(tmp_path):
    out = tmp_path / "run.avi"
    r = write_video(GOLDEN / "golden-4.2-improved", out, speed=2.0, fps=10.0, size=(480, 240))
    frames = read_back(out)
    assert len(frames) == r["frames"]
    assert abs(r["frames"] - (r["sim_s"] * 10.0 / 2.0 + 1)) <= 1.5, r  # one frame every 0.2 s of sim time
    assert frames[0].shape == (240, 480, 3)
    # the camera image is in the window 2..3 s of the bag (30 frames): there the left panel is a
    # picture (the hood's orange is in it), elsewhere the 'no current camera image' panel (flat grey)
    left = [f[:200, :240] for f in frames]
    pictures = [i for i, f in enumerate(left) if not blank(f)]
    assert pictures and all(0.15 * r["frames"] < i < 0.75 * r["frames"] for i in pictures), pictures
    assert blank(left[-1]) and blank(left[0])


def test_a_bag_without_images_still_gets_the_map_and_the_strip(tmp_path):
    out = tmp_path / "run.webm"  # and the browser container (VP9)
    r = write_video(GOLDEN / "golden-4.2-paper", out, speed=2.0, fps=10.0, end=2.0, size=(480, 240))
    frames = read_back(out)
    assert len(frames) == r["frames"] >= 8 and r["codec"] == "VP90"
    f = frames[-1].astype(float)
    assert blank(frames[-1][:200, :240])                 # no picture on the left
    assert f[:200, 240:].mean() > 200                    # the light map ...
    assert (np.abs(f[:200, 240:, 0] - f[:200, 240:, 2]) > 60).any()  # ... with coloured trajectories on it


def test_a_damaged_bag_is_a_clear_error(tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(GOLDEN / "golden-4.2-improved", bag)
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 3])
    with pytest.raises(VideoError, match="reindex"):
        write_video(bag, tmp_path / "x.avi", size=(480, 240))
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), "video", str(bag), "--out", str(tmp_path / "x.avi"),
                        "--quiet"], capture_output=True, text=True)
    assert r.returncode == 1 and "bag.py: error:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    with pytest.raises(VideoError, match="unknown container"):
        write_video(GOLDEN / "golden-4.2-paper", tmp_path / "x.mov")
    with pytest.raises(VideoError, match="no such bag|cannot open"):
        write_video(tmp_path / "missing", tmp_path / "x.avi")
