#!/usr/bin/env python3
"""Regenerate the golden bags under tests/data/golden/ that the replay tests (tests/test_replay.py)
play into the detector, ibvs and controller nodes.

    python3 scripts/make_golden_bags.py            # both bags, ~1 min
    python3 scripts/make_golden_bags.py --only golden-4.2-improved

Each bag is a real graph run (`scripts/run_graph.py --scenario tests/data/golden-4.2.yaml
--controller MODE --wind 3 --seed 0`, lockstep, 6 s) rewritten with every topic except the
camera's, plus the camera's /camera/image_raw and /camera/camera_info only inside a window of
IMAGE_WINDOW seconds (30 frames), so that a bag stays well under 10 MB (a 640x480 frame of the
textured ground is ~200 kB after zstd). How a bag was made (command, commit, window) is stored in
its metadata.yaml custom_data['golden'].

Regenerate them when a change is *meant* to change what the detector or the controllers do, and
say so in the change: the replay tests exist to catch changes that were not meant.
"""
import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

GOLDEN_DIR = ROOT / "tests" / "data" / "golden"
SCENARIO = ROOT / "tests" / "data" / "golden-4.2.yaml"
IMAGE_WINDOW = (2.0, 3.0)   # sim seconds [start, end) in which camera messages are kept
MAX_BYTES = 10 * 2**20
BAGS = {  # name -> (controller mode, keep images)
    "golden-4.2-improved": ("improved", True),
    "golden-4.2-paper": ("paper", False),
}


def filter_bag(src: Path, dst: Path, keep_images: bool, golden: dict) -> dict:
    """Copy src to dst (rosbag2 v9 / mcap / zstd) keeping camera topics only inside IMAGE_WINDOW."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

    lo, hi = (int(t * 1e9) for t in IMAGE_WINDOW)
    counts = {}
    with Reader(src) as r:
        w = Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP)
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        from flatservo_sim.bag_tools import load_metadata

        for k, v in (load_metadata(src).get("custom_data") or {}).items():
            w.set_custom_data(k, v)
        w.set_custom_data("golden", json.dumps(golden))
        w.open()
        out = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                                      offered_qos_profiles=c.ext.offered_qos_profiles) for c in r.connections}
        for c, t, raw in r.messages():
            if c.topic.startswith("/camera/") and not (keep_images and lo <= t < hi):
                continue
            w.write(out[c.id], t, raw)
            counts[c.topic] = counts.get(c.topic, 0) + 1
        w.close()
    return counts


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", choices=sorted(BAGS), default=None, help="regenerate only this bag (default: all)")
    a = p.parse_args(argv)
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    for name, (mode, images) in BAGS.items():
        if a.only and name != a.only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", str(SCENARIO.relative_to(ROOT)),
                   "--controller", mode, "--wind", "3", "--seed", "0", "--record", f"{tmp}/bag", "--quiet"]
            print("running:", " ".join(cmd[1:]), flush=True)
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            if r.returncode != 0:
                print(r.stdout + r.stderr, file=sys.stderr)
                return 1
            dst = GOLDEN_DIR / name
            if dst.exists():
                shutil.rmtree(dst)
            golden = {"made_by": "python3 scripts/make_golden_bags.py", "graph_command": " ".join(cmd[2:]),
                      "commit": commit, "image_window_s": list(IMAGE_WINDOW) if images else None}
            counts = filter_bag(Path(tmp) / "bag", dst, images, golden)
        size = sum(f.stat().st_size for f in dst.iterdir())
        print(f"{dst.relative_to(ROOT)}: {size / 2**20:.2f} MiB, " + ", ".join(f"{t} {n}" for t, n in counts.items()))
        if size > MAX_BYTES:
            print(f"make_golden_bags.py: error: {name} is {size / 2**20:.1f} MiB > 10 MiB", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
