"""Look-alike cars through the node graph (slow tier, lockstep, render + detect): the plant publishes the
look-alikes on /traffic/poses, the camera draws them, the detector reports every blob on /vision/candidates and
keeps the target with the identity lock; the bag holds it all (the look-alikes' /tf included) and its evaluation
scores identity. Two of the library's look-alike scenarios, as docs/decisions.md (*Look-alike cars*) asks."""
import json

import numpy as np
import pytest

from test_graph import run_graph

pytestmark = pytest.mark.slow


def messages(bag, topic):
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(connections=conns)]


@pytest.mark.parametrize("name, duration", [("bridge-swap", "50"), ("convoy", "45")])
def test_the_graph_keeps_the_target_among_look_alikes(tmp_path, name, duration):
    rc, out, err = run_graph(tmp_path, "--scenario", name, "--duration", duration, "--summary-json", str(tmp_path / "m.json"))
    assert rc == 0, out + err
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["wrong_target_frames"] == 0 and m["id_switches"] == 0 and m["fov_fraction"] == 1.0, m
    assert m["bag_complete"] and m["pixel_rms_px"] <= 3.0, m
    bag = tmp_path / "bag"
    from flatservo_common.world.scenario import load_scenario
    from flatservo_vision.ros_image import candidates_from_cloud

    n = len(load_scenario(name).traffic)
    traffic = messages(bag, "/traffic/poses")
    assert traffic and all(len(t.poses) == n for t in traffic)
    clouds = [candidates_from_cloud(c.data, [f.name for f in c.fields]) for c in messages(bag, "/vision/candidates")]
    counts = np.array([len(c) for c in clouds])
    # the look-alikes were in the image as blobs of their own, and never more than one blob was the answer
    assert counts.max() >= 2 and all(np.count_nonzero(c["selected"]) <= 1 for c in clouds), np.bincount(counts)
    frames = {tf.child_frame_id for msg in messages(bag, "/tf") for tf in msg.transforms}
    assert {f"traffic/{tc.name}/base_link" for tc in load_scenario(name).traffic} <= frames, frames
    if name == "bridge-swap":  # the lock coasted under the bridge, the twin in view the whole time
        assert 1.0 <= m["lock_coasting_s"] <= 2.5 and m["losses"] == 1, m
