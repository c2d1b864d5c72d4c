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
named with the shortfall); 5 the command path was attacked or lost: a writer of /controller/command that is
not the controller (named), command samples the plant refused as not signed by this run's controller, or the
plant's failsafe (its controller's commands stopped: it held, then landed; the reason named); 128 + N stopped
by signal N. Every outcome goes to --summary-json, with or without a bag.
"""
from __future__ import annotations

import argparse
import datetime
import os
import signal
import sys
import time
from pathlib import Path

from flatservo_common.graph_table import TARGET, in_namespace
from flatservo_common.ros_domain import DomainLease
from flatservo_common.ros_process import ros_env
from flatservo_common.world.scenario import ScenarioError, load_scenario
from flatservo_control.modes import DEFAULT_MODE, MODES
from flatservo_vision.identity import DETECTOR_MODES

from .arguments import add_progress_options, domain_id, nonneg, positive as _positive, ros_namespace
from .graph import PUBLISH_TIMEOUT_S, StartError, connect
from .layouts import PROCESS_LAYOUTS, host_of, process_groups
from .params import UsageError, node_params
from .report import evaluate_run, evaluate_unrecorded
from .supervise import LinkFaults, outage_spec, supervise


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
    rec.add_argument("--no-record", action="store_true",
                     help="record nothing: the summary then holds what the nodes measured themselves (the flight "
                          "envelope, rotors, command path, timing) and names the figures it lacks")
    p.add_argument("--image-transport", choices=("raw", "compressed"), default="raw",
                   help="the images the detector takes: raw (sensor_msgs/Image over shared memory) or compressed "
                        "(JPEG sensor_msgs/CompressedImage on /camera/image_raw/compressed, quality camera.jpeg_quality) "
                        "(default: %(default)s)")
    p.add_argument("--record-raw", action="store_true",
                   help="record the raw image stream too (~27 MB/s at 640x480 rgb8; by default the bag holds the "
                        "compressed images only)")
    p.add_argument("--hosts", default=None, metavar="onboard,ground",
                   help="two hosts on this machine (root: network namespaces joined by a veth pair, flatservo_bringup.hosts): "
                        "plant, camera, detector, ibvs and controller onboard, the recorder on the ground, discovery by "
                        "static peers across the link (README 'Onboard and ground')")
    p.add_argument("--link-outage", action="append", default=[], metavar="START:SECONDS",
                   help="with --hosts: take the link down at sim time START for SECONDS (repeatable)")
    p.add_argument("--link-rate", default=None, metavar="RATE",
                   help="with --hosts: cap the link (tc tbf), e.g. 20mbit")
    p.add_argument("--ground-image-hz", type=_positive, default=5.0, metavar="HZ",
                   help="with --hosts: the JPEG images for the ground, at most this rate (every Nth camera frame; the "
                        "detector onboard still gets every frame); 30: all (default: %(default)s)")
    p.add_argument("--identity", choices=DETECTOR_MODES, default="lock",
                   help="how the detector chooses the target's blob, look-alikes in view or not -- lock (the identity lock; "
                        "default), single (the one-car detector, no identity) or a rival to compare it with: nearest (no "
                        "gate) or largest (the largest blob) (default: %(default)s)")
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


def main(argv=None, runs: Path = Path("runs")) -> int:
    """run_graph.py: -> the exit status. `runs`: where a run without --record keeps its directory (runs/<time>)."""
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
        from flatservo_bringup.hosts import available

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
    run_dir = args.record.parent if args.record else runs / stamp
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
            from flatservo_bringup.hosts import TwoHosts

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
        groups = process_groups(args, sc)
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
    if rc != 0:
        if bag is not None:
            print(f"bag: {bag}")
        return rc
    if bag is None:  # --no-record: what the nodes measured themselves, and which figures that lacks
        return evaluate_unrecorded(args, sc, duration, pacing, graph, time.monotonic() - wall0)
    return evaluate_run(args, sc, duration, pacing, run_dir, bag, graph, time.monotonic() - wall0)
