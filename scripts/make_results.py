#!/usr/bin/env python3
"""Regenerate the measured tables of docs/results.md.

    python3 scripts/make_results.py            # in-process tables, about 4 minutes on 2 cores
    python3 scripts/make_results.py --graph    # also the 200 s node-graph run vs in-process (+3 min)
                                               # and u-turns + occlusion through the graph (+2 min)
"""
import dataclasses
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

from flatservo_control.modes import mode_config  # noqa: E402
from flatservo_sim.evaluation import evaluate  # noqa: E402
from flatservo_common.scenario import load_scenario  # noqa: E402
from flatservo_sim.simulator import SimConfig, run  # noqa: E402

DOC = ROOT / "docs" / "results.md"
COLS = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg",
        "generated_vs_car_rms_m", "generated_heading_error_rms_deg", "first_frame_out_of_view_s", "realtime_factor")


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"
    return str(v)


def row(label, sc_name, mode, wind=None, seed=0, render=None, cols=COLS):
    sc = load_scenario(sc_name)
    if wind is not None:
        sc = sc.with_wind(wind)
    m = evaluate(*_run(sc, mode, seed, render))
    print(f"  {label:45s} fov={m['fov_fraction']:.3f} pix_rms={m['pixel_rms_px']:.3g}", flush=True)
    return "| " + " | ".join([label] + [fmt(m.get(c)) for c in cols]) + " |"


def _run(sc, mode, seed, render=None):
    cfg = SimConfig(mode=mode, seed=seed)
    if render is not None:  # RenderParams: close the loop through the renderer and the detector
        from flatservo_vision.pipeline import RenderedMeasurement

        cfg.measure_fn = RenderedMeasurement(cfg.camera, cfg.car, render, occluders=sc.occluders)
    log = run(sc, cfg)
    return log.frames, log.ticks, log.meta


def table(rows, cols=COLS):
    head = "| run | " + " | ".join(cols) + " |\n|" + "---|" * (len(cols) + 1)
    return head + "\n" + "\n".join(rows) + "\n"


def replace(text, tag, body):
    pat = re.compile(rf"<!-- results:{tag} -->.*?<!-- /results:{tag} -->", re.S)
    block = f"<!-- results:{tag} -->\n{body}<!-- /results:{tag} -->"
    if not pat.search(text):
        raise SystemExit(f"docs/results.md has no '{tag}' section markers")
    return pat.sub(lambda _: block, text)


def graph_section() -> str:
    """run_graph.py --duration 200 (lockstep) next to simulate.py --render, same scenario and seed."""
    import json
    import subprocess
    import tempfile

    cols = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "wall_s", "realtime_factor")
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--duration", "200", "--quiet",
                            "--record", f"{tmp}/bag", "--summary-json", f"{tmp}/g.json"], capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"run_graph failed ({r.returncode}):\n{r.stderr[-3000:]}")
        g = json.loads(Path(f"{tmp}/g.json").read_text())
        size = sum(f.stat().st_size for f in Path(f"{tmp}/bag").iterdir())
    from flatservo_vision.scene import RenderParams

    sim = evaluate(*_run(load_scenario("paper-4.2"), "improved", 0, RenderParams(seed=0)))
    rows = [f"| graph (6 processes, bag) | {r.returncode} | " + " | ".join(fmt(g.get(c)) for c in cols) + " |",
            "| in-process `--render` | 0 | " + " | ".join(fmt(sim.get(c)) for c in cols) + " |"]
    diff = {c: abs(g[c] - sim[c]) / abs(sim[c]) * 100 for c in ("pixel_rms_px", "position_rms_m", "max_tilt_deg")}
    print(f"  graph vs in-process: {diff}", flush=True)
    return ("| run | exit | " + " | ".join(cols) + " |\n|" + "---|" * (len(cols) + 2) + "\n" + "\n".join(rows) + "\n\n"
            f"Differences: pixel RMS {diff['pixel_rms_px']:.1f} %, position RMS {diff['position_rms_m']:.1f} %, "
            f"max tilt {diff['max_tilt_deg']:.2f} % (requirement: within 10 %). Both sample the frames on the 5 ms control grid "
            "and use a detection one control step after its image; what differs is the pose's round trip through "
            "odometry messages (last-bit differences), which the detector's pixel quantisation turns into a different "
            f"sequence of sub-pixel measurement errors. Flight alone: {fmt(g.get('flight_wall_s'))} s "
            f"({fmt(g.get('flight_realtime_factor'))}x real time). Recorded per topic: "
            + ", ".join(f"{t} {n}" for t, n in g["topic_counts"].items())
            + " (/clock is best effort, as rclpy subscribes it; every other count equals what was published). "
            f"The bag is {size / 2**30:.2f} GiB (zstd chunks; the images dominate).\n")


LIBRARY = ("stop-and-go", "u-turns", "slalom", "gusty", "occlusion", "frame-drops", "latency")
LCOLS = ("fov_fraction", "visible_fraction", "pixel_rms_px", "pixel_max_px", "time_lost_s", "losses", "reacquire_s_max",
         "max_tilt_deg", "min_altitude_m", "max_altitude_m", "rotor_saturation_fraction")


def library_section(with_graph: bool) -> str:
    """Every library scenario: improved with --render and on the projection, paper on the projection;
    u-turns and occlusion through the graph with --graph."""
    import json
    import subprocess
    import tempfile

    from flatservo_vision.scene import RenderParams

    rows = []
    for name in LIBRARY:
        rows.append(row(f"{name}, improved, --render", name, "improved", render=RenderParams(seed=0), cols=LCOLS))
        rows.append(row(f"{name}, improved, projection", name, "improved", cols=LCOLS))
        rows.append(row(f"{name}, paper, projection", name, "paper", cols=LCOLS))
    if with_graph:
        for name in ("u-turns", "occlusion"):
            with tempfile.TemporaryDirectory() as tmp:
                r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--scenario", name, "--quiet",
                                    "--record", f"{tmp}/bag", "--summary-json", f"{tmp}/g.json"], capture_output=True, text=True)
                if r.returncode != 0:
                    raise SystemExit(f"run_graph {name} failed ({r.returncode}):\n{r.stderr[-3000:]}")
                g = json.loads(Path(f"{tmp}/g.json").read_text())
            print(f"  {name} graph: fov={g['fov_fraction']:.3f} pix_rms={g['pixel_rms_px']:.3g}", flush=True)
            rows.append("| " + " | ".join([f"{name}, improved, graph (lockstep, bag)"] + [fmt(g.get(c)) for c in LCOLS]) + " |")
    return table(rows, LCOLS)


def main():
    paper = mode_config("paper")
    main_rows = [
        row("paper-4.2 improved, no wind", "paper-4.2", "improved"),
        row("paper-4.2 paper, no wind", "paper-4.2", "paper"),
        row("paper-4.2 improved, --wind 5 (seed 0)", "paper-4.2", "improved", 5.0, 0),
        row("paper-4.2 improved, --wind 5 (seed 1)", "paper-4.2", "improved", 5.0, 1),
        row("paper-4.2 paper, --wind 5 (seed 0)", "paper-4.2", "paper", 5.0, 0),
        row("paper-4.1 improved", "paper-4.1", "improved"),
        row("paper-4.1 paper", "paper-4.1", "paper"),
    ]
    abl = [
        row("paper", "paper-4.2", paper),
        row("paper + yaw-acceleration limit", "paper-4.2", dataclasses.replace(paper, name="paper+psi", psi_dd_max=2.0)),
        row("paper + tilt limit", "paper-4.2", dataclasses.replace(paper, name="paper+tilt", a_max=4.575)),
        row("paper + both limits", "paper-4.2", dataclasses.replace(paper, name="paper+limits", psi_dd_max=2.0, a_max=4.575)),
        row("paper + both limits + compensation", "paper-4.2",
            dataclasses.replace(paper, name="paper+limits+comp", psi_dd_max=2.0, a_max=4.575, compensate=True)),
    ]
    from flatservo_vision.scene import RenderParams

    vcols = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg",
             "measurement_error_rms_px", "frames_without_measurement", "realtime_factor")
    vision_rows = [
        row("improved, projection only", "paper-4.2", "improved", cols=vcols),
        row("improved, --render", "paper-4.2", "improved", render=RenderParams(seed=0), cols=vcols),
        row("improved, --render --pixel-noise 8", "paper-4.2", "improved", render=RenderParams(seed=0, noise_sigma=8.0), cols=vcols),
        row("improved, --render, --wind 5", "paper-4.2", "improved", wind=5.0, render=RenderParams(seed=0), cols=vcols),
    ]
    text = DOC.read_text()
    if "--graph" in sys.argv[1:]:
        text = replace(text, "graph", graph_section())
    text = replace(text, "library", library_section("--graph" in sys.argv[1:]))
    text = replace(text, "vision", table(vision_rows, vcols))
    text = replace(text, "main", table(main_rows))
    text = replace(text, "ablation", table(abl))
    DOC.write_text(text)
    print(f"wrote {DOC.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
