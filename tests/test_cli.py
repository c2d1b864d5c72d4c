"""scripts/simulate.py and scripts/bench.py as a user runs them."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def sim(*args, **kw):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), *args],
                          capture_output=True, text=True, timeout=300, **kw)


def test_summary_json_and_plots(tmp_path):
    r = sim("--scenario", "paper-4.2", "--duration", "8", "--summary-json", str(tmp_path / "s.json"),
            "--plots", str(tmp_path / "fig"), "--quiet")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "s.json").read_text())
    for k in ("scenario", "controller", "duration_s", "frames", "fov_fraction", "pixel_rms_px", "pixel_max_px",
              "position_rms_m", "max_tilt_deg", "wall_s", "realtime_factor"):
        assert k in m
    assert m["scenario"] == "paper-4.2" and m["controller"] == "improved" and m["frames"] == 241
    pngs = sorted(p.name for p in (tmp_path / "fig").glob("*.png"))
    assert pngs == ["altitude.png", "attitude.png", "image_error.png", "robot_inputs.png", "target_loss.png", "trajectories.png"]
    assert all((tmp_path / "fig" / p).stat().st_size > 10_000 for p in pngs)
    assert "P in the image" in r.stdout and "tracking:" in r.stdout and "safety:" in r.stdout


def test_bad_arguments_exit_2_with_a_message(tmp_path):
    for args, needle in ((["--controller", "pid"], "invalid choice"), (["--duration", "-5"], "must be"),
                         (["--wind", "nan"], "finite"), (["--scenario", "atlantis"], "unknown scenario"),
                         (["--seed", "x"], "number")):
        r = sim(*args)
        assert r.returncode == 2 and needle in r.stderr, (args, r.stderr)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nmodel: dynamic\n")
    r = sim("--scenario", str(bad))
    assert r.returncode == 2 and str(bad) in r.stderr and "'duration'" in r.stderr


def test_core_modules_never_import_rclpy():
    """Only the ROS edge (`*_node.py`, `ros_*.py`) may import rclpy."""
    import ast

    sys.path.insert(0, str(ROOT / "scripts"))
    from bootstrap import PACKAGES

    checked = 0
    for pkg in PACKAGES:
        for f in (ROOT / "src" / pkg / pkg).rglob("*.py"):
            if f.name.endswith("_node.py") or f.name.startswith("ros_"):
                continue
            checked += 1
            for n in ast.walk(ast.parse(f.read_text())):
                if isinstance(n, ast.Import):
                    names = [a.name for a in n.names]
                else:
                    names = [n.module or ""] if isinstance(n, ast.ImportFrom) else []
                assert not any(x.split(".")[0] == "rclpy" for x in names), f
    assert checked >= 15


def test_bag_completeness_compares_the_publishers_counts(tmp_path):
    """run_graph's check (exit 4, flatservo_bringup.graph.bag_shortfall): each topic's count in the bag against its publisher's report."""
    import json as _json

    from flatservo_bringup import graph as rg
    nodes = ["plant", "camera", "detector", "ibvs", "controller", "recorder"]
    sent = {"plant": {"/clock": 500, "/quad/odom": 401, "/car/odom": 401},
            "camera": {"/camera/image_raw": 61, "/camera/image_raw/compressed": 61, "/camera/camera_info": 61},
            "detector": {"/vision/target": 61, "/vision/status": 61}, "ibvs": {"/ibvs/reference": 401},
            "controller": {"/controller/command": 401}}
    for n, c in sent.items():
        (tmp_path / f"status-{n}.json").write_text(_json.dumps({"node": n, "phase": "exited", "published": c}))
    complete = {t: c for d in sent.values() for t, c in d.items()}
    complete["/clock"] = 120  # best effort: not checked
    assert rg.bag_shortfall(tmp_path, nodes, complete)[0] == []
    short = dict(complete, **{"/camera/image_raw/compressed": 19})
    assert rg.bag_shortfall(tmp_path, nodes, short)[0] == [
        "/camera/image_raw/compressed: 19 of 61 published messages recorded (short by 42)"]
    # the raw images go to the detector, not into the bag unless --record-raw (graph_table.ImageStreams)
    from flatservo_common.graph_table import ImageStreams

    no_raw = {t: c for t, c in complete.items() if t != "/camera/image_raw"}
    assert rg.bag_shortfall(tmp_path, nodes, no_raw)[0] == []
    assert rg.bag_shortfall(tmp_path, nodes, no_raw, streams=ImageStreams("raw", record_raw=True))[0] == [
        "/camera/image_raw: 0 of 61 published messages recorded (short by 61)"]
    (tmp_path / "status-ibvs.json").write_text(_json.dumps({"node": "ibvs", "phase": "running"}))  # died: no final status
    assert rg.bag_shortfall(tmp_path, nodes, complete)[0] == ["/ibvs/reference: ibvs reported no publish count (no final status file)"]


def test_a_start_that_does_not_connect_is_retried_in_a_fresh_domain(tmp_path, monkeypatch):
    """flatservo_bringup.graph.connect: the plant exits 3 "did not connect" on the first attempt -> the graph is
    stopped, the lease released, the attempt's logs kept, and a new domain tried; a second failure
    on the last attempt is left to the main loop (which reports it and exits 1)."""
    import json as _json

    from flatservo_bringup import graph as rg
    attempts, released = [], []

    class FakeGraph:
        def __init__(self, env, log_dir, params, groups=None, namespace=""):
            n = len(attempts)

            class Proc:
                pid = 1000 + n

                def wait(self, timeout=None):
                    if n == 0:
                        return 3
                    raise subprocess.TimeoutExpired("plant", timeout)
            proc = Proc()
            self.log_dir, self.procs, self.n = log_dir, {"plant": (proc, None)}, len(attempts)
            self.logs = ["plant"]
            attempts.append(env)
            (log_dir / "plant.log").write_text(f"attempt {self.n}\n")
            st = ({"phase": "failed", "reason": "not_connected", "missing": ["ibvs waiting: x"]} if self.n == 0
                  else {"phase": "running", "t": 0.0})
            (log_dir / "status-plant.json").write_text(_json.dumps(dict(st, node="plant")))

        def status(self, name):
            return _json.loads((self.log_dir / f"status-{name}.json").read_text())

        def poll(self):
            return {"plant": 3 if self.n == 0 else None}

        def stop(self, names=None, timeout=15.0):
            pass

    class FakeLease:
        def __init__(self, i):
            self.domain_id = i

        def release(self):
            released.append(self.domain_id)

    monkeypatch.setattr(rg, "Graph", FakeGraph)
    bag = tmp_path / "bag"
    bag.mkdir()
    lease, graph = rg.connect(lambda: (FakeLease(len(attempts) + 10), {"ROS_DOMAIN_ID": str(len(attempts) + 10)}),
                              {"plant": {}}, tmp_path, bag, [])
    assert len(attempts) == 2 and released == [10] and lease.domain_id == 11 and graph.n == 1
    assert (tmp_path / "plant.attempt1.log").read_text() == "attempt 0\n"
    assert _json.loads((tmp_path / "status-plant.attempt1.json").read_text())["reason"] == "not_connected"
    assert not bag.exists()  # the failed attempt's (empty) bag is removed before the next recorder starts
