"""Parameter sweeps and Monte Carlo over the in-process simulator: the points of a sweep, one run of a
point, and the rows of its results. No ROS, no Dask (scripts/sweep.py distributes `run_point` with
dask.distributed; simulate.py uses `configure` so that a row's `command` reproduces it exactly).

A sweep is scenarios x controllers x the grid of its list-valued axes x `runs` repetitions; a
distribution-valued axis (uniform lo..hi) is sampled per run. Every run gets its own seed, derived
from the master seed and the point's scenario, grid cell and repetition -- not the controller and
not the gains, so the controllers and gain sets of a cell meet the same gusts, noise and samples
(paired comparisons).

Axes (AXES): wind [m/s], wind_dir [deg], pixel_noise [px, Gaussian on the projected point; with
render: grey levels], latency_steps [control steps], drop_rate [fraction of frames], offset_x,
offset_y [m, initial quadrotor offset], and gains as gain.NAME (k1, k2: eq. 17; lam, kv, w_att,
zeta_att, k_psi: the classic baseline).
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import resource
import time
import traceback

import numpy as np

AXES = {
    "wind": "mean wind speed [m/s] (gusts on)",
    "wind_dir": "wind direction [deg] (where the air moves to; default: the scenario's)",
    "pixel_noise": "Gaussian noise on the measured image point [px] (with render: pixel noise [grey levels])",
    "latency_steps": "image-pipeline latency [control steps]",
    "drop_rate": "fraction of camera frames dropped at random",
    "offset_x": "initial quadrotor offset along x [m]",
    "offset_y": "initial quadrotor offset along y [m]",
    "traffic_dx": "look-alike cars: initial offset along their own heading [m]",
    "traffic_dy": "look-alike cars: initial offset to the left of their heading [m]",
    "traffic_speed": "look-alike cars: factor on their wheel speeds (the same paths, driven faster or slower)",
}
IBVS_GAINS = ("k1", "k2")
CLASSIC_GAINS = ("lam", "kv", "w_att", "zeta_att", "k_psi")
INT_AXES = ("latency_steps",)


class SweepError(ValueError):
    pass


def check_axis(name: str) -> None:
    if name in AXES:
        return
    if name.startswith("gain.") and name[5:] in IBVS_GAINS + CLASSIC_GAINS:
        return
    raise SweepError(f"unknown sweep axis {name!r}; axes: {', '.join(AXES)}, gain.NAME with NAME one of "
                     f"{', '.join(IBVS_GAINS + CLASSIC_GAINS)}")


def parse_axis(name: str, text) -> dict:
    """An axis from the command line or a sweep file: 'A:B' (uniform in [A, B], sampled per run),
    'A:B:N' (N values from A to B), 'A,B,C' or a number or a YAML list (those values)."""
    check_axis(name)
    if isinstance(text, (list, tuple)):
        return {"values": [float(v) for v in text]}
    if isinstance(text, (int, float)):
        return {"values": [float(text)]}
    if isinstance(text, dict):
        if set(text) == {"uniform"} and len(text["uniform"]) == 2:
            lo, hi = (float(v) for v in text["uniform"])
            return _uniform(name, lo, hi)
        raise SweepError(f"axis {name}: expected a list, a number, 'A:B', 'A:B:N' or {{uniform: [A, B]}}, got {text!r}")
    s = str(text).strip()
    try:
        if ":" in s:
            parts = [float(p) for p in s.split(":")]
            if len(parts) == 2:
                return _uniform(name, *parts)
            if len(parts) == 3 and parts[2] >= 1 and parts[2] == int(parts[2]):
                return {"values": [float(v) for v in np.linspace(parts[0], parts[1], int(parts[2]))]}
            raise ValueError
        return {"values": [float(p) for p in s.split(",")]}
    except ValueError:
        raise SweepError(f"axis {name}: expected 'A:B' (uniform), 'A:B:N' (grid) or 'A,B,...' (values), got {text!r}") from None


def _uniform(name, lo, hi):
    if not (math.isfinite(lo) and math.isfinite(hi) and hi >= lo):
        raise SweepError(f"axis {name}: uniform bounds must be finite with high >= low, got {lo}, {hi}")
    return {"uniform": [lo, hi]}


@dataclasses.dataclass
class SweepSpec:
    scenarios: list
    controllers: list
    axes: dict                          # name -> {"values": [...]} or {"uniform": [lo, hi]}
    runs: int = 1
    master_seed: int = 0
    duration: float | None = None
    render: bool = False

    def __post_init__(self):
        if self.runs < 1:
            raise SweepError(f"runs must be >= 1, got {self.runs}")
        if not self.scenarios or not self.controllers:
            raise SweepError("a sweep needs at least one scenario and one controller")
        if self.duration is not None and not self.duration > 0:
            raise SweepError(f"duration must be > 0, got {self.duration}")
        for name in self.axes:
            check_axis(name)

    @staticmethod
    def from_dict(d: dict) -> "SweepSpec":
        """A sweep file's content: {scenarios: [..], controllers: [..], runs, seed, duration, render,
        axes: {NAME: values | 'A:B' | 'A:B:N' | {uniform: [A, B]}}, worlds: {count, seed, difficulty}} (worlds:
        generated ones, besides the scenarios)."""
        allowed = {"scenarios", "controllers", "runs", "seed", "duration", "render", "axes", "worlds"}
        bad = set(d) - allowed
        if bad:
            raise SweepError(f"unknown key(s) in the sweep file: {', '.join(sorted(bad))}; allowed: {', '.join(sorted(allowed))}")
        axes = {k: parse_axis(k, v) for k, v in (d.get("axes") or {}).items()}
        sc, ctl = d.get("scenarios", ["paper-4.2"] if not d.get("worlds") else []), d.get("controllers", ["improved"])
        if d.get("worlds"):  # {count, seed, difficulty}: generated worlds
            w = d["worlds"]
            if not isinstance(w, dict) or set(w) - {"count", "seed", "difficulty"} or "count" not in w:
                raise SweepError(f"worlds: expected {{count, seed, difficulty}}, got {w!r}")
            sc = ([sc] if isinstance(sc, str) else list(sc)) + world_names(int(w["count"]), int(w.get("seed", 0)),
                                                                         str(w.get("difficulty", "default")))
        return SweepSpec([sc] if isinstance(sc, str) else list(sc), [ctl] if isinstance(ctl, str) else list(ctl), axes,
                         int(d.get("runs", 1)), int(d.get("seed", 0)), d.get("duration"), bool(d.get("render", False)))


def world_names(count: int, first_seed: int = 0, difficulty: str = "default") -> list[str]:
    """The scenario names of `count` generated worlds, seeds first_seed.. (flatservo_common.world.generate)."""
    from flatservo_common.world.generate import knobs
    from flatservo_common.world.scenario import generated_name

    if count < 1 or first_seed < 0:
        raise SweepError(f"worlds: count must be >= 1 and the first seed >= 0, got {count}, {first_seed}")
    try:
        knobs(difficulty)
    except ValueError as exc:
        raise SweepError(str(exc)) from None
    return [generated_name(difficulty, first_seed + i) for i in range(count)]


def derive_seed(master: int, *parts) -> int:
    """A 31-bit seed from the master seed and the parts (stable across processes and Python versions)."""
    h = hashlib.sha256(json.dumps([master, *parts], sort_keys=True).encode()).digest()
    return int.from_bytes(h[:4], "little") & 0x7FFFFFFF


def points(spec: SweepSpec) -> list[dict]:
    """Every run of the sweep as a dict: key, scenario, controller, run, seed, duration, render and one
    value per axis. Order: scenario, grid cell, repetition, controller (paired runs next to each other)."""
    grid_names = [n for n, a in spec.axes.items() if "values" in a]
    dist_names = [n for n, a in spec.axes.items() if "uniform" in a]
    out = []
    for scenario in spec.scenarios:
        for cell in itertools.product(*(spec.axes[n]["values"] for n in grid_names)):
            grid = dict(zip(grid_names, cell))
            for r in range(spec.runs):
                conditions = sorted((k, v) for k, v in grid.items() if not k.startswith("gain."))
                seed = derive_seed(spec.master_seed, scenario, conditions, r)
                rng = np.random.default_rng(seed)
                sampled = {n: float(rng.uniform(*spec.axes[n]["uniform"])) for n in dist_names}
                values = {**grid, **sampled}
                for n in INT_AXES:
                    if n in values:
                        values[n] = int(round(values[n]))
                for controller in spec.controllers:
                    p = {"scenario": scenario, "controller": controller, "run": r, "seed": seed,
                         "duration": spec.duration, "render": spec.render, **values}
                    p["key"] = point_key(p)
                    out.append(p)
    return out


def point_key(p: dict) -> str:
    """A stable id of a point (its every parameter): what resuming a sweep matches on."""
    body = {k: v for k, v in p.items() if k != "key"}
    return hashlib.sha1(json.dumps(body, sort_keys=True).encode()).hexdigest()[:16]


def configure(scenario, controller: str, params: dict, seed: int, duration=None, render: bool = False,
              identity: str = "lock"):
    """(scenario, SimConfig) of one run: the scenario with the point's wind, faults and initial offset,
    the config with its controller (and gains), latency, noise and seed. The one place simulate.py and
    the sweep turn parameters into a run. Raises ValueError (GainError, SweepError) on a bad value."""
    from flatservo_common.world.occlusion import CameraFaults
    from flatservo_control.gains import ClassicGains, IBVSGains
    from flatservo_control.modes import mode_config
    from flatservo_vision.camera import PinholeCamera

    from flatservo_sim.simulator import SimConfig

    for name in params:
        check_axis(name)
    p = dict(params)
    if "wind" in p or "wind_dir" in p:
        scenario = scenario.with_wind(p.get("wind", math.hypot(*scenario.wind.mean[:2])), direction_deg=p.get("wind_dir"))
    if "drop_rate" in p:
        f = scenario.camera_faults
        scenario = dataclasses.replace(scenario, camera_faults=CameraFaults(float(p["drop_rate"]), f.bursts, seed))
    if "offset_x" in p or "offset_y" in p:
        x, y, z, psi = scenario.quad_initial
        scenario = dataclasses.replace(scenario, quad_initial=(x + p.get("offset_x", 0.0), y + p.get("offset_y", 0.0), z, psi))
    if any(k in p for k in ("traffic_dx", "traffic_dy", "traffic_speed")):
        if not scenario.traffic:
            raise SweepError(f"traffic_dx, traffic_dy, traffic_speed: {scenario.name} has no look-alike traffic")
        scenario = scenario.with_traffic_moved(p.get("traffic_dx", 0.0), p.get("traffic_dy", 0.0), p.get("traffic_speed", 1.0))
    mode = mode_config(controller)
    ibvs = {n: p["gain." + n] for n in IBVS_GAINS if "gain." + n in p}
    if ibvs:
        mode = dataclasses.replace(mode, ibvs_gains=dataclasses.replace(mode.ibvs_gains, **ibvs))
    classic = {n: p["gain." + n] for n in CLASSIC_GAINS if "gain." + n in p}
    if classic:
        if mode.variant != "classic":
            raise SweepError(f"gain(s) {', '.join(classic)} belong to the classic controller, not {controller}")
        mode = dataclasses.replace(mode, classic_gains=ClassicGains(**{**dataclasses.asdict(mode.classic_gains), **classic}))
    if ibvs:
        IBVSGains(**dataclasses.asdict(mode.ibvs_gains))  # validated
    cam_params = scenario.camera_params()
    cfg = SimConfig(mode=mode, seed=seed, duration=duration, camera=PinholeCamera.from_params(cam_params),
                    camera_rate=float(cam_params.get("rate", 30.0)))
    if "latency_steps" in p:
        cfg.latency_steps = int(p["latency_steps"])
        if cfg.latency_steps < 0:
            raise SweepError(f"latency_steps must be >= 0, got {cfg.latency_steps}")
    noise = float(p.get("pixel_noise", 0.0 if render else scenario.point_noise_px))  # a world's camera.point_noise_px
    if render:
        from flatservo_vision.pipeline import RenderedMeasurement
        from flatservo_vision.scene import RenderParams

        from flatservo_control.ibvs import desired_px

        cfg.measure_fn = RenderedMeasurement.for_scenario(scenario, cfg.camera, cfg.car, RenderParams(noise_sigma=noise, seed=seed),
                                                          acquire_at=desired_px(cfg.camera), identity=identity)
    else:
        cfg.point_noise_px = noise
    cfg.identity = identity
    return scenario, cfg


def command(p: dict) -> str:
    """The simulate.py command that reproduces the point's run."""
    axes = {k: v for k, v in p.items() if k in AXES or k.startswith("gain.")}
    parts = ["python3 scripts/simulate.py", f"--scenario {p['scenario']}", f"--controller {p['controller']}", f"--seed {p['seed']}"]
    if p.get("duration") is not None:
        parts.append(f"--duration {p['duration']:g}")
    if p.get("render"):
        parts.append("--render")
    for k, v in axes.items():
        parts.append(f"--set {k}={v!r}" if isinstance(v, float) else f"--set {k}={v}")
    return " ".join(parts)


def _scalar(v):
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return json.dumps(v)


def _metrics_into(row: dict, metrics: dict) -> None:
    """A finished run's summary metrics (dict-valued ones as JSON text), status, success and safety violations."""
    from .evaluation import safety_violations, success

    for k, v in metrics.items():
        if k not in ("scenario", "controller"):
            row[k] = _scalar(v)
    row.update(status="ok", error="", success=success(metrics), safety_violations="; ".join(safety_violations(metrics)))


def run_point(p: dict) -> dict:
    """Run one point in this process -> its result row: the point, status ('ok' or 'failed'), error,
    wall_s, cpu_s, success, safety_violations, the command that reproduces it, and every summary metric
    (dict-valued ones as JSON text). Never raises for a failed run: the exception is the row's error."""
    from flatservo_common.world.scenario import load_scenario

    from .evaluation import evaluate
    from flatservo_sim.simulator import run

    row = dict(p)
    row["command"] = command(p)
    wall0, cpu0 = time.perf_counter(), _cpu()
    try:
        params = {k: v for k, v in p.items() if k in AXES or k.startswith("gain.")}
        scenario, cfg = configure(load_scenario(p["scenario"]), p["controller"], params, int(p["seed"]), p.get("duration"),
                                  bool(p.get("render")))
        log = run(scenario, cfg)
        _metrics_into(row, evaluate(log.frames, log.ticks, log.meta))
    except Exception as exc:  # recorded, never lost: the sweep goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}", success=False,
                   safety_violations="")
    row["run_wall_s"] = time.perf_counter() - wall0
    row["run_cpu_s"] = _cpu() - cpu0
    return row


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def load_rows(path) -> list[dict]:
    """The rows of a results journal (JSON lines; a line cut short by a kill is ignored)."""
    rows = []
    try:
        with open(path) as f:
            for line in f:
                try:
                    rows.append(json.loads(line))
                except ValueError:
                    continue
    except FileNotFoundError:
        pass
    return rows


def columns(rows: list[dict]) -> list[str]:
    """Column order for the tables: the point's parameters first, then status, then the metrics."""
    first = ["key", "scenario", "controller", "run", "seed", "duration", "render"]
    params = sorted({k for r in rows for k in r if k in AXES or k.startswith("gain.")})
    status = ["status", "success", "safety_violations", "error", "run_wall_s", "run_cpu_s", "command"]
    rest = sorted({k for r in rows for k in r} - set(first) - set(params) - set(status))
    return first + params + status + rest


def run_graph_point(p: dict) -> dict:
    """Run one point through the node graph (scripts/run_graph.py under p['repo_root'], its own leased
    ROS domain, recording to a temporary bag that is deleted afterwards) -> its result row, as run_point.
    Axes: wind and latency_steps (the others are in-process only)."""
    import os
    import subprocess
    import sys
    import tempfile

    row = {k: v for k, v in p.items() if k != "repo_root"}
    cmd = [sys.executable, os.path.join(p["repo_root"], "scripts", "run_graph.py"), "--scenario", p["scenario"],
           "--controller", p["controller"], "--seed", str(p["seed"]), "--quiet"]
    if p.get("duration") is not None:
        cmd += ["--duration", repr(float(p["duration"]))]
    if "wind" in p:
        cmd += ["--wind", repr(float(p["wind"]))]
    if "latency_steps" in p:
        cmd += ["--latency-steps", str(int(p["latency_steps"]))]
    row["command"] = " ".join(["python3 scripts/run_graph.py"] + cmd[2:])
    wall0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="flatservo-sweep-") as tmp:
        summary = os.path.join(tmp, "summary.json")
        r = subprocess.run(cmd + ["--summary-json", summary, "--record", os.path.join(tmp, "bag")],
                           capture_output=True, text=True)
        row["run_wall_s"] = time.perf_counter() - wall0
        if r.returncode != 0 or not os.path.exists(summary):
            tail = (r.stderr or r.stdout).strip().splitlines()[-5:]
            row.update(status="failed", error=f"run_graph exit {r.returncode}: " + " | ".join(tail), success=False,
                       safety_violations="")
            return row
        with open(summary) as f:
            metrics = json.load(f)
    # the graph's rotor saturation is the plant's own account
    metrics["rotor_saturation_fraction"] = (metrics.get("plant_summary") or {}).get("rotor_saturation", math.nan)
    _metrics_into(row, metrics)
    row["run_cpu_s"] = sum(v for v in (metrics.get("cpu_s_per_node") or {}).values() if v)
    return row
