"""Library scenarios through the node graph (slow tier): the lockstep graph (render + detect + IBVS + control as
separate processes) is the in-process simulation with rendering (`simulate.py --render`), to REL, on the
part of u-turns with both U-turns and the whole of occlusion (three occluders: a loss, the search and the
re-acquisition each time). What the scenarios must achieve is asserted in-process on the whole runs
(tests/test_library.py: the same flights, rendered for occlusion); here, that the graph flies the same flight and
that the occluders reach the camera node (P hidden in the rendered images when the scenario says so)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from test_library import envelope  # evaluation.SAFETY_ENVELOPE, as in-process

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
REL = 1e-6
"""The figures, not to the last bit: the graph's differ from the in-process ones by up to 1.5e-8 (u-turns, 38 s: pixel
RMS) and 1.1e-7 (occlusion, 80 s: pixel max), measured 2026-12-24; a 12 s run is equal to 1e-9
(tests/test_graph_health.py)."""
FIGURES = ("pixel_rms_px", "pixel_max_px", "fov_fraction", "position_rms_m", "max_tilt_deg")
COUNTS = ("frames", "losses", "frames_without_measurement")
"""... and the counts exactly."""


def graph_and_in_process(tmp, scenario, duration=None):
    """(graph metrics, in-process metrics) of the first `duration` s of `scenario` (None: all of it), both runs side
    by side."""
    d = [] if duration is None else ["--duration", str(duration)]
    g = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", scenario, *d,
         "--record", str(tmp / "bag"), "--summary-json", str(tmp / "g.json"), "--quiet"]
    s = [sys.executable, str(ROOT / "scripts" / "simulate.py"), "--scenario", scenario, *d,
         "--render", "--summary-json", str(tmp / "s.json"), "--quiet"]
    pg = subprocess.Popen(g, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = subprocess.run(s, capture_output=True, text=True, timeout=900)
    out, err = pg.communicate(timeout=900)
    assert pg.returncode == 0, out[-3000:] + err[-3000:]
    assert ps.returncode == 0, ps.stdout[-3000:] + ps.stderr[-3000:]
    return json.loads((tmp / "g.json").read_text()), json.loads((tmp / "s.json").read_text())


def assert_same_flight(g, m):
    for k in FIGURES:
        assert abs(g[k] - m[k]) <= REL * max(1.0, abs(m[k])), (k, g[k], m[k])
    for k in COUNTS:
        assert g[k] == m[k], (k, g[k], m[k])
    envelope(g)


def test_u_turns_through_the_graph_is_the_in_process_flight(tmp_path):
    g, m = graph_and_in_process(tmp_path, "u-turns", 38.0)  # both U-turns (21.5-24.8 s, 33.6-36.4 s)
    assert_same_flight(g, m)
    assert g["fov_fraction"] == 1.0 and g["losses"] == 0 and g["pixel_rms_px"] <= 10.0 and g["bag_complete"], g


def test_occlusion_through_the_graph_is_the_in_process_flight(tmp_path):
    g, m = graph_and_in_process(tmp_path, "occlusion")  # all 80 s: the gantry, the bridge and the trees
    assert_same_flight(g, m)
    assert g["losses"] >= 2 and g["reacquired_all"] and g["reacquire_s_max"] <= 1.0 and g["bag_complete"], g
    assert g["pixel_rms_px"] <= 10.0 and g["fov_fraction"] == 1.0 and g["visible_fraction"] < 0.97, g
    # the detector saw the occluders: frames without a detection while P was hidden
    assert g["frames_without_measurement"] >= 0.8 * (1 - g["visible_fraction"]) * g["frames"], g
    assert g["time_searching_s"] > 1.0, g
