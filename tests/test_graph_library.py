"""Library scenarios through the node graph (slow tier): u-turns and occlusion, the targets asserted
on the metrics run_graph computes from the bag (render + detect + IBVS + control as separate
processes, lockstep). The occlusion run also checks that the occluders reach the camera node (P is
hidden in the rendered images when the projection model says so) and that the target state is in
the bag."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from test_library import envelope  # evaluation.SAFETY_ENVELOPE, as in-process

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]


def graph(tmp, scenario):
    cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", scenario, "--record", str(tmp / "bag"),
           "--summary-json", str(tmp / "m.json"), "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return json.loads((tmp / "m.json").read_text())


def test_u_turns_through_the_graph(tmp_path):
    m = graph(tmp_path, "u-turns")
    envelope(m)
    assert m["fov_fraction"] == 1.0 and m["losses"] == 0 and m["pixel_rms_px"] <= 10.0, m


def test_occlusion_through_the_graph(tmp_path):
    m = graph(tmp_path, "occlusion")
    envelope(m)
    assert m["losses"] >= 2 and m["reacquired_all"] and m["reacquire_s_max"] <= 1.0, m
    assert m["pixel_rms_px"] <= 10.0 and m["fov_fraction"] == 1.0 and m["visible_fraction"] < 0.97, m
    # the detector saw the occluders: frames without a detection while P was hidden
    assert m["frames_without_measurement"] >= 0.8 * (1 - m["visible_fraction"]) * m["frames"], m
    assert m["time_searching_s"] > 1.0, m
