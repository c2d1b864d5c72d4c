"""A component container for flatservo nodes: several nodes in one process (ROS edge).

    python -m flatservo_common.ros_container [--nice N] MODULE [MODULE ...] --ros-args -p NODE:NAME:=VALUE ...

Each MODULE is a node module that names its node class `NODE` (and, if it needs more time to drain
its queue at a stop than the default 2 s, `DRAIN_S`), e.g. flatservo_sim.plant_node. The nodes
share one rclpy context and one executor (ros_run.run_nodes); each keeps its own name,
parameters (node-scoped: `-p plant:duration:=60.0`), start-up check and status file. Between
nodes of one container a message wakes no other process (and the lean executor hands a publish to
the readers of its own process without a wait-set wake-up), which is what makes it cheap: the CPU
per process and per message kind of the composed graph are in docs/benchmarks.md, 'graph'. A node's
`nice` is ignored; --nice renices the container (-20..19; a negative one, to raise the control loop's priority,
needs root or CAP_SYS_NICE, else a warning and nice 0: ros_process.renice).

Imports its node modules by name (run_graph passes them), so flatservo_common depends on no other
flatservo package.
"""
from __future__ import annotations

import importlib
import sys

from .ros_process import renice
from .ros_run import run_nodes


def main(argv=None) -> int:
    argv = list(sys.argv if argv is None else argv)
    args = argv[1:]
    cut = args.index("--ros-args") if "--ros-args" in args else len(args)
    mine, ros = args[:cut], args[cut:]
    nice = 0
    if mine[:1] == ["--nice"]:
        try:
            nice = int(mine[1])
        except (IndexError, ValueError):
            nice = None
        if nice is None or not -20 <= nice <= 19:
            print("[ERROR] --nice expects an integer -20..19", file=sys.stderr, flush=True)
            return 2
        mine = mine[2:]
    if not mine:
        print("usage: python -m flatservo_common.ros_container [--nice N] MODULE [MODULE ...] --ros-args ...", file=sys.stderr)
        return 2
    makers, drain = [], 2.0
    for name in mine:
        try:
            mod = importlib.import_module(name)
            makers.append(mod.NODE)
        except (ImportError, AttributeError) as exc:
            print(f"[ERROR] {name}: not a flatservo node module ({exc})", file=sys.stderr, flush=True)
            return 2
        drain = max(drain, float(getattr(mod, "DRAIN_S", 2.0)))
    why = renice(nice)
    if why:
        print(f"[WARN] {why}", file=sys.stderr, flush=True)
    return run_nodes(makers, [argv[0]] + ros, drain)


if __name__ == "__main__":
    raise SystemExit(main())
