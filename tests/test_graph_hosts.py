"""Onboard and ground on two hosts (issue 25): `run_graph.py --hosts onboard,ground` runs the graph in two
network namespaces joined by a veth pair (flatservo_common.netns), the recorder on the ground, discovery by
static peers. Slow tier; needs root (CI runs as root) -- skipped, saying so, elsewhere."""
import json
import signal
import subprocess

import pytest

from test_graph import SHORT, plant_phase, run_graph, until

pytestmark = pytest.mark.slow


def _netns_ok():
    from flatservo_common.netns import available

    return available()


needs_netns = pytest.mark.skipif(_netns_ok() is not None, reason=f"network namespaces: {_netns_ok()}")


def commands(bag):
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/controller/command"]
        return [bytes(raw)[12:] for c, _, raw in r.messages(connections=conns)]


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
