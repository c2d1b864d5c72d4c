"""Library scenarios through the node graph (slow tier): the lockstep graph (render + detect + IBVS + control as
separate processes) is the in-process simulation with rendering (`simulate.py --render`), to REL, on the
part of u-turns with both U-turns and the part of occlusion with its first two occlusions (a loss, the search and
the re-acquisition each time). What the scenarios must achieve is asserted in-process on the whole runs
(tests/test_library.py: the same flights, rendered for occlusion); here, that the graph flies the same flight and
that the occluders reach the camera node (P hidden in the rendered images when the scenario says so)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
REL = 1e-6
"""Not to the last bit: over these 38-40 s the graph's figures differ from the in-process ones by 1.5e-8 (u-turns) and
1.3e-7 (occlusion) of the pixel RMS (measured 2026-12-24; a 12 s run is equal to 1e-9: tests/test_graph_health.py).
The counts (frames, losses, frames without a detection) are equal exactly."""
SAME = ("pixel_rms_px", "pixel_max_px", "fov_fraction", "frames", "position_rms_m", "max_tilt_deg", "losses",
        "frames_without_measurement")


def graph_and_in_process(tmp, scenario, duration):
    """(graph metrics, in-process metrics) of the first `duration` s of `scenario`, both runs side by side."""
    g = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", scenario, "--duration", str(duration),
         "--record", str(tmp / "bag"), "--summary-json", str(tmp / "g.json"), "--quiet"]
    s = [sys.executable, str(ROOT / "scripts" / "simulate.py"), "--scenario", scenario, "--duration", str(duration),
         "--render", "--summary-json", str(tmp / "s.json"), "--quiet"]
    pg = subprocess.Popen(g, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = subprocess.run(s, capture_output=True, text=True, timeout=900)
    out, err = pg.communicate(timeout=900)
    assert pg.returncode == 0, out[-3000:] + err[-3000:]
    assert ps.returncode == 0, ps.stdout[-3000:] + ps.stderr[-3000:]
    return json.loads((tmp / "g.json").read_text()), json.loads((tmp / "s.json").read_text())


def assert_same_flight(g, m):
    for k in SAME:
        assert k in g and k in m, k
        assert abs(g[k] - m[k]) <= REL * max(1.0, abs(m[k])), (k, g[k], m[k])
    for k in ("frames", "losses", "frames_without_measurement"):
        assert g[k] == m[k], (k, g[k], m[k])


def test_u_turns_through_the_graph_is_the_in_process_flight(tmp_path):
    g, m = graph_and_in_process(tmp_path, "u-turns", 38.0)  # both U-turns (21.5-24.8 s, 33.6-36.4 s)
    assert_same_flight(g, m)
    assert g["fov_fraction"] == 1.0 and g["losses"] == 0 and g["bag_complete"], g


def test_occlusion_through_the_graph_is_the_in_process_flight(tmp_path):
    g, m = graph_and_in_process(tmp_path, "occlusion", 40.0)  # the gantry and the bridge
    assert_same_flight(g, m)
    assert g["losses"] >= 2 and g["reacquired_all"] and g["visible_fraction"] < 0.97 and g["bag_complete"], g
    # the detector saw the occluders: frames without a detection while P was hidden
    assert g["frames_without_measurement"] >= 0.8 * (1 - g["visible_fraction"]) * g["frames"], g
