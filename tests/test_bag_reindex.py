"""bag.py reindex on bags left by a killed recorder (fast tier: bags written with rosbags directly,
snapshotted as a SIGKILL would leave them; the recorder node itself is killed in test_bag_integrity)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from flatservo_bags.bag_eval import BagError
from flatservo_bags.reindex import reindex

ROOT = Path(__file__).resolve().parents[1]
CHUNK = 2**20  # rosbags closes a chunk once it holds more than 1 MiB (uncompressed)


def payloads(ts, n):
    S = ts.types["std_msgs/msg/String"]
    # varied sizes so chunk boundaries fall mid-stream
    return [ts.serialize_cdr(S(data=f"m{i:06d}" + "x" * (200 + (i * 37) % 900)), "std_msgs/msg/String") for i in range(n)]


def write_bag(path, n, close):
    """A recorder-like bag; close=False leaves what a SIGKILL leaves (flushed chunks, no summary/metadata)."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    w.set_custom_data("flatservo", '{"seed": 7}')
    w.open()
    c = w.add_connection("/x", "std_msgs/msg/String", typestore=ts)
    data = payloads(ts, n)
    for i, d in enumerate(data):
        w.write(c, 1_000_000_000 + i * 5_000_000, d)
    if close:
        w.close()
        return data
    w.storage.bio.flush()
    snap = Path(str(path) + "-killed")
    snap.mkdir()
    shutil.copy(next(Path(path).glob("*.mcap")), snap / (snap.name + ".mcap"))
    w.abort()
    return data, snap


def read_all(bag):
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        return [(t, bytes(raw)) for _, t, raw in r.messages()]


def assert_prefix(bag, data, report):
    got = read_all(bag)
    assert [d for _, d in got] == data[:len(got)]  # exactly the first messages, bytes unchanged
    assert [t for t, _ in got] == [1_000_000_000 + i * 5_000_000 for i in range(len(got))]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == report["messages"] == len(got)
    assert meta["topics_with_message_count"][0]["message_count"] == len(got)
    return got


def test_reindex_recovers_a_killed_bag_losing_at_most_the_open_chunk(tmp_path):
    data, snap = write_bag(tmp_path / "bag", 6000, close=False)
    assert not (snap / "metadata.yaml").exists()
    report = reindex(snap)
    got = assert_prefix(snap, data, report)
    lost = data[len(got):]
    assert len(got) > 0.5 * len(data) and lost
    assert sum(len(d) + 31 for d in lost) <= CHUNK + max(map(len, data))  # record = 31 bytes of header + data
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), "info", str(snap)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and f"Count: {len(got)} |" in r.stdout and "zstd (mcap chunks)" in r.stdout, r.stderr


def test_reindex_of_a_truncated_file_keeps_every_complete_chunk(tmp_path):
    data, snap = write_bag(tmp_path / "bag", 6000, close=False)
    size = next(snap.glob("*.mcap")).stat().st_size
    kept = []
    for frac in (0.35, 0.6, 0.9):
        bag = tmp_path / f"cut{frac}"
        shutil.copytree(snap, bag)
        f = next(bag.glob("*.mcap"))
        f.rename(bag / f"{bag.name}.mcap")
        with open(bag / f"{bag.name}.mcap", "r+b") as fh:
            fh.truncate(int(size * frac))
        report = reindex(bag)
        assert report["bytes_dropped"] > 0 and "truncated" in report["stopped_at"]
        kept.append(len(assert_prefix(bag, data, report)))
    assert 0 < kept[0] < kept[1] < kept[2]


def test_reindex_of_a_complete_bag_changes_nothing_that_matters(tmp_path):
    data = write_bag(tmp_path / "bag", 3000, close=True)
    before = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    report = reindex(tmp_path / "bag")
    assert report["bytes_dropped"] == 0 and "footer" in report["stopped_at"]
    assert len(assert_prefix(tmp_path / "bag", data, report)) == 3000
    after = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert after["custom_data"] == before["custom_data"] == {"flatservo": '{"seed": 7}'}
    assert after["topics_with_message_count"] == before["topics_with_message_count"]  # QoS, hash, count
    assert after["duration"] == before["duration"] and after["starting_time"] == before["starting_time"]


def test_reindex_refuses_what_cannot_be_recovered(tmp_path):
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "garbage.mcap").write_bytes(b"this is not an mcap file at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        reindex(garbage)
    data, snap = write_bag(tmp_path / "bag", 100, close=False)  # died before the first chunk was written
    with pytest.raises(BagError, match="nothing recoverable"):
        reindex(snap)
    assert not list(snap.glob("*.reindex"))
    with pytest.raises(BagError, match="no such bag"):
        reindex(tmp_path / "missing")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), "reindex", str(garbage)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "bag.py: error:" in r.stderr and "Traceback" not in r.stderr
