#!/usr/bin/env python3
"""Bag tools for the pip-only install (on a full ROS 2 Jazzy install `ros2 bag` works too).

    python3 scripts/bag.py info BAG              # like `ros2 bag info`
    python3 scripts/bag.py plot BAG --out DIR    # paper-style figures + metrics from the bag alone

(play and reindex are not implemented yet.)
"""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()

from flatservo_sim.bag_eval import BagError, read_run  # noqa: E402
from flatservo_sim.bag_tools import info_text  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    i = sub.add_parser("info", help="summary of a bag: duration, topics, types, counts, frequency")
    i.add_argument("bag", type=Path)
    pl = sub.add_parser("plot", help="figures and metrics from a bag recorded by run_graph.py")
    pl.add_argument("bag", type=Path)
    pl.add_argument("--out", type=Path, required=True, metavar="DIR")
    pl.add_argument("--summary-json", type=Path, default=None, metavar="FILE")
    a = p.parse_args(argv)
    try:
        if a.cmd == "info":
            print(info_text(a.bag))
            return 0
        from flatservo_sim.evaluation import evaluate, format_table
        from flatservo_sim.plots import write_figures

        frames, ticks, meta = read_run(a.bag)
        meta.setdefault("wall_s", float("nan"))
        m = evaluate(frames, ticks, meta)
        print(format_table(m))
        if a.summary_json:
            a.summary_json.parent.mkdir(parents=True, exist_ok=True)
            a.summary_json.write_text(json.dumps(m, indent=2) + "\n")
        for f in write_figures(frames, ticks, meta, a.out):
            print(f"figure: {f}")
        return 0
    except BagError as exc:
        print(f"bag.py: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
