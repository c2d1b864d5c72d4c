"""Two vehicles through the node graph (slow tier): `run_graph.py --scenario two-vehicles` runs one
plant for both quadrotors and cars, a namespaced stack (camera, detector, ibvs, controller) per vehicle
under /uav1 and /uav2, one recorder. Both keep P in the image; no cross-talk: each vehicle's figures
are, to the last bit, those of the same vehicle flown alone through the graph (a single-vehicle copy
of its part of the file); the bag holds both namespaces, complete, with prefixed frames; bag.py plot
and video handle each vehicle."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
DURATION = "14"


def graph(tmp: Path, scenario: str, *extra):
    cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", scenario, "--duration", DURATION,
           "--record", str(tmp / "bag"), "--summary-json", str(tmp / "m.json"), "--quiet", *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return json.loads((tmp / "m.json").read_text()), p.stdout


def alone(tmp: Path, index: int) -> Path:
    """Vehicle `index` of two-vehicles.yaml as a single-vehicle scenario file."""
    d = yaml.safe_load((ROOT / "scenarios" / "two-vehicles.yaml").read_text())
    entry = d.pop("vehicles")[index]
    d.update({k: v for k, v in entry.items() if k != "name"})
    f = tmp / f"alone-{entry['name']}.yaml"
    f.write_text(yaml.safe_dump(d))
    return f


def test_two_vehicles_through_the_graph_without_cross_talk(tmp_path):
    from rosbags.highlevel import AnyReader

    both_dir = tmp_path / "both"
    both_dir.mkdir()
    m, out = graph(both_dir, "two-vehicles")
    assert set(m["vehicles"]) == {"uav1", "uav2"} and m["bag_complete"], m.get("bag_complete")
    assert "== vehicle uav2 ==" in out and "closest approach" in out
    for name, v in m["vehicles"].items():
        assert v["fov_fraction"] == 1.0 and v["pixel_rms_px"] < 2.0 and v["min_altitude_m"] > 5.0, (name, v)
    assert 5.0 < m["min_vehicle_distance_m"] < 20.0, m["min_vehicle_distance_m"]
    counts = m["topic_counts"]
    steps = int(DURATION) * 200 + 1
    for ns in ("uav1", "uav2"):
        assert counts[f"/{ns}/quad/odom"] == counts[f"/{ns}/controller/command"] == counts[f"/{ns}/ibvs/reference"] == steps
    # no cross-talk: each vehicle alone through the graph gives the same figures, bit for bit
    for i, name in enumerate(("uav1", "uav2")):
        d = tmp_path / name
        d.mkdir()
        single, _ = graph(d, str(alone(tmp_path, i)), "--seed", str(i))  # (vehicle i of a file: seed + i)
        for k in ("pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "frames"):
            assert m["vehicles"][name][k] == single[k], (name, k, m["vehicles"][name][k], single[k])
    # the bag: both namespaces' frames in one /tf tree
    seen = set()
    with AnyReader([both_dir / "bag"]) as r:
        conns = [c for c in r.connections if c.topic == "/tf_static"]
        for c, _, raw in r.messages(connections=conns):
            seen |= {(t.header.frame_id, t.child_frame_id) for t in r.deserialize(raw, c.msgtype).transforms}
    assert seen == {("uav1/camera_link", "uav1/camera_optical_frame"), ("uav2/camera_link", "uav2/camera_optical_frame")}, seen
    # bag.py plot (every vehicle) and video (one vehicle)
    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), "plot", str(both_dir / "bag"), "--out", str(tmp_path / "fig"),
                        "--summary-json", str(tmp_path / "p.json")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "p.json").read_text())["vehicles"]["uav2"]["pixel_rms_px"] == m["vehicles"]["uav2"]["pixel_rms_px"]
    assert (tmp_path / "fig" / "uav1" / "trajectories.png").exists() and (tmp_path / "fig" / "uav2" / "trajectories.png").exists()
    v = subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), "video", str(both_dir / "bag"), "--out",
                        str(tmp_path / "v.mp4"), "--vehicle", "uav2", "--end", "4", "--quiet"], capture_output=True, text=True, timeout=300)
    assert v.returncode == 0 and (tmp_path / "v.mp4").stat().st_size > 10_000, v.stderr
