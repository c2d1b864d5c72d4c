#!/usr/bin/env python3
"""Bag tools for the pip-only install (on a full ROS 2 Jazzy install `ros2 bag` works too).

    python3 scripts/bag.py info BAG              # like `ros2 bag info`, plus the completeness check (exit 4:
                                                 # a topic holds fewer messages than its publisher sent)
    python3 scripts/bag.py plot BAG --out DIR    # paper-style figures + metrics from the bag alone
    python3 scripts/bag.py play BAG [--topics T ...] [--rate R] [--clock] [--start S] [--loop] [--domain-id N]
                                    [--wait-for-subscribers TOPIC=N ...]
    python3 scripts/bag.py reindex BAG           # recover a bag whose recorder was killed (SIGKILL, power loss)
    python3 scripts/bag.py video BAG --out run.webm [--speed 4] [--fps 25] [--start S] [--end S] [--size 1280x560]
"""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()

from flatservo_bags.bag_eval import BagError, read_run  # noqa: E402
from flatservo_common.graph_table import CLOCK  # noqa: E402
from flatservo_bags.tools import completeness, info_text, load_metadata  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    i = sub.add_parser("info", help="summary of a bag: duration, topics, types, counts, frequency")
    i.add_argument("bag", type=Path, help="rosbag2 directory (metadata.yaml + .mcap)")
    pl = sub.add_parser("plot", help="figures and metrics from a bag recorded by run_graph.py")
    pl.add_argument("bag", type=Path, help="rosbag2 directory recorded by run_graph.py")
    pl.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the PNG figures")
    pl.add_argument("--summary-json", type=Path, default=None, metavar="FILE", help="also write the metrics as JSON")
    pl.add_argument("--vehicle", default=None, metavar="NAME",
                    help="a multi-vehicle bag: this vehicle only (default: every vehicle, figures in DIR/NAME)")
    py = sub.add_parser("play", help="republish the recorded messages with their original timing")
    py.add_argument("bag", type=Path, help="rosbag2 directory to play")
    py.add_argument("--topics", nargs="+", default=None, help="play only these topics (default: all)")
    py.add_argument("--rate", type=float, default=1.0, help="time scale, 2 = twice as fast (default: %(default)s)")
    py.add_argument("--clock", action="store_true", help="also publish /clock from the bag's time")
    py.add_argument("--start", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    py.add_argument("--loop", action="store_true", help="start again at the end, until Ctrl-C")
    py.add_argument("--domain-id", type=int, default=None, help="ROS domain to publish in (default: a free one, printed)")
    py.add_argument("--wait-for-subscribers", nargs="+", default=(), metavar="TOPIC=N",
                    help="before playing, wait until TOPIC has N matched subscribers (default: none)")
    py.add_argument("--wait-timeout", type=float, default=30.0, metavar="S",
                    help="seconds to wait for --wait-for-subscribers (default: %(default)s)")
    rx = sub.add_parser("reindex", help="make a bag whose recorder was killed readable again (rewrites the "
                                         ".mcap summary and metadata.yaml; loses at most the last unfinished chunk)")
    rx.add_argument("bag", type=Path, help="rosbag2 directory whose recorder was killed")
    vd = sub.add_parser("video", help="a video of the run from the bag alone: camera view with the detection, map, strip")
    vd.add_argument("bag", type=Path, help="rosbag2 directory recorded by run_graph.py")
    vd.add_argument("--out", type=Path, required=True, metavar="FILE",
                    help=".webm (VP9, plays in browsers), .mp4 (mp4v), .avi (MJPG); .webp or .gif: a short animation")
    vd.add_argument("--speed", type=float, default=4.0, help="sim seconds per video second (default: %(default)s)")
    vd.add_argument("--fps", type=float, default=25.0, help="video frames per second (default: %(default)s)")
    vd.add_argument("--start", type=float, default=0.0, metavar="S", help="from S sim seconds after the bag's start")
    vd.add_argument("--end", type=float, default=None, metavar="S", help="up to S sim seconds after the bag's start")
    vd.add_argument("--size", default="1280x560", metavar="WxH", help="video size (default: %(default)s)")
    vd.add_argument("--quiet", action="store_true", help="no progress bar")
    vd.add_argument("--vehicle", default=None, metavar="NAME",
                    help="a multi-vehicle bag: this vehicle only (default: a video per vehicle, FILE with -NAME before the suffix)")
    a = p.parse_args(argv)
    try:
        if a.cmd == "video":
            return video(a)
        if a.cmd == "reindex":
            from flatservo_bags.reindex import reindex

            r = reindex(a.bag)
            print(f"reindexed {r['file']}: {r['messages']} messages kept, {r['bytes_dropped']} of "
                  f"{r['bytes_scanned']} bytes dropped (scan stopped at: {r['stopped_at']})")
            for t, n in r["topics"].items():
                print(f"  {t}: {n}")
            return 0
        if a.cmd == "play":
            return play(a)
        if a.cmd == "info":
            print(info_text(a.bag))
            short = completeness(load_metadata(a.bag))
            if short:
                print("bag.py: error: the bag is incomplete: " + "; ".join(short), file=sys.stderr)
                return 4
            return 0
        from flatservo_experiments.evaluation import evaluate
        from flatservo_experiments.summary import format_summary
        from flatservo_experiments.plots import write_figures

        names = bag_vehicles(a.bag) if a.vehicle is None else [a.vehicle]
        out = {}
        for name in names or [None]:
            frames, ticks, meta = read_run(a.bag, namespace=name)
            meta.setdefault("wall_s", float("nan"))
            m = evaluate(frames, ticks, meta)
            if name is not None:
                print(f"== vehicle {name} ==")
            print(format_summary(m, [tuple(t) for t in meta.get("targets") or ()]))
            out[name] = m
            for f in write_figures(frames, ticks, meta, a.out / name if names and a.vehicle is None else a.out):
                print(f"figure: {f}")
        if a.summary_json:
            a.summary_json.parent.mkdir(parents=True, exist_ok=True)
            a.summary_json.write_text(json.dumps(out[None] if None in out else {"vehicles": out}, indent=2) + "\n")
        return 0
    except BagError as exc:
        print(f"bag.py: error: {exc}", file=sys.stderr)
        return 2


def bag_vehicles(bag) -> list:
    """The vehicles of a multi-vehicle bag (its run metadata), [] for a single-vehicle one."""
    from flatservo_bags.tools import load_metadata

    custom = load_metadata(bag).get("custom_data") or {}
    try:
        meta = json.loads(custom.get("flatservo", "{}"))
    except ValueError:
        return []
    return list(meta.get("vehicles", {}))


def video(a) -> int:
    from flatservo_experiments.video import VideoError, write_video

    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        print(f"bag.py: error: --size {a.size!r}: expected WxH, e.g. 1280x560", file=sys.stderr)
        return 2
    bar = None
    if not a.quiet:
        from tqdm import tqdm

        bar = tqdm(total=1000, unit="‰", file=sys.stderr, dynamic_ncols=True, desc="video")
    last = [0]

    def progress(f):
        n = int(f * 1000)
        if bar is not None and n > last[0]:
            bar.update(n - last[0])
            last[0] = n

    import time

    t0 = time.perf_counter()
    try:
        try:
            names = bag_vehicles(a.bag) if a.vehicle is None else [a.vehicle]
        except BagError as exc:
            raise VideoError(str(exc)) from None
        for name in names or [None]:
            out = a.out.with_name(f"{a.out.stem}-{name}{a.out.suffix}") if names and a.vehicle is None else a.out
            r = write_video(a.bag, out, speed=a.speed, fps=a.fps, start=a.start, end=a.end, size=(w, h), progress=progress,
                            vehicle=name)
    except VideoError as exc:
        print(f"bag.py: error: {exc}", file=sys.stderr)
        return 1
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    print(f"video: {r['file']}: {r['frames']} frames {r['size'][0]}x{r['size'][1]} {r['codec']}, {r['sim_s']:.1f} s of the run, "
          f"written in {wall:.1f} s ({r['frames'] / wall:.1f} frames/s)")
    return 0


def play(a) -> int:
    import math
    import os
    import time

    from flatservo_bags.tools import load_metadata
    from flatservo_common.graph_table import GRAPH_TOPICS

    if not (math.isfinite(a.rate) and a.rate > 0) or a.start < 0:
        print("bag.py: error: --rate must be > 0 and --start >= 0", file=sys.stderr)
        return 2
    info = load_metadata(a.bag)  # clear error for a missing or damaged bag
    recorded = {t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in info["topics_with_message_count"]}
    topics = a.topics or [t for t in recorded if not (a.clock and t == CLOCK)]
    unknown = [t for t in topics if t not in recorded]
    if unknown:
        print(f"bag.py: error: not in the bag: {', '.join(unknown)} (it has {', '.join(recorded)})", file=sys.stderr)
        return 2
    wait_for = {}
    for item in a.wait_for_subscribers:
        topic, _, n = item.rpartition("=")
        if topic not in topics or not n.isdigit() or int(n) < 1:
            print(f"bag.py: error: --wait-for-subscribers {item}: expected TOPIC=N with N >= 1 and TOPIC one of "
                  f"the played topics ({', '.join(topics)})", file=sys.stderr)
            return 2
        wait_for[topic] = int(n)
    if a.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(a.domain_id)
    from flatservo_common.ros_process import apply_transport_defaults
    from flatservo_common.ros_publishing import deliver
    from flatservo_common.ros_qos import qos

    apply_transport_defaults()
    import rclpy
    from rosbags.highlevel import AnyReader
    from rosgraph_msgs.msg import Clock

    from flatservo_common.ros_introspect import message_class

    from flatservo_common.graph_table import canonical, namespace_of

    ns = namespace_of(recorded)
    kinds = {t: k for t, _, k, _, _ in GRAPH_TOPICS}
    kinds.update({t: kinds.get(canonical(t, ns), "state") for t in recorded})  # /NS/quad/odom: the QoS of /quad/odom
    types = {}
    for t in topics:  # a type without typesupport here (the recorder's derived /tf: tf2_msgs) cannot be published
        try:
            types[t] = message_class(recorded[t])
        except ValueError as exc:
            if a.topics:
                print(f"bag.py: error: {t}: {exc}", file=sys.stderr)
                return 2
            print(f"bag.py: not playing {t}: {exc} (no typesupport in this install)", file=sys.stderr)
    topics = [t for t in topics if t in types]
    rclpy.init()
    node = rclpy.create_node("flatservo_bag_play")
    pubs = {t: node.create_publisher(types[t], t, qos(kinds.get(t, "state"))) for t in topics}
    clock_pub = node.create_publisher(Clock, CLOCK, qos("clock")) if a.clock else None
    if wait_for:
        end = time.monotonic() + a.wait_timeout
        while any(pubs[t].get_subscription_count() < n for t, n in wait_for.items()):
            if time.monotonic() > end:
                have = ", ".join(f"{t} {pubs[t].get_subscription_count()}/{n}" for t, n in wait_for.items())
                print(f"bag.py: error: subscribers not matched within {a.wait_timeout:g} s ({have})", file=sys.stderr)
                node.destroy_node()
                rclpy.try_shutdown()
                return 1
            time.sleep(0.05)
    else:
        time.sleep(1.0)  # discovery
    try:
        while True:
            with AnyReader([a.bag]) as r:
                conns = [c for c in r.connections if c.topic in pubs]
                t0 = r.start_time + int(a.start * 1e9)
                wall0 = None
                for conn, t, raw in r.messages(connections=conns, start=t0):
                    if wall0 is None:
                        wall0 = time.monotonic()
                    delay = wall0 + (t - t0) / 1e9 / a.rate - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    if clock_pub is not None:
                        c = Clock()
                        c.clock.sec, c.clock.nanosec = divmod(t, 1_000_000_000)
                        clock_pub.publish(c)
                    pubs[conn.topic].publish(bytes(raw))
            if not a.loop:
                deliver(node)  # reliable topics: the last messages reach the subscribers before we exit
                return 0
    except KeyboardInterrupt:
        return 0
    except Exception as exc:  # damaged data found while playing
        print(f"bag.py: error: {a.bag}: cannot play ({exc.__class__.__name__}: {exc})", file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
