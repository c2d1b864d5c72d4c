"""Sweeps and Monte Carlo (flatservo_experiments.sweep, scripts/sweep.py on dask.distributed).

Fast: axes, points and seeds, configure, a row reproduced by its printed simulate.py command, a failing
run recorded, a 6-run sweep on a LocalCluster with its tables and report, resuming a finished sweep.
Slow: a real `dask scheduler` + 2 `dask worker` processes; a sweep killed midway and resumed."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flatservo_common.world.scenario import load_scenario
from flatservo_experiments.sweep import SweepError, SweepSpec, configure, parse_axis, point_key, points, run_point

ROOT = Path(__file__).resolve().parents[1]
SWEEP = [sys.executable, str(ROOT / "scripts" / "sweep.py")]


def test_axis_specs():
    assert parse_axis("wind", "0:10") == {"uniform": [0.0, 10.0]}
    assert parse_axis("wind", "0:10:3") == {"values": [0.0, 5.0, 10.0]}
    assert parse_axis("gain.lam", "1,2,4") == {"values": [1.0, 2.0, 4.0]}
    assert parse_axis("wind", [1, 2]) == {"values": [1.0, 2.0]}
    assert parse_axis("wind", {"uniform": [2, 3]}) == {"uniform": [2.0, 3.0]}
    for bad in ("x", "3:1", "0:1:2.5", "1:2:3:4"):
        with pytest.raises(SweepError):
            parse_axis("wind", bad)
    with pytest.raises(SweepError, match="unknown sweep axis"):
        parse_axis("gust", "1")
    with pytest.raises(SweepError, match="unknown sweep axis"):
        parse_axis("gain.nope", "1")


def test_points_are_paired_seeded_and_stable():
    spec = SweepSpec(["paper-4.2"], ["improved", "classic"],
                     {"wind": parse_axis("wind", "0:10"), "latency_steps": parse_axis("latency_steps", "1,3"),
                      "gain.k1": parse_axis("gain.k1", "20,28")}, runs=3, master_seed=7)
    ps = points(spec)
    assert len(ps) == 2 * 2 * 3 * 2  # latency cells x gain cells x runs x controllers
    assert len({p["key"] for p in ps}) == len(ps)
    assert points(spec) == ps  # deterministic
    by_cond = {}
    for p in ps:  # one seed and one wind sample per (latency, run): shared by controllers and gains
        by_cond.setdefault((p["latency_steps"], p["run"]), set()).add((p["seed"], p["wind"]))
        assert 0.0 <= p["wind"] <= 10.0 and isinstance(p["latency_steps"], int)
    assert all(len(v) == 1 for v in by_cond.values())
    assert len({next(iter(v))[0] for v in by_cond.values()}) == len(by_cond)  # distinct seeds per condition
    other = points(SweepSpec(["paper-4.2"], ["improved"], spec.axes, runs=3, master_seed=8))
    assert {p["seed"] for p in other}.isdisjoint({p["seed"] for p in ps})
    assert point_key(ps[0]) == ps[0]["key"]


def test_configure_applies_every_axis():
    sc0 = load_scenario("paper-4.2")
    sc, cfg = configure(sc0, "classic", {"wind": 4.0, "wind_dir": 90.0, "drop_rate": 0.2, "offset_x": 1.5, "offset_y": -2.0,
                                         "latency_steps": 3, "pixel_noise": 0.5, "gain.lam": 3.0, "gain.k1": 20.0}, seed=11)
    assert sc.wind.mean[0] == pytest.approx(0.0, abs=1e-12) and sc.wind.mean[1] == pytest.approx(4.0) and sc.wind.gusts
    assert sc.camera_faults.drop_rate == 0.2 and sc.camera_faults.seed == 11
    assert sc.quad_initial[:2] == (sc0.quad_initial[0] + 1.5, sc0.quad_initial[1] - 2.0)
    assert cfg.latency_steps == 3 and cfg.point_noise_px == 0.5 and cfg.seed == 11
    assert cfg.mode.classic_gains.lam == 3.0 and cfg.mode.ibvs_gains.k1 == 20.0 and cfg.mode.name == "classic"
    with pytest.raises(SweepError, match="classic controller"):
        configure(sc0, "improved", {"gain.lam": 3.0}, seed=0)
    with pytest.raises(ValueError):
        configure(sc0, "improved", {"gain.k1": -1.0}, seed=0)


def test_a_row_is_reproduced_by_its_printed_command(tmp_path):
    p = points(SweepSpec(["paper-4.2"], ["classic"], {"wind": parse_axis("wind", "2:6"), "pixel_noise": parse_axis("pixel_noise", "0.5")},
                         duration=6.0, master_seed=3))[0]
    row = run_point(p)
    assert row["status"] == "ok", row["error"]
    out = tmp_path / "m.json"
    cmd = row["command"].split()
    assert cmd[:2] == ["python3", "scripts/simulate.py"]
    r = subprocess.run([sys.executable, str(ROOT / cmd[1])] + cmd[2:] + ["--quiet", "--summary-json", str(out)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    m = json.loads(out.read_text())
    for k in ("pixel_rms_px", "max_tilt_deg", "fov_fraction", "frames"):
        assert m[k] == row[k], k  # bit-identical


def test_a_run_that_raises_is_a_failed_row():
    p = {"scenario": "paper-4.2", "controller": "classic", "run": 0, "seed": 1, "duration": 2.0, "render": False, "gain.lam": 20.0}
    row = run_point(p)
    assert row["status"] == "failed" and row["success"] is False
    assert "GainError" in row["error"] and "lam < kv < w_att" in row["error"]
    assert row["command"].endswith("--set gain.lam=20.0")


def sweep(args, **kw):
    return subprocess.run(SWEEP + args, capture_output=True, text=True, timeout=600, **kw)


def read_table(out):
    import csv

    import pyarrow.parquet as pq

    table = pq.read_table(out / "results.parquet").to_pylist()
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["key"] for r in rows] == [r["key"] for r in table]
    return table


def test_a_six_run_sweep_on_a_local_cluster(tmp_path):
    out = tmp_path / "s"
    args = ["--scenario", "paper-4.2", "--controller", "improved", "--controller", "classic", "--runs", "3", "--wind", "0:10",
            "--duration", "5", "--workers", "2", "--quiet", "--out", str(out), "--report", str(tmp_path / "rep")]
    r = sweep(args)
    assert r.returncode == 0, r.stderr
    rows = read_table(out)
    assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}
    for k in ("seed", "status", "wind", "pixel_rms_px", "fov_fraction", "max_tilt_deg", "success", "command", "run_wall_s"):
        assert k in rows[0], k
    assert all(0 <= r["wind"] <= 10 and math.isfinite(r["pixel_rms_px"]) for r in rows)
    assert len({(r["seed"], r["wind"]) for r in rows}) == 3  # 3 conditions, each flown by both controllers
    rep = (tmp_path / "rep" / "report.md").read_text()
    assert "| paper-4.2 | improved | 3 |" in rep and "| paper-4.2 | classic | 3 |" in rep
    assert (tmp_path / "rep" / "by_wind.png").stat().st_size > 1000
    again = sweep(args)  # resume a finished sweep: nothing runs again
    assert again.returncode == 0, again.stderr
    assert "6 already in" in again.stdout and "0 to run" in again.stdout
    journal = out / "rows.jsonl"
    lines = journal.read_text().splitlines()
    assert len(lines) == 6 and len({json.loads(x)["code"] for x in lines}) == 1
    # rows made by other code (another commit, an edit since) are never taken as this code's: run again
    old = [dict(json.loads(x), code="0" * 16) if i < 2 else json.loads(x) for i, x in enumerate(lines)]
    journal.write_text("".join(json.dumps(x) + "\n" for x in old))
    third = sweep(args)
    assert third.returncode == 0, third.stderr
    assert "2 row(s) in" in third.stdout and "made by other code" in third.stdout and "2 to run" in third.stdout, third.stdout
    assert len(journal.read_text().splitlines()) == 8


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    out = tmp_path / "s"
    r = sweep(["--controller", "classic", "--gain", "lam=2,20", "--duration", "3", "--workers", "2", "--quiet", "--out", str(out)])
    assert r.returncode == 3, (r.returncode, r.stderr)  # 3: some rows failed
    rows = read_table(out)
    st = {r["gain.lam"]: r for r in rows}
    assert st[2.0]["status"] == "ok" and st[20.0]["status"] == "failed" and "GainError" in st[20.0]["error"]
    assert "(1 ok, 1 failed)" in r.stdout


def test_bad_sweep_arguments_are_refused(tmp_path):
    for args, msg in ((["--wind", "a:b"], "axis wind"), (["--controller", "pid"], "unknown controller"),
                      (["--scenario", "nope"], "nope"), (["--graph", "--pixel-noise", "1"], "--graph supports")):
        r = sweep(args + ["--out", str(tmp_path / "x")])
        assert r.returncode == 2 and msg in r.stderr, (args, r.stderr)


def wait_for(cond, timeout, what, proc):
    """Wait on a condition, blocking on `proc`'s exit between looks (no sleep); TimeoutError names `what`."""
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        try:
            proc.wait(timeout=0.2)
        except subprocess.TimeoutExpired:
            continue
        if not cond():
            raise RuntimeError(f"process exited ({proc.returncode}) before {what}")


@pytest.mark.slow
def test_a_sweep_on_an_existing_dask_cluster(tmp_path):
    dask = str(Path(sys.executable).parent / "dask")
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, DASK_DISTRIBUTED__LOGGING__DISTRIBUTED="error")
    procs = [subprocess.Popen([dask, "scheduler", "--scheduler-file", str(sched_file), "--port", "0", "--no-dashboard"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        wait_for(lambda: sched_file.exists() and sched_file.stat().st_size > 0, 60, "the scheduler's file", procs[0])
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--no-dashboard"],
                                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        out = tmp_path / "s"
        r = sweep(["--scheduler", address, "--runs", "4", "--wind", "0:10", "--duration", "4", "--quiet", "--out", str(out)])
        assert r.returncode == 0, r.stderr
        rows = read_table(out)
        assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.mark.slow
def test_a_sweep_killed_midway_resumes(tmp_path):
    out = tmp_path / "s"
    args = ["--runs", "12", "--wind", "0:10", "--duration", "40", "--workers", "2", "--quiet", "--out", str(out)]
    p = subprocess.Popen(SWEEP + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    journal = out / "rows.jsonl"

    def rows_done():
        return len(journal.read_text().splitlines()) if journal.exists() else 0

    try:
        wait_for(lambda: rows_done() >= 2, 300, "2 finished rows in the journal", p)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the sweep and its workers, mid-run
        p.wait()
    first = rows_done()
    assert 2 <= first < 12, first
    r = sweep(args)
    assert r.returncode == 0, r.stderr
    assert f"{first} already in" in r.stdout
    rows = read_table(out)
    assert len(rows) == 12 and len({r["key"] for r in rows}) == 12 and all(r["status"] == "ok" for r in rows)
    assert len(journal.read_text().splitlines()) == 12  # each run once


@pytest.mark.slow
def test_a_sweep_through_the_node_graph(tmp_path):
    out = tmp_path / "s"
    r = sweep(["--graph", "--runs", "2", "--wind", "0:3", "--duration", "3", "--quiet", "--out", str(out)])
    assert r.returncode == 0, r.stdout + r.stderr
    rows = read_table(out)
    assert len(rows) == 2 and all(x["status"] == "ok" for x in rows), rows
    for x in rows:
        assert x["measurement"] == "graph (render+detect, lockstep)" and x["fov_fraction"] == 1.0
        assert x["command"].startswith("python3 scripts/run_graph.py --scenario paper-4.2 --controller improved --seed ")
        assert x["bag_complete"] is True and x["run_cpu_s"] > 0
