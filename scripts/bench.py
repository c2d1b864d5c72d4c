#!/usr/bin/env python3
"""The one benchmark entry point: prints figures and records them in docs/benchmarks.md.

    python3 scripts/bench.py core [--json FILE] [--no-write]

Suites: core (in-process paper-4.2 real-time factor), vision (render/detect time and accuracy),
transport (image latency between two processes), graph (the full lockstep node graph, ~4 min).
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
    from flatservo_sim.scenario import load_scenario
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
            f"| same, pixel noise sigma = 8 (300 views) | {figures['noise8_accuracy_median_px']} / {figures['noise8_accuracy_max_px']} px | report |\n"
            f"| render with noise (median) | {figures['noise8_render_ms_median']} ms | - |\n")
    return figures, body


def suite_transport(args):
    """640x480 rgb8 between two processes at 30 Hz for 30 s: with our SHM profile and without."""
    import subprocess
    import tempfile

    from flatservo_vision.ros_common import DomainLease, ros_env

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
            pub = subprocess.run(mod + ["pub", "--rate", "30", "--seconds", "30"] + flag, env=env, capture_output=True, text=True, timeout=180)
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
              "(`flatservo_vision.ros_common`): the Fast DDS profile with a 64 MiB shared-memory segment "
              "(`src/flatservo_vision/flatservo_vision/config/fastdds_shm.xml`), synchronous publication, glibc "
              "malloc thresholds that keep image buffers on the heap, and pre-serialised images "
              "(`image_cdr.py`). `fastdds_default`: none of the first three.\n"
              "\nMeasured along the way (this machine, medians): default Fast DDS 15 ms; + SHM profile 3.7-4.3 ms; "
              "+ synchronous publication -1.4 ms (A/B, 2 x 600 frames); + malloc thresholds 2.9 ms vs 4.1 ms (A/B, 450 frames). "
              "Floor: a 64x48 image takes 1.3 ms between the same two processes.\n")
    return figures, body


def suite_graph(args):
    """The full 200 s paper-4.2 lockstep graph run with rendering, detection and recording."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "m.json"
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--duration", "200", "--quiet",
                            "--record", f"{tmp}/bag", "--summary-json", str(out)], capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"run_graph failed ({r.returncode}):\n{r.stderr[-3000:]}")
        m = json.loads(out.read_text())
    figures = {"realtime_factor": round(m["realtime_factor"], 3), "wall_s": round(m["wall_s"], 1),
               "cpu_s_per_node": m["cpu_s_per_node"], "latency_ms_median": None, "latency_ms_p99": None,
               "deadline_misses": None, "pixel_rms_px": round(m["pixel_rms_px"], 4), "fov_fraction": m["fov_fraction"]}
    print(f"  200 s in {figures['wall_s']} s wall -> {figures['realtime_factor']}x; CPU per node {figures['cpu_s_per_node']}")
    body = ("| figure | value | target |\n|---|---|---|\n"
            f"| wall time, 200 s paper-4.2 lockstep (render + detect + record, 640x480 / 30 Hz) | {figures['wall_s']} s | - |\n"
            f"| real-time factor | {figures['realtime_factor']}x | >= 5x (not met) |\n"
            + "".join(f"| CPU, {n} | {v} s | - |\n" for n, v in figures["cpu_s_per_node"].items())
            + "| --realtime latency median / p99, deadline misses | not measured: --realtime is not implemented yet | <= 10 ms, 0 |\n"
            f"\nTracking in the same run: fov_fraction {figures['fov_fraction']}, pixel RMS {figures['pixel_rms_px']} px.\n")
    return figures, body


SUITES = {"core": suite_core, "vision": suite_vision, "transport": suite_transport, "graph": suite_graph}


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def record(suite: str, command: str, body: str) -> None:
    BENCH_DOC.parent.mkdir(parents=True, exist_ok=True)
    text = BENCH_DOC.read_text() if BENCH_DOC.exists() else "# Benchmarks\n\nEach section is written by `scripts/bench.py SUITE`; rerun the command shown to reproduce.\n"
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
