"""`bag.py reindex`: make a rosbag2/MCAP bag readable again after its recorder was killed.

A recorder killed by SIGKILL or power loss leaves an .mcap file without its summary section
(no chunk indexes, statistics, footer), possibly ending in the middle of a record, and a
metadata.yaml that is missing or stale (the recorder writes a preliminary one with zero counts
at start-up and the real one at close). Recovery:

1. scan the file record by record from the start; every *complete* record is kept (a chunk is
   complete when all its bytes are present, its CRC matches and it decompresses); the scan stops
   at the first truncated or damaged record, so what is lost is at most the chunk that was being
   written when the recorder died (rosbags closes a chunk when it exceeds 1 MiB uncompressed);
2. write the recovered schemas, channels (with their offered-QoS metadata) and messages, in file
   order, to a new MCAP (profile ros2, zstd chunks, full summary) that replaces the old one;
3. write metadata.yaml (rosbag2 version 9) from what was recovered, keeping the topics' QoS,
   type hashes and custom_data from the stale metadata.yaml when there is one.

No ROS imports: this runs on the pip-only install.
"""
from __future__ import annotations

import io
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import yaml

from .bag_eval import BagError

MAGIC = b"\x89MCAP0\r\n"
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_FOOTER = 0x03, 0x04, 0x05, 0x06, 0x02


@dataclass
class ScanResult:
    good_bytes: int = 0          # end of the last complete record
    file_bytes: int = 0
    stop_reason: str = "end of file"


def scan(path: Path, take) -> ScanResult:
    """Calls take(record) for every schema, channel and message of the complete records of an MCAP
    file, in file order, up to the first truncated or damaged record (memory-mapped, streaming: a
    chunk's records are handed over only once the whole chunk has been read and checked)."""
    import mmap

    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Chunk, Message, Schema
    from mcap.stream_reader import breakup_chunk

    res = ScanResult()
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        res.file_bytes = size
        if size < len(MAGIC) or f.read(len(MAGIC)) != MAGIC:
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    try:
        pos = res.good_bytes = len(MAGIC)
        while True:
            if pos + 9 > size:
                res.stop_reason = "end of file" if pos == size else f"truncated record header at byte {pos}"
                break
            op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
            body_end = pos + 9 + length
            if body_end > size:
                res.stop_reason = (f"truncated record (opcode 0x{op:02x}) at byte {pos}: {length} bytes announced, "
                                   f"{size - pos - 9} present")
                break
            try:
                stream = ReadDataStream(io.BytesIO(data[pos + 9:body_end]))
                if op == _OP_CHUNK:
                    found = breakup_chunk(Chunk.read(stream), validate_crc=True)
                elif op == _OP_SCHEMA:
                    found = [Schema.read(stream)]
                elif op == _OP_CHANNEL:
                    found = [Channel.read(stream)]
                elif op == _OP_MESSAGE:
                    found = [Message.read(stream, length)]
                else:
                    found = []
                found = [r for r in found if isinstance(r, (Schema, Channel, Message))]
            except Exception as exc:  # damaged record: keep what came before it
                res.stop_reason = f"damaged record (opcode 0x{op:02x}) at byte {pos}: {exc.__class__.__name__}: {exc}"
                break
            for r in found:
                take(r)
            pos = res.good_bytes = body_end
            if op == _OP_FOOTER:
                res.stop_reason = "footer (the file was complete)"
                if data[pos:pos + len(MAGIC)] == MAGIC:
                    res.good_bytes = pos + len(MAGIC)
                break
    finally:
        data.close()
    return res


def _stale_metadata(bag: Path) -> dict:
    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return info if isinstance(info, dict) else {}
    except Exception:  # missing, empty or damaged: we are rebuilding it anyway
        return {}


def _type_hash(msgtype: str) -> str:
    try:
        from rosbags.typesys import Stores, get_typestore

        return get_typestore(Stores.ROS2_JAZZY).hash_rihs01(msgtype)
    except Exception:  # a type the typestore does not know: rosbag2 accepts an empty hash
        return ""


def metadata_dict(mcap_name: str, topics: list[dict], counts: list[int], start: int, end: int,
                  custom_data: dict | None) -> dict:
    """A rosbag2 version-9 metadata.yaml (the same keys rosbags' Writer and rosbag2 write)."""
    n = sum(counts)
    start = start if n else 0
    dur = max(0, end - start) if n else 0
    return {"rosbag2_bagfile_information": {
        "version": 9, "storage_identifier": "mcap", "relative_file_paths": [mcap_name],
        "duration": {"nanoseconds": dur}, "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": n,
        "topics_with_message_count": [{"topic_metadata": t, "message_count": c} for t, c in zip(topics, counts)],
        "compression_format": "", "compression_mode": "",
        "files": [{"path": mcap_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": dur}, "message_count": n}],
        "custom_data": custom_data or None, "ros_distro": "rosbags",
    }}


def write_metadata(bag: Path, meta: dict) -> None:
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(meta, sort_keys=False))
    os.replace(tmp, bag / "metadata.yaml")


def reindex(bag: Path) -> dict:
    """Recover `bag` in place; returns a report (messages kept, bytes dropped, why the scan stopped)."""
    from mcap.writer import CompressionType, Writer

    bag = Path(bag)
    if not bag.is_dir():
        raise BagError(f"{bag}: no such bag directory")
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise BagError(f"{bag}: expected exactly one .mcap file, found {len(files)}")
    path = files[0]
    stale = _stale_metadata(bag)
    old = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in stale.get("topics_with_message_count") or []
           if isinstance(t, dict) and isinstance(t.get("topic_metadata"), dict) and "name" in t["topic_metadata"]}
    from mcap.records import Channel, Schema

    tmp = path.with_suffix(".mcap.reindex")
    schemas, schema_ids, chan_ids, topics, counts = {}, {}, {}, [], []
    span = [2**63 - 1, 0]
    with open(tmp, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="flatservo bag.py reindex")

        def take(r):
            if isinstance(r, Schema):
                if r.id not in schema_ids:
                    schemas[r.id] = r
                    schema_ids[r.id] = w.register_schema(r.name, r.encoding, r.data)
            elif isinstance(r, Channel):
                if r.id not in chan_ids:
                    chan_ids[r.id] = (w.register_channel(r.topic, r.message_encoding, schema_ids.get(r.schema_id, 0),
                                                         dict(r.metadata)), len(topics))
                    msgtype = schemas[r.schema_id].name if r.schema_id in schemas else ""
                    t = dict(old.get(r.topic) or {})
                    t.update(name=r.topic, type=msgtype, serialization_format=r.message_encoding)
                    t.setdefault("offered_qos_profiles", r.metadata.get("offered_qos_profiles", ""))
                    t.setdefault("type_description_hash", _type_hash(msgtype))
                    topics.append(t)
                    counts.append(0)
            elif r.channel_id in chan_ids:  # a message on an unknown channel cannot be typed: dropped
                cid, i = chan_ids[r.channel_id]
                w.add_message(cid, r.log_time, r.data, r.publish_time, r.sequence)
                counts[i] += 1
                span[0], span[1] = min(span[0], r.log_time), max(span[1], r.log_time)

        try:
            res = scan(path, take)
        except BaseException:
            f.close()
            tmp.unlink(missing_ok=True)
            raise
        if not chan_ids:
            tmp.unlink(missing_ok=True)
            raise BagError(f"{path}: nothing recoverable ({res.stop_reason}); the recorder died before its first chunk")
        meta = metadata_dict(path.name, topics, counts, span[0], span[1], stale.get("custom_data"))
        w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta["rosbag2_bagfile_information"], sort_keys=False)})
        w.finish()
    os.replace(tmp, path)
    write_metadata(bag, meta)
    return {"file": str(path), "messages": sum(counts), "topics": dict(zip([t["name"] for t in topics], counts)),
            "bytes_scanned": res.file_bytes, "bytes_dropped": res.file_bytes - res.good_bytes,
            "stopped_at": res.stop_reason}
