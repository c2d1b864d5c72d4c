#!/usr/bin/env python3
"""Start the flatservo node graph (plant, camera, detector, ibvs, controller + recorder) in a ROS
domain of its own -- by default in two processes (the five nodes composed in one container, the
recorder in its own; --processes for the other layouts) -- run the scenario in lockstep (or
--realtime), and print the metrics computed from the recorded bag.

    python3 scripts/run_graph.py                                  # paper-4.2, improved, lockstep
    python3 scripts/run_graph.py --duration 60 --wind 5 --summary-json out/graph.json
    python3 scripts/run_graph.py --namespace uav1                 # every node and topic under /uav1
    python3 scripts/run_graph.py --scenario two-vehicles          # one plant, a stack per vehicle (/uav1, /uav2)

Exit status: 0 done; 1 a node failed (named) or the bag is unreadable; 2 bad arguments (also a
parameter a node refused: named, e.g. --param ibvs.k1=-3);
4 the bag is incomplete (a topic recorded fewer messages than its publisher reports having sent,
named with the shortfall); 5 a command intrusion (an unexpected publisher of /controller/command, whose
commands the plant refused: named); 128 + N stopped by signal N.
"""
import argparse
import datetime
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _cli import add_progress_options, nonneg, positive as _positive  # noqa: E402
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

from flatservo_common.timegrid import LATENCY_STEPS  # noqa: E402
from flatservo_control.modes import DEFAULT_MODE, MODES  # noqa: E402
from flatservo_common.scenario import ScenarioError, load_scenario  # noqa: E402
from flatservo_control.ibvs import desired_px  # noqa: E402
from flatservo_vision.camera import PinholeCamera  # noqa: E402
from flatservo_vision.identity import IDENTITY_MODES  # noqa: E402
from flatservo_common.car_model import CarGeometry  # noqa: E402
from flatservo_common.graph_table import IMAGE_TOPICS, TARGET, in_namespace  # noqa: E402
from flatservo_common.params_file import ParamsFileError, read_params, write_params_file  # noqa: E402
from flatservo_common.ros_common import MAX_DOMAIN_ID, DomainLease, read_status, ros_env  # noqa: E402
from flatservo_sim.evaluation import run_metadata  # noqa: E402
from flatservo_sim.scenario_params import (  # noqa: E402
    camera_scenario_params, detector_target_params, ibvs_altitude_params, ibvs_target_params,
)

PROCESS_LAYOUTS = {
    # composed (default): the five nodes of the 200 Hz loop share one process (a component container,
    # flatservo_common.container): Fast DDS delivers between them in-process, without waking another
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
    ("recorder", "flatservo_sim.recorder_node"),
)


def domain_id(text: str) -> int:
    """A ROS domain id, checked before anything starts: 0..232 (Fast DDS on Linux: the ports of higher ids
    pass 65535)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"a ROS domain id is 0..{MAX_DOMAIN_ID}, got {v}")
    return v


def ros_namespace(text: str) -> str:
    """A ROS namespace: segments of letters, digits and underscores, each starting with a letter (uav1, fleet/uav1)."""
    import re

    ns = text.strip("/")
    if ns and not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*", ns):
        raise argparse.ArgumentTypeError(f"not a ROS namespace: {text!r} (segments of letters, digits, _, starting with a letter)")
    return ns


def build_parser():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper-4.2", help="scenario name or YAML path, dynamic scenarios (default: %(default)s)")
    p.add_argument("--target", choices=("hood", "marker"), default=None,
                   help="what marks P: the orange hood or an AprilTag 36h11 on it (default: the scenario's target:, "
                        "else the hood; docs/conventions.md)")
    p.add_argument("--controller", choices=MODES, default=DEFAULT_MODE, help="controller mode (default: %(default)s)")
    p.add_argument("--duration", type=_positive, default=None, metavar="S", help="simulated seconds (default: the scenario's)")
    p.add_argument("--wind", type=nonneg(float), default=None, metavar="MPS",
                   help="mean wind speed [m/s] with gusts (default: the scenario's)")
    p.add_argument("--seed", type=nonneg(int), default=0, help="seed of the gusts and the camera noise (default: %(default)s)")
    p.add_argument("--realtime", action="store_true",
                   help="plant paced to the wall clock, nodes as fast as they can; reports deadline misses and latency "
                        "(default: deterministic lockstep)")
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--record", type=Path, default=None, metavar="DIR", help="bag directory (default: runs/<time>/bag)")
    rec.add_argument("--no-record", action="store_true", help="record nothing (no metrics)")
    p.add_argument("--image-transport", choices=("raw", "compressed"), default="raw",
                   help="the images the detector takes: raw (sensor_msgs/Image over shared memory) or compressed "
                        "(JPEG sensor_msgs/CompressedImage on /camera/image_raw/compressed, quality camera.jpeg_quality) "
                        "(default: %(default)s)")
    p.add_argument("--record-raw", action="store_true",
                   help="record the raw image stream too (~27 MB/s at 640x480 rgb8; by default the bag holds the "
                        "compressed images only)")
    p.add_argument("--hosts", default=None, metavar="onboard,ground",
                   help="two hosts on this machine (root: network namespaces joined by a veth pair, flatservo_common.netns): "
                        "plant, camera, detector, ibvs and controller onboard, the recorder on the ground, discovery by "
                        "static peers across the link (README 'Onboard and ground')")
    p.add_argument("--link-outage", action="append", default=[], metavar="START:SECONDS",
                   help="with --hosts: take the link down at sim time START for SECONDS (repeatable)")
    p.add_argument("--link-rate", default=None, metavar="RATE",
                   help="with --hosts: cap the link (tc tbf), e.g. 20mbit")
    p.add_argument("--ground-image-hz", type=_positive, default=5.0, metavar="HZ",
                   help="with --hosts: the JPEG images for the ground, at most this rate (every Nth camera frame; the "
                        "detector onboard still gets every frame); 30: all (default: %(default)s)")
    p.add_argument("--identity", choices=IDENTITY_MODES, default="lock",
                   help="look-alike traffic: how the detector chooses the target's blob -- lock (the identity lock; "
                        "default) or a rival to compare it with: nearest (no gate) or largest (the largest blob) (default: %(default)s)")
    p.add_argument("--external-camera", action="store_true",
                   help="no camera node: an outside source (a real camera driver, a bag replay) publishes "
                        "/camera/image_raw (or .../compressed) and /camera/camera_info for the detector and the ibvs node "
                        "(docs/topics.md 'An external camera'); needs --realtime")
    p.add_argument("--summary-json", type=Path, default=None, metavar="FILE", help="write every metric as JSON")
    p.add_argument("--video", type=Path, default=None, metavar="FILE",
                   help="also write a video of the run from the bag (bag.py video: .webm, .mp4, .avi; 4x real time)")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write paper-style PNG figures from the bag")
    p.add_argument("--domain-id", type=domain_id, default=None, metavar="N",
                   help="ROS domain, 0-232 (default: a free one, leased and printed)")
    p.add_argument("--step-timeout", type=_positive, default=20.0, metavar="S",
                   help="wall seconds a node may take to answer one step before the run stops (default: %(default)s)")
    p.add_argument("--latency-steps", type=nonneg(int), default=None, metavar="N",
                   help="fixed image-pipeline latency in control steps (default: the scenario's camera.latency_s, "
                        "else flatservo_common.timegrid.LATENCY_STEPS)")
    p.add_argument("--processes", choices=("auto",) + tuple(PROCESS_LAYOUTS), default="auto",
                   help="composed: plant, ibvs, controller, camera and detector in one process (a component container), "
                        "the recorder in its own; split: control loop, image pipeline and recorder a process each; "
                        "isolated: one process per node; auto: composed in lockstep, split with --realtime (default: %(default)s)")
    p.add_argument("--keep-alive", action="store_true",
                   help="keep the graph up after the scenario ends (ros2 topic/node/param inspection) until Ctrl-C")
    p.add_argument("--namespace", type=ros_namespace, default=None, metavar="NS",
                   help="run every node, topic and service under /NS (e.g. uav1: /uav1/quad/odom, /uav1/ibvs); /clock, "
                        "/tf and /diagnostics stay global (default: the root namespace)")
    p.add_argument("--params", action="append", default=[], type=Path, metavar="FILE",
                   help="a ROS 2 parameter file (`--params-file` YAML: NODE: {ros__parameters: {...}}, /** for every node; "
                        "a `ros2 param dump` output is accepted) over the defaults; repeatable; --param comes last. "
                        "The run's own parameters are in RUN_DIR/params.yaml")
    p.add_argument("--print-params", action="store_true",
                   help="print the parameters run_graph sets on every node for these options (the others keep their "
                        "defaults, docs/topics.md; `ros2 param dump` of a running node prints all) as a ROS 2 parameter file "
                        "and exit; edit it, pass it back with --params (the run's own paths, RUN_DIR/..., are set by each run)")
    p.add_argument("--param", action="append", default=[], metavar="NODE.NAME=VALUE",
                   help="set a node's ROS parameter, e.g. recorder.compression=lz4 or plant.clock_every_steps=4 "
                        "(repeatable; docs/topics.md lists them)")
    add_progress_options(p, "stdout")
    return p


EXIT_INCOMPLETE_BAG = 4
EXIT_INTRUSION = 5  # an unexpected publisher of /controller/command (its commands refused): the flight ran, the run says so
EXIT_BAD_PARAMETER = 2  # what a node exits with when it refuses a parameter (ros_common.run_nodes)
START_ATTEMPTS = 3
START_TIMEOUT_S = 30.0
"""A start whose graph does not connect within START_TIMEOUT_S (the plant exits 3 naming the unmatched
pairs) is retried on a fresh domain, at most START_ATTEMPTS times in all. Seen on this platform: a
publisher-subscription pair between two processes (ibvs -> recorder on /ibvs/reference) that Fast DDS
never matched within 60 s although both processes matched every other peer; the next start connects."""


PUBLISH_TIMEOUT_S = 90.0
"""Lockstep: how long a publish may keep failing (a reader not acknowledging: paused, stuck) before the
node stops naming the topic (ros_common.count_publishes), and how long a stopped node waits for its
readers to acknowledge everything it published. Longer than the DDS participant lease (60 s,
fastdds_shm.xml), after which a reader that died no longer holds a writer back."""
PROGRESS_PERIOD_S = 0.5


class StartError(RuntimeError):
    """The graph's start hung (run_graph exits 1)."""


def connect(env_for, params: dict, run_dir: Path, bag, interrupted: list, groups=None, namespace: str = ""):
    """Start the graph and wait for the plant to start step 0 (or to fail otherwise, which the main
    loop reports); retry a start that did not connect. -> (lease, graph) of the attempt that stands."""
    for attempt in range(1, START_ATTEMPTS + 1):
        lease, env = env_for()
        graph = Graph(env, run_dir, params, groups=groups, namespace=namespace)
        (run_dir / "pids.json").write_text(json.dumps({n: p.pid for n, (p, _) in graph.procs.items()}))
        (run_dir / "graph.json").write_text(json.dumps({"domain_id": lease.domain_id, "attempt": attempt,
                                                        "pids": {n: p.pid for n, (p, _) in graph.procs.items()}}))
        plant = graph.procs["plant"][0]
        deadline = time.monotonic() + START_TIMEOUT_S + 60.0  # the plant gives up after START_TIMEOUT_S itself
        while True:
            if interrupted:
                return lease, graph
            if graph.status("plant").get("phase") in ("running", "done", "idle"):
                return lease, graph
            if EXIT_BAD_PARAMETER in graph.poll().values():
                return lease, graph  # a node refused its parameters: no retry (the main loop names it, exit 2)
            try:  # block on the plant's exit; between exits, look at its status file
                status = plant.wait(timeout=0.1)
            except subprocess.TimeoutExpired:
                status = None
                if time.monotonic() > deadline:
                    graph.stop()
                    lease.release()
                    raise StartError(f"the plant neither started step 0 nor gave up within "
                                     f"{START_TIMEOUT_S + 60.0:g} s (domain {lease.domain_id}):\n{graph.tail('plant')}") from None
            if status is not None:
                st = graph.status("plant")
                if status != 3 or st.get("reason") != "not_connected" or attempt == START_ATTEMPTS:
                    return lease, graph  # the main loop reports it
                why = " | ".join(st.get("missing", []))
                print(f"\nstart attempt {attempt} in domain {lease.domain_id}: the graph did not connect: {why}; "
                      "retrying in a fresh domain", file=sys.stderr, flush=True)
                graph.stop()
                lease.release()
                # keep the failed attempt's logs and status files
                for f in [run_dir / f"{label}.log" for label in graph.logs] + [run_dir / f"status-{n}.json" for n in graph.procs]:
                    if f.exists():
                        f.rename(f.with_name(f"{f.stem}.attempt{attempt}{f.suffix}"))
                if bag is not None and Path(bag).exists():  # the recorder of that attempt recorded nothing
                    import shutil

                    shutil.rmtree(bag)
                break
    raise AssertionError("unreachable")


def published_counts(run_dir: Path, nodes, namespace: str = "", streams=None) -> tuple[dict, list[str]]:
    """{topic: messages sent} from the `published` counts of the nodes' final status files, for the
    topics of graph_table.GRAPH_TOPICS whose publisher is in the graph and that the recorder records
    (streams: graph_table.ImageStreams; /clock is best effort: not checked), and the topics whose
    publisher left no final status. Topics by their name in `namespace`."""
    from flatservo_common.graph_table import GRAPH_TOPICS, ImageStreams, in_namespace

    streams = streams or ImageStreams()
    published, missing = {}, []
    vehicles = sorted({n.rpartition("/")[0] for n in nodes if "/" in n})  # a multi-vehicle graph's stacks: NAME/ibvs ...
    for topic, _, kind, pub, _ in GRAPH_TOPICS:
        if kind in ("clock", "diagnostics") or not streams.recorded(topic):
            continue
        # (label of the publishing node, the topic's name) for each vehicle, or the one of a single-vehicle graph
        where = ([(pub if pub == "plant" else f"{v}/{pub}", in_namespace(topic, v)) for v in vehicles] if vehicles
                 else [(pub, in_namespace(topic, namespace))])
        for label, full in where:
            if label not in nodes:
                continue
            counts = read_status(run_dir / f"status-{label.replace('/', '-')}.json").get("published")
            if not isinstance(counts, dict):
                missing.append(f"{full}: {label} reported no publish count (no final status file)")
            else:
                published[full] = counts.get(full, 0)
    return published, missing


def image_streams(args):
    """The run's image streams (graph_table.ImageStreams) from --image-transport and --record-raw."""
    from flatservo_common.graph_table import ImageStreams

    return ImageStreams(args.image_transport, args.record_raw)


def bag_shortfall(run_dir: Path, nodes, recorded: dict, namespace: str = "", streams=None, sampled=()) -> tuple[list[str], dict]:
    """Every recorded topic's count in the bag against what its publisher says it published: (problems, [] =
    complete; the publishers' counts, which go into the bag's metadata). `sampled`: topics recorded best effort
    by design (--hosts: the images to the ground), reported but not a shortfall."""
    from flatservo_sim.bag_tools import shortfall

    published, missing = published_counts(run_dir, nodes, namespace, streams)
    checked = {t: n for t, n in published.items() if t not in sampled}
    return missing + shortfall(checked, recorded), published


class Graph:
    """The graph's processes: one per node, or nodes composed into containers (`groups`, e.g.
    [("control", ["plant", "ibvs", "controller"]), ...]: flatservo_common.container). `procs` maps
    every node to its process (nodes of one container share it); a container's log is LABEL.log and
    each of its nodes' NODE.log links to it."""

    def __init__(self, env, log_dir: Path, params: dict, groups=None, namespace: str = ""):
        """env: the processes' environment, or (--hosts) a function label -> (command prefix, environment)
        that starts a process on its host."""
        self.env, self.log_dir, self.procs, self.logs, self.labels = env, log_dir, {}, [], {}
        where = env if callable(env) else (lambda label: ([], env))
        ns_args = ["-r", f"__ns:=/{namespace}"] if namespace else []  # every node, topic and service under /NAMESPACE
        modules = dict(NODES)
        groups = groups or [(name, [name]) for name, _ in NODES]
        # every node's parameters in one standard ROS 2 parameter file (what `ros2 param dump` gives back)
        pfile = log_dir / "params.yaml"
        write_params_file(pfile, params, namespace)
        for label, members, *nice in groups:
            members = [m for m in members if m in params]
            if not members:
                continue
            own_ns = {m.rpartition("/")[0] for m in members}.pop()  # a vehicle's stack: all under /NAME
            margs = ["-r", f"__ns:=/{own_ns}"] if own_ns else ns_args
            if len(members) == 1:
                name = members[0]
                node = name.split("/")[-1]
                args = [sys.executable, "-m", modules[node], "--ros-args", "-r", f"__node:={node}", *margs, "--params-file", str(pfile)]
            else:  # one params file for every node: each takes its own entry (by its fully qualified name)
                args = [sys.executable, "-m", "flatservo_common.container", *(["--nice", str(nice[0])] if nice else []),
                        *(modules[m.split("/")[-1]] for m in members), "--ros-args", *margs, "--params-file", str(pfile)]
            (log_dir / f"{label}.log").unlink(missing_ok=True)  # never through a link left by an earlier run in this directory
            log = open(log_dir / f"{label}.log", "w")
            self.logs.append(label)
            prefix, penv = where(label)  # `ip netns exec HOST` execs the program: the pid is the node process's
            proc = subprocess.Popen(prefix + args, env=penv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
            for m in members:
                if m != label:
                    link = log_dir / f"{label_file(m)}.log"
                    link.unlink(missing_ok=True)
                    link.symlink_to(f"{label}.log")
                    self.logs.append(label_file(m))
                self.procs[m], self.labels[m] = (proc, log), label
        self.pidfds = {}
        for name, (proc, _) in self.procs.items():  # readable when the process exits (Linux >= 5.3)
            try:
                self.pidfds[name] = os.pidfd_open(proc.pid)
            except (AttributeError, OSError):
                self.pidfds[name] = None

    def describe(self, name) -> str:
        """'node NAME', or for a node of a container 'process LABEL (its nodes)'."""
        proc = self.procs[name][0]
        mates = [n for n, (p, _) in self.procs.items() if p is proc]
        if len(mates) == 1:
            return f"node '{name}'"
        return f"process '{self.labels[name]}' ({', '.join(mates)})"

    def status(self, name) -> dict:
        """The node's status file (ros_common.StatusFile): phase, progress, at exit its publish counts."""
        return read_status(self.log_dir / f"status-{label_file(name)}.json")

    def progress(self):
        """(sim t, pixel error or None, target visible) from the ibvs node's status, or None."""
        st = self.status(next((n for n in self.procs if n.split("/")[-1] == "ibvs"), "ibvs"))  # (the first vehicle's)
        return (st["t"], st.get("pixel_error_px"), bool(st.get("visible"))) if "t" in st else None

    def wait_any(self, timeout: float, wake_fd: int) -> None:
        """Block until a node exits, a signal arrives (wake_fd: signal.set_wakeup_fd) or timeout."""
        import select

        fds = [wake_fd] + [fd for fd in self.pidfds.values() if fd is not None]
        r, _, _ = select.select(fds, [], [], timeout)
        if wake_fd in r:
            os.read(wake_fd, 512)

    def poll(self):
        return {n: p.poll() for n, (p, _) in self.procs.items()}

    def tail(self, name, n=12):
        try:
            return "".join((self.log_dir / f"{label_file(name)}.log").read_text().splitlines(True)[-n:])
        except OSError:
            return ""

    def stop(self, names=None, timeout=15.0):
        names = names or list(self.procs)
        once = list({id(self.procs[n][0]): n for n in names}.values())  # one node per process (a container's nodes share it)
        for n in once:
            p, _ = self.procs[n]
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                    os.killpg(p.pid, signal.SIGCONT)  # a stopped process (SIGSTOP) handles the SIGINT only when continued
                except ProcessLookupError:
                    pass
        end = time.monotonic() + timeout
        for n in once:
            p, log = self.procs[n]
            try:
                p.wait(max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                print(f"{self.describe(n)} did not stop within {timeout:g} s of SIGINT: killed", file=sys.stderr)
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
            log.close()
        for n in names:
            fd = self.pidfds.pop(n, None) if hasattr(self, "pidfds") else None
            if fd is not None:
                os.close(fd)


def layout_of(args) -> str:
    """--processes auto: composed in lockstep (the fewest wake-ups per step), split with --realtime
    (rendering a frame must not hold up a control step: measured in docs/benchmarks.md 'graph')."""
    if args.processes != "auto":
        return args.processes
    return "split" if args.realtime else "composed"


class UsageError(ValueError):
    pass


RUN_OWNED = ("graph_nodes", "status_file", "timing_file", "bag", "run_metadata", "image_transport", "record_raw")
"""Parameters run_graph sets for each run (its files, its graph -- the image streams with --image-transport
and --record-raw, the same on every node that handles images): a params file cannot override them (a
`ros2 param dump` of an earlier run carries that run's paths)."""


def node_params(args, sc, duration, pacing: str, run_dir: Path, bag) -> tuple[dict, dict]:
    """-> (ROS parameters of every node, the run metadata the recorder stores). The scenario's camera
    goes to every node that needs it; --param NODE.NAME=VALUE last (UsageError if malformed)."""
    cam, geom = PinholeCamera.from_params(sc.camera_params()), CarGeometry()
    cam_rate = float(sc.camera_params().get("rate", 30.0))
    latency = sc.latency_steps(200, LATENCY_STEPS) if args.latency_steps is None else args.latency_steps
    meta = run_metadata(sc, args.controller, duration, cam, desired_px(cam), geom, latency, args.seed,
                        wind_mps=args.wind, pacing=pacing)
    common = {"use_sim_time": "true"}
    streams = {"image_transport": args.image_transport, "record_raw": bool(args.record_raw)}  # graph_table.ImageStreams
    params = {
        # the plant is the clock's source and the recorder records /clock as data: neither runs on it
        "plant": dict(common, use_sim_time="false", scenario=str(sc.source), seed=args.seed, duration=float(duration),
                      wind=float(args.wind if args.wind is not None else -1.0),
                      expected_subscribers=(2 if args.external_camera else 3) + (bag is not None),
                      expected_car_subscribers=(0 if args.external_camera else 1) + (bag is not None),
                      step_timeout_s=args.step_timeout, pacing=pacing, keep_alive=str(args.keep_alive).lower(),
                      timing_file=str(run_dir / "timing.json"), start_timeout_s=START_TIMEOUT_S),
        "camera": dict(common, seed=args.seed, width=cam.width, height=cam.height, fx=cam.fx, fy=cam.fy, cx=cam.cx, cy=cam.cy,
                       rate=cam_rate, **camera_scenario_params(sc), **streams,
                       **({"compressed_every": max(1, int(round(cam_rate / args.ground_image_hz)))} if args.hosts else {})),
        "detector": dict(common, **streams, **detector_target_params(sc, args.identity, desired_px(cam))),
        # the ibvs node knows nothing of the scenario but z_d(t), as parameters (profiles.sinsum_to_params)
        "ibvs": dict(common, mode=args.controller, **ibvs_altitude_params(sc), **ibvs_target_params(sc),
                     detection_timeout_s=args.step_timeout, camera_rate=cam_rate,
                     duration=float(duration), latency_steps=latency, sync="latest" if args.realtime else "stamps"),
        "controller": dict(common, mode=args.controller),
    }
    if args.external_camera:  # the images come from outside the graph (docs/topics.md)
        del params["camera"]
    if sc.vehicles:  # one plant for every vehicle; per vehicle a stack (camera, detector, ibvs, controller) under /NAME
        stack = {k: params.pop(k) for k in ("camera", "detector", "ibvs", "controller")}
        metas = {}
        for i, (name, vsc, ctrl) in enumerate(sc.vehicles):  # vehicle i: seed + i (its gusts, its camera), as simulate.py
            vcam = PinholeCamera.from_params(vsc.camera_params())
            vrate = float(vsc.camera_params().get("rate", 30.0))
            vlat = vsc.latency_steps(200, LATENCY_STEPS) if args.latency_steps is None else args.latency_steps
            mode = ctrl or args.controller
            metas[name] = run_metadata(vsc, mode, duration, vcam, desired_px(vcam), geom, vlat, args.seed + i,
                                       wind_mps=args.wind, pacing=pacing)
            params[f"{name}/camera"] = dict(stack["camera"], seed=args.seed + i, width=vcam.width, height=vcam.height,
                                            fx=vcam.fx, fy=vcam.fy,
                                            cx=vcam.cx, cy=vcam.cy, rate=vrate, **camera_scenario_params(vsc))
            params[f"{name}/detector"] = dict(stack["detector"])
            params[f"{name}/ibvs"] = dict(stack["ibvs"], mode=mode, **ibvs_altitude_params(vsc), camera_rate=vrate,
                                          latency_steps=vlat)
            params[f"{name}/controller"] = dict(stack["controller"], mode=mode)
        meta = {"vehicles": metas}
    if bag is not None:
        # --realtime: the recorder at nice 19 (not 10): it compresses each image just when the control loop
        # has the step after the frame to do; measured 430 -> 341 deadline misses in 40,000 steps
        params["recorder"] = dict(common, use_sim_time="false", **({"nice": 19} if args.realtime else {}), bag=str(bag), **streams,
                                  **({"link_images": True} if args.hosts else {}),
                                  run_metadata=json.dumps(json.dumps(meta)),
                                  **({"namespaces": ",".join(n for n, _, _ in sc.vehicles)} if sc.vehicles else {}))
    bare = sorted({n.split("/")[-1] for n in params}, key=[m for m, _ in NODES].index)
    for name, p in params.items():  # the start-up check: every pair of graph_table.GRAPH_TOPICS among these nodes
        p["graph_nodes"] = ",".join(bare)
        p["status_file"] = str(run_dir / f"status-{label_file(name)}.json")  # phase, progress; at exit what it published
        # lockstep: a reader that falls behind slows the graph down, nothing is dropped; realtime: never block
        p["publish_policy"] = "drop" if args.realtime else "block"
        p["publish_timeout_s"] = PUBLISH_TIMEOUT_S
    for f in args.params:  # ROS 2 parameter files (e.g. a `ros2 param dump` of an earlier run), in order, over the defaults
        try:
            given = read_params(Path(f).read_text(), params, args.namespace, source=str(f), known=[n for n, _ in NODES])
        except OSError as exc:
            raise UsageError(f"--params {f}: {exc.strerror or exc}") from None
        except ParamsFileError as exc:
            raise UsageError(f"--params: {exc}") from None
        for node, values in given.items():
            for k, v in values.items():
                if k in RUN_OWNED or k.startswith("qos_overrides.") or k == "start_type_description_service":
                    continue  # this run's own (its files, its graph) and rclpy's read-only ones: kept
                params[node][k] = v
    for spec in args.param:
        node, _, rest = spec.partition(".")
        key, eq, value = rest.partition("=")
        if node not in params or not key or not eq:
            raise UsageError(f"--param {spec!r}: expected NODE.NAME=VALUE with NODE one of {', '.join(params)}")
        params[node][key] = value
    return params, meta


def label_file(label: str) -> str:
    """A node's label (plant, uav1/ibvs) as a file name part (plant, uav1-ibvs)."""
    return label.replace("/", "-")


def vehicle_groups(sc):
    """The processes of a multi-vehicle graph: the plant, a container per vehicle (its stack, under /NAME), the recorder."""
    return [("sim", ["plant"])] + [(name, [f"{name}/{n}" for n in ("camera", "detector", "ibvs", "controller")])
                                   for name, _, _ in sc.vehicles] + [("recorder", ["recorder"])]


class Progress:
    """The progress line: rewritten in place on a terminal, a whole line every `every` sim seconds in a log."""

    def __init__(self, graph, duration: float, every: float, quiet: bool):
        self.graph, self.duration, self.every, self.quiet = graph, duration, every, quiet
        self.tty = sys.stdout.isatty()
        self.next_line, self.sim_start, self.wall0 = every, None, time.monotonic()

    def show(self):
        if self.quiet:
            return
        pr = self.graph.progress()
        if not self.tty:
            if pr is not None and pr[0] >= self.next_line:
                self.next_line = (pr[0] // self.every + 1) * self.every
                err = f"{pr[1]:.2f} px" if pr[1] is not None else "-"
                print(f"  sim t = {pr[0]:.1f} / {self.duration:g} s, {time.monotonic() - self.wall0:.0f} s wall, pixel error {err}, "
                      f"target {'visible' if pr[2] else 'NOT VISIBLE'}", flush=True)
            return
        if pr is None:
            line = "starting ..."
        else:
            self.sim_start = self.sim_start or (time.monotonic(), pr[0])
            el = time.monotonic() - self.sim_start[0]
            rtf = f"{(pr[0] - self.sim_start[1]) / el:5.2f}x" if el > 1 else "  -  "
            err = f"{pr[1]:6.2f} px" if pr[1] is not None else "   -   "
            line = (f"sim {pr[0]:6.1f} / {self.duration:g} s  {rtf} real time  pixel error {err}  "
                    f"target {'visible' if pr[2] else 'NOT VISIBLE'}")
        print(f"\r  {line:<90s}", end="", flush=True)

    def end(self):
        if not self.quiet and self.tty:
            print()


def host_of(label: str) -> str:
    """--hosts: the recorder (and any ground monitor) on the ground, every other process onboard."""
    return "ground" if label == "recorder" else "onboard"


class LinkFaults:
    """--link-outage START:SECONDS: the link down from sim time START for SECONDS (the plant's progress), up
    again after; what happened, in wall and sim time, in `.log`."""

    def __init__(self, hosts, outages):
        self.hosts, self.log = hosts, []
        self.pending = sorted(outages)
        self.down_until = None
        self.bytes0 = hosts.counters() if hosts else None

    @property
    def active(self) -> bool:
        """An outage to start or to end: the main loop looks at the sim time every 0.1 s."""
        return self.hosts is not None and bool(self.pending or self.down_until is not None)

    def tick(self, sim_t):
        if self.hosts is None or sim_t is None:
            return
        if self.down_until is not None and sim_t >= self.down_until:
            self.hosts.set_link(True)
            self.log.append({"event": "up", "sim_t": sim_t, "wall": time.time()})
            self.down_until = None
        if self.down_until is None and self.pending and sim_t >= self.pending[0][0]:
            start, secs = self.pending.pop(0)
            self.hosts.set_link(False)
            self.log.append({"event": "down", "sim_t": sim_t, "wall": time.time(), "for_s": secs})
            self.down_until = start + secs

    def end(self):
        if self.hosts is not None and self.down_until is not None:
            self.hosts.set_link(True)
            self.down_until = None
        if self.hosts is not None:
            c = self.hosts.counters()
            self.bytes = {h: (c[h][0] - self.bytes0[h][0], c[h][1] - self.bytes0[h][1]) for h in c}


def outage_spec(text: str) -> tuple[float, float]:
    start, _, secs = text.partition(":")
    try:
        a, b = float(start), float(secs)
    except ValueError:
        raise UsageError(f"--link-outage {text!r}: expected START:SECONDS (sim time, seconds)") from None
    if not (a >= 0 and b > 0):
        raise UsageError(f"--link-outage {text!r}: START must be >= 0 and SECONDS > 0")
    return a, b


def supervise(graph, lease, args, duration: float, interrupted: list, wake_r: int, link=None) -> int:
    """Until the plant is done (or a node dies, or a signal): 0, 1 (a node failed) or 128 + signal."""
    progress = Progress(graph, duration, args.progress_every, args.quiet)
    kept_alive = False
    # the plant's own watchdog stops a run whose commands stop coming after step_timeout; this one, a run
    # whose plant process itself stopped (its status file, refreshed while it steps or waits on a blocked
    # publish, goes silent while the phase says running)
    silent_s = 2 * args.step_timeout + 5.0
    try:
        while True:
            graph.wait_any(0.1 if link is not None and link.active else PROGRESS_PERIOD_S, wake_r)
            states = graph.poll()
            if link is not None:
                pr = graph.progress()
                link.tick(pr[0] if pr else None)
            if interrupted:
                if kept_alive:  # the scenario had finished: a normal end
                    print(f"\n{signal.Signals(interrupted[0]).name}: stopping the graph", file=sys.stderr)
                    return 0
                print(f"\ninterrupted ({signal.Signals(interrupted[0]).name}): stopping the graph", file=sys.stderr)
                return 128 + interrupted[0]
            if args.keep_alive and not kept_alive and graph.status("plant").get("phase") == "idle":
                kept_alive = True
                print(f"\nscenario done; the graph stays up in domain {lease.domain_id} for inspection "
                      "(ros2 topic/node/param, scripts/topic.py). Ctrl-C to stop and evaluate.", flush=True)
            if kept_alive:
                continue
            refusing = [n for n, st in states.items() if st == EXIT_BAD_PARAMETER]  # ros_common.run_nodes: refused at start-up
            if refusing:
                n = refusing[0]
                refused = [ln for ln in graph.tail(n, 40).splitlines() if "[ERROR]" in ln and "parameter" in ln]
                print(f"\nrun_graph.py: error: {graph.describe(n)} refused its parameters: "
                      f"{refused[-1].replace('[ERROR] ', '') if refused else graph.tail(n)}", file=sys.stderr)
                return 2
            if states["plant"] is not None:
                if states["plant"] != 0:
                    print(f"\n{graph.describe('plant')} exited with status {states['plant']}:\n{graph.tail('plant')}", file=sys.stderr)
                    return 1
                return 0  # (the others deliver what they published, acknowledged, when they are stopped)
            dead = [n for n, s in states.items() if s is not None]
            if dead:
                n = dead[0]
                print(f"\n{graph.describe(n)} died (status {states[n]}); its last log lines:\n{graph.tail(n)}", file=sys.stderr)
                return 1
            st = graph.status("plant")  # a process that stopped (SIGSTOP, a deadlock) reports nothing, exits never
            if st.get("phase") == "running" and time.monotonic() - st.get("wall", time.monotonic()) > silent_s:
                print(f"\nstalled: {graph.describe('plant')} has not reported progress for {silent_s:g} s (its status file); "
                      f"last log lines:\n{graph.tail('plant')}", file=sys.stderr)
                return 1
            progress.show()
    finally:
        progress.end()


def evaluate_run(args, sc, duration: float, pacing: str, run_dir: Path, bag: Path, graph, wall: float) -> int:
    """The metrics from the bag (plus the nodes' own accounts), the completeness check, figures."""
    from flatservo_sim.bag_eval import BagError
    from flatservo_sim.bag_tools import record_published
    from flatservo_sim.summary import format_summary

    statuses = {n: graph.status(n) for n in graph.procs}
    plant_summary = statuses.get("plant", {}).get("summary")
    sim_wall = plant_summary.get("flight_wall_s") if plant_summary else None
    if sc.vehicles:
        return evaluate_vehicles(args, sc, pacing, run_dir, bag, graph, wall)
    try:
        metrics, frames, ticks, bmeta = bag_metrics(bag, None, wall, pacing)
    except BagError as exc:
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        return 1
    if args.realtime:
        import numpy as np

        from flatservo_sim.timing import frame_latencies

        try:
            timing = json.loads((run_dir / "timing.json").read_text())
        except (OSError, ValueError) as exc:
            print(f"run_graph.py: error: no plant timing file ({exc})", file=sys.stderr)
            return 1
        metrics.update(frame_latencies(timing, np.round(ticks["t"] * 1e9).astype(np.int64), ticks["t_meas"],
                                       np.round(frames["t"] * 1e9).astype(np.int64)))
    # each node's CPU at its exit: its process's, or in a container its callbacks' (ros_common.run_nodes);
    # per process: the whole process (what the machine spent), the nodes it held named by its label
    metrics["cpu_s_per_node"] = {n: st.get("cpu_s") for n, st in statuses.items()}
    metrics["cpu_s_per_process"] = {st.get("process", n): st.get("process_cpu_s", st.get("cpu_s")) for n, st in statuses.items()}
    kinds = {}  # CPU of the callbacks per message kind (topic), over every process
    for st in statuses.values():
        for k, v in (st.get("process_cpu_s_by_kind") or {}).items():
            kinds[k] = round(kinds.get(k, 0.0) + v, 3)
    metrics["cpu_s_per_message_kind"] = dict(sorted(kinds.items(), key=lambda kv: -kv[1]))
    metrics["plant_summary"] = plant_summary  # the plant's own account: wall, CPU, round trips or misses
    if sim_wall:  # wall_s includes start-up (imports, discovery) and the bag's closing; this is the flight alone
        metrics["flight_wall_s"] = sim_wall
        metrics["flight_realtime_factor"] = duration / sim_wall
    metrics["topic_counts"] = bmeta["topic_counts"]
    sampled = {in_namespace(t, args.namespace) for t in IMAGE_TOPICS} if args.hosts else set()
    shortfall, published = bag_shortfall(run_dir, list(graph.procs), bmeta["topic_counts"], args.namespace, image_streams(args),
                                         sampled)
    record_published(bag, {t: n for t, n in published.items() if t not in sampled})  # so that `bag.py info` can check it too
    metrics["bag_complete"] = not shortfall
    if sampled:  # best effort to the ground by design: what arrived of what was sent
        metrics["link_images_received"] = {t: [bmeta["topic_counts"].get(t, 0), published[t]] for t in sorted(sampled)
                                           if t in published}
    link = getattr(args, "link_faults", None)
    if link is not None and link.hosts is not None:  # --hosts: what crossed the link, when it was down, the gaps
        from flatservo_sim.bag_tools import stamp_gaps

        metrics["link_bytes"] = {h: {"tx": tx, "rx": rx} for h, (tx, rx) in link.bytes.items()}
        metrics["link_events"] = link.log
        metrics["bag_gaps"] = stamp_gaps(bag, min_gap_s=0.25)
    intrusions = (plant_summary or {}).get("command_intrusions") or []
    metrics["command_intrusions"] = intrusions
    metrics["refused_commands"] = (plant_summary or {}).get("refused_commands", 0)
    print(format_summary(metrics, sc.targets))
    report_end(args, bag, shortfall, metrics)
    for i in intrusions:  # the plant's command guard (flatservo_sim.command_guard): refused, and said here
        print(f"run_graph.py: INTRUSION: node '{i['namespace'].rstrip('/')}/{i['node']}' (GID {i['gid']}) published on "
              f"/controller/command from step {i['first_seen_step']}; the plant refused {metrics['refused_commands']} "
              "command(s) not from its own controller", file=sys.stderr)
    if args.plots:
        from flatservo_sim.plots import write_figures

        for f in write_figures(frames, ticks, bmeta, args.plots):
            print(f"figure: {f}")
    if args.video:
        from flatservo_sim.video import VideoError, write_video

        try:
            r = write_video(bag, args.video)
        except VideoError as exc:
            print(f"run_graph.py: error: {exc}", file=sys.stderr)
            return 1
        print(f"video: {r['file']} ({r['frames']} frames, {r['codec']})")
    if intrusions:
        return EXIT_INTRUSION
    return EXIT_INCOMPLETE_BAG if shortfall else 0


def report_end(args, bag: Path, shortfall: list, summary: dict) -> None:
    """The bag's path, its completeness (an error naming what is missing), --summary-json."""
    print(f"bag: {bag}")
    if shortfall:
        print("run_graph.py: error: the bag is incomplete: " + "; ".join(shortfall), file=sys.stderr)
    if args.summary_json:
        args.summary_json.parent.mkdir(parents=True, exist_ok=True)
        args.summary_json.write_text(json.dumps(summary, indent=2) + "\n")


def bag_metrics(bag: Path, namespace, wall: float, pacing: str):
    """-> (metrics, frames, ticks, bag metadata) of one vehicle of the bag (namespace None: the only one); BagError."""
    from flatservo_sim.bag_eval import read_run
    from flatservo_sim.evaluation import evaluate

    frames, ticks, bmeta = read_run(bag, namespace=namespace)
    bmeta["wall_s"] = wall
    metrics = evaluate(frames, ticks, bmeta)
    metrics["measurement"] = f"graph (render+detect, {pacing})"
    return metrics, frames, ticks, bmeta


def evaluate_vehicles(args, sc, pacing: str, run_dir: Path, bag: Path, graph, wall: float) -> int:
    """A multi-vehicle run: each vehicle's metrics from its namespace in the bag, the quadrotors' closest
    approach, the completeness check over every vehicle's topics."""
    from flatservo_sim.bag_eval import BagError
    from flatservo_sim.bag_tools import record_published
    from flatservo_sim.evaluation import closest_approach
    from flatservo_sim.summary import format_summary

    out, tracks, counts = {"scenario": sc.name, "vehicles": {}}, {}, None
    for name, vsc, _ in sc.vehicles:
        try:
            m, _, ticks, bmeta = bag_metrics(bag, name, wall, pacing)
        except BagError as exc:
            print(f"run_graph.py: error: {exc}", file=sys.stderr)
            return 1
        counts = bmeta["topic_counts"]
        out["vehicles"][name] = m
        tracks[name] = (ticks["t"], ticks["state"])
        print(f"== vehicle {name} ==")
        print(format_summary(m, vsc.targets, diagnostics=False))
    d, t, pair = closest_approach(tracks)
    out["min_vehicle_distance_m"], out["min_vehicle_distance_t_s"], out["min_vehicle_distance_pair"] = d, t, list(pair)
    shortfall, published = bag_shortfall(run_dir, list(graph.procs), counts, streams=image_streams(args))
    record_published(bag, published)
    out["topic_counts"], out["bag_complete"] = counts, not shortfall
    out["plant_summary"] = graph.status("plant").get("summary")
    print(f"== vehicles ==\n  closest approach of the quadrotors [m]      {d:.2f} ({pair[0]}-{pair[1]} at t = {t:.2f} s)\n"
          f"  every published message in the bag          {'yes' if not shortfall else 'NO'}")
    report_end(args, bag, shortfall, out)
    return EXIT_INCOMPLETE_BAG if shortfall else 0


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    args.namespace = args.namespace or ""
    pacing = "realtime" if args.realtime else "lockstep"
    try:
        sc = load_scenario(args.scenario).with_target(args.target)
    except ScenarioError as exc:
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        return 2
    if sc.model != "dynamic":
        print(f"run_graph.py: error: {sc.name} is a kinematic scenario; the graph runs dynamic ones", file=sys.stderr)
        return 2
    if args.external_camera and not args.realtime:
        print("run_graph.py: error: --external-camera needs --realtime (in lockstep the plant steps when the detection of "
              "every frame slot of its camera is in; an outside camera is not on the plant's clock)", file=sys.stderr)
        return 2
    if args.external_camera and sc.vehicles:
        print(f"run_graph.py: error: --external-camera is for a single-vehicle graph ({sc.name} has {len(sc.vehicles)})",
              file=sys.stderr)
        return 2
    if sc.vehicles and args.namespace:
        print(f"run_graph.py: error: {sc.name} has {len(sc.vehicles)} vehicles, each under its own name; --namespace is "
              "for a single-vehicle graph", file=sys.stderr)
        return 2
    if (args.link_outage or args.link_rate) and not args.hosts:
        print("run_graph.py: error: --link-outage and --link-rate need --hosts onboard,ground", file=sys.stderr)
        return 2
    if args.link_outage and not args.realtime:
        print("run_graph.py: error: --link-outage needs --realtime (in lockstep every node waits for the ground's "
              "acknowledgements: an outage stops the graph, by design)", file=sys.stderr)
        return 2
    if args.hosts:
        from flatservo_common.netns import available

        if args.hosts.replace(" ", "") != "onboard,ground":
            print(f"run_graph.py: error: --hosts {args.hosts!r}: the layout is 'onboard,ground'", file=sys.stderr)
            return 2
        why = available()
        if why:
            print(f"run_graph.py: error: --hosts: {why}", file=sys.stderr)
            return 2
    try:
        args.link_outage = [outage_spec(s) for s in args.link_outage]
    except UsageError as exc:
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        return 2
    duration = args.duration or sc.duration
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    run_dir = (args.record.parent if args.record else ROOT / "runs" / stamp)
    if args.print_params:  # nothing starts, nothing is created: the parameter file of this run, to edit and pass back
        run_dir = Path("RUN_DIR")
    elif args.record:
        run_dir.mkdir(parents=True, exist_ok=True)
    else:  # runs/<time>, and -2, -3 ... for runs started within the same second (seen: two runs' logs mixed)
        for i in range(1, 1000):
            d = run_dir if i == 1 else run_dir.with_name(f"{stamp}-{i}")
            try:
                d.mkdir(parents=True)
                run_dir = d
                break
            except FileExistsError:
                continue
    bag = None if args.no_record else (args.record or run_dir / "bag")
    try:
        params, _ = node_params(args, sc, duration, pacing, run_dir, bag)
    except UsageError as exc:
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        return 2
    if args.print_params:
        from flatservo_common.params_file import dump_params

        print(dump_params(params, args.namespace), end="")
        return 0

    hosts = []  # the onboard/ground namespaces of the attempt that stands (--hosts)

    def env_for():
        lease = DomainLease(args.domain_id)
        if args.hosts:
            from flatservo_common.netns import TwoHosts

            for h in hosts:  # a retried start: the last attempt's pair goes first
                h.remove()
            hosts[:] = [TwoHosts(lease.domain_id).create()]
            if args.link_rate:
                hosts[0].set_rate(args.link_rate)
            two, base = hosts[0], ros_env(lease.domain_id)
            print(f"two hosts: onboard {two.ns['onboard']} ({two.addr['onboard']}), ground {two.ns['ground']} "
                  f"({two.addr['ground']}); ROS graph in domain {lease.domain_id}; to inspect it from the ground:\n"
                  f"  sudo ip netns exec {two.ns['ground']} env ROS_DOMAIN_ID={lease.domain_id} "
                  f"ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_STATIC_PEERS={two.addr['onboard']} "
                  f"RMW_IMPLEMENTATION=rmw_fastrtps_cpp ros2 topic echo {in_namespace(TARGET, args.namespace)}", flush=True)
            return lease, (lambda label: (two.prefix(host_of(label)), two.env(host_of(label), base)))
        print(f"ROS graph in domain {lease.domain_id}; to inspect it from another shell:\n"
              f"  export ROS_DOMAIN_ID={lease.domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
              f"RMW_IMPLEMENTATION=rmw_fastrtps_cpp\n  ros2 topic echo {in_namespace(TARGET, args.namespace)}", flush=True)
        return lease, ros_env(lease.domain_id)

    interrupted = []

    def on_signal(signum, _frame):
        interrupted.append(signum)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    wake_r, wake_w = os.pipe()  # a signal wakes the main loop's wait at once
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w)
    wall0 = time.monotonic()
    try:
        groups = vehicle_groups(sc) if sc.vehicles else PROCESS_LAYOUTS[layout_of(args)]
        lease, graph = connect(env_for, params, run_dir, bag, interrupted, groups, args.namespace)
    except StartError as exc:
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        for h in hosts:
            h.remove()
        return 1
    except RuntimeError as exc:  # DomainLease: no free domain; NetnsError: the namespaces could not be made
        print(f"run_graph.py: error: {exc}", file=sys.stderr)
        for h in hosts:
            h.remove()
        return 2
    rc = 0
    link = args.link_faults = LinkFaults(hosts[0] if hosts else None, args.link_outage)
    try:
        rc = supervise(graph, lease, args, duration, interrupted, wake_r, link)
    finally:
        signal.set_wakeup_fd(-1)
        for fd in (wake_r, wake_w):
            os.close(fd)
        # nodes deliver what they published (up to PUBLISH_TIMEOUT_S for a reader that is behind) when stopped;
        # after a failure (a node died: its readers' acks never come) the run is lost anyway: 15 s
        graph.stop([n for n in graph.procs if n != "recorder"], timeout=PUBLISH_TIMEOUT_S + 15.0 if rc == 0 or interrupted else 15.0)
        if "recorder" in graph.procs:  # last: it writes what it has queued, then closes the bag
            graph.stop(["recorder"], timeout=90.0)
        link.end()
        for h in hosts:  # the namespaces go, also after a failure or Ctrl-C
            h.remove()
        lease.release()
    if rc != 0 or bag is None:
        if bag is not None:
            print(f"bag: {bag}")
        return rc
    return evaluate_run(args, sc, duration, pacing, run_dir, bag, graph, time.monotonic() - wall0)


if __name__ == "__main__":
    sys.exit(main())
