"""Bag tools for the pip-only install (no ros2 bag): `info` like `ros2 bag info`. No ROS imports."""
from __future__ import annotations

import datetime
from pathlib import Path

import yaml

from .bag_eval import BagError


def load_metadata(bag: Path) -> dict:
    bag = Path(bag)
    if not bag.exists():
        raise BagError(f"{bag}: no such bag")
    if not bag.is_dir() or not (bag / "metadata.yaml").is_file():
        raise BagError(f"{bag}: not a rosbag2 directory (no metadata.yaml)")
    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        _ = info["topics_with_message_count"], info["duration"]["nanoseconds"], info["starting_time"]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise BagError(f"{bag}: unreadable metadata.yaml ({exc.__class__.__name__}: {exc})") from None
    return info


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024


def _when(ns: int) -> str:
    t = datetime.datetime.fromtimestamp(ns / 1e9, datetime.timezone.utc)
    return f"{t:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000:09d} ({ns / 1e9:.9f})"


def mcap_chunk_compression(path: Path) -> str:
    """Compression of the chunks of an .mcap file, from its summary (BagError if unreadable)."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except Exception as exc:  # the mcap reader raises several types for damaged files
        raise BagError(f"{path}: unreadable MCAP file ({exc.__class__.__name__}: {exc}); "
                       f"a recorder that was killed leaves no summary: recover it with `bag.py reindex {path.parent}`") from None
    if summary is None:
        raise BagError(f"{path}: MCAP file without a summary section (recorder killed?): "
                       f"recover it with `bag.py reindex {path.parent}`")
    kinds = sorted({c.compression or "none" for c in summary.chunk_indexes})
    return ", ".join(kinds) or "no chunks"


def info_text(bag: Path) -> str:
    """The `ros2 bag info` summary, plus each topic's mean frequency."""
    bag = Path(bag)
    info = load_metadata(bag)
    files = info.get("relative_file_paths") or []
    size = sum((bag / f).stat().st_size for f in files if (bag / f).exists())
    dur = info["duration"]["nanoseconds"]
    start = info["starting_time"]["nanoseconds_since_epoch"]
    lines = [
        f"Files:             {', '.join(files)}",
        f"Bag size:          {_size(size)}",
        f"Storage id:        {info.get('storage_identifier', '?')}",
        f"ROS Distro:        {info.get('ros_distro', '?')}",
        f"Duration:          {dur / 1e9:.9f}s",
        f"Start:             {_when(start)}",
        f"End:               {_when(start + dur)}",
        f"Messages:          {info.get('message_count', 0)}",
        "Compression:       " + (
            f"{mcap_chunk_compression(bag / files[0])} (mcap chunks)" if info.get("storage_identifier") == "mcap" and files
            else f"{info.get('compression_format') or 'none'} ({info.get('compression_mode') or 'none'})"),
        completeness_line(info),
        "Topic information:",
    ]
    for t in info["topics_with_message_count"]:
        m, n = t["topic_metadata"], t["message_count"]
        hz = f"{n / (dur / 1e9):.2f} Hz" if dur > 0 else "-"
        lines.append(f"  Topic: {m['name']} | Type: {m['type']} | Count: {n} | Frequency: {hz} | "
                     f"Serialization Format: {m.get('serialization_format', 'cdr')}")
    return "\n".join(lines)


PUBLISHED_KEY = "flatservo_published"
"""custom_data key of metadata.yaml: JSON {topic: messages its publisher reports having sent},
written by run_graph after the recorder closed the bag (record_published); `bag.py info` checks it."""


def shortfall(published: dict, recorded: dict) -> list[str]:
    """Each topic's count in the bag against its publisher's report. [] = complete."""
    out = []
    for topic, sent in published.items():
        got = recorded.get(topic, 0)
        if got < sent:
            out.append(f"{topic}: {got} of {sent} published messages recorded (short by {sent - got})")
    return out


def record_published(bag: Path, published: dict) -> None:
    """Store the publishers' counts in the bag's metadata.yaml (custom_data[PUBLISHED_KEY])."""
    import json

    from .reindex import write_metadata

    bag = Path(bag)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info["custom_data"] = dict(info.get("custom_data") or {}, **{PUBLISHED_KEY: json.dumps(published, sort_keys=True)})
    write_metadata(bag, meta)


def completeness(info: dict) -> list[str] | None:
    """The completeness check of a bag's metadata: None when it carries no publisher counts (a bag
    not recorded by run_graph), else shortfall() of its topics' counts."""
    import json

    raw = (info.get("custom_data") or {}).get(PUBLISHED_KEY)
    if raw is None:
        return None
    try:
        published = json.loads(raw)
    except ValueError:
        return [f"custom_data {PUBLISHED_KEY} is not JSON"]
    recorded = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    return shortfall(published, recorded)


def completeness_line(info: dict) -> str:
    short = completeness(info)
    if short is None:
        return "Complete:          not checked (no publisher counts in the metadata)"
    if not short:
        return "Complete:          yes (every topic holds what its publisher reports having sent)"
    return "Complete:          NO -- " + "; ".join(short)


def stamp_gaps(bag: Path, min_gap_s: float = 0.25, topics=None) -> dict:
    """{topic: [[gap start s, gap end s], ...]}: where a topic's header stamps jump by more than min_gap_s and more
    than 5x its median period (what a link outage cost the ground's bag, when). Topics of at least 10 messages;
    /diagnostics and the derived /tf left out."""
    import numpy as np
    from rosbags.highlevel import AnyReader

    from flatservo_common.cdr import CdrError, header_stamp_ns

    stamps = {}
    with AnyReader([Path(bag)]) as r:
        conns = [c for c in r.connections if c.topic not in ("/diagnostics", "/tf", "/tf_static", "/clock")
                 and (topics is None or c.topic in topics)]
        for c, _, raw in r.messages(connections=conns):
            try:
                stamps.setdefault(c.topic, []).append(header_stamp_ns(raw))
            except CdrError:
                continue
    out = {}
    for topic, s in sorted(stamps.items()):
        if len(s) < 10:
            continue
        a = np.sort(np.asarray(s, dtype=np.int64)) / 1e9
        d = np.diff(a)
        period = float(np.median(d)) if d.size else 0.0
        big = np.nonzero(d > max(min_gap_s, 5 * period))[0]
        if big.size:
            out[topic] = [[round(float(a[i]), 3), round(float(a[i + 1]), 3)] for i in big]
    return out
