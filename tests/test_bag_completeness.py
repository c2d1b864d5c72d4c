"""The bag's completeness check (fast): run_graph stores the publishers' counts in metadata.yaml;
`bag.py info` shows the check and exits 4 when a topic holds fewer messages than were sent."""
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from flatservo_bags.tools import PUBLISHED_KEY, completeness, info_text, load_metadata, record_published

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden" / "golden-4.2-paper"


def counts(bag):
    return {t["topic_metadata"]["name"]: t["message_count"] for t in load_metadata(bag)["topics_with_message_count"]}


def bag_py(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "bag.py"), *args], capture_output=True, text=True, timeout=120)


def test_a_bag_without_publisher_counts_is_not_checked(tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(GOLDEN, bag)
    assert completeness(load_metadata(bag)) is None
    assert "not checked" in info_text(bag)


def test_complete_and_incomplete_bags(tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(GOLDEN, bag)
    recorded = counts(bag)
    record_published(bag, {t: n for t, n in recorded.items() if t != "/clock"})
    assert completeness(load_metadata(bag)) == []
    assert "Complete:          yes" in info_text(bag)
    assert yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]["flatservo"]  # kept
    r = bag_py("info", str(bag))
    assert r.returncode == 0, r.stdout + r.stderr
    topic = "/controller/command"
    record_published(bag, dict(recorded, **{topic: recorded[topic] + 7}))
    n = recorded[topic]
    assert completeness(load_metadata(bag)) == [f"{topic}: {n} of {n + 7} published messages recorded (short by 7)"]
    r = bag_py("info", str(bag))
    assert r.returncode == 4 and "Complete:          NO" in r.stdout and "short by 7" in r.stderr, r.stdout + r.stderr
    from rosbags.highlevel import AnyReader  # the extra custom_data keeps the bag readable

    with AnyReader([bag]) as rd:
        assert sum(1 for c, _, _ in rd.messages() if c.topic == topic) == recorded[topic]
    assert PUBLISHED_KEY in load_metadata(bag)["custom_data"]
