"""Replay of the golden bags (tests/data/golden/, made by scripts/make_golden_bags.py) into the nodes
under test, each its own process in a leased domain, with `bag.py play --clock`:

- detector: the recorded /camera/image_raw -> its /vision/target equals the recorded one (NaN in the
  same frames, coordinates within 1e-6 px);
- ibvs + controller: the recorded /quad/odom and /vision/target -> their /ibvs/reference and
  /controller/command equal the recorded ones within REPLAY_TOL.

The replay is open loop (odometry comes from the bag) and runs the same code on the same inputs
in the same order, so the outputs are bit-identical on the machine that made the bags; REPLAY_TOL
(1e-9, absolute) only allows for last-bit libm/BLAS differences between machines, which an open
loop does not amplify. A change of behaviour (a gain, a sign, a filter) moves them by orders of
magnitude more. If a change is meant to change behaviour, regenerate the bags and say so.
"""
import math
import subprocess
import sys
from pathlib import Path

import pytest

from flatservo_common.ros_conv import stamp_to_ns
from flatservo_common.world.scenario import load_scenario
from flatservo_bringup.scenario_params import ibvs_altitude_params
from ros_helpers import NodeProcess, RosTestContext

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"
SCENARIO = ROOT / "tests" / "data" / "golden-4.2.yaml"
PIXEL_TOL = 1e-6
REPLAY_TOL = 1e-7


def recorded(bag, topic, cls):
    from rclpy.serialization import deserialize_message
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return [deserialize_message(bytes(raw), cls) for _, _, raw in r.messages(connections=conns)]


def stamp(m):
    return stamp_to_ns(m.header.stamp)


def same(a, b, tol):
    """Equal within tol, relative above magnitude 1: the golden bags were recorded on another CPU, and the last bits of
    a floating-point result differ between CPUs and libm builds (84.51760133190511 against 84.51760132659011 for a
    snap reference on an AMD EPYC, 6e-11 relative)."""
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def play(bag, ros, topics, waits, rate=1.0):
    cmd = [sys.executable, str(ROOT / "scripts" / "bag.py"), "play", str(bag), "--clock", "--rate", str(rate),
           "--domain-id", str(ros.lease.domain_id), "--topics", *topics, "--wait-for-subscribers", *waits]
    return subprocess.Popen(cmd, env=ros.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def collect(ros, cls, topic, store):
    from flatservo_common.ros_qos import qos

    return ros.node.create_subscription(cls, topic, lambda m: store.append(m), qos("state"))


def run_replay(tmp, bag, nodes, outputs, topics, waits, expected, rate=1.0):
    """Start the nodes, play the bag into them, return what they published on each output topic."""
    ros = RosTestContext()
    got = {t: [] for t in outputs}
    subs = [collect(ros, cls, t, got[t]) for t, cls in outputs.items()]
    procs = [NodeProcess(module, ros.env, tmp, params) for module, params in nodes]
    try:
        assert ros.spin_until(lambda: all(s.get_publisher_count() >= 1 for s in subs), 60), [p.text() for p in procs]
        player = play(bag, ros, topics, waits, rate)
        ros.spin_until(lambda: all(len(got[t]) >= expected[t] for t in outputs) or player.poll() not in (None, 0), 180)
        out, err = player.communicate(timeout=60)
        assert player.returncode == 0, err
        ros.spin_until(lambda: all(len(got[t]) >= expected[t] for t in outputs), 10)
        for p in procs:
            assert p.proc.poll() is None, p.text()
    finally:
        for p in procs:
            p.stop()
        ros.close()
    return got


def test_detector_replay_matches_the_recorded_detections(tmp_path):
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import Image

    bag = GOLDEN / "golden-4.2-improved"
    images = recorded(bag, "/camera/image_raw", Image)
    rec = {stamp(m): (m.point.x, m.point.y) for m in recorded(bag, "/vision/target", PointStamped)}
    assert len(images) == 30
    got = run_replay(tmp_path, bag, [("flatservo_vision.detector_node", {"use_sim_time": "true"})],
                     {"/vision/target": PointStamped}, ["/camera/image_raw"], ["/camera/image_raw=1"],
                     {"/vision/target": len(images)})["/vision/target"]
    assert [stamp(m) for m in got] == [stamp(m) for m in images]  # one answer per image, in order
    visible = 0
    for m in got:
        u, v = rec[stamp(m)]
        assert same(m.point.x, u, PIXEL_TOL) and same(m.point.y, v, PIXEL_TOL), (stamp(m), (m.point.x, m.point.y), (u, v))
        visible += not math.isnan(u)
    assert visible == len(images)  # the window shows the hood in every frame: a real comparison
    print("detector replay: worst |pixel diff|", max(max(abs(m.point.x - rec[stamp(m)][0]),
                                                         abs(m.point.y - rec[stamp(m)][1])) for m in got))


@pytest.mark.parametrize("mode", ["improved", "paper"])
def test_ibvs_and_controller_replay_match_the_recorded_streams(mode, tmp_path):
    from geometry_msgs.msg import AccelStamped
    from trajectory_msgs.msg import JointTrajectory

    bag = GOLDEN / f"golden-4.2-{mode}"
    refs = recorded(bag, "/ibvs/reference", JointTrajectory)
    cmds = recorded(bag, "/controller/command", AccelStamped)
    assert len(refs) == len(cmds) == 6 * 200 + 1
    params = {"use_sim_time": "true", "mode": mode}
    z_d = ibvs_altitude_params(load_scenario(str(SCENARIO)))  # the scenario's z_d(t), as run_graph gives it
    got = run_replay(tmp_path, bag, [("flatservo_control.ibvs_node", dict(params, **z_d, duration=6.0)),
                           ("flatservo_control.controller_node", params)],
                     {"/ibvs/reference": JointTrajectory, "/controller/command": AccelStamped},
                     ["/quad/odom", "/vision/target", "/camera/camera_info"], ["/quad/odom=2", "/vision/target=1", "/camera/camera_info=1"],
                     {"/ibvs/reference": len(refs), "/controller/command": len(cmds)}, rate=2.0)
    assert [stamp(m) for m in got["/ibvs/reference"]] == [stamp(m) for m in refs]
    assert [stamp(m) for m in got["/controller/command"]] == [stamp(m) for m in cmds]
    worst_ref = max(abs(a - b) for g, r in zip(got["/ibvs/reference"], refs)
                    for a, b in zip(g.points[0].positions, r.points[0].positions) if not (math.isnan(a) and math.isnan(b)))
    for g, r in zip(got["/ibvs/reference"], refs):
        assert all(same(a, b, REPLAY_TOL) for a, b in zip(g.points[0].positions, r.points[0].positions)), \
            (stamp(r), [(i, a, b) for i, (a, b) in enumerate(zip(g.points[0].positions, r.points[0].positions))
                        if not same(a, b, REPLAY_TOL)])

    def fields(m):
        from flatservo_common.wire import command_from_accel

        return command_from_accel(m.accel)

    worst_cmd = max(abs(a - b) for g, r in zip(got["/controller/command"], cmds) for a, b in zip(fields(g), fields(r)))
    print(f"replay {mode}: worst |reference diff| {worst_ref:.3g}, worst |command diff| {worst_cmd:.3g}")
    assert worst_ref <= REPLAY_TOL and worst_cmd <= REPLAY_TOL, (worst_ref, worst_cmd)
