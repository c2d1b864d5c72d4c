"""flatservo_common.command_auth and flatservo_sim.command_guard, without a graph: every attack of
tests/test_command_attacks.py replayed against the verifier in milliseconds, with exact counts."""
import os
import stat

import pytest

from flatservo_common import command_auth as ca
from flatservo_common.msg_cdr import AccelStampedCodec, decode_accel_stamped_frame
from flatservo_sim.command_guard import CommandGuard

TOPIC = "/controller/command"
HOVER = (0.0, 0.0, 9.81, 0.0, 0.0, 0.0)
CUT = (0.0,) * 6


def controller(key, n, start_ns=0, step_ns=5_000_000, topic=TOPIC):
    """n signed samples of a controller at 200 Hz: (stamp, frame_id, doubles)."""
    s = ca.CommandSigner(key, topic, "base_link")
    return [(start_ns + k * step_ns, s.frame_id(start_ns + k * step_ns, HOVER), HOVER) for k in range(n)]


def test_the_controllers_samples_pass_and_a_five_times_faster_rogue_gets_none_in():
    key = ca.new_key()
    g = CommandGuard(key, TOPIC, "/controller")
    ours = controller(key, 1000)
    rogue_sent = 0
    for k, (t, f, v) in enumerate(ours):
        for j in range(5):  # 5 rogue samples per controller sample: made-up tags, sequence numbers far ahead
            assert g.check(t, f"base_link{ca.MARK}{10**9 + 5 * k + j}:{os.urandom(16).hex()}", CUT) == ca.FORGED
            rogue_sent += 1
        assert g.check(t, f, v) == ca.ACCEPTED
    c = g.counts()
    assert c["accepted"] == 1000 and c["forged"] == rogue_sent == 5000 and c["replay"] == c["duplicate"] == 0
    assert g.refused == 5000 and c["controller_refused"] == 0


def test_copied_stamps_and_tags_with_another_payload_are_forged():
    key = ca.new_key()
    g = CommandGuard(key, TOPIC, "/controller")
    for t, f, v in controller(key, 200):
        assert g.check(t, f, CUT) == ca.FORGED  # the mimic: the same stamp and frame_id, a thrust cut
        assert g.check(t + 1, f, v) == ca.FORGED  # another stamp under the same tag
        assert g.check(t, f, v) == ca.ACCEPTED
    assert g.counts()["forged"] == 400 and g.counts()["accepted"] == 200


def test_replays_of_this_run_and_samples_of_another_run_or_vehicle_are_refused():
    key = ca.new_key()
    g = CommandGuard(key, TOPIC, "/controller")
    ours = controller(key, 300)
    for t, f, v in ours[:200]:
        assert g.check(t, f, v) == ca.ACCEPTED
    assert g.check(*ours[199]) == ca.DUPLICATE  # the last one again (a relay): not applied twice
    for s in ours[:199]:  # a replay of this run's own samples, verbatim
        assert g.check(*s) == ca.REPLAY
    # a recorded bag of another run (another key), and the same key's samples for another vehicle's topic
    for s in controller(ca.new_key(), 300)[200:] + controller(key, 300, topic="/uav2/controller/command")[200:]:
        assert g.check(*s) == ca.FORGED
    for s in ours[200:]:
        assert g.check(*s) == ca.ACCEPTED
    c = g.counts()
    assert (c["accepted"], c["duplicate"], c["replay"], c["forged"]) == (300, 1, 199, 200)
    # a newer sequence number with an older stamp (a tag the controller never made) cannot be built without the key;
    # with it, the verifier still refuses going back in time
    s = ca.CommandSigner(key, TOPIC, "base_link")
    s.seq = 10_000
    old = ours[0][0]
    assert g.check(old, s.frame_id(old, HOVER), HOVER) == ca.REPLAY


@pytest.mark.parametrize("frame_id", ["base_link", "base_link;auth=v1:", "base_link;auth=v1:x:yy", "base_link;auth=v1:5:00",
                                      f"base_link;auth=v1:5:{'z' * 32}", ""])
def test_malformed_or_missing_tags_are_forged(frame_id):
    g = CommandGuard(ca.new_key(), TOPIC, "/controller")
    assert g.check(0, frame_id, HOVER) == ca.FORGED


def test_a_plant_without_key_applies_everything_and_says_it_is_unauthenticated():
    g = CommandGuard(None, TOPIC, "/controller")
    assert g.check(0, "base_link", CUT) == ca.ACCEPTED and g.counts()["authenticated"] is False


def test_the_tag_travels_in_a_standard_accel_stamped():
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import deserialize_message

    key = ca.new_key()
    (t, f, v), = controller(key, 1, start_ns=12_345_000_000)
    data = AccelStampedCodec().encode(t, f, v[:3], v[3:])
    m = deserialize_message(data, AccelStamped)  # what `ros2 topic echo` shows
    assert m.header.frame_id == f and m.header.frame_id.startswith("base_link;auth=v1:1:") and m.accel.linear.z == 9.81
    t2, f2, v2 = decode_accel_stamped_frame(data)
    assert (t2, f2, v2) == (t, f, v)
    assert CommandGuard(key, TOPIC, "/controller").check(t2, f2, v2) == ca.ACCEPTED


def test_writers_that_are_not_the_controller_are_named_once_and_unknown_names_are_waited_for():
    g = CommandGuard(ca.new_key(), TOPIC, "/uav1/controller", name_wait_s=5.0)
    g.plant_host = "aaaa"
    ours = ("01.0f.aa.aa.01", "controller", "/uav1")
    assert g.watch([ours], 0, 0.0) == []
    new = g.watch([ours, ("01.0f.bb.bb.02", "rogue", "/")], 10, 1.0)
    assert [(i["node"], i["namespace"], i["host_id"], i["same_host_as_plant"]) for i in new] == [("rogue", "/", "bbbb", False)]
    assert g.watch([ours, ("01.0f.bb.bb.02", "rogue", "/")], 20, 2.0) == []  # once
    unknown = ("01.0f.aa.aa.03", "_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_")
    assert g.watch([ours, unknown], 30, 3.0) == [] and g.pending_names() == 1  # the name may still arrive
    named = g.watch([ours, ("01.0f.aa.aa.03", "tool", "/ground")], 40, 4.0)  # it did: named
    assert [(i["node"], i["same_host_as_plant"]) for i in named] == [("tool", True)] and g.pending_names() == 0
    other = ("01.0f.cc.cc.04", "_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_")
    assert g.watch([ours, other], 50, 5.0) == []
    late = g.watch([ours, other], 60, 10.5)  # never named: reported with its GID and host after the bound
    assert [(i["node"], i["gid"], i["host_id"]) for i in late] == [("unknown after 5.5 s", "01.0f.cc.cc.04", "cccc")]
    twin = g.watch([ours, ("01.0f.dd.dd.05", "controller", "/uav1")], 70, 11.0)  # a second writer under our name
    assert len(twin) == 2 and all("2 writers named /uav1/controller" in i["note"] for i in twin)


def test_the_key_comes_from_a_pipe_once_or_an_owner_only_file(tmp_path):
    key = ca.new_key()
    env = {ca.ENV_FD: str(ca.key_pipe(key))}
    assert ca.load_key(env) == key and ca.ENV_FD not in env  # read, closed, and not passed on
    f = tmp_path / "key"
    f.write_text(key.hex() + "\n")
    os.chmod(f, stat.S_IRUSR | stat.S_IWUSR)
    assert ca.load_key({ca.ENV_FILE: str(f)}) == key
    os.chmod(f, 0o644)
    with pytest.raises(ca.CommandKeyError, match="readable by others"):
        ca.load_key({ca.ENV_FILE: str(f)})
    assert ca.load_key({}) is None
    with pytest.raises(ca.CommandKeyError, match="cannot read"):
        ca.load_key({ca.ENV_FD: "not-a-number"})


def test_the_kept_hmac_state_gives_the_documented_tag():
    """CommandSigner's tag is HMAC-SHA256 over exactly the bytes docs/topics.md names (a user's controller can
    write it from that text alone)."""
    import hashlib
    import hmac
    import struct

    key = ca.new_key()
    s = ca.CommandSigner(key, "/uav1/controller/command", "uav1/base_link")
    for k in range(3):
        frame, seq, tag = ca.split_frame(s.frame_id(1_000_000_000 + k, HOVER))
        msg = (b"flatservo/controller/command/v1\x00" + b"/uav1/controller/command\x00" + b"uav1/base_link\x00"
               + struct.pack("<qQ6d", 1_000_000_000 + k, seq, *HOVER))
        assert (frame, seq) == ("uav1/base_link", k + 1)
        assert tag == hmac.new(key, msg, hashlib.sha256).digest()[:16].hex()
