"""`run_graph.py --external-camera`: the graph without its camera node, driven by an outside image source
(tests/camera_replay.py replays a golden bag's frames into the graph's domain, as a camera driver would
publish them). Slow tier: a realtime graph."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from test_graph import SHORT, plant_phase, run_graph, until

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden" / "golden-4.2-improved"


def targets(bag):
    from rosbags.highlevel import AnyReader

    out = {}
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/vision/target"]
        for c, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, c.msgtype)
            out[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = (m.point.x, m.point.y, m.point.z)
    return out


@pytest.mark.serial  # realtime
def test_an_outside_camera_drives_the_detector(tmp_path):
    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "20", "--realtime", "--external-camera",
                  "--summary-json", str(tmp_path / "m.json"), wait=False)
    # a camera that starts before the graph is up loses its first frames (the detector answers none before it
    # is ready): replay once the plant steps, i.e. every node, the recorder included, matched its pairs
    until(p, lambda: plant_phase(tmp_path).get("phase") in ("running", "done"), 120, "the graph running (the plant stepping)")
    from flatservo_common.ros_process import ros_env

    domain = json.loads((tmp_path / "graph.json").read_text())["domain_id"]
    replay = subprocess.run([sys.executable, str(ROOT / "tests" / "camera_replay.py"), str(GOLDEN), str(tmp_path / "sent.json"),
                             "60"], env=ros_env(domain), capture_output=True, text=True, timeout=180)
    out, err = p.communicate(timeout=600)
    assert replay.returncode == 0, replay.stdout + replay.stderr + out + err
    assert p.returncode == 0, out + err
    sent = json.loads((tmp_path / "sent.json").read_text())["stamps"]
    assert len(sent) == 30
    got, want = targets(tmp_path / "bag"), targets(GOLDEN)
    # every replayed frame answered, with the point the graph's own detector found in the same frame
    for t in sent:
        assert t in got, (t, sorted(got)[:5])
        assert all(a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(got[t], want[t])), (t, got[t], want[t])
    pids = json.loads((tmp_path / "pids.json").read_text())
    assert "camera" not in pids and {"plant", "detector", "ibvs", "controller", "recorder"} <= set(pids)
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["bag_complete"] and "/camera/image_raw/compressed" not in m["topic_counts"]


def test_external_camera_needs_realtime(tmp_path):
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--external-camera")
    assert rc == 2 and "--external-camera needs --realtime" in err, out + err
