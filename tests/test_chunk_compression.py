"""The recorder's chunk compressors (recorder_node.set_chunk_compressor): bags written with zstd at
another level, lz4, or none read back message for message with rosbags and the mcap library (fast:
rosbags' writer directly, no ROS process)."""
import pytest

from flatservo_bags.recorder_node import set_chunk_compressor


@pytest.mark.parametrize("kind, level, expected", [("zstd", 3, "zstd"), ("zstd", 1, "zstd"), ("lz4", 3, "lz4"), ("none", 3, "")])
def test_bags_read_back_with_each_compressor(tmp_path, kind, level, expected):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    String = ts.types["std_msgs/msg/String"]
    bag = tmp_path / "bag"
    w = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    if kind != "none":
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    w.open()
    set_chunk_compressor(w.storage, kind, level)
    conn = w.add_connection("/t", "std_msgs/msg/String", typestore=ts)
    texts = [f"message {i} " + "x" * (i % 3000) for i in range(3000)]  # > 1 MiB: several chunks
    for i, text in enumerate(texts):
        w.write(conn, i, ts.serialize_cdr(String(data=text), "std_msgs/msg/String"))
    w.close()
    with AnyReader([bag], default_typestore=ts) as r:
        got = [r.deserialize(raw, c.msgtype).data for c, _, raw in r.messages()]
    assert got == texts
    with open(bag / "bag.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert len(summary.chunk_indexes) > 1 and {c.compression for c in summary.chunk_indexes} == {expected}
