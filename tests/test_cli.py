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
    assert "fov_fraction" in r.stdout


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

    checked = 0
    for pkg in ("flatservo_sim", "flatservo_vision", "flatservo_control"):
        for f in (ROOT / "src" / pkg / pkg).rglob("*.py"):
            if f.name.endswith("_node.py") or f.name.startswith("ros_"):
                continue
            checked += 1
            for n in ast.walk(ast.parse(f.read_text())):
                names = [a.name for a in n.names] if isinstance(n, ast.Import) else [n.module or ""] if isinstance(n, ast.ImportFrom) else []
                assert not any(x.split(".")[0] == "rclpy" for x in names), f
    assert checked >= 15


def test_bag_completeness_compares_the_publishers_counts(tmp_path):
    """run_graph's check (exit 4): each topic's count in the bag against its publisher's report."""
    import importlib.util
    import json as _json

    spec = importlib.util.spec_from_file_location("run_graph", Path(__file__).resolve().parents[1] / "scripts" / "run_graph.py")
    rg = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rg)
    nodes = ["plant", "camera", "detector", "ibvs", "controller", "recorder"]
    sent = {"plant": {"/clock": 500, "/quad/odom": 401, "/car/odom": 401}, "camera": {"/camera/image_raw": 61, "/camera/camera_info": 61},
            "detector": {"/vision/target": 61, "/vision/status": 61}, "ibvs": {"/ibvs/reference": 401},
            "controller": {"/controller/command": 401}}
    for n, c in sent.items():
        (tmp_path / f"counts-{n}.json").write_text(_json.dumps({"node": n, "published": c}))
    complete = {t: c for d in sent.values() for t, c in d.items()}
    complete["/clock"] = 120  # best effort: not checked
    assert rg.bag_shortfall(tmp_path, nodes, complete) == []
    short = dict(complete, **{"/camera/image_raw": 19})
    assert rg.bag_shortfall(tmp_path, nodes, short) == ["/camera/image_raw: 19 of 61 published messages recorded (short by 42)"]
    (tmp_path / "counts-ibvs.json").unlink()
    assert rg.bag_shortfall(tmp_path, nodes, complete) == ["/ibvs/reference: ibvs reported no publish count (FileNotFoundError)"]
