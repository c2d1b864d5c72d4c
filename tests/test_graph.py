"""The five-node graph started by scripts/run_graph.py (slow tier): tracking from the bag,
determinism, SIGINT, a dying node, a stalled node, two graphs at once, no orphan processes."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
SHORT = str(ROOT / "tests" / "data" / "graph-short.yaml")


def run_graph(tmp, *args, wait=True, timeout=600):
    cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--record", str(tmp / "bag"), "--quiet", *args]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    if not wait:
        return p
    out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err


def started(p, tmp, settle=5.0):
    """Wait until run_graph has started its nodes (pids.json), then let the flight run a little."""
    end = time.monotonic() + 120
    while not (tmp / "pids.json").exists() and time.monotonic() < end:
        assert p.poll() is None, p.communicate()
        time.sleep(0.2)
    time.sleep(settle)
    return json.loads((tmp / "pids.json").read_text())


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not a running orphan
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def assert_no_orphans(tmp):
    pids = json.loads((tmp / "pids.json").read_text())
    assert len(pids) == 6
    end = time.monotonic() + 5
    while any(alive(p) for p in pids.values()) and time.monotonic() < end:
        time.sleep(0.1)
    assert not [n for n, p in pids.items() if alive(p)]


def commands(bag):
    """(receive time, stamp, frame, the six doubles, sequence number) of each command: everything but its tag, which
    is made with the run's own key (flatservo_common.command_auth) and so differs between runs."""
    from rosbags.highlevel import AnyReader

    from flatservo_common.command_auth import split_frame
    from flatservo_common.msg_cdr import decode_accel_stamped_frame

    out = []
    with AnyReader([bag]) as r:
        for c, t, raw in r.messages():
            if c.topic == "/controller/command":
                stamp, frame_id, v = decode_accel_stamped_frame(bytes(raw))
                frame, seq, tag = split_frame(frame_id)
                assert tag is not None and len(tag) == 32, frame_id  # every sample signed
                out.append((t, stamp, frame, v, seq))
    return out


def test_graph_tracks_the_car_metrics_from_the_bag(tmp_path):
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--summary-json", str(tmp_path / "m.json"))
    assert rc == 0, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 3.0 and m["max_tilt_deg"] <= 35.0, m
    counts = m["topic_counts"]
    steps = 30 * 200 + 1
    assert counts["/quad/odom"] == counts["/car/odom"] == counts["/ibvs/reference"] == counts["/controller/command"] == steps
    assert counts["/camera/image_raw/compressed"] == counts["/camera/camera_info"] == counts["/vision/target"] == 30 * 30 + 1
    assert "/camera/image_raw" not in counts  # the raw stream goes to the detector only (--record-raw records it)
    assert 0 < counts["/clock"] <= steps // 4 + 2  # every plant.clock_every_steps = 4 steps (best effort)
    # the bag is a rosbag2 directory readable by rosbags and by the mcap reader
    from mcap.reader import make_reader

    meta = (tmp_path / "bag" / "metadata.yaml").read_text()
    assert "version: 9" in meta and "storage_identifier: mcap" in meta
    with open(next((tmp_path / "bag").glob("*.mcap")), "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2"
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert {ci.compression for ci in summary.chunk_indexes} == {"lz4"}  # (recorder_node.COMPRESSION)
    # /tf derived by the recorder: per odometry message, and the chain to camera_optical is the renderer's camera
    from test_frames import check_bag_tf

    assert counts["/tf"] == counts["/quad/odom"] + counts["/car/odom"] and counts["/tf_static"] == 1
    assert check_bag_tf(tmp_path / "bag") == 3 * steps  # world->quad, gimbal->camera, world->car per step
    assert "flatservo_derived" in meta
    assert_no_orphans(tmp_path)


def test_graph_is_deterministic(tmp_path):
    """The same run three times at once (own domains), with the nodes composed in one process, split in
    three, and one process per node: bit-identical commands and detections (lockstep does not depend on
    timing, nor on which process a node runs in)."""
    runs = {layout: tmp_path / layout for layout in ("composed", "split", "isolated")}
    procs = []
    for layout, d in runs.items():
        d.mkdir()
        procs.append(run_graph(d, "--scenario", SHORT, "--duration", "8", "--seed", "3", "--processes", layout, wait=False))
    for p in procs:
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, out + err
    ca, cb, cc = (commands(d / "bag") for d in runs.values())
    assert len(ca) == 8 * 200 + 1 and ca == cb == cc  # bit-identical command streams
    ta, tb, tc = (detections(d / "bag") for d in runs.values())
    assert len(ta) == 8 * 30 + 1 and ta == tb == tc


def detections(bag):
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        return [bytes(raw)[12:] for c, t, raw in r.messages(connections=[c for c in r.connections if c.topic == "/vision/target"])]


def plant_phase(tmp):
    from flatservo_common.ros_status import read_status

    return read_status(tmp / "status-plant.json")


def until(p, cond, timeout, what):
    """Block on run_graph's exit (a failure) in 0.1 s slices until cond() holds; fail naming `what`."""
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, f"{what}: not within {timeout:g} s"
        try:
            p.wait(timeout=0.1)
        except subprocess.TimeoutExpired:
            continue
        raise AssertionError(f"{what}: run_graph exited {p.returncode} first: {p.communicate()}")


def flying(p, tmp, sim_s):
    """Wait (on the plant's status file) until the flight has reached sim time `sim_s`."""
    until(p, lambda: plant_phase(tmp).get("phase") in ("running", "done", "idle") and plant_phase(tmp).get("t", 0.0) >= sim_s,
          180, f"the flight reaching t = {sim_s} s")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sigint_stops_everything_and_closes_the_bag(tmp_path, sig, code):
    p = run_graph(tmp_path, "--scenario", SHORT, wait=False)
    started(p, tmp_path, 0.0)
    flying(p, tmp_path, 2.0)
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    assert p.returncode == code, out + err
    assert_no_orphans(tmp_path)
    from rosbags.highlevel import AnyReader

    import yaml

    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([tmp_path / "bag"]) as r:  # complete: every message metadata.yaml counts is readable
        counts = {}
        for c, _, _ in r.messages():
            counts[c.topic] = counts.get(c.topic, 0) + 1
    assert counts == {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
                      if t["message_count"]}
    assert counts["/controller/command"] > 200


@pytest.mark.parametrize("layout, named", [("isolated", "node 'detector' died"),
                                           ("composed", "process 'sim' (plant, ibvs, controller, camera, detector) exited")])
def test_a_dying_node_stops_the_run_and_is_named(tmp_path, layout, named):
    p = run_graph(tmp_path, "--scenario", SHORT, "--processes", layout, wait=False)
    started(p, tmp_path, 0.0)
    flying(p, tmp_path, 0.5)  # after the start-up check: the flight has begun
    os.kill(json.loads((tmp_path / "pids.json").read_text())["detector"], signal.SIGKILL)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 1 and named in err, out + err
    assert_no_orphans(tmp_path)


@pytest.mark.parametrize("layout, named", [("isolated", "stalled: no /"),  # (the plant's or the ibvs node's watchdog)
                                           ("composed", "stalled: process 'sim' (plant, ibvs, controller, camera, detector) has not")])
def test_a_stalled_node_stops_the_run_with_a_clear_error(tmp_path, layout, named):
    """isolated: the detector stopped, the plant's (or the ibvs node's) watchdog names what it waits for;
    composed: the whole process stopped, run_graph's own watchdog (its status file went silent)."""
    p = run_graph(tmp_path, "--scenario", SHORT, "--step-timeout", "3", "--processes", layout, wait=False)
    started(p, tmp_path, 0.0)
    flying(p, tmp_path, 0.5)  # after the start-up check: the flight has begun
    pid = json.loads((tmp_path / "pids.json").read_text())["detector"]
    os.kill(pid, signal.SIGSTOP)
    try:
        out, err = p.communicate(timeout=120)
    finally:
        try:
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
    assert p.returncode == 1 and named in err, out + err
    assert_no_orphans(tmp_path)


def test_bag_tools_on_a_recorded_bag(tmp_path):
    import shutil

    import yaml

    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--duration", "3")
    assert rc == 0, out + err
    bagpy = [sys.executable, str(ROOT / "scripts" / "bag.py")]
    r = subprocess.run(bagpy + ["info", str(tmp_path / "bag")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for t in meta["topics_with_message_count"]:  # every topic, with the count of metadata.yaml
        assert f"Topic: {t['topic_metadata']['name']} | Type: {t['topic_metadata']['type']} | Count: {t['message_count']} |" in r.stdout
    assert "lz4 (mcap chunks)" in r.stdout and "Storage id:        mcap" in r.stdout
    r = subprocess.run(bagpy + ["plot", str(tmp_path / "bag"), "--out", str(tmp_path / "fig")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and len(list((tmp_path / "fig").glob("*.png"))) == 6, r.stderr
    # damaged bags: a clear error and exit 2 from every tool, never a traceback
    bad = tmp_path / "bad"
    shutil.copytree(tmp_path / "bag", bad)
    mcap_file = next(bad.glob("*.mcap"))
    with open(mcap_file, "r+b") as f:
        f.truncate(mcap_file.stat().st_size // 2)
    for cmd in (["info", str(bad)], ["plot", str(bad), "--out", str(tmp_path / "f2")], ["play", str(bad), "--rate", "50"]):
        r = subprocess.run(bagpy + cmd, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and "bag.py: error:" in r.stderr and "Traceback" not in r.stderr, (cmd, r.stderr)
    # corrupted in the middle (summary intact): reading the data fails cleanly, reindex keeps what is before
    zeroed = tmp_path / "zeroed"
    shutil.copytree(tmp_path / "bag", zeroed)
    mcap_file = next(zeroed.glob("*.mcap"))
    with open(mcap_file, "r+b") as f:
        f.seek(mcap_file.stat().st_size // 2)
        f.write(b"\0" * 65536)
    r = subprocess.run(bagpy + ["plot", str(zeroed), "--out", str(tmp_path / "f3")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "bag.py: error:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = subprocess.run(bagpy + ["reindex", str(zeroed)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "damaged record" in r.stdout, r.stdout + r.stderr
    (bad / "metadata.yaml").write_text("rosbag2_bagfile_information: [broken")
    r = subprocess.run(bagpy + ["info", str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "unreadable metadata.yaml" in r.stderr and "Traceback" not in r.stderr
    # reindex: the truncated file with a broken metadata.yaml becomes a readable bag again
    r = subprocess.run(bagpy + ["reindex", str(bad)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "messages kept" in r.stdout, r.stderr
    r = subprocess.run(bagpy + ["info", str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Topic: /controller/command" in r.stdout, r.stderr


@pytest.mark.serial
def test_bag_play_into_topic_hz_shows_the_recorded_rate(tmp_path):
    from flatservo_common.ros_domain import DomainLease

    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--duration", "6")
    assert rc == 0, out + err
    with DomainLease() as lease:
        env = dict(os.environ)
        play = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "bag.py"), "play", str(tmp_path / "bag"),
                                 "--topics", "/camera/image_raw/compressed", "--clock", "--domain-id", str(lease.domain_id)],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "topic.py"), "--domain-id", str(lease.domain_id),
                            "hz", "/camera/image_raw/compressed", "--duration", "5"], env=env, capture_output=True, text=True, timeout=60)
        p_out, p_err = play.communicate(timeout=60)
    assert play.returncode == 0, p_err
    rates = [float(line.split(":")[1]) for line in r.stdout.splitlines() if line.startswith("average rate")]
    recorded = (6 * 30 + 1) / 6.0
    assert rates and abs(rates[-1] - recorded) / recorded < 0.05, (rates, r.stderr)


@pytest.mark.serial
def test_realtime_run_reports_latency_and_deadline_misses(tmp_path):
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--duration", "18", "--realtime",
                             "--summary-json", str(tmp_path / "m.json"))
    assert rc == 0, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["measurement"] == "graph (render+detect, realtime)" and m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 3.0
    # every frame's latency measured (a few may be superseded on a loaded machine)
    assert m["frames_with_latency"] >= 0.9 * m["frames"] and m["frames_never_used"] <= 0.1 * m["frames"]
    # What the realtime loop must do, not how fast this machine is (the speed figures and their targets are
    # the benchmark's: `bench.py command`, docs/benchmarks.md): each frame's detection reaches the plant as
    # a command before the next frame is rendered (median under one frame period, p99 under three), and the
    # control loop misses at most one deadline in twenty. A loaded CI machine measured a median of 15.7 ms
    # (the record's quiet machine 5.2 ms); a loop that queued frames or stalled would exceed these.
    frame_ms = 1000.0 / 30.0
    assert 0.0 < m["latency_ms_median"] <= m["latency_ms_p99"] <= m["latency_ms_max"], m
    assert m["latency_ms_median"] < frame_ms and m["latency_ms_p99"] < 3 * frame_ms, m
    assert m["steps"] == 18 * 200 and m["deadline_misses"] <= 0.05 * m["steps"], m
    # paced to the wall clock: the flight took at least its simulated duration
    timing = json.loads((tmp_path / "timing.json").read_text())
    span_s = (timing["published_ns"][-1] - timing["published_ns"][0]) / 1e9
    assert 17.9 <= span_s <= 18.0 + 2.0, span_s  # (the first publication itself may take a few ms)


@pytest.mark.parametrize("module, param", [("flatservo_sim.plant_node", "pacing:=fast"), ("flatservo_control.ibvs_node", "sync:=soon"),
                                           ("flatservo_bags.recorder_node", "nice:=-21"), ("flatservo_sim.plant_node",
                                                                                         "step_timeout_s:=-1.0"),
                                           ("flatservo_control.controller_node", "ky:=[1.0,-2.0,3.0,4.0]"),
                                           ("flatservo_control.controller_node", "k12:=-1.0")])
def test_bad_node_parameters_are_refused_naming_them(module, param, tmp_path):
    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env

    with DomainLease() as lease:
        args = ["--ros-args", "-p", param] + (["-p", f"bag:={tmp_path / 'b'}"] if "recorder" in module else [])
        r = subprocess.run([sys.executable, "-m", module, *args], env=ros_env(lease.domain_id), capture_output=True, text=True, timeout=60)
    name = param.split(":=")[0]
    assert r.returncode == 2 and f"parameter '{name}'" in r.stderr, r.stdout + r.stderr


def test_keep_alive_keeps_the_graph_up_until_ctrl_c(tmp_path):
    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "3", "--keep-alive", "--summary-json", str(tmp_path / "m.json"), wait=False)
    started(p, tmp_path, 0.0)
    until(p, lambda: plant_phase(tmp_path).get("phase") == "idle", 120, "the plant idling after the scenario (keep-alive)")
    time.sleep(3.0)  # well after the scenario's end: everything still up
    pids = json.loads((tmp_path / "pids.json").read_text())  # of the start that connected
    assert p.poll() is None and all(alive(pid) for pid in pids.values())
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0 and "scenario done; the graph stays up" in out, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["topic_counts"]["/controller/command"] == 3 * 200 + 1
    assert_no_orphans(tmp_path)


def test_parameters_are_served_by_a_running_node(tmp_path):
    """`ros2 param get` against a node on the lean executor: its parameter services answer."""
    from ros_helpers import NodeProcess, RosTestContext

    ros = RosTestContext()
    node = NodeProcess("flatservo_control.controller_node", ros.env, tmp_path, {"mode": "paper", "k11": 12.0})
    try:
        values = ros.get_parameters("controller", ["mode", "k11", "kx"], log=node.text)
        assert values[0].string_value == "paper" and values[1].double_value == 12.0
        assert list(values[2].double_array_value) == [4.0, 6.0, 4.0, 1.0]  # Table 1, the paper mode's default
    finally:
        node.stop()
        ros.close()


def test_a_container_runs_several_nodes_with_their_own_parameters(tmp_path):
    """flatservo_common.ros_container: two nodes in one process, node-scoped parameters, both serving
    `ros2 param get`; a module that is not a node module is refused (exit 2)."""
    import subprocess

    from ros_helpers import RosTestContext

    bad = subprocess.run([sys.executable, "-m", "flatservo_common.ros_container", "json"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and "not a flatservo node module" in bad.stderr, bad.stdout + bad.stderr
    ros = RosTestContext()
    log = open(tmp_path / "container.log", "w")
    p = subprocess.Popen([sys.executable, "-m", "flatservo_common.ros_container", "flatservo_control.controller_node",
                          "flatservo_vision.detector_node", "--ros-args", "-p", "controller:mode:=paper",
                          "-p", "controller:k11:=12.0", "-p", "detector:min_area_px:=12.5"],
                         env=ros.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        for node, names, check in (("controller", ["mode", "k11"], lambda v: v[0].string_value == "paper" and v[1].double_value == 12.0),
                                   ("detector", ["min_area_px"], lambda v: v[0].double_value == 12.5)):
            values = ros.get_parameters(node, names, log=(tmp_path / "container.log").read_text)
            assert check(values), (node, values)
        assert p.poll() is None
    finally:
        os.killpg(p.pid, signal.SIGINT)
        assert p.wait(timeout=30) == 0, (tmp_path / "container.log").read_text()
        log.close()
        ros.close()


def test_five_starts_in_a_row_all_connect_and_lose_nothing(tmp_path):
    """The start-up check (graph_table.GRAPH_TOPICS): step 0 only when every pair, the recorder's
    included, is matched -- so every start records every message from t = 0."""
    for i in range(5):
        d = tmp_path / str(i)
        d.mkdir()
        rc, out, err = run_graph(d, "--scenario", SHORT, "--duration", "2", "--summary-json", str(d / "m.json"))
        assert rc == 0, f"start {i}: " + out + err
        counts = json.loads((d / "m.json").read_text())["topic_counts"]
        assert counts["/quad/odom"] == counts["/controller/command"] == counts["/ibvs/reference"] == 2 * 200 + 1, (i, counts)
        assert counts["/camera/image_raw/compressed"] == counts["/vision/target"] == 2 * 30 + 1, (i, counts)


def test_a_node_that_never_connects_stops_the_start_naming_the_pair(tmp_path):
    """The detector is listed in the graph but never started: the plant does not start step 0 and,
    after start_timeout_s, exits 3 naming the missing node and the unmatched pairs."""
    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env
    from ros_helpers import NodeProcess

    nodes = "plant,camera,detector,ibvs,controller"
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    common = {"use_sim_time": "true", "graph_nodes": nodes, "scenario": SHORT}
    procs = [NodeProcess("flatservo_sim.plant_node", env, tmp_path, dict(common, start_timeout_s=8.0, duration=2.0)),
             NodeProcess("flatservo_vision.camera_node", env, tmp_path, {"use_sim_time": "true", "graph_nodes": nodes}),
             NodeProcess("flatservo_control.ibvs_node", env, tmp_path, {"use_sim_time": "true", "graph_nodes": nodes, "duration": 2.0}),
             NodeProcess("flatservo_control.controller_node", env, tmp_path, {"use_sim_time": "true", "graph_nodes": nodes})]
    try:
        rc = procs[0].proc.wait(timeout=60)
        log = procs[0].text()
    finally:
        for p in procs:
            p.stop()
        lease.release()
    assert rc == 3, log
    assert "did not connect within 8 s" in log and "detector: no status" in log, log
    assert "subscribers matched: starting" not in log


def published_counts(tmp):
    """{topic: n} from the nodes' final status files (what each publisher reports having sent)."""
    from flatservo_common.ros_status import read_status

    out = {}
    for f in tmp.glob("status-*.json"):
        if ".attempt" not in f.name:
            out.update(read_status(f).get("published", {}))
    return out


def test_a_paused_recorder_slows_the_graph_and_loses_nothing(tmp_path):
    """SIGSTOP the recorder for 20 s in a lockstep flight, then SIGCONT: the writers' histories fill,
    the publishers wait for it (block policy) instead of failing or dropping, the run finishes with
    exit 0 and the bag holds every message each publisher reports having sent."""
    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "30", "--summary-json", str(tmp_path / "m.json"), wait=False)
    started(p, tmp_path, 0.0)
    flying(p, tmp_path, 2.0)
    rec = json.loads((tmp_path / "graph.json").read_text())["pids"]["recorder"]
    os.kill(rec, signal.SIGSTOP)
    try:
        time.sleep(20.0)  # the fault itself: 20 s of a recorder that takes nothing
        assert p.poll() is None, p.communicate()
    finally:
        os.kill(rec, signal.SIGCONT)
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0, out + err
    counts = json.loads((tmp_path / "m.json").read_text())["topic_counts"]
    sent = published_counts(tmp_path)
    assert sent["/quad/odom"] == 30 * 200 + 1
    for topic in ("/quad/odom", "/car/odom", "/ibvs/reference", "/controller/command", "/camera/image_raw/compressed",
                  "/camera/camera_info", "/vision/target", "/vision/status"):
        assert counts[topic] == sent[topic], (topic, counts[topic], sent[topic])
    assert_no_orphans(tmp_path)


def test_a_slow_extra_subscriber_harms_nothing(tmp_path):
    """A user's subscriber that takes 50 ms per message (a slow `ros2 topic echo`) on the images and
    the odometry: no node dies, the run ends 0 with a complete bag, and the extra subscriber got data."""
    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "6", "--summary-json", str(tmp_path / "m.json"), wait=False)
    started(p, tmp_path, 0.0)
    until(p, (tmp_path / "graph.json").exists, 120, "run_graph writing graph.json")
    from flatservo_common.ros_process import ros_env

    domain = json.loads((tmp_path / "graph.json").read_text())["domain_id"]
    got = tmp_path / "extra.json"
    extra = subprocess.Popen([sys.executable, str(ROOT / "tests" / "slow_subscriber.py"), str(got), "0.05",
                              "/camera/image_raw:sensor_msgs/msg/Image", "/quad/odom:nav_msgs/msg/Odometry"],
                             env=ros_env(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, err = p.communicate(timeout=600)
    finally:
        os.killpg(extra.pid, signal.SIGINT)
        extra_out = extra.communicate(timeout=60)[0]
    assert p.returncode == 0, out + err
    counts = json.loads((tmp_path / "m.json").read_text())["topic_counts"]
    assert counts["/quad/odom"] == counts["/controller/command"] == 6 * 200 + 1
    assert counts["/camera/image_raw/compressed"] == 6 * 30 + 1
    received = json.loads(got.read_text())
    assert received["/camera/image_raw"] > 0 and received["/quad/odom"] > 0, (received, extra_out)
    assert_no_orphans(tmp_path)


def test_a_30_s_graph_run_prints_finite_figures_and_progress_lines(tmp_path):
    """paper-4.2 for 30 s (the car starts at 20 s, the scenario's window at 40 s): finite tracking
    figures evaluated from the car's start, said in one line; progress as whole lines in a log."""
    cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--duration", "30", "--record", str(tmp_path / "bag"),
           "--summary-json", str(tmp_path / "m.json"), "--progress-every", "10"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((tmp_path / "m.json").read_text())
    import math

    for k in ("pixel_rms_px", "pixel_max_px", "position_rms_m", "fov_fraction"):
        assert math.isfinite(m[k]), (k, m[k])
    assert m["eval_window_s"][0] == 20.0 and m["frames_in_window"] > 250
    assert "evaluated from the car's start" in r.stdout and "\r" not in r.stdout
    progress = [ln for ln in r.stdout.splitlines() if ln.strip().startswith("sim t = ")]
    ts = [float(ln.split("sim t = ")[1].split(" /")[0]) for ln in progress]  # (the ibvs node reports each 1 s of sim time)
    # one line per 10 s period of sim time (the status file it is read from is written at most every 0.5 s of
    # wall time, ~2 s of sim time at 4x: a line says the first t seen in its period)
    assert 2 <= len(ts) <= 3 and ts[0] >= 10.0 and all(b // 10 > a // 10 for a, b in zip(ts, ts[1:])), progress


def test_a_320x240_camera_from_the_scenario_tracks_through_the_graph(tmp_path):
    """The scenario's camera block (320x240, fx = 250) reaches the camera node, the ibvs node takes the
    intrinsics from /camera/camera_info, the evaluation from the bag: paper-4.2 tracked, fov 1.0."""
    scenario = str(ROOT / "tests" / "data" / "camera-320x240.yaml")
    rc, out, err = run_graph(tmp_path, "--scenario", scenario, "--summary-json", str(tmp_path / "m.json"))
    assert rc == 0, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 2.0, m
    assert "320x240, fx 250" in (tmp_path / "ibvs.log").read_text()
    from flatservo_bags.bag_eval import read_run

    _, _, meta = read_run(tmp_path / "bag")
    assert meta["camera"]["width"] == 320 and meta["desired_px"] == [227.5, 120.0]
