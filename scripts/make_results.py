#!/usr/bin/env python3
"""Measure the figures of docs/results.md into records (docs/data/results-*.json) and render the
documents' generated blocks from the records (scripts/records.py, scripts/docs_blocks.py).

    python3 scripts/make_results.py                  # every in-process section (about 5 minutes on 2 cores), then render
    python3 scripts/make_results.py --graph          # also the node-graph runs (+5 minutes)
    python3 scripts/make_results.py --only main,hoods   # those sections only
    python3 scripts/make_results.py --render         # no measurement: rewrite every generated block from the records
    python3 scripts/make_results.py --check          # exit 1, naming file and line, when a block differs from its records

Sections: main (paper-4.2 / 4.1 in both modes, with the analysis of the runs the text quotes), ablation,
vision (--render), library (the scenario library, in-process), hoods (detected / expected hood area),
models (which target motion model predicts P best), graph, library-graph and default-run (through the
node graph; with --graph or --only; default-run is the README's first screen), visible-part (rendered against the
projection model's visible part of the hood on 200 generated worlds; --only, about 6 minutes on 2 cores).
"""
import argparse
import dataclasses
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

import numpy as np  # noqa: E402

from records import check, machine_speed, make_record, render_all, save  # noqa: E402

SECTIONS = ("main", "ablation", "vision", "library", "hoods", "models", "px-time", "graph", "library-graph", "default-run",
            "marker", "guard-rows", "lookalikes", "lookalikes-graph", "visible-part")
GRAPH = ("graph", "library-graph", "default-run", "marker", "lookalikes-graph")
IN_PROCESS = ("main", "ablation", "vision", "library", "hoods", "models", "px-time", "lookalikes")
LIBRARY = ("stop-and-go", "u-turns", "slalom", "gusty", "occlusion", "frame-drops", "latency", "fast-weave", "lane-change",
           "hard-brake")
GRAPH_LIBRARY = ("u-turns", "slalom", "fast-weave", "occlusion")


def _scalars(m: dict) -> dict:
    """The scalar metrics of a run (what the tables may show)."""
    return {k: v for k, v in m.items() if v is None or isinstance(v, (bool, int, float, str))}


def _run(sc_name, mode, seed=0, wind=None, render=None, target=None):
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate
    from flatservo_sim.simulator import SimConfig, run

    sc = load_scenario(sc_name).with_target(target)
    if wind is not None:
        sc = sc.with_wind(wind)
    cfg = SimConfig(mode=mode, seed=seed)
    if render is not None:  # RenderParams: close the loop through the renderer and the detector
        from flatservo_vision.pipeline import RenderedMeasurement

        cfg.measure_fn = RenderedMeasurement(cfg.camera, cfg.car, render, occluders=sc.occluders, target=sc.target)
    log = run(sc, cfg)
    return log, evaluate(log.frames, log.ticks, log.meta), sc


def row(label, sc_name, mode, wind=None, seed=0, render=None, keep_log=False, target=None):
    log, m, sc = _run(sc_name, mode, seed, wind, render, target)
    print(f"  {label:45s} fov={m['fov_fraction']:.3f} pix_rms={m['pixel_rms_px']:.3g}", flush=True)
    out = {"label": label, "scenario": sc_name, "mode": mode if isinstance(mode, str) else mode.name, "wind": wind, "seed": seed,
           "render": render is not None, "metrics": _scalars(m)}
    return (out, log, sc) if keep_log else out


# ---- analyses of single runs (what the text of docs/results.md quotes) ---------------------------
def frame_error(log):
    fr, meta = log.frames, log.meta
    u0, v0 = meta["desired_px"]
    e = np.hypot(fr["u"] - u0, fr["v"] - v0)
    return fr["t"], e, fr["u"]


def analyse_step(log, sc) -> dict:
    """The car's start (eq. 38's step) in an improved run: the peak image error after it, the
    field-of-view guard's climb (altitude reference above z_d(t)), and from when on P stays within 1 px."""
    t, e, u = frame_error(log)
    t_s = float(sc.motion_start)
    after = (t >= t_s) & np.isfinite(e)
    k = int(np.argmax(np.where(after, e, -1)))
    tk = log.ticks["t"]
    zd = np.array([sc.altitude.value(x) for x in tk])
    off = log.ticks["ref_z"][:, 0] - zd
    j = int(np.argmax(off))
    raised = np.nonzero(off > 1e-3)[0]
    bad = np.nonzero(after & (e > 1.0))[0]
    return {"step_t_s": t_s, "peak_px": float(e[k]), "peak_t_s": float(t[k]), "peak_u_px": float(u[k]),
            "climb_max_m": float(off[j]), "climb_max_t_s": float(tk[j]),
            "back_on_zd_t_s": float(tk[raised[-1] + 1]) if raised.size and raised[-1] + 1 < tk.size else None,
            "within_1px_from_t_s": float(t[bad[-1] + 1]) if bad.size and bad[-1] + 1 < t.size else t_s}


def analyse_paper_loss(log, sc) -> dict:
    """The paper mode losing P at the car's step: what its unlimited reference asked for between the
    step and the loss, how many control steps the rotors could not realise, how far it fell behind."""
    from flatservo_control.flatness import G0

    tk = log.ticks
    t = tk["t"]
    t_s = float(sc.motion_start)
    fr = log.frames
    lost = fr["t"][(fr["in_view"] < 0.5) & (fr["t"] >= t_s)]
    t_l = float(lost[0]) if lost.size else float(t[-1])
    w = (t >= t_s) & (t < t_l)
    acc = np.hypot(tk["ref_x"][w, 2], tk["ref_y"][w, 2])
    sat = np.any(np.abs(tk["u_cmd"][w] - tk["u_applied"][w]) > 1e-9, axis=1)
    behind = np.hypot(tk["state"][w, 0] - tk["ref_x"][w, 0], tk["state"][w, 1] - tk["ref_y"][w, 0])
    a = float(acc.max())
    return {"step_t_s": t_s, "loss_t_s": t_l, "ref_acc_max": a, "ref_tilt_deg": math.degrees(math.atan(a / G0)),
            "ref_yaw_acc_max": float(np.abs(tk["ref_psi"][w, 2]).max()), "saturated_steps": int(sat.sum()),
            "steps": int(w.sum()), "behind_max_m": float(behind.max())}


def rms_without(log, t_from: float, t_to: float) -> float:
    """Pixel RMS over the evaluation window without the frames in [t_from, t_to)."""
    t, e, _ = frame_error(log)
    vis = log.frames["visible"] > 0.5
    sel = (t >= log.meta["eval_start_s"]) & vis & ~((t >= t_from) & (t < t_to)) & np.isfinite(e)
    return float(np.sqrt(np.mean(e[sel] ** 2)))


# ---- sections -------------------------------------------------------------------------------------
def section_main():
    r42, log42, sc42 = row("paper-4.2 improved, no wind", "paper-4.2", "improved", keep_log=True)
    p42, logp, scp = row("paper-4.2 paper, no wind", "paper-4.2", "paper", keep_log=True)
    rows = [r42, p42,
            row("paper-4.2 improved, --wind 5 (seed 0)", "paper-4.2", "improved", 5.0, 0),
            row("paper-4.2 improved, --wind 5 (seed 1)", "paper-4.2", "improved", 5.0, 1),
            row("paper-4.2 paper, --wind 5 (seed 0)", "paper-4.2", "paper", 5.0, 0),
            row("paper-4.1 improved", "paper-4.1", "improved"),
            row("paper-4.1 paper", "paper-4.1", "paper")]
    return {"rows": rows, "improved_step": analyse_step(log42, sc42), "paper_loss": analyse_paper_loss(logp, scp)}


def section_ablation():
    from flatservo_control.modes import mode_config

    paper = mode_config("paper")
    a_max = 9.81 * math.tan(math.radians(25.0))
    variants = [("paper", paper),
                ("paper + yaw-acceleration limit", dataclasses.replace(paper, name="paper+psi", psi_dd_max=2.0)),
                ("paper + tilt limit", dataclasses.replace(paper, name="paper+tilt", a_max=a_max)),
                ("paper + both limits", dataclasses.replace(paper, name="paper+limits", psi_dd_max=2.0, a_max=a_max)),
                ("paper + both limits + compensation",
                 dataclasses.replace(paper, name="paper+limits+comp", psi_dd_max=2.0, a_max=a_max, compensate=True))]
    return {"rows": [row(label, "paper-4.2", mode) for label, mode in variants], "tilt_limit_deg": 25.0, "psi_dd_max": 2.0}


def section_vision():
    from flatservo_vision.scene import RenderParams

    return {"rows": [row("improved, projection only", "paper-4.2", "improved"),
                     row("improved, --render", "paper-4.2", "improved", render=RenderParams(seed=0)),
                     row("improved, --render --pixel-noise 8", "paper-4.2", "improved", render=RenderParams(seed=0, noise_sigma=8.0)),
                     row("improved, --render, --wind 5", "paper-4.2", "improved", wind=5.0, render=RenderParams(seed=0))]}


def section_library():
    from flatservo_vision.scene import RenderParams

    rows, extra = [], {}
    for name in LIBRARY:
        rows.append(row(f"{name}, improved, --render", name, "improved", render=RenderParams(seed=0)))
        r, log, sc = row(f"{name}, improved, projection", name, "improved", keep_log=True)
        rows.append(r)
        if name == "stop-and-go":  # the unphysical step at 55 s: the run without the 3 s after it
            step = _last_start(sc)
            extra["stop_and_go_step_t_s"] = step
            extra["stop_and_go_without_step_rms_px"] = rms_without(log, step, step + 3.0)
        rows.append(row(f"{name}, paper, projection", name, "paper"))
    return {"rows": rows, "library": list(LIBRARY), **extra}


def _last_start(sc) -> float:
    """When the car last drives off from standstill (its wheel speeds, sampled at 1 kHz)."""
    t = np.arange(0.0, sc.duration, 0.001)
    moving = np.array([abs(sum(sc.wheels(x))) > 1e-9 for x in t])
    starts = np.nonzero(moving[1:] & ~moving[:-1])[0]
    return float(t[starts[-1] + 1])


def section_hoods():
    """Detected blob area over the hood's expected image area (fx fy A / Z^2), with image noise 8:
    unoccluded (paper-4.2 60 s, u-turns 75 s) and under the occluders (occlusion)."""
    from flatservo_common.world.scenario import load_scenario
    from flatservo_sim.simulator import SimConfig, run
    from flatservo_vision.pipeline import RenderedMeasurement
    from flatservo_vision.scene import RenderParams

    out = {}
    for name, dur in (("paper-4.2", 60.0), ("u-turns", 75.0), ("occlusion", None)):
        sc = load_scenario(name)
        cfg = SimConfig(mode="improved", seed=0, duration=dur)
        cfg.measure_fn = RenderedMeasurement(cfg.camera, cfg.car, RenderParams(seed=0, noise_sigma=8.0), occluders=sc.occluders)
        log = run(sc, cfg)
        fr = log.frames
        expected = cfg.camera.fx * cfg.camera.fy * cfg.car.hood_area / fr["depth"] ** 2
        ratio = fr["area"] / expected
        ok = np.isfinite(ratio) & (fr["visible"] > 0.5)
        out[name] = {"duration_s": dur or sc.duration, "frames": int(ok.sum()), "min": float(ratio[ok].min()),
                     "median": float(np.median(ratio[ok])), "max": float(ratio[ok].max())}
        print(f"  hoods {name}: {out[name]}", flush=True)
    from flatservo_control.modes import MIN_AREA_RATIO

    return {"scenarios": out, "noise_sigma": 8.0, "min_area_ratio": MIN_AREA_RATIO}


def section_models():
    import compare_target_models as ctm

    return ctm.measure()


def _graph(args, *extra):
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--quiet", *extra,
                            "--record", f"{tmp}/bag", "--summary-json", f"{tmp}/g.json"], capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"run_graph {' '.join(extra)} failed ({r.returncode}):\n{r.stderr[-3000:]}")
        g = json.loads(Path(f"{tmp}/g.json").read_text())
        g["bag_bytes"] = sum(f.stat().st_size for f in Path(f"{tmp}/bag").iterdir())
    return g


def section_graph():
    """run_graph.py --duration 200 (lockstep) next to simulate.py --render, same scenario and seed; the same
    graph with the detector on the JPEG stream (--image-transport compressed); and, for the recording's
    cost, the figures of the record this one replaces (`before`: its commit, bag size, flight speed)."""
    from flatservo_bags.recorder_node import COMPRESSION
    from flatservo_vision.scene import RenderParams
    from records import Records

    try:
        old = Records()["results-graph"]
        before = {"commit": old["commit"], "utc": old["utc"], "bag_bytes": old["figures"]["bag_bytes"],
                  "graph": old["figures"]["graph"], "recorded_images": old["figures"].get("recorded_images", "/camera/image_raw")}
    except KeyError:
        before = None
    g = _graph(None, "--duration", "200")
    gc = _graph(None, "--duration", "200", "--image-transport", "compressed")
    sim = row("in-process `--render`", "paper-4.2", "improved", render=RenderParams(seed=0))
    keep = ("exit", "fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "wall_s", "realtime_factor",
            "flight_wall_s", "flight_realtime_factor")
    graph = {k: g.get(k) for k in keep}
    return {"graph": graph, "in_process": sim, "topic_counts": g["topic_counts"], "bag_bytes": g["bag_bytes"],
            "compression": COMPRESSION, "processes": list((g.get("cpu_s_per_process") or {}).keys()),
            "recorded_images": "/camera/image_raw/compressed",
            "compressed_transport": {"graph": {k: gc.get(k) for k in keep}, "bag_bytes": gc["bag_bytes"],
                                     "command": "python3 scripts/run_graph.py --duration 200 --image-transport compressed"},
            "before": before, "command": "python3 scripts/run_graph.py --duration 200"}


def section_default_run():
    """The default mission as a newcomer runs it (`python3 scripts/run_graph.py`): its summary (the README's
    excerpt), wall time and bag size."""
    import time

    from flatservo_common.world.scenario import load_scenario

    t0 = time.monotonic()
    g = _graph(None)
    wall = time.monotonic() - t0
    return {"command": "python3 scripts/run_graph.py", "summary": g, "command_wall_s": round(wall, 1),
            "bag_bytes": g["bag_bytes"], "targets": [list(t) for t in load_scenario("paper-4.2").targets]}


def section_guard_rows():
    """The rows of the compare-wind sweep's record that the tilt guard band can have changed (improved, max tilt
    >= modes.TILT_GUARD_DEG): each rerun in-process with the row's own command (scenario, seed, wind)."""
    from flatservo_common.world.scenario import load_scenario
    from flatservo_control.modes import TILT_GUARD_DEG
    from flatservo_experiments.sweep import configure
    from flatservo_experiments.evaluation import evaluate
    from flatservo_sim.simulator import run
    from records import Records

    rec = Records()["sweep-compare-wind"]
    out = []
    for r in rec["figures"]["rows"]:
        if r["controller"] != "improved" or r["max_tilt_deg"] < TILT_GUARD_DEG - 0.01:
            continue
        sc, cfg = configure(load_scenario(r["scenario"]), "improved", {"wind": r["wind"]}, r["seed"], None, False)
        log = run(sc, cfg)
        m = evaluate(log.frames, log.ticks, log.meta)
        new = {k: m[k] for k in ("fov_fraction", "pixel_rms_px", "pixel_max_px", "max_tilt_deg")}
        out.append({"command": r["command"], "wind": r["wind"], "seed": r["seed"], "before": {k: r[k] for k in new}, "now": new})
        print(f"  guard row {r['command']}: {r['pixel_rms_px']:.4g} -> {new['pixel_rms_px']:.4g} px, tilt "
              f"{r['max_tilt_deg']:.3f} -> {new['max_tilt_deg']:.3f}", flush=True)
    return {"sweep_record": {"commit": rec["commit"], "utc": rec["utc"]}, "guard_deg": TILT_GUARD_DEG,
            "improved_rows": sum(1 for r in rec["figures"]["rows"] if r["controller"] == "improved"), "rows": out}


MARKER_GRAPH = ("paper-4.2", "u-turns")


def section_marker():
    """The marker target (an AprilTag on the hood) through the graph, render + detect, lockstep: paper-4.2 and
    u-turns with `--target marker`, next to the in-process `--render --target marker` runs."""
    from flatservo_vision.scene import RenderParams

    rows = []
    for name in MARKER_GRAPH:
        g = _graph(None, "--scenario", name, "--target", "marker")
        print(f"  marker {name} graph: fov={g['fov_fraction']:.3f} pix_rms={g['pixel_rms_px']:.3g}", flush=True)
        rows.append({"label": f"{name}, marker, graph (lockstep, bag)", "scenario": name, "metrics": _scalars(g),
                     "command": f"python3 scripts/run_graph.py --scenario {name} --target marker"})
        r = row(f"{name}, marker, in-process `--render`", name, "improved", render=RenderParams(seed=0), target="marker")
        rows.append(dict(r, command=f"python3 scripts/simulate.py --scenario {name} --render --target marker"))
    return {"rows": rows}


def section_library_graph():
    rows = []
    for name in GRAPH_LIBRARY:
        g = _graph(None, "--scenario", name)
        print(f"  {name} graph: fov={g['fov_fraction']:.3f} pix_rms={g['pixel_rms_px']:.3g}", flush=True)
        rows.append({"label": f"{name}, improved, graph (lockstep, bag)", "scenario": name, "mode": "improved",
                     "metrics": _scalars(g), "command": f"python3 scripts/run_graph.py --scenario {name}"})
    return {"rows": rows}


LOOKALIKES = ("parallel-lanes", "overtake", "crossing", "convoy", "bridge-swap")
LOOKALIKE_RUNS = (("lock", False), ("lock", True), ("nearest", True), ("largest", True))
IDENTITY_COLS = ("fov_fraction", "pixel_rms_px", "wrong_target_frames", "id_switches", "ambiguous_s", "lock_coasting_s", "losses",
                 "max_tilt_deg")
CROSSING_FIGURE = ROOT / "docs" / "figures" / "crossing-identity.png"
CONVOY_FRAME = ROOT / "docs" / "figures" / "convoy-frame.png"


def _lookalike_run(name, identity, render):
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate, success
    from flatservo_sim.simulator import run
    from flatservo_experiments.sweep import configure

    sc, cfg = configure(load_scenario(name), "improved", {}, 0, None, render, identity)
    log = run(sc, cfg)
    m = evaluate(log.frames, log.ticks, log.meta)
    m["success"] = success(m)
    return log, m


def section_lookalikes():
    """The five look-alike scenarios in-process, seed 0: the identity lock on the exact projection and on rendered
    images, and its two rivals on rendered images (nearest-neighbour without a gate; the largest blob, what the
    single-car detector does); the crossing figure (image u of the measured point vs the target's and the crosser's
    true P over time, lock and largest blob)."""
    from flatservo_experiments.plots import _plt

    rows, logs = [], {}
    for name in LOOKALIKES:
        for identity, render in LOOKALIKE_RUNS:
            log, m = _lookalike_run(name, identity, render)
            how = "rendered" if render else "projection"
            flag = " --render" if render else ""
            rows.append({"scenario": name, "identity": identity, "measurement": how,
                         "metrics": {k: m.get(k) for k in IDENTITY_COLS + ("success",)},
                         "command": f"python3 scripts/simulate.py --scenario {name}{flag} --identity {identity}"})
            print(f"  {name} {identity} {how}: " + ", ".join(f"{k}={m.get(k)}" for k in ("wrong_target_frames", "pixel_rms_px",
                                                                                        "success")), flush=True)
            if name == "crossing" and render:
                logs[identity] = log
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
    for ax, key, lab in zip(axes, ("u", "v"), ("u [px]", "v [px]")):
        f = logs["lock"].frames
        sel = (f["t"] >= 20.5) & (f["t"] <= 23.5)
        ax.plot(f["t"][sel], f[key][sel], color="k", lw=2.5, alpha=0.35, label="target's P (truth)")
        ax.plot(f["t"][sel], f[f"traffic_{key}"][sel, 0], color="tab:red", lw=2.5, alpha=0.35, label="crosser's P (truth)")
        for ident, colour, mk, ms in (("largest", "tab:orange", "x", 6), ("lock", "tab:blue", "o", 3)):
            g = logs[ident].frames
            s2 = (g["t"] >= 20.5) & (g["t"] <= 23.5)
            ax.plot(g["t"][s2], g[f"{key}_meas"][s2], mk, ms=ms, color=colour, label=f"answered: {ident}")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[0].set_title("crossing (rendered images): the point each selector answers, against the true image points")
    axes[1].set_xlabel("t [s]")
    # the lock (the default, traffic or not) on every single-car hood scenario of the library against the one-car
    # detector (`--identity single`), rendered, seed 0, each scenario's whole duration (issue 33: no regression)
    from flatservo_common.world.scenario import list_scenarios, load_scenario
    from flatservo_experiments.evaluation import evaluate
    from flatservo_experiments.sweep import configure
    from flatservo_sim.simulator import run

    limits = []
    for name in list_scenarios():
        sc = load_scenario(name)
        if sc.traffic or sc.target.kind != "hood":
            continue
        entry = {"scenario": name}
        for variant in ("single", "lock"):
            sc, cfg = configure(load_scenario(name), "improved", {}, 0, None, True, variant)
            log = run(sc, cfg)
            m = evaluate(log.frames, log.ticks, log.meta)
            entry["duration_s"] = log.meta["duration_s"]
            entry[variant] = {k: m.get(k) for k in ("fov_fraction", "pixel_rms_px", "losses", "visible_fraction", "max_tilt_deg")}
            if variant == "lock":
                entry["lock_counts"] = dict(cfg.measure_fn.lock.counts)
                entry["continued"] = cfg.measure_fn.lock.continued
        limits.append(entry)
        print(f"  single vs lock on {name}: {entry}", flush=True)
    CROSSING_FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(CROSSING_FIGURE, dpi=90)
    plt.close(fig)
    return {"rows": rows, "figure": str(CROSSING_FIGURE.relative_to(ROOT)), "limits": limits}


LOOKALIKES_GRAPH = ("bridge-swap", "convoy")


def section_lookalikes_graph():
    """bridge-swap and convoy through the node graph (lockstep, render + detect) next to the in-process --render runs;
    a frame of the convoy's video (bag.py video) at the first lane change."""
    import cv2

    from flatservo_experiments.video import write_video

    rows = []
    for name in LOOKALIKES_GRAPH:
        with tempfile.TemporaryDirectory() as tmp:
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), "--quiet", "--scenario", name,
                                "--record", f"{tmp}/bag", "--summary-json", f"{tmp}/g.json"], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"run_graph --scenario {name} failed ({r.returncode}):\n{r.stderr[-3000:]}")
            g = json.loads(Path(f"{tmp}/g.json").read_text())
            if name == "convoy":
                write_video(f"{tmp}/bag", f"{tmp}/v.avi", speed=1.0, fps=10.0, start=21.5, end=23.5)
                cap = cv2.VideoCapture(f"{tmp}/v.avi")
                frames = []
                while True:
                    ok, fr = cap.read()
                    if not ok:
                        break
                    frames.append(fr)
                cap.release()
                CONVOY_FRAME.parent.mkdir(parents=True, exist_ok=True)
                cv2.imwrite(str(CONVOY_FRAME), frames[len(frames) // 2])
        print(f"  {name} graph: wrong={g['wrong_target_frames']} px={g['pixel_rms_px']:.3g}", flush=True)
        rows.append({"label": f"{name}, graph (lockstep, bag)", "scenario": name,
                     "metrics": {k: g.get(k) for k in IDENTITY_COLS + ("bag_complete",)},
                     "command": f"python3 scripts/run_graph.py --scenario {name}"})
        _, m = _lookalike_run(name, "lock", True)
        rows.append({"label": f"{name}, in-process `--render`", "scenario": name, "metrics": {k: m.get(k) for k in IDENTITY_COLS},
                     "command": f"python3 scripts/simulate.py --scenario {name} --render"})
    return {"rows": rows, "frame": str(CONVOY_FRAME.relative_to(ROOT)),
            "frame_command": "python3 scripts/bag.py video BAG --out convoy.avi --speed 1 --fps 10 --start 21.5 --end 23.5 "
                             "(the middle frame)"}


PX_TIME_FIGURE = ROOT / "docs" / "sweeps" / "compare-library" / "px_vs_time.png"


def section_px_time():
    """Image error vs time, improved and classic side by side, on slalom and stop-and-go: the runs of the
    compare-library sweep (its record's seeds), redone in-process and drawn into PX_TIME_FIGURE."""
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate
    from flatservo_experiments.plots import _plt
    from flatservo_sim.simulator import SimConfig, run
    from records import Records

    sweep = Records()["sweep-compare-library"]
    seeds = {(r["scenario"], r["controller"]): r["seed"] for r in sweep["figures"]["rows"]}
    scen, modes = ("slalom", "stop-and-go"), ("improved", "classic")
    plt = _plt()
    fig, axes = plt.subplots(len(scen), 1, figsize=(10, 6.5), constrained_layout=True)
    out = {}
    for ax, name in zip(axes, scen):
        for mode, colour in zip(modes, ("tab:blue", "tab:orange")):
            sc = load_scenario(name)
            log = run(sc, SimConfig(mode=mode, seed=seeds[(name, mode)]))
            m = evaluate(log.frames, log.ticks, log.meta)
            t, e, _ = frame_error(log)
            ax.plot(t, e, color=colour, lw=0.8, label=f"{mode}: {m['pixel_rms_px']:.3g} px RMS, max {m['pixel_max_px']:.3g}")
            out[f"{name}/{mode}"] = {"seed": seeds[(name, mode)], "pixel_rms_px": m["pixel_rms_px"], "pixel_max_px": m["pixel_max_px"]}
            print(f"  px-time {name} {mode}: {out[f'{name}/{mode}']}", flush=True)
        ax.set_title(f"{name} (exact projection, the scenario's wind; seeds of the compare-library sweep)")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("|P - P*| [px]")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
    fig.savefig(PX_TIME_FIGURE, dpi=90)
    plt.close(fig)
    return {"runs": out, "figure": str(PX_TIME_FIGURE.relative_to(ROOT)), "sweep_record_utc": sweep["utc"]}


AGREEMENT_WORLDS = range(0, 200)  # the tuning set's worlds (a check of the measurement model, nothing tuned on it)
AGREEMENT_EVERY = 15  # besides every frame where the model clips the hood: every 15th frame (whole hoods)


def _agreement_world(seed: int) -> list:
    """One generated world flown with the projection model (its own wind, latency, noise, drops), then, at the poses
    of that flight, the renderer + single-car hood detector against the projection model's visible part and against
    the earlier model (P's exact image when P itself is visible): one row per compared frame."""
    from flatservo_common.world.scenario import generated_name, load_scenario
    from flatservo_experiments.sweep import configure
    from flatservo_sim.simulator import detected_blobs, frame_visibility, run
    from flatservo_vision.detector import HoodDetector
    from flatservo_vision.scene import RenderParams, SceneRenderer

    sc, cfg = configure(load_scenario(generated_name("default", seed)), "improved", {}, seed)
    log = run(sc, cfg)
    fr, tk = log.frames, log.ticks
    states = np.asarray(tk["state"])
    renderer, det = SceneRenderer(cfg.camera, cfg.car, RenderParams(seed=seed), sc.occluders), HoodDetector()
    rows = []
    for i in range(len(fr["t"])):
        if not (fr["fraction"][i] != 1.0 or i % AGREEMENT_EVERY == 0):
            continue
        k = int(np.searchsorted(tk["t"], fr["t"][i]))
        if k >= len(tk["t"]) or abs(tk["t"][k] - fr["t"][i]) > 1e-9:
            continue
        s = states[k]
        pose, car = (s[0], s[1], s[2], s[5]), (fr["car_x"][i], fr["car_y"][i], fr["car_theta"][i])
        u, v, _, _, vis = frame_visibility(cfg.camera, cfg.car, sc.occluders, pose, car)
        blobs = detected_blobs(cfg.camera, cfg.car, sc.occluders, pose, car, u, v)
        d = det.detect(renderer.render(pose, car))
        clipped = not blobs or blobs[0].fraction < 1.0 or len(blobs) > 1
        rows.append((seed, float(fr["t"][i]), clipped, d.visible, bool(blobs), vis,
                     math.hypot(d.u - blobs[0].u, d.v - blobs[0].v) if d.visible and blobs else math.nan,
                     math.hypot(d.u - u, d.v - v) if d.visible and vis else math.nan,
                     blobs[0].fraction if blobs else 0.0))
    return rows


def section_visible_part():
    """Rendered vs projection model on 200 generated worlds: the point the detector finds in the rendered frame
    against the projection model's visible part of the hood (and against the earlier model, P's exact image), at
    the same poses. Whole hoods: every 15th frame; clipped ones (an occluder, the car's own glass, the border): all."""
    import multiprocessing

    with multiprocessing.Pool(2) as pool:
        rows = [r for rs in pool.map(_agreement_world, AGREEMENT_WORLDS, chunksize=4) for r in rs]

    def pcts(x):
        x = np.asarray([a for a in x if math.isfinite(a)])
        return {"n": int(x.size), **({f"p{q}": float(np.percentile(x, q)) for q in (50, 90, 99)} | {"max": float(x.max())}
                                     if x.size else {})}

    out = {"worlds": [AGREEMENT_WORLDS.start, AGREEMENT_WORLDS.stop - 1], "every": AGREEMENT_EVERY, "frames": len(rows)}
    for name, sel in (("whole", [r for r in rows if not r[2]]), ("clipped", [r for r in rows if r[2]])):
        out[name] = {"frames": len(sel), "new_px": pcts(r[6] for r in sel), "old_px": pcts(r[7] for r in sel),
                     "both_see": sum(1 for r in sel if r[3] and r[4]), "only_detector": sum(1 for r in sel if r[3] and not r[4]),
                     "only_model": sum(1 for r in sel if r[4] and not r[3]), "neither": sum(1 for r in sel if not r[3] and not r[4]),
                     "old_only_detector": sum(1 for r in sel if r[3] and not r[5]),
                     "old_only_model": sum(1 for r in sel if r[5] and not r[3])}
        print(f"  visible-part {name}: {out[name]}", flush=True)
    worst = sorted((r for r in rows if math.isfinite(r[6])), key=lambda r: -r[6])[:5]
    out["worst"] = [{"world": r[0], "t": r[1], "new_px": r[6], "fraction": r[8]} for r in worst]
    return out


RUNNERS = {"px-time": section_px_time,
           "main": section_main, "ablation": section_ablation, "vision": section_vision, "library": section_library,
           "hoods": section_hoods, "models": section_models, "graph": section_graph, "library-graph": section_library_graph,
           "default-run": section_default_run, "marker": section_marker, "guard-rows": section_guard_rows,
           "lookalikes": section_lookalikes, "lookalikes-graph": section_lookalikes_graph,
           "visible-part": section_visible_part}
TIMED = {"main", "ablation", "vision", "library", "graph", "library-graph", "default-run", "marker"}  # their rows carry real-time factors


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--graph", action="store_true", help=f"also the node-graph sections ({', '.join(GRAPH)})")
    p.add_argument("--only", default=None, metavar="S[,S]", help=f"these sections only: {', '.join(SECTIONS)}")
    p.add_argument("--render", action="store_true", help="measure nothing; rewrite the generated blocks from the records")
    p.add_argument("--check", action="store_true",
                   help="measure nothing; exit 1 when a generated block of README.md, docs/results.md or docs/benchmarks.md "
                        "differs from its records or a record is missing (file and line named)")
    args = p.parse_args(argv)
    if args.check:
        problems = check()
        for line in problems:
            print(line)
        if problems:
            print(f"make_results.py --check: {len(problems)} problem(s); rerun the command a block's last line names, or "
                  "`python3 scripts/make_results.py --render` after editing a record", file=sys.stderr)
            return 1
        print("make_results.py --check: every generated block is what its records give")
        return 0
    if not args.render:
        names = IN_PROCESS + (GRAPH if args.graph else ())
        if args.only:
            names = tuple(n.strip() for n in args.only.split(","))
            bad = [n for n in names if n not in RUNNERS]
            if bad:
                p.error(f"unknown section(s) {', '.join(bad)}; sections: {', '.join(SECTIONS)}")
        for name in names:
            print(f"section {name}:", flush=True)
            speed = machine_speed() if name in TIMED else None
            figures = RUNNERS[name]()
            path = save(make_record(f"results-{name}", f"python3 scripts/make_results.py --only {name}", figures, speed=speed))
            print(f"  record: {path.relative_to(ROOT)}", flush=True)
    problems = render_all()
    for line in problems:
        print(f"make_results.py: {line}", file=sys.stderr)
    print("rendered README.md, docs/results.md, docs/benchmarks.md from the records")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
