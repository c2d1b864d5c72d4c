"""The end of a run: metrics from the bag and the nodes' own accounts, the bag's completeness, the
summary, figures and video."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from flatservo_common.graph_table import IMAGE_TOPICS, in_namespace
from flatservo_common.ros_exits import EXIT_INCOMPLETE_BAG, EXIT_INTRUSION

from .graph import bag_shortfall
from .params import image_streams


def evaluate_run(args, sc, duration: float, pacing: str, run_dir: Path, bag: Path, graph, wall: float) -> int:
    """The metrics from the bag (plus the nodes' own accounts), the completeness check, figures."""
    from flatservo_bags.bag_eval import BagError
    from flatservo_bags.tools import record_published
    from flatservo_experiments.summary import format_summary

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

        from flatservo_experiments.timing import frame_latencies

        try:
            timing = json.loads((run_dir / "timing.json").read_text())
        except (OSError, ValueError) as exc:
            print(f"run_graph.py: error: no plant timing file ({exc})", file=sys.stderr)
            return 1
        metrics.update(frame_latencies(timing, np.round(ticks["t"] * 1e9).astype(np.int64), ticks["t_meas"],
                                       np.round(frames["t"] * 1e9).astype(np.int64)))
    # each node's CPU at its exit: its process's, or in a container its callbacks' (ros_run.run_nodes);
    # per process: the whole process (what the machine spent), the nodes it held named by its label
    metrics["cpu_s_per_node"] = {n: st.get("cpu_s") for n, st in statuses.items()}
    metrics["cpu_s_per_process"] = {st.get("process", n): st.get("process_cpu_s", st.get("cpu_s")) for n, st in statuses.items()}
    kinds = {}  # CPU of the callbacks per message kind (topic), over every process
    for st in statuses.values():
        for k, v in (st.get("process_cpu_s_by_kind") or {}).items():
            kinds[k] = round(kinds.get(k, 0.0) + v, 3)
    metrics["cpu_s_per_message_kind"] = dict(sorted(kinds.items(), key=lambda kv: -kv[1]))
    metrics["plant_summary"] = plant_summary  # the plant's own account: wall, CPU, round trips or misses
    if plant_summary:  # the rotors' saturation is the plant's to know (the bag has the commands), as in-process
        metrics.setdefault("rotor_saturation_fraction", plant_summary["rotor_saturation"])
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
        from flatservo_bags.tools import stamp_gaps

        metrics["link_bytes"] = {h: {"tx": tx, "rx": rx} for h, (tx, rx) in link.bytes.items()}
        metrics["link_events"] = link.log
        metrics["bag_gaps"] = stamp_gaps(bag, min_gap_s=0.25)
    alarms = command_path(metrics, plant_summary, graph)
    print(format_summary(metrics, sc.targets))
    report_end(args, bag, shortfall, metrics)
    for line in alarms:
        print(f"run_graph.py: {line}", file=sys.stderr)
    if args.plots:
        from flatservo_experiments.plots import write_figures

        for f in write_figures(frames, ticks, bmeta, args.plots):
            print(f"figure: {f}")
    if args.video:
        from flatservo_experiments.video import VideoError, write_video

        try:
            r = write_video(bag, args.video)
        except VideoError as exc:
            print(f"run_graph.py: error: {exc}", file=sys.stderr)
            return 1
        print(f"video: {r['file']} ({r['frames']} frames, {r['codec']})")
    if alarms:
        return EXIT_INTRUSION
    return EXIT_INCOMPLETE_BAG if shortfall else 0


def command_path(metrics: dict, plant_summary: dict | None, graph) -> list[str]:
    """The plant's account of the command path into `metrics` (command_intrusions, refused_commands, commands,
    failsafe, dead nodes) -> the alarms that make the run exit 5 (an intrusion, a forged or replayed sample, the
    failsafe), each a line naming what happened."""
    ps = plant_summary or {}
    intrusions = ps.get("command_intrusions") or []
    cmds = ps.get("commands") or {}
    per_vehicle = cmds if cmds and "accepted" not in cmds else {"": cmds}
    metrics.update(command_intrusions=intrusions, refused_commands=ps.get("refused_commands", 0), commands=cmds,
                   failsafe=ps.get("failsafe"))
    dead = getattr(graph, "died", {}) if graph is not None else {}
    if dead:
        metrics["nodes_died"] = dead
    alarms = []
    for i in intrusions:  # the plant's command guard (flatservo_sim.command_guard)
        host = {True: "the plant's host", False: "another host", None: "host unknown"}[i.get("same_host_as_plant")]
        alarms.append(f"INTRUSION: node '{i['namespace'].rstrip('/')}/{i['node']}' (GID {i['gid']}, host id {i['host_id']}: "
                      f"{host}) writes /controller/command (seen from step {i['first_seen_step']})"
                      + (f"; {i['note']}" if i.get("note") else ""))
    for name, c in per_vehicle.items():
        bad = {k: c.get(k, 0) for k in ("forged", "replay", "duplicate") if c.get(k)}
        if bad:
            alarms.append(f"INTRUSION{' ' + name if name else ''}: the plant refused "
                          + ", ".join(f"{n} {k}" for k, n in bad.items()) + " command sample(s) (not this run's "
                          f"controller's; {c.get('accepted', 0)} of the controller's applied, "
                          f"{c.get('controller_refused', 0)} of them refused)")
        fs = c.get("failsafe")
        if fs:
            alarms.append(f"FAILSAFE{' ' + name if name else ''}: {fs['reason']}; engaged at t = {fs['engaged_t_s']:g} s, "
                          f"{fs['phase']}" + (f" at t = {fs['landed_t_s']:g} s" if fs.get("landed_t_s") is not None else ""))
    for n, why in dead.items():
        alarms.append(f"node '{n}' died during the flight ({why}); the plant flew its failsafe")
    return alarms


LACKING_WITHOUT_BAG = ("frames", "fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "visible_fraction",
                       "time_lost_s", "losses", "wrong_target_frames", "latency_ms_median", "latency_ms_p99")
"""What a run without a bag cannot say: the image-side and tracking figures come from the recorded streams."""


def evaluate_unrecorded(args, sc, duration: float, pacing: str, graph, wall: float) -> int:
    """--no-record: the summary from what the nodes measured themselves (the plant's flight envelope, rotors,
    command path and timing), with the figures it lacks named; --summary-json written; exit 5 on an alarm."""
    statuses = {n: graph.status(n) for n in graph.procs}
    ps = statuses.get("plant", {}).get("summary")
    if not ps:
        print("run_graph.py: error: the plant left no summary (its status file)", file=sys.stderr)
        return 1
    m = {"scenario": sc.name, "controller": args.controller, "duration_s": duration,
         "measurement": f"graph (no bag: the nodes' own accounts, {pacing})", "wall_s": wall,
         "flight_wall_s": ps.get("flight_wall_s"), "flown_s": ps.get("flown_s"),
         "rotor_saturation_fraction": ps.get("rotor_saturation"), **(ps.get("envelope") or {}),
         "figures_lacking": list(LACKING_WITHOUT_BAG), "plant_summary": ps,
         "cpu_s_per_node": {n: st.get("cpu_s") for n, st in statuses.items()}}
    if ps.get("envelope_per_vehicle"):
        m["envelope_per_vehicle"] = ps["envelope_per_vehicle"]
    for k in ("deadline_misses", "overruns", "round_trip_ms"):
        if k in ps:
            m[k] = ps[k]
    from flatservo_experiments.evaluation import safety_violations

    m["safety_violations"] = safety_violations(m)
    alarms = command_path(m, ps, graph)
    print(f"{sc.name} / {args.controller}: {ps.get('flown_s', duration):g} s flown of {duration:g} ({m['measurement']})")
    for k in ("max_tilt_deg", "min_altitude_m", "max_altitude_m", "max_speed_mps", "rotor_saturation_fraction"):
        if m.get(k) is not None:
            print(f"  {k:<32s} {m[k]:.4g}")
    print(f"  safety envelope                  {'inside' if not m['safety_violations'] else '; '.join(m['safety_violations'])}")
    print(f"  not measured without a bag       {', '.join(LACKING_WITHOUT_BAG)} (--record)")
    if args.summary_json:
        args.summary_json.parent.mkdir(parents=True, exist_ok=True)
        args.summary_json.write_text(json.dumps(m, indent=2) + "\n")
    for line in alarms:
        print(f"run_graph.py: {line}", file=sys.stderr)
    return EXIT_INTRUSION if alarms else 0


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
    from flatservo_bags.bag_eval import read_run
    from flatservo_experiments.evaluation import evaluate

    frames, ticks, bmeta = read_run(bag, namespace=namespace)
    bmeta["wall_s"] = wall
    metrics = evaluate(frames, ticks, bmeta)
    metrics["measurement"] = f"graph (render+detect, {pacing})"
    return metrics, frames, ticks, bmeta


def evaluate_vehicles(args, sc, pacing: str, run_dir: Path, bag: Path, graph, wall: float) -> int:
    """A multi-vehicle run: each vehicle's metrics from its namespace in the bag, the quadrotors' closest
    approach, the completeness check over every vehicle's topics."""
    from flatservo_bags.bag_eval import BagError
    from flatservo_bags.tools import record_published
    from flatservo_experiments.evaluation import closest_approach
    from flatservo_experiments.summary import format_summary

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
    for name, sat in ((out["plant_summary"] or {}).get("rotor_saturation_per_vehicle") or {}).items():
        if name in out["vehicles"]:  # (the plant's own account, as for one vehicle)
            out["vehicles"][name].setdefault("rotor_saturation_fraction", sat)
    alarms = command_path(out, out["plant_summary"], graph)
    print(f"== vehicles ==\n  closest approach of the quadrotors [m]      {d:.2f} ({pair[0]}-{pair[1]} at t = {t:.2f} s)\n"
          f"  every published message in the bag          {'yes' if not shortfall else 'NO'}")
    report_end(args, bag, shortfall, out)
    for line in alarms:
        print(f"run_graph.py: {line}", file=sys.stderr)
    if alarms:
        return EXIT_INTRUSION
    return EXIT_INCOMPLETE_BAG if shortfall else 0
