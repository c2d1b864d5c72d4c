#!/usr/bin/env python3
"""Parameter sweeps and Monte Carlo on dask.distributed: one row per run in DIR/results.parquet and
DIR/results.csv (the run's parameters, seed, status, and every summary metric of simulate.py).

    python3 scripts/sweep.py --scenario paper-4.2 --controller improved --runs 4 --wind 0:10 --duration 20 --out DIR
    python3 scripts/sweep.py --config sweeps/wind-mc.yaml --out DIR --report docs/sweeps/wind-mc
    python3 scripts/sweep.py ... --scheduler tcp://HOST:8786       # an existing Dask cluster

Axes (flags, or `axes:` in a --config YAML file): 'A:B' samples uniformly in [A, B] per run, 'A:B:N'
is a grid of N values, 'A,B,C' a list. --runs N repeats every grid cell N times, each run with its own
seed derived from --seed (printed in the table with the simulate.py command that reproduces the row).
By default a LocalCluster with one single-threaded worker process per core runs the in-process
simulator; --graph runs each point through the node graph (run_graph.py, its own ROS domain each),
at most one graph per 2 cores unless --workers says otherwise.

Resumable: rows are journalled to DIR/rows.jsonl as they finish, each with the digest of the code that
made it (`code_digest`: the content of src/, scenarios/, sweeps/, requirements.txt and this script, committed
or not); re-running the same command skips the rows already there made by the same code and runs again
those made by other code (--retry-failed runs the failed ones again). A run that raises is a row with
status 'failed' and its exception, never lost. --report DIR writes a Markdown summary and PNG figures.
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

from flatservo_bringup.arguments import positive  # noqa: E402
from flatservo_experiments.sweep import AXES, SweepError, SweepSpec, columns, load_rows, parse_axis, points  # noqa: E402

FLAG_AXES = {"wind": "--wind", "wind_dir": "--wind-dir", "pixel_noise": "--pixel-noise", "latency_steps": "--latency-steps",
             "drop_rate": "--drop-rate", "offset_x": "--offset-x", "offset_y": "--offset-y"}


def build_parser():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, default=None, metavar="YAML", help="a sweep file (flags given as well override it)")
    p.add_argument("--scenario", action="append", default=None, help="scenario name or file (repeatable; default paper-4.2)")
    p.add_argument("--worlds", type=int, default=None, metavar="N",
                   help="N generated worlds (generated:DIFFICULTY:SEED, seeds from --worlds-seed), instead of the scenarios")
    p.add_argument("--worlds-seed", type=int, default=0, metavar="S", help="the first generated world's seed (default 0)")
    p.add_argument("--difficulty", default="default", help="generated worlds' difficulty: easy, default or hard (default: %(default)s)")
    p.add_argument("--controller", action="append", default=None, help="paper, improved or classic (repeatable; default improved)")
    p.add_argument("--runs", type=int, default=None, help="runs per grid cell (Monte Carlo; default 1)")
    p.add_argument("--seed", type=int, default=None, help="master seed (default 0)")
    p.add_argument("--duration", type=positive, default=None, metavar="S", help="simulated seconds (default: the scenario's)")
    p.add_argument("--render", action="store_true", help="close the loop through the renderer and detector (slower)")
    for name, flag in FLAG_AXES.items():
        p.add_argument(flag, dest=name, default=None, metavar="SPEC", help=f"{AXES[name]}: A:B | A:B:N | A,B,...")
    p.add_argument("--gain", action="append", default=[], metavar="NAME=SPEC", help="a gain axis, e.g. lam=1,2,4 or k1=20:40:3")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="results directory")
    p.add_argument("--scheduler", default=None, metavar="ADDR", help="address of a running Dask scheduler (tcp://HOST:8786)")
    p.add_argument("--workers", type=int, default=None, help="local workers (default: one per core; --graph: one per 2 cores)")
    p.add_argument("--graph", action="store_true", help="run each point through the node graph (axes: wind, latency_steps)")
    p.add_argument("--retry-failed", action="store_true", help="run the rows that failed before again")
    p.add_argument("--report", type=Path, default=None, metavar="DIR", help="write report.md and PNG figures there")
    p.add_argument("--record", default=None, metavar="NAME",
                   help="also write the measurement record docs/data/NAME.json (every run's key figures, the command, time, "
                        "commit) and render the documents' blocks from the records (scripts/records.py)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def spec_from_args(args) -> SweepSpec:
    d = {}
    if args.config:
        import yaml

        try:
            d = yaml.safe_load(args.config.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise SweepError(f"{args.config}: cannot read the sweep file: {exc}") from None
        if not isinstance(d, dict):
            raise SweepError(f"{args.config}: a sweep file is a mapping")
    spec = SweepSpec.from_dict(d)
    if args.scenario:
        spec.scenarios = args.scenario
    if args.worlds is not None:  # generated worlds instead of (or with --scenario, besides) named ones
        from flatservo_experiments.sweep import world_names

        worlds = world_names(args.worlds, args.worlds_seed, args.difficulty)
        spec.scenarios = (args.scenario or []) + worlds
    if args.controller:
        spec.controllers = args.controller
    if args.runs is not None:
        spec.runs = args.runs
    if args.seed is not None:
        spec.master_seed = args.seed
    if args.duration is not None:
        spec.duration = args.duration
    spec.render = spec.render or args.render
    for name in FLAG_AXES:
        if getattr(args, name) is not None:
            spec.axes[name] = parse_axis(name, getattr(args, name))
    for g in args.gain:
        name, eq, text = g.partition("=")
        if not eq:
            raise SweepError(f"--gain {g!r}: expected NAME=SPEC")
        spec.axes["gain." + name.strip()] = parse_axis("gain." + name.strip(), text)
    spec.__post_init__()
    from flatservo_common.world.scenario import GENERATED_PREFIX, ScenarioError, load_scenario, parse_generated_name
    from flatservo_control.modes import MODES

    for c in spec.controllers:
        if c not in MODES:
            raise SweepError(f"unknown controller {c!r}; choose from {', '.join(MODES)}")
    for s in spec.scenarios:
        if s.startswith(GENERATED_PREFIX):  # checked by name: generating 1,000 worlds here would take minutes
            try:
                parse_generated_name(s)
            except ScenarioError as exc:
                raise SweepError(str(exc)) from None
            continue
        try:
            sc = load_scenario(s)
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
        if sc.vehicles:  # a sweep row is one vehicle's flight: refuse rather than sweep the first vehicle alone
            raise SweepError(f"{s}: a scenario with {len(sc.vehicles)} vehicles cannot be swept (one flight per row); "
                             "simulate.py runs it")
    if args.graph:
        bad = [a for a in spec.axes if a not in ("wind", "latency_steps")]
        if bad or spec.render:
            raise SweepError(f"--graph supports the axes wind and latency_steps only (the graph renders anyway); got {bad}")
    return spec


def write_tables(out: Path, rows: list[dict]) -> None:
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = columns(rows)
    table = [{c: r.get(c) for c in cols} for r in rows]
    pq.write_table(pa.Table.from_pylist(table), out / "results.parquet.tmp")
    os.replace(out / "results.parquet.tmp", out / "results.parquet")
    with open(out / "results.csv.tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(table)
    os.replace(out / "results.csv.tmp", out / "results.csv")


CODE_PATHS = ("src", "scenarios", "sweeps", "requirements.txt", "scripts/sweep.py")
"""What a sweep's rows depend on (at least records.DEPENDS' "sweep-" paths; the graph's too: all of src/)."""


def code_digest(root: Path = ROOT, paths=CODE_PATHS) -> str:
    """SHA-256 of the working tree's files under `paths` (tracked or not, ignored ones left out), names and
    content: rows journalled under one digest were made by the same code, whether or not it was committed."""
    import hashlib
    import subprocess

    r = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--", *paths],
                       cwd=root, capture_output=True, check=True)
    h = hashlib.sha256()
    for name in sorted(set(n for n in r.stdout.decode().split("\0") if n)):
        f = root / name
        if f.is_file():
            h.update(name.encode() + b"\0" + hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()[:16]


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        spec = spec_from_args(args)
    except SweepError as exc:
        print(f"sweep.py: error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.out / "rows.jsonl"
    todo = points(spec)
    code = code_digest()
    journalled = load_rows(journal)
    done = {r["key"]: r for r in journalled if r.get("code") == code}
    other = len({r["key"] for r in journalled} - set(done))
    if other:
        print(f"sweep: {other} row(s) in {journal} were made by other code (not {code}): run again", flush=True)
    if args.retry_failed:
        done = {k: r for k, r in done.items() if r.get("status") == "ok"}
    keys = {p["key"] for p in todo}
    pending = [p for p in todo if p["key"] not in done]
    print(f"sweep: {len(todo)} runs ({len(spec.scenarios)} scenario(s) x {len(spec.controllers)} controller(s) x "
          f"{len(todo) // max(1, len(spec.scenarios) * len(spec.controllers))} point(s)); {len(todo) - len(pending)} already "
          f"in {journal}, {len(pending)} to run", flush=True)
    (args.out / "sweep.json").write_text(json.dumps(
        {"scenarios": spec.scenarios, "controllers": spec.controllers, "axes": spec.axes, "runs": spec.runs,
         "seed": spec.master_seed, "duration": spec.duration, "render": spec.render, "graph": args.graph,
         "command": "python3 scripts/sweep.py " + " ".join(argv if argv is not None else sys.argv[1:])}, indent=2) + "\n")
    wall0 = time.monotonic()
    failed = 0
    if pending:
        failed = run_pending(args, pending, journal, done, code)
    rows = [done[p["key"]] for p in todo if p["key"] in done]
    write_tables(args.out, rows)
    wall = time.monotonic() - wall0
    ok = sum(1 for r in rows if r.get("status") == "ok")
    print(f"sweep: {len(rows)} rows ({ok} ok, {len(rows) - ok} failed) in {wall:.1f} s -> {args.out / 'results.parquet'}, "
          f"{args.out / 'results.csv'}")
    if len(rows) < len(keys):
        print(f"sweep.py: error: {len(keys) - len(rows)} runs have no row", file=sys.stderr)
        return 1
    command = "python3 scripts/sweep.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.report:
        from flatservo_experiments.sweep_report import write_report

        for f in write_report(rows, spec, args.report, command):
            print(f"report: {f}")
    if args.record:
        from records import make_record, render_all, save

        from flatservo_experiments.sweep_report import record_figures

        path = save(make_record(args.record, command, record_figures(rows, spec)))
        print(f"record: {path.relative_to(ROOT)}")
        for line in render_all():
            print(f"sweep.py: {line}", file=sys.stderr)
    return 0 if not failed else 3


def run_pending(args, pending, journal: Path, done: dict, code: str) -> int:
    """Run the pending points on Dask; journal each row (with `code`, the digest of the code that made it) as it
    arrives. -> the number of failed rows."""
    import logging

    from distributed import Client, LocalCluster, as_completed

    from flatservo_experiments.sweep import run_graph_point, run_point

    import dask

    logging.getLogger("distributed").setLevel(logging.ERROR)
    # the workers' statistical profiler (a thread sampling every 10 ms) cost ~30 % per run here (measured: 6.0 vs
    # 4.6 s per 200 s run; 5.2 s without it); off for the local cluster (an external cluster keeps its own config)
    dask.config.set({"distributed.worker.profile.enabled": False})
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler, timeout="30s")
    else:
        cores = os.cpu_count() or 1
        n = args.workers or (max(1, cores // 2) if args.graph else cores)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    fn = run_graph_point if args.graph else run_point
    extra = {"repo_root": str(ROOT)} if args.graph else {}
    failed = 0
    try:
        futures = {client.submit(fn, dict(p, **extra) if extra else p, key=f"run-{p['key']}", pure=False): p for p in pending}
        bar = None
        if not args.quiet:
            from tqdm import tqdm

            bar = tqdm(total=len(futures), unit="run", file=sys.stderr, dynamic_ncols=True)
        with open(journal, "a+b") as jb:  # a line cut short by a kill: end it, so the next row starts a line
            if jb.tell() > 0:
                jb.seek(-1, os.SEEK_END)
                if jb.read(1) != b"\n":
                    jb.write(b"\n")
        with open(journal, "a") as jf:
            for fut in as_completed(futures):
                p = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # the worker died or the task could not run: still a row
                    row = dict(p, status="failed", error=f"{type(exc).__name__}: {exc}", success=False)
                row.pop("repo_root", None)
                row["code"] = code
                failed += row.get("status") != "ok"
                jf.write(json.dumps(row) + "\n")
                jf.flush()
                os.fsync(jf.fileno())
                done[row["key"]] = row
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(failed=failed)
        if bar is not None:
            bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return failed


if __name__ == "__main__":
    sys.exit(main())
