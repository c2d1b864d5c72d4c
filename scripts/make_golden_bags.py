#!/usr/bin/env python3
"""Regenerate the golden bags under tests/data/golden/ that the replay tests (tests/test_replay.py)
play into the detector, ibvs and controller nodes.

    python3 scripts/make_golden_bags.py            # both bags, ~1 min
    python3 scripts/make_golden_bags.py --only golden-4.2-improved

Each bag is a real graph run (`scripts/run_graph.py --scenario tests/data/golden-4.2.yaml
--controller MODE --wind 3 --seed 0`, lockstep, 6 s) rewritten with every topic except the
camera's, plus /camera/camera_info for every frame (the ibvs node takes its intrinsics from it) and
/camera/image_raw only inside a window of IMAGE_WINDOW seconds (30 frames), so that a bag stays well
under 10 MB (a 640x480 frame of the textured ground is ~200 kB after zstd); the run records the raw frames
(--record-raw), and the recorder's JPEG stream is left out.

    python3 scripts/make_golden_bags.py --add-camera-info   # bags made before that: add the camera_info
                                                             # of every frame, nothing else changes

How a bag was made (command, commit, window) is stored in its metadata.yaml custom_data['golden'].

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

from flatservo_common.frames import CAMERA_OPTICAL  # noqa: E402
from flatservo_common.graph_table import CAMERA_INFO, IMAGE, IMAGE_COMPRESSED, TARGET  # noqa: E402

GOLDEN_DIR = ROOT / "tests" / "data" / "golden"
SCENARIO = ROOT / "tests" / "data" / "golden-4.2.yaml"
IMAGE_WINDOW = (2.0, 3.0)   # sim seconds [start, end) in which camera messages are kept
MAX_BYTES = 10 * 2**20
BAGS = {  # name -> (controller mode, keep images)
    "golden-4.2-improved": ("improved", True),
    "golden-4.2-paper": ("paper", False),
}


def filter_bag(src: Path, dst: Path, keep_images: bool, golden: dict) -> dict:
    """Copy src to dst (rosbag2 v9 / mcap / zstd) keeping the raw images only inside IMAGE_WINDOW, and none of the
    recorder's JPEG stream (the replay tests play the raw frames)."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

    lo, hi = (int(t * 1e9) for t in IMAGE_WINDOW)
    counts = {}
    with Reader(src) as r:
        w = Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP)
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        from flatservo_bags.tools import PUBLISHED_KEY, load_metadata

        for k, v in (load_metadata(src).get("custom_data") or {}).items():
            if k != PUBLISHED_KEY:  # the publishers' counts describe the recorded bag, not this filtered copy
                w.set_custom_data(k, v)
        w.set_custom_data("golden", json.dumps(golden))
        w.open()
        out = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                                      offered_qos_profiles=c.ext.offered_qos_profiles) for c in r.connections}
        for c, t, raw in r.messages():
            if c.topic == IMAGE_COMPRESSED or (c.topic == IMAGE and not (keep_images and lo <= t < hi)):
                continue
            w.write(out[c.id], t, raw)
            counts[c.topic] = counts.get(c.topic, 0) + 1
        w.close()
    return counts


def add_camera_info(bag: Path) -> int:
    """Rewrite a golden bag made when only the image window kept /camera/camera_info: add a
    camera_info for every frame without one (the frames are the /vision/target stamps), built from
    the run's camera (metadata) exactly as the camera node builds it (ros_image.camera_info_msg,
    frame camera_optical_frame). The recorded streams are not touched (same messages, same log times).
    -> messages added."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from flatservo_bags.bag_eval import camera_of
    from flatservo_bags.tools import load_metadata

    ts = get_typestore(Stores.ROS2_JAZZY)
    info = load_metadata(bag)
    custom = dict(info.get("custom_data") or {})
    cam = camera_of(json.loads(custom.get("flatservo", "{}"))).camera_info_fields()
    Info, Header, Time = ts.types["sensor_msgs/msg/CameraInfo"], ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    RoI = ts.types["sensor_msgs/msg/RegionOfInterest"]
    import numpy as np

    def info_msg(stamp):
        return ts.serialize_cdr(Info(header=Header(stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id=CAMERA_OPTICAL),
                                     height=cam["height"], width=cam["width"], distortion_model=cam["distortion_model"],
                                     d=np.array(cam["d"], float), k=np.array(cam["k"], float), r=np.array(cam["r"], float),
                                     p=np.array(cam["p"], float), binning_x=0, binning_y=0,
                                     roi=RoI(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)), Info.__msgtype__)

    tmp = bag.with_name(bag.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    added = 0
    with Reader(bag) as r:
        frames = sorted({t for c, t, _ in r.messages() if c.topic == TARGET})
        have = {t for c, t, _ in r.messages() if c.topic == CAMERA_INFO}
        w = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        golden = json.loads(custom.get("golden", "{}"))
        golden["camera_info_added"] = "every frame's /camera/camera_info added by make_golden_bags.py --add-camera-info"
        custom["golden"] = json.dumps(golden)
        for k, v in custom.items():
            w.set_custom_data(k, v)
        w.open()
        out = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                                      offered_qos_profiles=c.ext.offered_qos_profiles) for c in r.connections}
        info_conn = next((out[c.id] for c in r.connections if c.topic == CAMERA_INFO), None)
        if info_conn is None:
            img = next(c for c in r.connections if c.topic == TARGET)
            info_conn = w.add_connection(CAMERA_INFO, "sensor_msgs/msg/CameraInfo", typestore=ts,
                                         offered_qos_profiles=img.ext.offered_qos_profiles)
        pending = [t for t in frames if t not in have]
        for c, t, raw in r.messages():
            while pending and pending[0] <= t:  # in log-time order, before the messages of the same stamp
                w.write(info_conn, pending[0], info_msg(pending.pop(0)))
                added += 1
            w.write(out[c.id], t, raw)
        for t in pending:
            w.write(info_conn, t, info_msg(t))
            added += 1
        w.close()
    shutil.rmtree(bag)
    tmp.rename(bag)
    fix_file_name(bag, f"{tmp.name}.mcap")
    return added


def fix_file_name(bag: Path, written: str) -> None:
    """rosbags names the .mcap after the directory it wrote: give it the bag's name again."""
    (bag / written).rename(bag / f"{bag.name}.mcap")
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace(written, f"{bag.name}.mcap"))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", choices=sorted(BAGS), default=None, help="regenerate only this bag (default: all)")
    p.add_argument("--add-camera-info", action="store_true",
                   help="do not re-run: add every frame's /camera/camera_info to the existing bags (see above)")
    a = p.parse_args(argv)
    if a.add_camera_info:
        for name in BAGS:
            if not a.only or name == a.only:
                print(f"{name}: {add_camera_info(GOLDEN_DIR / name)} camera_info messages added")
        return 0
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    for name, (mode, images) in BAGS.items():
        if a.only and name != a.only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", str(SCENARIO.relative_to(ROOT)),
                   "--controller", mode, "--wind", "3", "--seed", "0", "--record", f"{tmp}/bag", "--record-raw", "--quiet"]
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
