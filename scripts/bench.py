#!/usr/bin/env python3
"""The one benchmark entry point: prints figures, writes them as a measurement record
(docs/data/bench-SUITE.json: the figures, this command, UTC time, commit, machine and the machine's
speed beside any timing) and renders docs/benchmarks.md (and every other generated block) from the
records (scripts/records.py, scripts/docs_blocks.py).

    python3 scripts/bench.py core [--json FILE] [--no-write]

Suites: core (in-process paper-4.2 real-time factor), vision (render/detect time and accuracy),
transport (image latency between two processes, flatservo's transport defaults one at a time),
graph (the full node graph: lockstep, lockstep with a 40 ms image latency, --realtime; ~10 min),
startup (30 graph starts), profile (py-spy on each process of a running graph), sweep (200 runs on
this machine's cores), video (bag.py video on the default mission), tests (the suite on a fresh
clone: counts and times), command (what authenticated commands cost: per sample, and the graph side by
side with an earlier commit), hosts (onboard and ground on two network namespaces: one host, two hosts, a link
outage, a 20 mbit link; root; ~6 min).
"""
import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

from records import machine, machine_speed, make_record, render_all, save  # noqa: E402


CORE_DRIVER = """
import json, sys, time
from flatservo_common.world.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run
mode, seconds = sys.argv[1], float(sys.argv[2])
sc = load_scenario("paper-4.2")
t0, c0 = time.perf_counter(), time.process_time()
run(sc, SimConfig(mode=mode, duration=seconds))
t1 = time.perf_counter()
run(sc, SimConfig(mode=mode, duration=seconds))
print(json.dumps({"wall_s": t1 - t0, "cpu_s": time.process_time() - c0, "warm_s": time.perf_counter() - t1}))
"""
"""Two in-process runs in one fresh process, each timed around run() alone (imports excluded): the first (what
one `simulate.py` run pays: it includes loading the compiled kernels from their cache, or whatever else a first
run does) and the second, the same again (what each further run of a sweep worker pays). The same text for both
trees: it uses only what both commits have (load_scenario, SimConfig(mode, duration), run)."""


def _side_by_side_core(args, modes=("improved", "paper", "classic"), seconds=60.0, reps=4):
    """paper-4.2, `seconds` in-process per mode, the tree at --against and this one, each run in a fresh
    process, ABBA order (cancels a linear drift of the machine's speed), with the frozen probe before and after."""
    import statistics
    import subprocess
    import tempfile

    import machine_probe
    from bootstrap import PACKAGES

    out = {"against": args.against, "seconds": seconds, "reps": reps, "probe_before": machine_probe.probe()}
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), args.against], check=True,
                       capture_output=True)
        try:
            out["against_commit"] = subprocess.run(["git", "-C", str(wt), "rev-parse", "HEAD"], capture_output=True,
                                                   text=True, check=True).stdout.strip()
            sides = [(label, {**os.environ, "PYTHONPATH": os.pathsep.join(str(tree / "src" / p) for p in PACKAGES)})
                     for label, tree in (("before", wt), ("after", ROOT))]
            modes_out = {}
            for mode in modes:
                walls = {"before": [], "after": []}
                warms = {"before": [], "after": []}
                for rep in range(reps):
                    for label, env in (sides if rep % 2 == 0 else sides[::-1]):
                        r = subprocess.run([sys.executable, "-c", CORE_DRIVER, mode, str(seconds)], env=env,
                                           capture_output=True, text=True)
                        if r.returncode != 0:
                            raise SystemExit(f"core {label} {mode} failed ({r.returncode}):\n{r.stderr[-3000:]}")
                        got = json.loads(r.stdout.strip().splitlines()[-1])
                        walls[label].append(round(got["wall_s"], 3))
                        warms[label].append(round(got["warm_s"], 3))
                        print(f"  {mode:9s} {label:6s} #{rep + 1}: {walls[label][-1]} s first run, {warms[label][-1]} s second,"
                              f" for {seconds:g} s", flush=True)
                med = statistics.median
                modes_out[mode] = {"before_s": walls["before"], "after_s": walls["after"],
                                   "speedup": round(med(walls["before"]) / med(walls["after"]), 3),
                                   "before_warm_s": warms["before"], "after_warm_s": warms["after"],
                                   "speedup_warm": round(med(warms["before"]) / med(warms["after"]), 3)}
            out["modes"] = modes_out
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)], capture_output=True)
    out["probe_after"] = machine_probe.probe()
    return out


def suite_core(args):
    """Real-time factor of the full in-process paper-4.2 run (improved, no wind, 200 s); then, side by side with
    --against in one sitting (_side_by_side_core), 60 s of each mode."""
    from flatservo_experiments.evaluation import evaluate
    from flatservo_common.world.scenario import load_scenario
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
    figures["first_compile"] = _first_compile()
    figures["side_by_side"] = _side_by_side_core(args)
    return figures


FIRST_RUN = """
import json, time
from flatservo_common.world.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run
t0 = time.perf_counter()
run(load_scenario("paper-4.2"), SimConfig(mode="improved", duration=0.5))
print(json.dumps({"first_run_s": time.perf_counter() - t0}))
"""


def _first_compile(reps: int = 2) -> dict:
    """What compiling the kernels costs (flatservo_common.jit): a 0.5 s run in a fresh process with an empty kernel
    cache (FLATSERVO_JIT_CACHE a new directory: every kernel compiled and saved), then again on that cache (loaded);
    the difference is the one-off compile of a checkout (or of a changed kernel module)."""
    import subprocess
    import tempfile

    out = {"compile_s": [], "cached_s": []}
    for _ in range(reps):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "FLATSERVO_JIT_CACHE": cache}
            for key in ("compile_s", "cached_s"):
                r = subprocess.run([sys.executable, "-c", FIRST_RUN], env=env, capture_output=True, text=True, check=True)
                out[key].append(round(json.loads(r.stdout.strip().splitlines()[-1])["first_run_s"], 3))
    out["extra_s"] = round(min(out["compile_s"]) - min(out["cached_s"]), 2)
    print(f"  first compile: {out['compile_s']} s with an empty cache, {out['cached_s']} s cached -> {out['extra_s']} s once")
    return out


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
    from flatservo_common.world.car_model import TargetSpec
    from flatservo_vision.accuracy import measure_compressed
    from flatservo_vision.detector import MarkerDetector

    figures["marker"] = {}
    tag = TargetSpec("marker", 0, 0.6)
    for label, rp in (("clean", RenderParams(seed=0)), ("noise8", RenderParams(seed=0, noise_sigma=8.0)),
                      ("blur3", RenderParams(seed=0, motion_blur_px=3.0)),
                      ("noise8_blur3", RenderParams(seed=0, noise_sigma=8.0, motion_blur_px=3.0))):
        mk = measure(SceneRenderer(params=rp, target=tag), MarkerDetector(0), 300, seed=5)
        figures["marker"][label] = {"median_px": round(mk["median_px"], 4), "max_px": round(mk["max_px"], 4),
                                    "detect_ms_median": round(mk["detect_ms_median"], 3), "views": mk["n"],
                                    "all_visible": mk["all_visible"]}
        print(f"  marker ({label}): median {mk['median_px']:.4f} px, max {mk['max_px']:.4f} px, detect "
              f"{mk['detect_ms_median']:.2f} ms, all found: {mk['all_visible']}")
    figures["marker_size_m"] = tag.size_m

    figures["compressed"] = {}
    for kind, quality in (("jpeg", 90), ("jpeg", 75), ("png", 0)):  # the camera's default, a thinner one, lossless
        c = measure_compressed(SceneRenderer(params=RenderParams(seed=0)), HoodDetector(), 300, seed=3, kind=kind, quality=quality)
        label = f"{kind}{quality or ''}"
        figures["compressed"][label] = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in c.items()}
        print(f"  {label}: encode {c['encode_ms_median']:.2f} ms, decode {c['decode_ms_median']:.2f} ms, "
              f"{c['bytes_median'] / 1e3:.1f} kB a frame (raw {c['raw_bytes'] / 1e3:.0f} kB); accuracy median "
              f"{c['median_px']:.4f} px, max {c['max_px']:.4f} px ({c['n']} views)")
    return figures


TRANSPORT_VARIANTS = (  # (label, what, environment variables of ros_env kept, width, height)
    ("fastdds_default", "plain Fast DDS: default profile, asynchronous publication, default malloc", (), 640, 480),
    ("shm_profile", "+ the shared-memory profile (64 MiB segment)", ("FASTRTPS_DEFAULT_PROFILES_FILE",), 640, 480),
    ("shm_sync", "+ synchronous publication", ("FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_FASTRTPS_PUBLICATION_MODE"), 640, 480),
    ("flatservo_defaults", "+ malloc thresholds: flatservo's defaults, which every node applies", None, 640, 480),
    ("floor_64x48", "flatservo's defaults, a 64x48 image (the cost that does not scale with the image)", None, 64, 48),
)
TRANSPORT_TUNED = ("FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_FASTRTPS_PUBLICATION_MODE", "MALLOC_MMAP_THRESHOLD_",
                   "MALLOC_TRIM_THRESHOLD_")


def suite_transport(args):
    """Images between two processes at 30 Hz for 30 s, reliable keep-all, publish stamp -> callback:
    plain Fast DDS, then flatservo's transport defaults added one at a time (an A/B of each), and the
    floor (a 64x48 image with every default)."""
    import subprocess
    import tempfile

    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env

    results = {}
    for label, what, keep, w, h in TRANSPORT_VARIANTS:
        with DomainLease() as lease, tempfile.TemporaryDirectory() as tmp:
            env = ros_env(lease.domain_id)
            if keep is not None:  # only the listed defaults (--plain: the probe adds none itself)
                env = {k: v for k, v in env.items() if k not in TRANSPORT_TUNED or k in keep}
            out = f"{tmp}/sub.json"
            mod = [sys.executable, "-m", "flatservo_vision.ros_transport_probe"]
            flag = (["--plain"] if keep is not None else []) + ["--width", str(w), "--height", str(h)]
            sub = subprocess.Popen(mod + ["sub", "--expect", "900", "--seconds", "30", "--out", out] + flag, env=env)
            pub = subprocess.run(mod + ["pub", "--rate", "30", "--seconds", "30"] + flag, env=env, capture_output=True, text=True,
                                 timeout=180)
            sub.wait(timeout=180)
            sent = json.loads(pub.stdout.strip().splitlines()[-1])["frames_sent"]
            r = json.loads(Path(out).read_text())
            results[label] = {"what": what, "width": w, "height": h, "frames_sent": sent,
                              "frames_lost": sent - r["frames_received"],
                              "latency_ms_median": round(r["latency_ms_median"], 3), "latency_ms_p99": round(r["latency_ms_p99"], 3),
                              "latency_ms_max": round(r["latency_ms_max"], 3)}
            print(f"  {label:18s} {results[label]}", flush=True)
    return {"variants": results, "target_latency_ms_median": 3.0}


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


def suite_graph(args):
    """The full 200 s paper-4.2 graph with rendering, detection and recording (640x480 / 30 Hz):
    lockstep (default latency), lockstep with an 8-step (40 ms) image latency, and --realtime."""
    import tempfile

    from flatservo_control.ibvs_node import HOLD_MAX_S
    from flatservo_bags.recorder_node import COMPRESSION

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        speed_before = machine_speed()
        lock = _graph_run(tmp, "lockstep")
        speed_after = machine_speed()
        args.speed = [speed_before, speed_after]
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
               "lockstep_plant": lock["plant_done"], "hold_max_s": HOLD_MAX_S, "compression": COMPRESSION}
    return figures


HOSTS_S = 60


def suite_hosts(args):
    """Onboard and ground on two hosts (run_graph --hosts onboard,ground, root), realtime, paper-4.2 for HOSTS_S s:
    one host, two hosts, two hosts with the link down 10 s from t = 20 s, two hosts on a 20 mbit link. Per run: the
    onboard loop's deadline misses and pixel RMS, the ground bag's completeness per topic (received of sent; the
    images best effort at 5 Hz), the gaps, and the bytes per second over the link."""
    import subprocess
    import tempfile

    runs = (("one host", ()), ("two hosts", ("--hosts", "onboard,ground")),
            ("two hosts, link down 10 s at t = 20 s", ("--hosts", "onboard,ground", "--link-outage", "20:10")),
            ("two hosts, 20 mbit link", ("--hosts", "onboard,ground", "--link-rate", "20mbit")))
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in runs:
            d = Path(tmp) / str(len(out))
            summary = d / "m.json"
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", "paper-4.2", "--duration",
                                str(HOSTS_S), "--realtime", "--quiet", "--record", str(d / "bag"), "--summary-json", str(summary),
                                *extra], capture_output=True, text=True)
            if not summary.exists():
                raise SystemExit(f"run_graph {' '.join(extra)} failed ({r.returncode}):\n{r.stderr[-3000:]}")
            m = json.loads(summary.read_text())
            row = {"exit": r.returncode, "deadline_misses": m.get("deadline_misses"), "steps": m.get("steps"),
                   "pixel_rms_px": m.get("pixel_rms_px"), "fov_fraction": m.get("fov_fraction"),
                   "bag_complete": m.get("bag_complete"), "topic_counts": m.get("topic_counts"),
                   "link_images_received": m.get("link_images_received"), "bag_gaps": m.get("bag_gaps"),
                   "link_events": m.get("link_events"),
                   "link_bytes_per_s": ({h: round(v["rx"] / HOSTS_S) for h, v in m["link_bytes"].items()}
                                        if m.get("link_bytes") else None)}
            out[label] = row
            print(f"  {label}: {row}", flush=True)
    return {"duration_s": HOSTS_S, "runs": out}


def suite_startup(args):
    """The full graph (plant, camera, detector, ibvs, controller, recorder) started `--starts` times
    back to back, 2 s flights, recording: how many starts failed (non-zero exit or a bag that is not
    complete from t = 0), and how many needed run_graph's retry in a fresh domain."""
    import subprocess
    import tempfile
    import time

    from flatservo_common.graph_table import COMMAND, IMAGE_COMPRESSED, QUAD_ODOM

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
                ok = c.get(QUAD_ODOM) == c.get(COMMAND) == 401 and c.get(IMAGE_COMPRESSED) == 61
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
    return figures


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
        from flatservo_common.ros_status import read_status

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
        figures = {}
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
    figures = {"seconds": secs, "rate_hz": 50, "processes": figures}
    return figures


def suite_sweep(args):
    """sweep.py on this machine: --sweep-runs runs of paper-4.2 improved (200 s each, wind uniform 0-10 m/s)
    on a LocalCluster with one worker per core; serial reference: --serial-runs of the same points (spread
    over the sweep) one after the other in this process. Speed-up = serial wall per run / sweep wall per run."""
    import subprocess
    import tempfile
    import time

    from flatservo_experiments.sweep import SweepSpec, parse_axis, points, run_point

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
    return figures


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
            code = ("import resource, time; from flatservo_experiments.video import write_video; "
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
    return {"bag_mib": round(size / 2**20), "videos": results, "bag": "the default mission (200 s, recorded by the suite)"
            if args.bag is None else str(args.bag)}


def _junit(path: Path) -> dict:
    """Counts and per-test times of a pytest junit XML file (its test suites: scripts/test.py writes one per pass)."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")  # scripts/test.py: one per pass
    cases = []
    for c in (c for suite in suites for c in suite.iter("testcase")):
        status = "failed" if c.find("failure") is not None or c.find("error") is not None else (
            "skipped" if c.find("skipped") is not None else "passed")
        cases.append({"id": f"{c.get('classname')}::{c.get('name')}", "s": round(float(c.get("time", 0.0)), 2), "status": status})
    return {"tests": len(cases), "passed": sum(c["status"] == "passed" for c in cases),
            "failed": sum(c["status"] == "failed" for c in cases), "skipped": sum(c["status"] == "skipped" for c in cases),
            "pytest_s": round(sum(float(suite.get("time", 0.0)) for suite in suites), 1), "cases": cases}


def suite_tests(args):
    """The suite as CI runs it: a fresh clone of HEAD (uncommitted changes are not in it), CI=true; the
    set-up alone (`python3 scripts/bootstrap.py`: .venv from nothing, which every entry script does
    first), then `python3 scripts/test.py -m "not slow"` and the whole suite, `python3 scripts/test.py`.
    Counts and times from pytest's junit XML, and the wall time of each command."""
    import subprocess
    import tempfile
    import time

    out = {}
    with tempfile.TemporaryDirectory(prefix="flatservo-tests-") as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        env = dict(os.environ, CI="true")
        env.pop("VIRTUAL_ENV", None)
        t0 = time.monotonic()
        subprocess.run(["python3", "scripts/bootstrap.py"], cwd=clone, env=env, check=True, capture_output=True)
        out["setup_s"] = round(time.monotonic() - t0, 1)
        print(f"  set-up (.venv from nothing): {out['setup_s']} s", flush=True)
        for label, extra in (("fast", ["-m", "not slow"]), ("all", [])):
            xml = Path(tmp) / f"{label}.xml"
            t0 = time.monotonic()
            r = subprocess.run(["python3", "scripts/test.py", *extra, "-q", f"--junitxml={xml}"], cwd=clone, env=env,
                               capture_output=True, text=True)
            wall = time.monotonic() - t0
            j = _junit(xml) if xml.exists() else {"tests": 0, "cases": []}
            slow = sorted(j["cases"], key=lambda c: -c["s"])[:5]
            out[label] = {"command": " ".join(["python3 scripts/test.py", *(f'"{a}"' if " " in a else a for a in extra)]),
                          "exit": r.returncode, "wall_s": round(wall, 1), **{k: v for k, v in j.items() if k != "cases"},
                          "slowest": slow, "fuzz_s": round(sum(c["s"] for c in j["cases"] if "safety_fuzz" in c["id"]), 1)}
            print(f"  {label}: exit {r.returncode}, {j.get('tests')} tests in {j.get('pytest_s')} s of pytest, {wall:.0f} s wall",
                  flush=True)
            if r.returncode != 0:
                print(r.stdout[-3000:], r.stderr[-2000:], file=sys.stderr)
    return out


COMMAND_AGAINST = "7e7f725"
"""bench.py command: the commit before authenticated commands (docs/decisions.md), run side by side."""


def _sign_verify_us(n: int = 20000) -> dict:
    """Per sample: the controller's tag and encoding, the plant's decoding and check (flatservo_common.command_auth)."""
    import time

    from flatservo_common.command_auth import CommandSigner, CommandVerifier, new_key
    from flatservo_common.msg_cdr import AccelStampedCodec, Vector6Codec, decode_accel_stamped, decode_accel_stamped_frame

    key, v = new_key(), (0.0, 0.0, 9.81, 0.01, -0.02, 0.003)
    signer, codec, plain = CommandSigner(key, "/controller/command", "base_link"), AccelStampedCodec(), Vector6Codec("base_link")
    t0 = time.perf_counter()
    signed = [codec.encode(k * 5_000_000, signer.frame_id(k * 5_000_000, v), v[:3], v[3:]) for k in range(n)]
    t1 = time.perf_counter()
    unsigned = [plain.encode(k * 5_000_000, v[:3], v[3:]) for k in range(n)]
    t2 = time.perf_counter()
    verifier = CommandVerifier(key, "/controller/command")
    for data in signed:
        t, f, d = decode_accel_stamped_frame(data)
        verifier.check(t, f, d)
    t3 = time.perf_counter()
    for data in unsigned:
        decode_accel_stamped(data)
    t4 = time.perf_counter()
    assert verifier.counts["accepted"] == n
    us = lambda a, b: round((b - a) / n * 1e6, 2)  # noqa: E731
    return {"sign_encode_us": us(t0, t1), "encode_unsigned_us": us(t1, t2), "decode_verify_us": us(t2, t3),
            "decode_unsigned_us": us(t3, t4), "samples": n, "message_bytes_signed": len(signed[-1]),
            "message_bytes_unsigned": len(unsigned[-1])}


def suite_command(args):
    """What authenticating the commands costs: per sample (sign + encode, decode + verify, against the unsigned
    codec), and the graph side by side with COMMAND_AGAINST (--against) in one sitting, alternating: the lockstep
    step round trip (plant: publish step k -> its command in) and the realtime end-to-end latency and deadline
    misses, paper-4.2, 60 s each, in ABBA order. The earlier commit runs from a git worktree on this checkout's
    .venv (its packages first on PYTHONPATH)."""
    import subprocess
    import tempfile

    from bootstrap import PACKAGES

    figures = {"per_sample": _sign_verify_us(), "against": args.against}
    print(f"  per sample: {figures['per_sample']}", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        wt = tmp / "before"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), args.against], check=True,
                       capture_output=True)
        try:
            figures["against_commit"] = subprocess.run(["git", "-C", str(wt), "rev-parse", "HEAD"], capture_output=True,
                                                       text=True, check=True).stdout.strip()
            env_before = {**os.environ, "PYTHONPATH": os.pathsep.join(str(wt / "src" / p) for p in PACKAGES)}
            rows = {}
            sides = (("before", wt, env_before), ("after", ROOT, dict(os.environ)))
            # ABBA: this machine's speed drifts over minutes (every run of a sitting slower than the one before, by
            # up to 10 %, measured): alternating the order cancels a linear drift; lockstep 4 runs each, realtime 2
            plan = [(rep, "lockstep", side) for rep in range(4) for side in (sides if rep % 2 == 0 else sides[::-1])]
            plan += [(rep, "realtime", side) for rep in range(2) for side in (sides if rep % 2 == 0 else sides[::-1])]
            for rep, pacing, (label, cwd, env) in plan:
                d = tmp / f"{label}-{pacing}-{rep}"
                out = d / "m.json"
                cmd = [sys.executable, "-c", "import sys; from flatservo_bringup.cli import main; sys.exit(main())",
                       "--scenario", "paper-4.2", "--duration", "60", "--quiet", "--record", str(d / "bag"),
                       "--summary-json", str(out)] + (["--realtime"] if pacing == "realtime" else [])
                r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
                if r.returncode != 0 or not out.exists():
                    raise SystemExit(f"{label} {pacing} failed ({r.returncode}):\n{r.stderr[-3000:]}")
                m = json.loads(out.read_text())
                ps = m.get("plant_summary") or {}
                row = {"flight_wall_s": m.get("flight_wall_s"), "fov_fraction": m.get("fov_fraction"),
                       "pixel_rms_px": m.get("pixel_rms_px"),
                       "cpu_s_graph": round(sum(v for v in (m.get("cpu_s_per_process") or {}).values() if v), 2)}
                if pacing == "lockstep":
                    row.update({f"round_trip_ms_{k}": round(v, 3) for k, v in ps["round_trip_ms"].items()})
                else:
                    row.update(latency_ms_median=m.get("latency_ms_median"), latency_ms_p99=m.get("latency_ms_p99"),
                               deadline_misses=m.get("deadline_misses"), steps=m.get("steps"))
                rows.setdefault(f"{label} {pacing}", []).append(row)
                print(f"  {label} {pacing} #{rep + 1}: {row}", flush=True)
            figures["runs"] = rows
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)], capture_output=True)
    return figures


SUITES = {"command": suite_command, "tests": suite_tests, "video": suite_video, "sweep": suite_sweep, "startup": suite_startup,
          "profile": suite_profile, "core": suite_core, "vision": suite_vision, "transport": suite_transport,
          "graph": suite_graph, "hosts": suite_hosts}


TIMED = {"command", "core", "vision", "transport", "graph", "startup", "profile", "sweep", "video", "tests", "hosts"}
"""Suites whose figures are timings: their record carries the machine's speed, taken before (and for
graph, around) the measurement."""


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suite", choices=sorted(SUITES), help="benchmark suite")
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the figures as JSON")
    p.add_argument("--no-write", action="store_true", help="write no record (docs/data/bench-SUITE.json) and leave the docs alone")
    p.add_argument("--starts", type=int, default=30, metavar="N", help="startup: how many graph starts (default %(default)s)")
    p.add_argument("--bag", type=Path, default=None, help="video: the bag to render (default: record the default mission)")
    p.add_argument("--sweep-runs", type=int, default=200, metavar="N", help="sweep: runs of the sweep (default %(default)s)")
    p.add_argument("--serial-runs", type=int, default=20, metavar="N", help="sweep: runs of the serial reference (default %(default)s)")
    p.add_argument("--against", default=COMMAND_AGAINST, metavar="COMMIT",
                   help="command, core: the earlier commit to run side by side (default %(default)s)")
    p.add_argument("--profile-s", type=int, default=20, metavar="S", help="profile: wall seconds to sample (default: %(default)s)")
    args = p.parse_args(argv)
    print(f"bench {args.suite} on {machine()}")
    args.speed = None
    speed = machine_speed() if args.suite in TIMED else None
    figures = SUITES[args.suite](args)
    if args.speed is not None:  # the suite took its own (graph: before and after its lockstep run)
        speed = args.speed
    print(json.dumps(figures, indent=2))
    if speed is not None:
        print(f"machine speed: {speed}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    if not args.no_write:
        command = "python3 scripts/bench.py " + " ".join(argv if argv is not None else sys.argv[1:])
        path = save(make_record(f"bench-{args.suite}", command.strip(), figures, speed=speed))
        print(f"record: {path.relative_to(ROOT)}")
        problems = render_all()
        for line in problems:
            print(f"bench.py: {line}", file=sys.stderr)
        print("rendered README.md, docs/results.md, docs/benchmarks.md from the records")
    return 0


if __name__ == "__main__":
    sys.exit(main())
