"""The command path under attack, as real processes (issue: only our controller drives the vehicle).
Rogue writers of /controller/command (tests/rogue_commander.py) against the graph: every rogue sample
refused and counted exactly, none of the controller's refused, the flight unchanged (lockstep: the same
odometry byte for byte) and inside evaluation.SAFETY_ENVELOPE; a controller that dies in realtime leaves the
vehicle to the plant's failsafe (hold, land). The same attacks without a graph: tests/test_command_guard.py;
from the ground and the onboard host: tests/test_graph_hosts.py."""
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from test_graph import SHORT, plant_phase, run_graph, until

pytestmark = pytest.mark.slow
ROGUE = str(Path(__file__).with_name("rogue_commander.py"))
FLIGHT_A_S = 30
FLIGHT_B_WALL_S = 30.0


def start_rogue(domain, mode, *args, prefix=(), env=None, wait=True):
    """A rogue process, in a session of its own (with autogroup scheduling, as much CPU as any process of the
    graph: not a share of pytest's); returns once its writer exists (its 'ready' line), or at once with
    wait=False (then `ready(p)`: several start side by side)."""
    from flatservo_common.ros_process import ros_env

    p = subprocess.Popen(list(prefix) + [sys.executable, ROGUE, mode, *args], env=env or ros_env(domain),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    return ready(p) if wait else p


def ready(p):
    """p, once its writer exists (the rogue's 'ready' line)."""
    line = p.stdout.readline()
    assert '"ready"' in line, (line, p.stderr.read() if p.poll() is not None else "")
    return p


def rogue_result(p, timeout=180):
    out, err = p.communicate(timeout=timeout)
    assert p.returncode == 0, out + err
    r = json.loads(out.strip().splitlines()[-1])
    assert r["acked"], r  # every sample it sent reached the readers (so the plant's count must match exactly)
    return r


def odometry(bag):
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        return [bytes(raw) for c, _, raw in r.messages(connections=[c for c in r.connections if c.topic == "/quad/odom"])]


def controller_sent(tmp):
    from flatservo_common.ros_status import read_status

    return read_status(tmp / "status-controller.json")["published"]["/controller/command"]


@pytest.mark.serial  # the flood's rate, against the controller's
def test_rogues_at_five_times_the_rate_mimics_and_replays_get_no_sample_in(tmp_path):
    """Lockstep, one host. A clean flight A; then flight B with four rogues: a flood of thrust cuts with made-up
    tags at >= 5x the controller's rate (6x flight A's), started (and matched) before the plant starts; a mimic under the
    controller's own node name that copies each controller sample's stamp and tag onto a thrust cut; a replay
    of this run's own samples 0.5 s late; a replay of flight A's recorded commands (another run's key).
    Flight A is 30 s of graph-short; flight B as long as flight A's pace makes FLIGHT_B_WALL_S of wall time (at
    least 60 s): the attack's phases (6 s of sending and the acknowledgements, the three later rogues started
    together while the flood sends) take ~10 s of wall time (once, with a fixed 60 s flight B, a faster graph and the
    rogues started one after the other, 93 of the last rogue's samples reached a plant that had landed); the test
    says so if the flight ends first."""
    from flatservo_common.ros_domain import DomainLease
    from flatservo_experiments.evaluation import safety_violations

    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    rc, out, err = run_graph(a, "--scenario", SHORT, "--duration", str(FLIGHT_A_S), "--summary-json", str(a / "m.json"))
    assert rc == 0, out + err
    # the flood at 6x the rate the controller reached in flight A (the graph's speed is this machine's and this
    # code's: a fixed rate would turn into less than 5x when the loop gets faster), at least 5 kHz
    ma = json.loads((a / "m.json").read_text())
    flood_hz = max(5000, math.ceil(6 * controller_sent(a) / ma["plant_summary"]["flight_wall_s"]))
    flight_b_s = max(60, math.ceil(FLIGHT_B_WALL_S * FLIGHT_A_S / ma["plant_summary"]["flight_wall_s"]))
    lease = DomainLease()
    try:
        d = lease.domain_id
        flood = start_rogue(d, "flood", "--rate", str(flood_hz), "--duration", "2", "--name", "rogue_flood")
        lease.release()  # handed to run_graph (--domain-id takes the lease itself)
        p = run_graph(b, "--scenario", SHORT, "--duration", str(flight_b_s), "--domain-id", str(d),
                      "--summary-json", str(b / "m.json"), wait=False)
        until(p, lambda: plant_phase(b).get("phase") == "running", 120, "flight B stepping")
        # in phases (a rogue's reader of the command topic would drown in the flood's samples, a live replay would
        # resend another rogue's): the flood, the mimic, the live replay, flight A's commands; each sends only once its
        # writer has matched the plant, the recorder and its own reader (--readers 3)
        go = [tmp_path / f"go{i}" for i in range(3)]
        others = [start_rogue(d, "mimic", "--duration", "1.5", "--name", "controller", "--readers", "3", "--go", str(go[0]),
                              wait=False),
                  start_rogue(d, "replay-live", "--duration", "1.5", "--delay", "0.5", "--name", "rogue_replay",
                              "--readers", "3", "--go", str(go[1]), wait=False),
                  start_rogue(d, "replay-bag", "--bag", str(a / "bag"), "--rate", "1000", "--duration", "1",
                              "--name", "rogue_bag", "--go", str(go[2]), wait=False)]
        others = [ready(r) for r in others]
        results = [rogue_result(flood)]
        for g, r in zip(go, others):
            g.touch()
            results.append(rogue_result(r))
        rf, rm, rr, rb = results
        # every rogue done (each waited until its samples were acknowledged) while the plant still flies: a
        # reader that has gone also "acknowledges", so a flight that ended first would count short
        assert p.poll() is None, "flight B ended before the attack did: " + "".join(p.communicate()[1:])
        out, err = p.communicate(timeout=600)
    finally:
        lease.release()
    assert p.returncode == 5, out + err
    m = json.loads((b / "m.json").read_text())
    c = m["commands"]
    sent = controller_sent(b)
    assert sent == flight_b_s * 200 + 1 and c["accepted"] == sent and c["controller_refused"] == 0, c  # every one of ours applied
    assert rf["sent"] > 0 and rm["sent"] > 0 and rr["sent"] > 0 and rb["sent"] > 0, (rf, rm, rr, rb)
    assert c["forged"] == rf["sent"] + rm["sent"] + rb["sent"], (c, rf, rm, rb)  # exactly the rogues' samples
    assert c["replay"] + c["duplicate"] == rr["sent"], (c, rr)
    assert m["plant_summary"]["flown_s"] == flight_b_s  # the whole flight, under attack
    controller_hz = sent / m["plant_summary"]["flight_wall_s"]
    assert rf["rate_hz"] >= 5 * controller_hz, (rf["rate_hz"], controller_hz)
    # the flight itself did not change: the same odometry, byte for byte, as the clean flight (its 30 s: lockstep
    # makes the first 30 s of a longer flight the same flight)
    odom_a, odom_b = odometry(a / "bag"), odometry(b / "bag")
    assert len(odom_b) > len(odom_a) > FLIGHT_A_S * 200 and odom_b[:len(odom_a)] == odom_a
    assert m["fov_fraction"] == 1.0 and not safety_violations(m), m
    # each rogue named, with its host; the mimic as a second writer under the controller's own name
    names = {i["node"] for i in m["command_intrusions"]}
    assert {"rogue_flood", "rogue_replay", "rogue_bag", "controller"} <= names, m["command_intrusions"]
    assert all(i["same_host_as_plant"] is True for i in m["command_intrusions"]), m["command_intrusions"]
    for n in ("/rogue_flood'", "/rogue_replay'", "/rogue_bag'", "2 writers named /controller"):
        assert n in err, (n, err)


def test_without_a_bag_the_run_still_reports_the_attack_and_its_envelope(tmp_path):
    """--no-record: the summary JSON is written from the nodes' own accounts, names what it lacks, and an attack
    still exits 5. The 2 s flood starts once the plant is stepping and the flight is 60 s (about 30 s of wall time
    here, beside another test): the plant must still be flying when the flood's last sample reaches it (a flood
    started with the graph could outlast a lockstep flight as the loop got faster: 370 of 4,000 samples counted,
    once); the test says so if it was not. Lockstep and exact counts, nothing measured against a rate: it runs beside
    other tests."""
    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_status import read_status

    go = tmp_path / "go"
    lease = DomainLease()
    try:
        flood = start_rogue(lease.domain_id, "flood", "--rate", "2000", "--duration", "2", "--name", "rogue_flood",
                            "--readers", "1", "--go", str(go))
        lease.release()  # handed to run_graph (--domain-id takes the lease itself)
        # run_graph's own code with its runs/ in tmp_path (run_graph.py keeps them in the checkout): the status file
        # to wait on and the check that nothing was recorded both look there
        cmd = [sys.executable, "-c", "import sys; from flatservo_bringup.cli import main; sys.exit(main())", "--quiet", "--no-record",
               "--scenario", SHORT, "--duration", "60", "--domain-id", str(lease.domain_id),
               "--summary-json", str(tmp_path / "m.json")]
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                             start_new_session=True)

        def stepping():
            files = list(tmp_path.glob("runs/*/status-plant.json"))
            return bool(files) and read_status(files[0]).get("phase") == "running"

        until(p, stepping, 120, "the plant stepping")
        go.touch()
        rf = rogue_result(flood)
        assert p.poll() is None, "the flight ended before the flood did: " + "".join(p.communicate()[1:])
        out, err = p.communicate(timeout=600)
    finally:
        lease.release()
    assert p.returncode == 5 and "INTRUSION" in err, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["commands"]["forged"] == rf["sent"] > 0 and m["commands"]["accepted"] == 60 * 200 + 1, (m["commands"], rf)
    assert {"fov_fraction", "pixel_rms_px"} <= set(m["figures_lacking"]) and "fov_fraction" not in m, m
    assert m["safety_violations"] == [] and 4.5 <= m["min_altitude_m"] and m["max_tilt_deg"] <= 38.0, m
    assert [i["node"] for i in m["command_intrusions"]] == ["rogue_flood"], m["command_intrusions"]
    assert not list(tmp_path.glob("runs/*/bag")), "nothing recorded"


@pytest.mark.serial  # realtime
def test_a_controller_that_dies_in_flight_leaves_the_vehicle_to_the_failsafe(tmp_path):
    """Realtime, a process per node: the controller killed (SIGKILL) at t ~ 8 s. The plant holds the last
    command for failsafe_after_s, then brakes, holds failsafe_hold_s and lands; ERROR on /diagnostics; run_graph
    names the reason and exits 5."""
    from flatservo_experiments.evaluation import TILT_LIMIT_DEG, TILT_MARGIN_DEG

    p = run_graph(tmp_path, "--scenario", SHORT, "--realtime", "--processes", "isolated",
                  "--summary-json", str(tmp_path / "m.json"), wait=False)
    until(p, lambda: plant_phase(tmp_path).get("t", 0.0) >= 8.0, 180, "the realtime flight at t = 8 s")
    os.kill(json.loads((tmp_path / "pids.json").read_text())["controller"], signal.SIGKILL)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 5, out + err
    assert "FAILSAFE: no authenticated command for 0.25 s" in err and "node 'controller' died" in err, err
    m = json.loads((tmp_path / "m.json").read_text())
    fs = m["failsafe"]
    assert fs["phase"] == "landed" and 8.0 <= fs["engaged_t_s"] <= 10.0, fs
    # held for hold_s, then came down at land_mps from the hold altitude: not before, and not much after
    z = fs["hold_point"][2]
    assert fs["engaged_t_s"] + 5.0 + (z - 1.0) / 1.0 <= fs["landed_t_s"] <= fs["engaged_t_s"] + 5.0 + z / 1.0 + 3.0, fs
    assert m["plant_summary"]["flown_s"] < 30.0 and m["max_tilt_deg"] <= TILT_LIMIT_DEG + TILT_MARGIN_DEG, m
    assert m["rotor_saturation_fraction"] < 0.01, m
    from rosbags.highlevel import AnyReader

    levels = []
    with AnyReader([tmp_path / "bag"]) as r:
        for c, _, raw in r.messages(connections=[c for c in r.connections if c.topic == "/diagnostics"]):
            msg = r.deserialize(raw, c.msgtype)
            levels += [(int.from_bytes(s.level, "little") if isinstance(s.level, bytes) else int(s.level), s.message)
                       for s in msg.status if "simulation" in s.name]
    assert any(lv == 2 and "FAILSAFE" in text for lv, text in levels), levels[-5:]
    # the whole flight, from the odometry itself: the 0.25 s between the controller's death and the failsafe too
    # (its last angular accelerations held there spun the airframe to 116 deg: failsafe.attitude_hold)
    with AnyReader([tmp_path / "bag"]) as r:
        tilts = [math.degrees(2 * math.asin(min(1.0, math.hypot(o.pose.pose.orientation.x, o.pose.pose.orientation.y))))
                 for o in (r.deserialize(raw, c.msgtype) for c, _, raw in
                           r.messages(connections=[c for c in r.connections if c.topic == "/quad/odom"]))]
    assert max(tilts) <= TILT_LIMIT_DEG + TILT_MARGIN_DEG, max(tilts)
