#!/usr/bin/env python3
"""Run a scenario in-process on the core library (no middleware) and report its metrics.

    python3 scripts/simulate.py                                   # paper-4.2, improved
    python3 scripts/simulate.py --scenario paper-4.1 --controller paper --plots out/fig
    python3 scripts/simulate.py --wind 5 --seed 3 --summary-json out/summary.json
    python3 scripts/simulate.py --controller classic --set gain.lam=2 --set drop_rate=0.1   # a sweep row's command
"""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()

from flatservo_bringup.arguments import add_progress_options, nonneg as _nonneg, positive as _positive  # noqa: E402
from flatservo_control.modes import DEFAULT_MODE, MODES  # noqa: E402
from flatservo_experiments.evaluation import evaluate  # noqa: E402
from flatservo_experiments.summary import format_summary  # noqa: E402
from flatservo_common.world.scenario import ScenarioError, list_scenarios, load_scenario  # noqa: E402
from flatservo_vision.identity import DETECTOR_MODES  # noqa: E402
from flatservo_sim.simulator import run  # noqa: E402


def build_parser():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper-4.2",
                   help=f"a scenario name ({', '.join(list_scenarios())}) or a path to a YAML file (default: %(default)s)")
    p.add_argument("--controller", choices=MODES, default=DEFAULT_MODE, help="controller mode (default: %(default)s)")
    p.add_argument("--wind", type=_nonneg(float), default=None, metavar="MEAN_MPS",
                   help="mean wind speed [m/s] with gusts (direction from the scenario)")
    p.add_argument("--seed", type=_nonneg(int), default=0, help="seed of the gust process (default: 0)")
    p.add_argument("--duration", type=_positive, default=None, metavar="S", help="simulated seconds (default: the scenario's)")
    p.add_argument("--summary-json", type=Path, default=None, metavar="FILE", help="write the metrics as JSON")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write paper-style PNG figures")
    p.add_argument("--target", choices=("hood", "marker"), default=None,
                   help="what marks P: the orange hood or an AprilTag 36h11 on it (default: the scenario's target:, "
                        "else the hood; docs/conventions.md)")
    p.add_argument("--render", action="store_true",
                   help="close the loop through the renderer and the hood detector (real pixels) instead of "
                        "the exact projection of P")
    p.add_argument("--identity", choices=DETECTOR_MODES, default="lock",
                   help="how the target's blob is chosen among the hood blobs, look-alikes or not -- lock (the identity "
                        "lock, flatservo_vision.identity.TargetLock; default), single (the one-car detector, no identity) "
                        "or a rival to compare it with: nearest "
                        "(nearest the last point, no gate) or largest (the largest blob) (default: %(default)s)")
    p.add_argument("--pixel-noise", type=_nonneg(float), default=None, metavar="SIGMA",
                   help="Gaussian noise on the measured image point [px]; with --render: pixel noise std [grey levels]")
    p.add_argument("--latency-steps", type=_nonneg(int), default=None, metavar="N",
                   help="image-pipeline latency in control steps (default: the scenario's camera.latency_s, else "
                        "flatservo_common.timegrid.LATENCY_STEPS, as the graph)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a sweep axis (flatservo_experiments.sweep.AXES: wind, wind_dir, pixel_noise, latency_steps, drop_rate, "
                        "offset_x, offset_y, gain.NAME); repeatable; what sweep.py rows print")
    add_progress_options(p, "stderr")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario).with_target(args.target)
    except ScenarioError as exc:
        print(f"simulate.py: error: {exc}", file=sys.stderr)
        return 2
    from flatservo_experiments.sweep import configure

    params = {}
    for spec in args.set:
        name, eq, value = spec.partition("=")
        try:
            params[name.strip()] = float(value)
        except ValueError:
            eq = ""
        if not eq:
            print(f"simulate.py: error: --set {spec!r}: expected NAME=NUMBER", file=sys.stderr)
            return 2
    if args.wind is not None:
        params["wind"] = args.wind
    if args.pixel_noise is not None:
        params["pixel_noise"] = args.pixel_noise
    if args.latency_steps is not None:
        params["latency_steps"] = args.latency_steps
    if scenario.vehicles:
        return run_vehicles(args, scenario, params)
    try:
        scenario, cfg = configure(scenario, args.controller, params, args.seed, args.duration, args.render, args.identity)
    except ValueError as exc:
        print(f"simulate.py: error: {exc}", file=sys.stderr)
        return 2
    measure = cfg.measure_fn

    tty, next_line = sys.stderr.isatty(), [args.progress_every]

    def progress(t, total):
        if args.quiet:
            return
        if tty:
            print(f"\r  sim t = {t:7.1f} / {total:.0f} s", end="", file=sys.stderr, flush=True)
        elif t >= next_line[0] - 1e-9:  # a log: whole lines, no carriage returns
            next_line[0] += args.progress_every
            print(f"  sim t = {t:.1f} / {total:.0f} s", file=sys.stderr, flush=True)

    log = run(scenario, cfg, progress=progress)
    if not args.quiet and sys.stderr.isatty():
        print(file=sys.stderr)
    metrics = evaluate(log.frames, log.ticks, log.meta)
    metrics["measurement"] = "render+detect" if args.render else "projection"
    if measure is not None:
        metrics["detector_status_counts"] = measure.status_counts
    print(format_summary(metrics, scenario.targets))
    print(f"scenario file: {scenario.source}")
    write_summary(args.summary_json, metrics)
    if args.plots:
        from flatservo_experiments.plots import write_figures

        for f in write_figures(log.frames, log.ticks, log.meta, args.plots):
            print(f"figure: {f}")
    return 0


def write_summary(path, metrics: dict) -> None:
    """--summary-json: every metric as JSON (None: not asked for)."""
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(metrics, indent=2, allow_nan=True) + "\n")
        print(f"summary: {path}")


def run_vehicles(args, scenario, params) -> int:
    """A multi-vehicle scenario (scenario.py `vehicles`): each vehicle's flight (its quadrotor, car,
    camera and controller; the file's wind, each with its own gusts: seed + index), its metrics, and the
    closest approach of the quadrotors (flatservo_experiments.evaluation.closest_approach)."""
    from flatservo_control.modes import MODES
    from flatservo_experiments.evaluation import closest_approach
    from flatservo_experiments.sweep import configure

    logs, out = {}, {"scenario": scenario.name, "vehicles": {}}
    for i, (name, sc, controller) in enumerate(scenario.vehicles):
        mode = controller or args.controller
        if mode not in MODES:
            print(f"simulate.py: error: {scenario.source}: vehicle {name}: controller {mode!r} is not one of {', '.join(MODES)}",
                  file=sys.stderr)
            return 2
        try:
            sc, cfg = configure(sc, mode, params, args.seed + i, args.duration, args.render)
        except ValueError as exc:
            print(f"simulate.py: error: {exc}", file=sys.stderr)
            return 2
        if not args.quiet:
            print(f"  {name}: {mode}", file=sys.stderr, flush=True)
        log = run(sc, cfg)
        m = evaluate(log.frames, log.ticks, log.meta)
        m["measurement"] = "render+detect" if args.render else "projection"
        logs[name], out["vehicles"][name] = log, m
        print(f"== vehicle {name} ==")
        print(format_summary(m, sc.targets))
    d, t, pair = closest_approach({n: (lg.ticks["t"], lg.ticks["state"]) for n, lg in logs.items()})
    out["min_vehicle_distance_m"], out["min_vehicle_distance_t_s"], out["min_vehicle_distance_pair"] = d, t, list(pair)
    print(f"== vehicles ==\n  closest approach of the quadrotors [m]      {d:.2f} ({pair[0]}-{pair[1]} at t = {t:.2f} s)")
    print(f"scenario file: {scenario.source}")
    write_summary(args.summary_json, out)
    if args.plots:
        from flatservo_experiments.plots import write_figures

        for name, log in logs.items():
            for f in write_figures(log.frames, log.ticks, log.meta, args.plots / name):
                print(f"figure: {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
