"""How the graph's nodes are laid out in processes: the nodes and their modules, the process layouts
(composed, split, isolated), the multi-vehicle layout and which host a process runs on (--hosts)."""
from __future__ import annotations

PROCESS_LAYOUTS = {
    # composed (default): the five nodes of the 200 Hz loop share one process (a component container,
    # flatservo_common.ros_container): Fast DDS delivers between them in-process, without waking another
    # process per message -- the lockstep graph's main cost on this platform (docs/benchmarks.md 'graph').
    # The recorder keeps its own process (it must survive, and be paused, on its own; compression on the other core).
    # (in this order: the executor serves a ready odometry to ibvs and controller before the camera renders)
    "composed": (("sim", ("plant", "ibvs", "controller", "camera", "detector")), ("recorder", ("recorder",))),
    # split: the control loop (plant, ibvs, controller) and the image pipeline (camera, detector) in a
    # process each, so that rendering a frame never delays a control step (--realtime's default)
    # (the image pipeline at nice 5, as its nodes are on their own: the control loop wins a busy core)
    "split": (("control", ("plant", "ibvs", "controller")), ("vision", ("camera", "detector"), 5), ("recorder", ("recorder",))),
    # isolated: one process per node (fault isolation; kill or pause one node)
    "isolated": None,
}


NODES = (  # (name, module)
    ("plant", "flatservo_sim.plant_node"),
    ("camera", "flatservo_vision.camera_node"),
    ("detector", "flatservo_vision.detector_node"),
    ("ibvs", "flatservo_control.ibvs_node"),
    ("controller", "flatservo_control.controller_node"),
    ("recorder", "flatservo_bags.recorder_node"),
)


def layout_of(args) -> str:
    """--processes auto: composed in lockstep (the fewest wake-ups per step), split with --realtime
    (rendering a frame must not hold up a control step: measured in docs/benchmarks.md 'graph')."""
    if args.processes != "auto":
        return args.processes
    return "split" if args.realtime else "composed"


def process_groups(args, sc):
    """The processes to start: the layout's (or the multi-vehicle one), with --realtime the control loop's
    process (split: `control`) at ros_process.CONTROL_NICE, above a busy machine's other processes (isolated:
    the plant, ibvs and controller nodes get it as their `nice` parameter, params.py)."""
    from flatservo_common.ros_process import CONTROL_NICE

    if sc.vehicles:
        return vehicle_groups(sc)
    groups = PROCESS_LAYOUTS[layout_of(args)]
    if not args.realtime or groups is None:
        return groups
    return tuple((label, members, CONTROL_NICE) if label == "control" else (label, members, *nice)
                 for label, members, *nice in groups)


def label_file(label: str) -> str:
    """A node's label (plant, uav1/ibvs) as a file name part (plant, uav1-ibvs)."""
    return label.replace("/", "-")


def status_path(run_dir, label: str):
    """The node's status file in the run directory (ros_status.StatusFile): RUN_DIR/status-LABEL.json."""
    return run_dir / f"status-{label_file(label)}.json"


def vehicle_groups(sc):
    """The processes of a multi-vehicle graph: the plant, a container per vehicle (its stack, under /NAME), the recorder."""
    return [("sim", ["plant"])] + [(name, [f"{name}/{n}" for n in ("camera", "detector", "ibvs", "controller")])
                                   for name, _, _ in sc.vehicles] + [("recorder", ["recorder"])]

def host_of(label: str) -> str:
    """--hosts: the recorder (and any ground monitor) on the ground, every other process onboard."""
    return "ground" if label == "recorder" else "onboard"
