#!/usr/bin/env python3
"""The one benchmark entry point: prints figures and records them in docs/benchmarks.md.

    python3 scripts/bench.py core [--json FILE] [--no-write]

Suites: core (in-process paper-4.2 real-time factor), vision (render/detect time and accuracy),
transport (image latency between two processes), graph (the full node graph: lockstep, lockstep with a
40 ms image latency, --realtime; ~10 min).
"""
import argparse
import datetime
import json
import os
import platform
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

BENCH_DOC = ROOT / "docs" / "benchmarks.md"


def suite_core(args):
    """Real-time factor of the full in-process paper-4.2 run (improved, no wind, 200 s)."""
    from flatservo_sim.evaluation import evaluate
    from flatservo_common.scenario import load_scenario
    from flatservo_sim.simulator import SimConfig, run

    results = {}
    for label, mode, wind in (("improved", "improved", None), ("paper", "paper", None), ("improved_wind5", "improved", 5.0)):
        sc = load_scenario("paper-4.2")
        if wind:
            sc = sc.with_wind(wind)
        log = run(sc, SimConfig(mode=mode))
        m = evaluate(log.frames, log.ticks, log.meta)
        results[label] = {"wall_s": round(m["wall_s"], 3), "realtime_factor": round(m["realtime_factor"], 1)}
        print(f"  paper-4.2 {label:15s} 200 s simulated in {m['wall_s']:.2f} s wall -> {m['realtime_factor']:.1f}x real time")
    figures = {"realtime_factor": results["improved"]["realtime_factor"], "wall_s": results["improved"]["wall_s"],
               "runs": results, "target_realtime_factor": 50}
    table = ["| run (paper-4.2, 200 s, plant 1 kHz, control 200 Hz, camera 30 Hz) | wall [s] | real-time factor |",
             "|---|---|---|"]
    table += [f"| {k} | {v['wall_s']} | {v['realtime_factor']}x |" for k, v in results.items()]
    return figures, "\n".join(table) + "\n\nTarget: >= 50x for the improved run (JSON key `realtime_factor`).\n"


def suite_vision(args):
    """Render and detect timings (median over >= 300 frames, 640x480) and accuracy (1000 views)."""
    from flatservo_vision.accuracy import measure
    from flatservo_vision.detector import HoodDetector
    from flatservo_vision.scene import RenderParams, SceneRenderer

    r = SceneRenderer(params=RenderParams(seed=0))
    measure(r, HoodDetector(), 20, seed=99)  # warm-up (caches, first allocations)
    m = measure(r, HoodDetector(), 1000, seed=1)
    noisy = measure(SceneRenderer(params=RenderParams(seed=0, noise_sigma=8.0)), HoodDetector(), 300, seed=2)
    figures = {"render_ms_median": round(m["render_ms_median"], 3), "detect_ms_median": round(m["detect_ms_median"], 3),
               "accuracy_median_px": round(m["median_px"], 4), "accuracy_max_px": round(m["max_px"], 4),
               "frames": m["n"], "noise8_accuracy_median_px": round(noisy["median_px"], 4),
               "noise8_accuracy_max_px": round(noisy["max_px"], 4), "noise8_render_ms_median": round(noisy["render_ms_median"], 3)}
    print(f"  render {figures['render_ms_median']} ms, detect {figures['detect_ms_median']} ms (median, {m['n']} frames)")
    print(f"  accuracy median {figures['accuracy_median_px']} px, max {figures['accuracy_max_px']} px; "
          f"with noise sigma 8: median {figures['noise8_accuracy_median_px']} px, max {figures['noise8_accuracy_max_px']} px")
    body = ("| figure | value | target |\n|---|---|---|\n"
            f"| render, 640x480 rgb8 (median of {m['n']}) | {figures['render_ms_median']} ms | <= 2 ms |\n"
            f"| detect (median of {m['n']}) | {figures['detect_ms_median']} ms | <= 1 ms |\n"
            f"| centroid vs exact projection of P, median / max ({m['n']} random unoccluded views, noise off) | "
            f"{figures['accuracy_median_px']} / {figures['accuracy_max_px']} px | <= 0.3 / 1.5 px |\n"
            f"| same, pixel noise sigma = 8 (300 views) | {figures['noise8_accuracy_median_px']} / "
            f"{figures['noise8_accuracy_max_px']} px | report |\n"
            f"| render with noise (median) | {figures['noise8_render_ms_median']} ms | - |\n")
    return figures, body


def suite_transport(args):
    """640x480 rgb8 between two processes at 30 Hz for 30 s: with our SHM profile and without."""
    import subprocess
    import tempfile

    from flatservo_common.ros_common import DomainLease, ros_env

    results = {}
    tuned = ("FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_FASTRTPS_PUBLICATION_MODE", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")
    for label, shm in (("flatservo_defaults", True), ("fastdds_default", False)):
        with DomainLease() as lease, tempfile.TemporaryDirectory() as tmp:
            env = ros_env(lease.domain_id)
            if not shm:  # plain Fast DDS: no profile, asynchronous publication, default malloc
                env = {k: v for k, v in env.items() if k not in tuned}
            out = f"{tmp}/sub.json"
            mod = [sys.executable, "-m", "flatservo_vision.ros_transport_probe"]
            flag = [] if shm else ["--plain"]
            sub = subprocess.Popen(mod + ["sub", "--expect", "900", "--seconds", "30", "--out", out] + flag, env=env)
            pub = subprocess.run(mod + ["pub", "--rate", "30", "--seconds", "30"] + flag, env=env, capture_output=True, text=True,
                                 timeout=180)
            sub.wait(timeout=180)
            sent = json.loads(pub.stdout.strip().splitlines()[-1])["frames_sent"]
            r = json.loads(Path(out).read_text())
            results[label] = {"frames_sent": sent, "frames_lost": sent - r["frames_received"],
                              "latency_ms_median": round(r["latency_ms_median"], 3), "latency_ms_p99": round(r["latency_ms_p99"], 3),
                              "latency_ms_max": round(r["latency_ms_max"], 3)}
            print(f"  {label:16s} {results[label]}")
    figures = dict(results["flatservo_defaults"])
    figures["fastdds_default"] = results["fastdds_default"]
    body = ("| transport (640x480 rgb8, 30 Hz, 30 s, reliable keep-all) | median | p99 | max | sent | lost |\n|---|---|---|---|---|---|\n"
            + "".join(f"| {k} | {v['latency_ms_median']} ms | {v['latency_ms_p99']} ms | {v['latency_ms_max']} ms | "
                      f"{v['frames_sent']} | {v['frames_lost']} |\n" for k, v in results.items())
            + "\nTarget: median <= 3 ms and no frame lost with flatservo's defaults, which every node applies "
              "(`flatservo_common.ros_common`): the Fast DDS profile with a 64 MiB shared-memory segment "
              "(`src/flatservo_common/flatservo_common/config/fastdds_shm.xml`), synchronous publication, glibc "
              "malloc thresholds that keep image buffers on the heap, and pre-serialised images "
              "(`image_cdr.py`). `fastdds_default`: none of the first three.\n"
              "\nMeasured along the way (this machine, medians): default Fast DDS 15 ms; + SHM profile 3.7-4.3 ms; "
              "+ synchronous publication -1.4 ms (A/B, 2 x 600 frames); + malloc thresholds 2.9 ms vs 4.1 ms (A/B, 450 frames). "
              "Floor: a 64x48 image takes 1.3 ms between the same two processes.\n")
    return figures, body


def _graph_run(tmp: Path, name: str, *extra):
    import subprocess

    out = tmp / f"{name}.json"
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--duration", "200", "--quiet",
                        "--record", str(tmp / name / "bag"), "--summary-json", str(out), *extra], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"run_graph {' '.join(extra)} failed ({r.returncode}):\n{r.stderr[-3000:]}")
    m = json.loads(out.read_text())
    m["plant_done"] = m.get("plant_summary") or ""
    print(f"  {name}: wall {m['wall_s']:.1f} s, flight {m.get('flight_wall_s')} s; {m['plant_done']}", flush=True)
    return m


def platform_jitter(seconds: float = 20.0, rate: int = 200) -> dict:
    """A bare Python loop sleeping to 200 Hz deadlines (no ROS, nothing else running): how often
    the machine itself wakes it more than one period late."""
    import time

    import numpy as np

    late, t0 = [], time.monotonic()
    for k in range(1, int(seconds * rate) + 1):
        target = t0 + k / rate
        while (now := time.monotonic()) < target:
            time.sleep(max(0.0, target - now - 2e-4))
        late.append((time.monotonic() - target) * 1e3)
    a = np.asarray(late)
    return {"ticks": len(a), "late_over_5ms": int((a > 1000 / rate).sum()), "lateness_ms_p99": round(float(np.percentile(a, 99)), 2),
            "lateness_ms_max": round(float(a.max()), 2)}


def graph_notes(f) -> str:
    """What the figures say, from the measured figures: how the speed was reached, or why not."""
    cpu = f.get("cpu_s_total") or sum(v for v in f["cpu_s_per_process"].values() if v)
    cores = os.cpu_count() or 1
    j = f["platform_jitter"]
    late = 100 * j["late_over_5ms"] / j["ticks"]
    miss = 100 * f["deadline_misses"] / f["steps"]
    out = (f"\nLockstep: {cpu:.0f} CPU-s for 200 s of flight on {cores} cores (so at most {cores * 200 / cpu:.2f}x "
           "at this cost). Where it went before and what took it away (issue 10): every message between processes "
           "wakes a thread in the receiving one, and a wake-up costs ~50-100 us of CPU on this platform (measured: an "
           "Odometry/AccelStamped ping-pong took ~500 us of CPU per round trip between two processes, ~250 in each; "
           "164 us between two nodes of one process, 73 us with raw takes) -- so the five nodes of the 200 Hz loop run "
           "composed in one process (`--processes`, flatservo_common.container), the recorder in its own; the 200 Hz "
           "messages are hand-encoded CDR (flatservo_common.msg_cdr) instead of rclpy's generic conversion; the "
           "ground texture is pre-wrapped (no BORDER_WRAP in the warp); the bag's chunks are lz4; in a process, a "
           "publish is taken by the readers of that process straight away, without a wait-set wake-up "
           "(flatservo_common.ros_executor.HOT_PASSES).\n")
    if miss > 100 * j["late_over_5ms"] / j["ticks"] + 1 or (f["latency_ms_median"] or 1e9) > 10:
        out += (f"\nRealtime: {miss:.1f} % of the steps missed (platform: a bare 200 Hz loop late on {late:.1f} % of its ticks); "
                "the latency is render + image transport + detection + the wait for the next control step.\n")
    else:
        out += (f"\nRealtime (`--processes split`, the default with --realtime: rendering never holds up a control step): "
                f"{miss:.2f} % of the steps missed; the references after a frame's pose wait up to 1 ms for its "
                "detection (ibvs `hold_max_s`), so it reaches the next command; the recorder runs at nice 19.\n")
    return out


def suite_graph(args):
    """The full 200 s paper-4.2 graph with rendering, detection and recording (640x480 / 30 Hz):
    lockstep (default latency), lockstep with an 8-step (40 ms) image latency, and --realtime."""
    import tempfile

    def machine_speed() -> float:
        """The in-process core's real-time factor on 60 s of paper-4.2 right now: this machine's speed
        varies by +-25 % from one quarter of an hour to the next (the same graph run: 4.29x at 13:18,
        3.32x at 13:34), so the graph's figures come with it (bench core: 61x on a quick moment)."""
        from flatservo_common.scenario import load_scenario
        from flatservo_sim.evaluation import evaluate
        from flatservo_sim.simulator import SimConfig, run

        log = run(load_scenario("paper-4.2"), SimConfig(mode="improved", duration=60.0))
        return round(evaluate(log.frames, log.ticks, log.meta)["realtime_factor"], 1)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        speed_before = machine_speed()
        lock = _graph_run(tmp, "lockstep")
        speed_after = machine_speed()
        lock8 = _graph_run(tmp, "lockstep-latency8", "--latency-steps", "8")
        rt = _graph_run(tmp, "realtime", "--realtime")
    jitter = platform_jitter()
    print(f"  platform: {jitter}")
    r3 = lambda v: None if v is None else round(v, 3)  # noqa: E731
    figures = {"realtime_factor": r3(lock["realtime_factor"]), "wall_s": round(lock["wall_s"], 1),
               "flight_realtime_factor": r3(lock.get("flight_realtime_factor")), "flight_wall_s": lock.get("flight_wall_s"),
               "cpu_s_per_node": lock["cpu_s_per_node"], "cpu_s_per_process": lock["cpu_s_per_process"],
               "cpu_s_per_message_kind": lock["cpu_s_per_message_kind"],
               "cpu_s_total": round(sum(v for v in lock["cpu_s_per_process"].values() if v), 1),
               "latency8_realtime_factor": r3(lock8["realtime_factor"]),
               "latency8_flight_realtime_factor": r3(lock8.get("flight_realtime_factor")),
               "latency_ms_median": r3(rt["latency_ms_median"]), "latency_ms_p99": r3(rt["latency_ms_p99"]),
               "deadline_misses": rt["deadline_misses"], "plant_overruns": rt["plant_overruns"], "steps": rt["steps"],
               "realtime_frames_never_used": rt["frames_never_used"], "realtime_cpu_s_per_node": rt["cpu_s_per_node"],
               "pixel_rms_px": r3(lock["pixel_rms_px"]), "fov_fraction": lock["fov_fraction"],
               "latency8_pixel_rms_px": r3(lock8["pixel_rms_px"]), "realtime_pixel_rms_px": r3(rt["pixel_rms_px"]),
               "realtime_fov_fraction": rt["fov_fraction"], "platform_jitter": jitter,
               "core_realtime_factor_before_after": [speed_before, speed_after],
               "lockstep_plant": lock["plant_done"]}
    body = ("| figure | value | target |\n|---|---|---|\n"
            f"| lockstep wall time, 200 s paper-4.2 (render + detect + record, 640x480 / 30 Hz), whole run | {figures['wall_s']} s | - |\n"
            f"| real-time factor, whole run (start-up and bag closing included) | {figures['realtime_factor']}x | >= 4x, goal 5x "
            f"({met(figures['realtime_factor'] >= 4)}) |\n"
            f"| total CPU, all processes | {figures['cpu_s_total']} s | <= 90 s ({met(figures['cpu_s_total'] <= 90)}) |\n"
            f"| real-time factor, flight alone ({figures['flight_wall_s']} s) | {figures['flight_realtime_factor']}x | - |\n"
            + "".join(f"| CPU, process {n.replace(',', ', ')} | {v} s | - |\n" for n, v in figures["cpu_s_per_process"].items())
            + "".join(f"| CPU, node {n} (its callbacks) | {v} s | - |\n" for n, v in figures["cpu_s_per_node"].items())
            + "".join(f"| CPU, callbacks taking `{k}` | {v} s | - |\n" for k, v in figures["cpu_s_per_message_kind"].items())
            + f"| lockstep, `--latency-steps 8` (40 ms image latency): real-time factor whole / flight | "
            f"{figures['latency8_realtime_factor']}x / {figures['latency8_flight_realtime_factor']}x | - |\n"
            f"| `--realtime` end-to-end latency (pose stamp -> first command using the frame) median / p99 | "
            f"{figures['latency_ms_median']} ms / {figures['latency_ms_p99']} ms | "
            f"median <= 10 ms ({met(figures['latency_ms_median'] <= 10)}) |\n"
            f"| `--realtime` deadline misses (command not back before the next 5 ms step) | "
            f"{figures['deadline_misses']} of {figures['steps']}"
            f" (+ {figures['plant_overruns']} plant overruns) | <= platform late ticks + 1 pp "
            f"({met(100 * figures['deadline_misses'] / figures['steps'] <= 100 * jitter['late_over_5ms'] / jitter['ticks'] + 1)}) |\n"
            f"| machine speed: the in-process core on 60 s of paper-4.2, just before / after the lockstep run | "
            f"{speed_before}x / {speed_after}x | - |\n"
            f"| platform: bare Python 200 Hz sleep loop, ticks > 5 ms late | {jitter['late_over_5ms']} of {jitter['ticks']} "
            f"(p99 {jitter['lateness_ms_p99']} ms, max {jitter['lateness_ms_max']} ms) | - |\n"
            f"\nTracking: lockstep fov_fraction {figures['fov_fraction']}, pixel RMS {figures['pixel_rms_px']} px; "
            f"latency 8: {figures['latency8_pixel_rms_px']} px; realtime: fov {figures['realtime_fov_fraction']}, "
            f"{figures['realtime_pixel_rms_px']} px. Lockstep plant: {figures['lockstep_plant']}.\n"
            f"\n`--realtime` CPU per node: {figures['realtime_cpu_s_per_node']}; frames whose detection was never used: "
            f"{figures['realtime_frames_never_used']}.\n" + graph_notes(figures))
    return figures, body


def met(ok: bool) -> str:
    """The target column's verdict, from the measured figure."""
    return "met" if ok else "**not met**"


def suite_startup(args):
    """The full graph (plant, camera, detector, ibvs, controller, recorder) started `--starts` times
    back to back, 2 s flights, recording: how many starts failed (non-zero exit or a bag that is not
    complete from t = 0), and how many needed run_graph's retry in a fresh domain."""
    import subprocess
    import tempfile
    import time

    from flatservo_common.graph_table import COMMAND, IMAGE, QUAD_ODOM

    n, results = args.starts, []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(n):
            d = Path(tmp) / str(i)
            t0 = time.monotonic()
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario",
                                str(ROOT / "tests" / "data" / "graph-short.yaml"), "--duration", "2", "--quiet",
                                "--record", str(d / "bag"), "--summary-json", str(d / "m.json")], capture_output=True, text=True)
            wall = time.monotonic() - t0
            attempt = json.loads((d / "graph.json").read_text()).get("attempt") if (d / "graph.json").exists() else None
            ok = r.returncode == 0
            why = ""
            if ok:
                c = json.loads((d / "m.json").read_text())["topic_counts"]
                ok = c.get(QUAD_ODOM) == c.get(COMMAND) == 401 and c.get(IMAGE) == 61
                why = "" if ok else f"counts {c}"
            else:
                why = f"exit {r.returncode}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ''}"
            results.append({"start": i, "ok": ok, "attempts": attempt, "wall_s": round(wall, 2), "why": why})
            print(f"  start {i + 1:2d}/{n}: {'ok' if ok else 'FAILED'}, attempts {attempt}, {wall:.1f} s {why}", flush=True)
    import numpy as np

    walls = np.array([r["wall_s"] for r in results])
    failures = [r for r in results if not r["ok"]]
    retried = [r for r in results if (r["attempts"] or 1) > 1]
    figures = {"starts": n, "failures": len(failures), "retried": len(retried), "wall_s_median": round(float(np.median(walls)), 2),
               "wall_s_max": round(float(walls.max()), 2), "failed": failures, "retried_starts": retried}
    body = ("| figure | value | target |\n|---|---|---|\n"
            f"| starts of the full graph (6 nodes, 2 processes, 2 s flight, recording), back to back | {n} | 30 |\n"
            f"| failed starts (non-zero exit, or a bag without every message from t = 0) | {len(failures)} | "
            f"0 ({met(not failures and n >= 30)}) |\n"
            f"| starts that needed run_graph's retry in a fresh domain (a pair Fast DDS never matched) | {len(retried)} | report |\n"
            f"| wall per run (start-up + 2 s flight + bag closing), median / max | {figures['wall_s_median']} s / "
            f"{figures['wall_s_max']} s | - |\n")
    if failures:
        body += "\nFailures: " + "; ".join(f"start {r['start']}: {r['why']}" for r in failures) + "\n"
    return figures, body


def suite_profile(args):
    """py-spy on every node of a running lockstep graph (paper-4.2, 640x480 / 30 Hz, recording): for
    `--profile-s` wall seconds once the flight has begun, 50 samples/s each (non-blocking); the
    functions with the most samples per node, by own time and inclusive."""
    import collections
    import shutil
    import subprocess
    import tempfile
    import time

    spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    secs = args.profile_s
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--duration", str(int(secs * 2 + 40)),
                                "--quiet", "--record", str(tmp / "bag")], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        from flatservo_common.ros_common import read_status

        end = time.monotonic() + 180
        while read_status(tmp / "status-plant.json").get("t", 0) < 5.0:  # the flight has begun
            if time.monotonic() > end:
                raise SystemExit("the graph did not reach t = 5 s of flight within 180 s")
            try:  # block on run_graph's exit (a failure) between looks at the plant's status
                run.wait(timeout=0.2)
            except subprocess.TimeoutExpired:
                continue
            raise SystemExit(f"run_graph exited {run.returncode} before the flight began: {run.stderr.read()}")
        by_pid = {}
        for n, pid in json.loads((tmp / "graph.json").read_text())["pids"].items():  # nodes of a container share a pid
            by_pid.setdefault(pid, []).append(n)
        pids = {"+".join(ns): pid for pid, ns in by_pid.items()}
        spies = {n: subprocess.Popen([spy, "record", "--nonblocking", "-r", "50", "-d", str(int(secs)), "-f", "raw",
                                      "-o", str(tmp / f"{n}.txt"), "-p", str(pid)],
                                     stdout=open(tmp / f"{n}.spy.log", "w"), stderr=subprocess.STDOUT)
                 for n, pid in pids.items()}
        for sp in spies.values():
            sp.wait()
        run.wait()
        figures, rows = {}, []
        for n in pids:
            if not (tmp / f"{n}.txt").exists():
                raise SystemExit(f"py-spy on {n} wrote nothing:\n{(tmp / f'{n}.spy.log').read_text()}")
            own, incl, total = collections.Counter(), collections.Counter(), 0
            for line in (tmp / f"{n}.txt").read_text().splitlines():
                stack, _, cnt = line.rpartition(" ")
                frames, cnt = stack.split(";"), int(cnt)
                total += cnt
                own[frames[-1]] += cnt
                for fr in set(frames):
                    incl[fr] += cnt
            short = lambda fr: fr.split(" (")[0] + " (" + fr.split(" (")[1].split("/")[-1] if " (" in fr else fr  # noqa: E731
            top = [(short(fr), round(100 * c / total, 1)) for fr, c in own.most_common(4)]
            figures[n] = {"samples": total, "cpu_fraction": round(total / (50 * secs), 2), "own": top}
            rows.append(f"| {n} | {total / (50 * secs):.0%} | " + "; ".join(f"{fr} {pc} %" for fr, pc in top) + " |")
    body = (f"py-spy 0.4, {secs:g} s of a lockstep flight, 50 samples/s per node (non-blocking); a sample is a moment "
            "the process was running. `publisher.py:70` / `ros_executor.py:99` are rclpy's C calls into rcl / Fast DDS "
            "(publish: conversion + a reliable write to every reader; wait: the wait set), so that is transport, not Python.\n\n"
            "| node | busy | most samples, own time |\n|---|---|---|\n" + "\n".join(rows) + "\n")
    return figures, body


def suite_sweep(args):
    """sweep.py on this machine: --sweep-runs runs of paper-4.2 improved (200 s each, wind uniform 0-10 m/s)
    on a LocalCluster with one worker per core; serial reference: --serial-runs of the same points (spread
    over the sweep) one after the other in this process. Speed-up = serial wall per run / sweep wall per run."""
    import subprocess
    import tempfile
    import time

    from flatservo_sim.sweep import SweepSpec, parse_axis, points, run_point

    n, n_serial = args.sweep_runs, args.serial_runs
    spec = SweepSpec(["paper-4.2"], ["improved"], {"wind": parse_axis("wind", "0:10")}, runs=n, master_seed=1)
    pts = points(spec)
    t0 = time.perf_counter()
    sample = pts[:: max(1, n // n_serial)][:n_serial]  # spread over the sweep (its winds), not its first points
    serial = [run_point(p) for p in sample]
    serial_wall = time.perf_counter() - t0
    bad = [r for r in serial if r["status"] != "ok"]
    print(f"  serial: {n_serial} runs in {serial_wall:.1f} s ({serial_wall / n_serial:.2f} s/run)"
          + (f", {len(bad)} failed" if bad else ""))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "sweep.py"), "--scenario", "paper-4.2", "--controller", "improved",
                            "--runs", str(n), "--wind", "0:10", "--seed", "1", "--quiet", "--out", tmp], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"bench sweep: sweep.py failed ({r.returncode}): {r.stderr[-2000:]}")
        import pyarrow.parquet as pq

        rows = pq.read_table(Path(tmp) / "results.parquet").to_pylist()
    ok = sum(1 for x in rows if x["status"] == "ok")
    cpu = sum(x["run_cpu_s"] for x in rows)
    speedup = (serial_wall / n_serial) / (wall / n)
    workers = os.cpu_count() or 1
    print(f"  sweep: {n} runs in {wall:.1f} s on {workers} workers -> {3600 * n / wall:.0f} runs/hour, speed-up {speedup:.2f}x")
    figures = {"runs": n, "ok": ok, "wall_s": round(wall, 1), "runs_per_hour": round(3600 * n / wall), "workers": workers,
               "serial_runs": n_serial, "serial_s_per_run": round(serial_wall / n_serial, 3), "speedup": round(speedup, 2),
               "cpu_s_per_run": round(cpu / n, 3), "target_speedup": 1.8}
    met = "met" if speedup >= 1.8 else "**not met**"
    body = ("| figure | value | target |\n|---|---|---|\n"
            f"| sweep of {n} runs, paper-4.2 improved, 200 s each, wind uniform 0-10 m/s: wall (cluster start, tables incl.) "
            f"| {wall:.1f} s | - |\n"
            f"| runs per hour | {3600 * n / wall:.0f} | - |\n"
            f"| serial reference: {n_serial} of the points (every {max(1, n // n_serial)}th) one after another in one process "
            f"| {serial_wall / n_serial:.2f} s/run | - |\n"
            f"| speed-up over serial on {workers} workers | {speedup:.2f}x | >= 1.8x ({met}) |\n"
            f"| CPU per run (in the workers) | {cpu / n:.2f} s | - |\n"
            f"| rows ok | {ok} of {n} | all |\n")
    return figures, body


def suite_video(args):
    """bag.py video on a recorded run (--bag; default: records the default mission, 200 s): frames per
    second of the writer, and the peak memory of the process that streamed the bag."""
    import subprocess
    import tempfile
    import time

    with tempfile.TemporaryDirectory() as tmp:
        bag = args.bag
        if bag is None:
            bag = Path(tmp) / "bag"
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--quiet", "--record", str(bag)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"bench video: run_graph failed ({r.returncode}): {r.stderr[-2000:]}")
        size = sum(f.stat().st_size for f in Path(bag).glob("*.mcap"))
        results = {}
        for ext in (".webm", ".mp4"):
            out = Path(tmp) / f"run{ext}"
            code = ("import resource, time; from flatservo_sim.video import write_video; "
                    "t = time.perf_counter(); r = write_video(%r, %r); w = time.perf_counter() - t; "
                    "print(r['frames'], w, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)") % (str(bag), str(out))
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"bench video: {r.stderr[-2000:]}")
            frames, wall, rss = r.stdout.split()[-3:]
            results[ext] = {"frames": int(frames), "wall_s": round(float(wall), 1), "fps": round(int(frames) / float(wall), 1),
                            "peak_rss_mib": round(int(rss) / 1024), "file_mib": round(out.stat().st_size / 2**20, 1),
                            "process_s": round(time.perf_counter() - t0, 1)}
            print(f"  {ext}: {results[ext]}")
    figures = {"bag_mib": round(size / 2**20), "videos": results}
    body = (f"Bag: {'the default mission (200 s, recorded by the suite)' if args.bag is None else args.bag}, "
            f"{size / 2**20:.0f} MiB of MCAP; video 1280x560, 25 fps, 4x real time (`bag.py video` defaults).\n\n"
            "| container (codec) | frames | wall [s] | frames per second | peak memory [MiB] | file [MiB] |\n|---|---|---|---|---|---|\n")
    names = {".webm": "webm (VP9)", ".mp4": "mp4 (mp4v)"}
    for ext, v in results.items():
        body += f"| {names[ext]} | {v['frames']} | {v['wall_s']} | {v['fps']} | {v['peak_rss_mib']} | {v['file_mib']} |\n"
    body += "\nPeak memory is the whole process's (Python, numpy, OpenCV, rosbags); the bag is streamed, not loaded.\n"
    return figures, body


SUITES = {"video": suite_video, "sweep": suite_sweep, "startup": suite_startup, "profile": suite_profile, "core": suite_core,
          "vision": suite_vision,
          "transport": suite_transport, "graph": suite_graph}


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def record(suite: str, command: str, body: str) -> None:
    BENCH_DOC.parent.mkdir(parents=True, exist_ok=True)
    text = BENCH_DOC.read_text() if BENCH_DOC.exists() else (
        "# Benchmarks\n\nEach section is written by `scripts/bench.py SUITE`; rerun the command shown to reproduce.\n")
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    section = (f"<!-- bench:{suite} -->\n## {suite}\n\nCommand: `{command}`  \nMeasured: {stamp} on {machine()}\n\n"
               f"{body}<!-- /bench:{suite} -->")
    pat = re.compile(rf"<!-- bench:{suite} -->.*?<!-- /bench:{suite} -->", re.S)
    text = pat.sub(lambda _: section, text) if pat.search(text) else text.rstrip() + "\n\n" + section + "\n"
    BENCH_DOC.write_text(text)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suite", choices=sorted(SUITES), help="benchmark suite")
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the figures as JSON")
    p.add_argument("--no-write", action="store_true", help="do not update docs/benchmarks.md")
    p.add_argument("--starts", type=int, default=30, metavar="N", help="startup: how many graph starts (default %(default)s)")
    p.add_argument("--bag", type=Path, default=None, help="video: the bag to render (default: record the default mission)")
    p.add_argument("--sweep-runs", type=int, default=200, metavar="N", help="sweep: runs of the sweep (default %(default)s)")
    p.add_argument("--serial-runs", type=int, default=20, metavar="N", help="sweep: runs of the serial reference (default %(default)s)")
    p.add_argument("--profile-s", type=int, default=20, metavar="S", help="profile: wall seconds to sample (default: %(default)s)")
    args = p.parse_args(argv)
    print(f"bench {args.suite} on {machine()}")
    figures, body = SUITES[args.suite](args)
    print(json.dumps(figures, indent=2))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    if not args.no_write:
        record(args.suite, f"python3 scripts/bench.py {args.suite}", body)
        print(f"recorded in {BENCH_DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
