"""The graph as a ROS engineer looks at it (slow tier): one lockstep run of a short flight whose camera
drops frames (30 % at random and a 1 s burst), recorded.

- the camera says on the wire which frames it lost (/camera/frame_dropped, one std_msgs/Header per lost
  slot): images + lost slots = every due frame slot, and the ibvs node, which knows nothing of the
  scenario, never waits for a lost frame -- the run equals the in-process simulation with rendering
  (simulate.py --render) to the last bits;
- every node reports on /diagnostics (recorded): its statuses named 'NODE: what', levels OK..STALE,
  stamped in sim time; the camera's 'frames' status is WARN while it drops frames; the ibvs node's
  target and geofence statuses carry their key values."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
DURATION = 12.0


def faulty_scenario(tmp: Path) -> Path:
    data = yaml.safe_load((ROOT / "tests" / "data" / "graph-short.yaml").read_text())
    data["name"] = "graph-short-drops"
    data["camera"] = {"faults": {"drop_rate": 0.3, "drop_bursts": [[8.0, 9.0]], "seed": 7}}
    f = tmp / "drops.yaml"
    f.write_text(yaml.safe_dump(data))
    return f


def test_lost_frames_on_the_wire_and_diagnostics_in_the_bag(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from rosbags.highlevel import AnyReader

    from flatservo_common.cdr import header_stamp_ns
    from flatservo_common.world.scenario import load_scenario
    from flatservo_common.timegrid import step_stamp_ns
    from flatservo_common.timegrid import FrameSchedule

    sc_file = faulty_scenario(tmp_path)
    cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", str(sc_file), "--duration", str(DURATION),
           "--record", str(tmp_path / "bag"), "--summary-json", str(tmp_path / "g.json"), "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    g = json.loads((tmp_path / "g.json").read_text())

    # the frame slots, and which the scenario's faults drop (the simulator's knowledge, used here only to check)
    sc = load_scenario(str(sc_file))
    sched = FrameSchedule(30.0)
    slots = [t for t in (step_stamp_ns(k, 200) for k in range(int(DURATION * 200) + 1)) if sched.due(t)]
    lost = [t for t in slots if sc.camera_faults.dropped(t)]
    assert 0.2 * len(slots) < len(lost) < 0.6 * len(slots)  # a real test of the path: many lost frames

    with AnyReader([tmp_path / "bag"]) as r:
        by_topic = {}
        for conn, _, raw in r.messages():
            by_topic.setdefault(conn.topic, []).append(bytes(raw))
    dropped = [header_stamp_ns(m) for m in by_topic["/camera/frame_dropped"]]
    images = [header_stamp_ns(m) for m in by_topic["/camera/image_raw/compressed"]]
    assert dropped == lost and sorted(images + dropped) == slots
    assert g["topic_counts"]["/ibvs/reference"] == int(DURATION * 200) + 1 and g["bag_complete"]

    # the same flight in-process, rendering and detecting: the graph's lockstep result to the last bits
    s = subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), "--scenario", str(sc_file), "--duration",
                        str(DURATION), "--render", "--summary-json", str(tmp_path / "s.json"), "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert s.returncode == 0, s.stderr
    m = json.loads((tmp_path / "s.json").read_text())
    for k in ("pixel_rms_px", "pixel_max_px", "fov_fraction", "frames"):
        assert abs(g[k] - m[k]) <= 1e-9 * max(1.0, abs(m[k])), (k, g[k], m[k])

    # /diagnostics: every node, named statuses, sim-time stamps, the camera's drops as WARN
    arrays = [deserialize_message(raw, DiagnosticArray) for raw in by_topic["/diagnostics"]]
    statuses = {}
    for a in arrays:
        t = a.header.stamp.sec + a.header.stamp.nanosec * 1e-9
        assert 0.0 <= t <= DURATION + 1.0, t
        for st in a.status:
            statuses.setdefault(st.name, []).append((st.level[0], st.message, {kv.key: kv.value for kv in st.values}))
    for name in ("plant: simulation", "camera: frames", "detector: detection", "ibvs: target", "ibvs: geofence", "ibvs: odometry",
                 "controller: publishing", "recorder: bag", "plant: publishing", "ibvs: inputs"):
        assert name in statuses, sorted(statuses)
    assert all(0 <= lvl <= 3 for v in statuses.values() for lvl, _, _ in v)
    assert not [n for n in statuses if n.endswith(": diagnostics")], "a status failed (reported instead of its values)"
    assert float(statuses["plant: simulation"][-1][2]["rotor_saturation"]) < 0.01
    assert any(lvl == 1 and "dropping frames" in msg for lvl, msg, _ in statuses["camera: frames"])
    last_target = statuses["ibvs: target"][-1][2]
    assert last_target["target_state"] == "tracking" and int(last_target["frames_dropped"]) == len(lost), last_target
    fence = statuses["ibvs: geofence"][-1]
    assert fence[0] == 0 and float(fence[2]["floor_m"]) == pytest.approx(2.95) and fence[2]["clamped_steps"] == "0"


def test_a_namespaced_graph_is_the_same_run_under_its_namespace(tmp_path):
    """run_graph --namespace uav1: every topic of the table under /uav1 (but /clock, /tf, /diagnostics),
    frames prefixed (uav1/base_link ...), parameters under /uav1/NODE in params.yaml, statuses named
    'uav1/NODE: ...' -- and the lockstep run is the root-namespace run, to the last bit."""
    import yaml
    from rosbags.highlevel import AnyReader

    from flatservo_common.graph_table import GRAPH_TOPICS, in_namespace

    short = str(ROOT / "tests" / "data" / "graph-short.yaml")
    out = {}
    for ns in ("", "uav1"):
        d = tmp_path / (ns or "root")
        cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", short, "--duration", "4",
               "--record", str(d / "bag"), "--summary-json", str(d / "m.json"), "--quiet"] + (["--namespace", ns] if ns else [])
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
        out[ns] = json.loads((d / "m.json").read_text())
    root, ns = out[""], out["uav1"]
    for k in ("pixel_rms_px", "pixel_max_px", "position_rms_m", "frames", "fov_fraction"):
        assert ns[k] == root[k], (k, ns[k], root[k])
    for topic, _, kind, *_ in GRAPH_TOPICS:
        if topic in root["topic_counts"] and kind not in ("clock", "diagnostics"):  # (best effort; wall-clock paced)
            assert ns["topic_counts"][in_namespace(topic, "uav1")] == root["topic_counts"][topic], topic
    assert "/uav1/quad/odom" in ns["topic_counts"] and "/clock" in ns["topic_counts"] and "/tf" in ns["topic_counts"]
    assert ns["bag_complete"]
    params = yaml.safe_load((tmp_path / "uav1" / "params.yaml").read_text())
    assert "/uav1/ibvs" in params and params["/uav1/ibvs"]["ros__parameters"]["mode"] == "improved"
    frames_seen, hw = set(), set()
    with AnyReader([tmp_path / "uav1" / "bag"]) as r:
        wanted = ("/uav1/quad/odom", "/tf_static", "/diagnostics", "/uav1/camera/image_raw/compressed")
        conns = [c for c in r.connections if c.topic in wanted]
        for c, _, raw in r.messages(connections=conns):
            if c.topic == "/uav1/camera/image_raw/compressed":
                continue
            m = r.deserialize(raw, c.msgtype)
            if c.topic == "/uav1/quad/odom":
                frames_seen.add((m.header.frame_id, m.child_frame_id))
            elif c.topic == "/tf_static":
                frames_seen |= {(t.header.frame_id, t.child_frame_id) for t in m.transforms}
            else:
                hw |= {(s.hardware_id, s.name.split(":")[0]) for s in m.status}
    assert frames_seen == {("world", "uav1/base_link"), ("uav1/camera_link", "uav1/camera_optical_frame")}, frames_seen
    assert ("uav1", "uav1/ibvs") in hw and ("uav1", "uav1/plant") in hw, hw
