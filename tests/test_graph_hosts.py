"""Onboard and ground on two hosts (docs/decisions.md, *Two hosts*): `run_graph.py --hosts onboard,ground` runs the graph in two
network namespaces joined by a veth pair (flatservo_bringup.hosts), the recorder on the ground, discovery by
static peers. Slow tier; needs root (CI runs as root) -- skipped, saying so, elsewhere."""
import json
import signal
import subprocess

import pytest

from test_graph import SHORT, plant_phase, run_graph, until

pytestmark = pytest.mark.slow


def _netns_ok():
    from flatservo_bringup.hosts import available

    return available()


needs_netns = pytest.mark.skipif(_netns_ok() is not None, reason=f"network namespaces: {_netns_ok()}")


def commands(bag):
    """Each command without its tag (made with the run's own key: flatservo_common.command_auth)."""
    from rosbags.highlevel import AnyReader

    from flatservo_common.command_auth import split_frame
    from flatservo_common.msg_cdr import decode_accel_stamped_frame

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/controller/command"]
        out = []
        for c, _, raw in r.messages(connections=conns):
            stamp, frame_id, v = decode_accel_stamped_frame(bytes(raw))
            out.append((stamp, split_frame(frame_id)[:2], v))
        return out


def namespaces():
    return subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout


@needs_netns
def test_lockstep_across_the_link_is_bit_identical_to_one_host(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir(), two.mkdir()
    rc, out, err = run_graph(one, "--scenario", SHORT, "--duration", "10")
    assert rc == 0, out + err
    rc, out, err = run_graph(two, "--scenario", SHORT, "--duration", "10", "--hosts", "onboard,ground",
                             "--summary-json", str(two / "m.json"))
    assert rc == 0, out + err
    a, b = commands(one / "bag"), commands(two / "bag")
    assert len(a) == 2001 and a == b  # the same commands, byte for byte
    m = json.loads((two / "m.json").read_text())
    assert m["bag_complete"] and not m["bag_gaps"], m
    # what the ground recorded crossed the link (UDP on the veth, not shared memory): at least the bag's bytes
    bag_bytes = sum(f.stat().st_size for f in (two / "bag").iterdir())
    assert m["link_bytes"]["ground"]["rx"] > bag_bytes, (m["link_bytes"], bag_bytes)
    domain = json.loads((two / "graph.json").read_text())["domain_id"]
    assert f"flatservo{domain}-onboard" not in namespaces() and f"flatservo{domain}-ground" not in namespaces()


@needs_netns
def test_the_namespaces_go_after_ctrl_c(tmp_path):
    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "60", "--hosts", "onboard,ground", wait=False)
    until(p, lambda: plant_phase(tmp_path).get("phase") == "running", 120, "the two-host graph stepping")
    domain = json.loads((tmp_path / "graph.json").read_text())["domain_id"]
    assert f"flatservo{domain}-onboard" in namespaces()
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=300)
    assert p.returncode == 128 + signal.SIGINT
    assert f"flatservo{domain}-onboard" not in namespaces() and f"flatservo{domain}-ground" not in namespaces()


def test_hosts_flags_are_checked(tmp_path):
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--link-rate", "20mbit")
    assert rc == 2 and "need --hosts" in err, err
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--hosts", "a,b")
    assert rc == 2 and "onboard,ground" in err, err
    rc, out, err = run_graph(tmp_path, "--scenario", SHORT, "--hosts", "onboard,ground", "--link-outage", "5:2")
    assert rc == 2 and "needs --realtime" in err, err


def link_recovery_s() -> float:
    """How long after the link came up again the ground still missed images, in the record of `bench.py hosts`
    (docs/data/bench-hosts.json: its run with an outage; the end of the images' gap minus the up event's sim time)."""
    from pathlib import Path

    rec = json.loads((Path(__file__).resolve().parents[1] / "docs" / "data" / "bench-hosts.json").read_text())
    runs = [r for r in rec["figures"]["runs"].values() if r.get("link_events")]
    assert runs, "docs/data/bench-hosts.json has no run with an outage"
    return max(max(b for _, b in r["bag_gaps"]["/camera/image_raw/compressed"]) - r["link_events"][-1]["sim_t"] for r in runs)


def realtime(tmp, name, *extra):
    d = tmp / name
    d.mkdir()
    rc, out, err = run_graph(d, "--scenario", SHORT, "--duration", "20", "--realtime", "--hosts", "onboard,ground",
                             "--summary-json", str(d / "m.json"), *extra)
    return rc, json.loads((d / "m.json").read_text()) if (d / "m.json").exists() else None, out + err


@needs_netns
@pytest.mark.serial  # realtime, a link's timing
def test_an_outage_and_a_thin_link_leave_the_onboard_loop_alone(tmp_path):
    """Realtime, 20 s: the link down for 3 s from t = 8 s, or capped at 20 mbit. The onboard loop keeps flying
    (fov 1.0, pixel RMS and deadline misses within noise of the same run without the fault); the state topics
    reach the ground's bag in full (reliable: the writers keep what the ground has not acknowledged and resend
    it when the link is back); the images (best effort to the ground, 5 Hz) lose what the outage dropped, and the
    bag's gaps say where."""
    rc, base, log = realtime(tmp_path, "base")
    assert rc == 0 and base["fov_fraction"] == 1.0, log
    rc, out, log = realtime(tmp_path, "outage", "--link-outage", "8:3")
    assert rc == 0, log
    assert [e["event"] for e in out["link_events"]] == ["down", "up"] and 7.9 <= out["link_events"][0]["sim_t"] <= 8.6, out
    assert out["fov_fraction"] == 1.0 and out["bag_complete"], out
    assert out["pixel_rms_px"] <= base["pixel_rms_px"] + 1.0, (out["pixel_rms_px"], base["pixel_rms_px"])
    assert out["deadline_misses"] <= base["deadline_misses"] + 100, (out["deadline_misses"], base["deadline_misses"])
    gaps = out["bag_gaps"].get("/camera/image_raw/compressed", [])
    assert any(a <= 9.0 and b >= 10.5 for a, b in gaps), out["bag_gaps"]  # the images of the outage: gone, and said
    assert set(out["bag_gaps"]) <= {"/camera/image_raw/compressed"}, out["bag_gaps"]
    # the rest there: images are lost only from the link going down until it has recovered after coming up again
    # (best effort: nothing is resent); how long that recovery takes is what docs/data/bench-hosts.json measured
    # (its 10 s outage: the gap ended 1.6 s after the link came up), allowed twice here
    down, up = (e["sim_t"] for e in out["link_events"])
    recovery = 2.0 * link_recovery_s()
    assert all(down - 0.2 <= a and b <= up + recovery for a, b in gaps), (gaps, down, up, recovery)
    got, sent = out["link_images_received"]["/camera/image_raw/compressed"]
    rate = (sent - 1) / 20.0  # the images' rate to the ground (--ground-image-hz), from what the run sent in its 20 s
    lost_at_most = round((up + recovery - down) * rate) + 1
    assert sent - lost_at_most <= got < sent, (got, sent, lost_at_most)
    rc, thin, log = realtime(tmp_path, "thin", "--link-rate", "20mbit")
    assert rc == 0 and thin["fov_fraction"] == 1.0 and thin["bag_complete"] and not thin["bag_gaps"], log
    assert thin["pixel_rms_px"] <= base["pixel_rms_px"] + 1.0 and thin["deadline_misses"] <= base["deadline_misses"] + 100, thin
    assert thin["link_bytes"]["ground"]["rx"] / 20.0 < 20e6 / 8, thin["link_bytes"]  # under the cap, on average


@needs_netns
@pytest.mark.serial  # realtime, the flood's rate
def test_rogues_on_the_ground_and_onboard_get_no_sample_in(tmp_path):
    """Realtime, two hosts, 25 s. A flood of thrust cuts paced at 10x the controller's 200 Hz from the ground host
    (asserted: at least 5x),
    matched before the plant starts, and a mimic on the onboard host that copies each controller sample's stamp
    and tag onto a thrust cut. The plant applies every sample of its controller and none of theirs (exact counts),
    names both writers with their host, flies on inside the safety envelope; run_graph exits 5."""

    from flatservo_bringup.hosts import TwoHosts
    from flatservo_common.ros_process import ros_env
    from flatservo_experiments.evaluation import safety_violations
    from test_command_attacks import controller_sent, rogue_result, start_rogue

    p = run_graph(tmp_path, "--scenario", SHORT, "--duration", "25", "--realtime", "--hosts", "onboard,ground",
                  "--summary-json", str(tmp_path / "m.json"), wait=False)
    until(p, lambda: (tmp_path / "graph.json").exists(), 120, "the two hosts made")
    domain = json.loads((tmp_path / "graph.json").read_text())["domain_id"]
    hosts = TwoHosts(domain)
    try:
        # (both rogues at normal priority, the control loop above them: ros_process.CONTROL_NICE; with the loop at
        # nice 0 too, a 2 kHz flood beside a busy loop on 2 shared cores starved the image pipeline and the
        # controller -- late detections, reference jumps, 50 deg of tilt, twice a crash -- none of its samples applied)
        flood = start_rogue(domain, "flood", "--rate", "2000", "--duration", "6", "--name", "rogue_ground",
                            prefix=hosts.prefix("ground"), env=hosts.env("ground", ros_env(domain)))
    except AssertionError:
        p.kill()
        raise
    until(p, lambda: plant_phase(tmp_path).get("t", 0.0) >= 2.0, 120, "the two-host graph at t = 2 s")
    mimic = start_rogue(domain, "mimic", "--duration", "6", "--name", "rogue_onboard", "--readers", "3",
                        prefix=hosts.prefix("onboard"), env=hosts.env("onboard", ros_env(domain)))
    rf, rm = rogue_result(flood), rogue_result(mimic)
    print("rogues:", rf, rm)
    out, err = p.communicate(timeout=600)
    assert p.returncode == 5, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    c = m["commands"]
    sent = controller_sent(tmp_path)
    assert c["accepted"] == sent == 25 * 200 + 1 and c["controller_refused"] == 0, (c, sent)
    assert c["forged"] == rf["sent"] + rm["sent"] and c["replay"] == c["duplicate"] == 0, (c, rf, rm)
    assert rf["rate_hz"] >= 5 * 200 and rm["sent"] > 200, (rf, rm)
    by_name = {i["node"]: i for i in m["command_intrusions"]}
    assert set(by_name) == {"rogue_ground", "rogue_onboard"}, m["command_intrusions"]
    assert by_name["rogue_onboard"]["same_host_as_plant"] is True, by_name
    assert by_name["rogue_ground"]["host_id"] != by_name["rogue_onboard"]["host_id"], by_name
    assert by_name["rogue_ground"]["same_host_as_plant"] is False, by_name
    assert "/rogue_ground'" in err and "another host" in err, err
    shown = {k: m.get(k) for k in ("fov_fraction", "pixel_rms_px", "deadline_misses", "max_tilt_deg", "min_altitude_m")}
    assert m["fov_fraction"] == 1.0 and not safety_violations(m), (shown, safety_violations(m))  # no thrust cut applied
