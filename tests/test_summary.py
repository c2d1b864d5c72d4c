"""The newcomer's view (fast): short runs give finite figures and say how they were evaluated; the
grouped summary with units and a verdict against the scenario's targets."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from flatservo_experiments.evaluation import evaluation_start
from flatservo_common.world.scenario import ScenarioError, load_scenario, parse_scenario
from flatservo_experiments.summary import format_summary, verdict

ROOT = Path(__file__).resolve().parents[1]
META = {"eval_start_s": 40.0, "motion_start_s": 20.0, "duration_s": 30.0}


def test_the_window_moves_to_what_a_short_run_has():
    assert evaluation_start(dict(META, duration_s=200.0), 200.0) == (40.0, None)
    t0, note = evaluation_start(META, 30.0)
    assert t0 == 20.0 and "from the car's start, t = 20 s" in note and "ends before" in note
    t0, note = evaluation_start(dict(META, duration_s=5.0), 5.0)
    assert t0 == 0.0 and note.startswith("no frames after the car started")


def test_simulate_30_s_prints_finite_tracking_figures():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), "--duration", "30", "--summary-json", "/dev/stdout",
                        "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout[r.stdout.index("\n{") + 1:r.stdout.rindex("}") + 1])
    for k in ("pixel_rms_px", "pixel_max_px", "position_rms_m", "fov_fraction"):
        assert math.isfinite(m[k]), (k, m[k])
    assert m["frames_in_window"] > 250 and m["eval_window_s"][0] == 20.0
    assert "evaluated from the car's start" in r.stdout and "nan" not in r.stdout.split("\n{")[0].lower()
    assert "verdict: not judged" in r.stdout  # the targets are for the full window


def test_progress_lines_when_not_a_terminal():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), "--duration", "12", "--progress-every", "5"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "\r" not in r.stderr
    assert [ln.strip() for ln in r.stderr.splitlines() if "sim t" in ln] == ["sim t = 5.0 / 12 s", "sim t = 10.0 / 12 s"]


def test_verdict_against_targets():
    targets = load_scenario("paper-4.2").targets
    assert ("pixel_rms_px", "<=", 2.0) in targets and ("fov_fraction", ">=", 1.0) in targets
    good = {"fov_fraction": 1.0, "pixel_rms_px": 0.3, "position_rms_m": 0.01, "max_tilt_deg": 20.0}
    assert verdict(good, targets)[0] is True
    bad = dict(good, pixel_rms_px=2.5)
    ok, lines = verdict(bad, targets)
    assert ok is False and any(ln.strip().startswith("NOT MET  pixel_rms_px 2.5") for ln in lines)
    assert verdict(dict(good, pixel_rms_px=math.nan), targets)[0] is False  # no figure is not a pass
    assert verdict(good, ())[0] is None


def test_summary_groups_units_and_headline():
    m = {"scenario": "paper-4.2", "controller": "improved", "duration_s": 200.0, "fov_fraction": 1.0, "pixel_rms_px": 0.318,
         "max_tilt_deg": 31.2, "wall_s": 144.0, "realtime_factor": 1.39, "flight_realtime_factor": 1.45,
         "cpu_s_per_node": {"plant": 33.5, "camera": 50.3}, "eval_window_s": [40.0, 200.0], "eval_window_note": None,
         "reference_limited_steps": 530}
    text = format_summary(m, load_scenario("paper-4.2").targets)
    lines = text.splitlines()
    assert lines[0].startswith("paper-4.2 / improved: 200 s simulated")
    assert "P in the image 100 %" in lines[1] and "pixel RMS 0.318 px" in lines[1]
    assert "verdict: TARGETS NOT MET" in text  # position_rms_m missing: not a pass
    for head in ("tracking:", "safety:", "timing:", "diagnostics (keys as in --summary-json):"):
        assert head in lines
    assert text.index("timing:") < text.index("diagnostics") and "reference_limited_steps" in text.split("diagnostics")[1]
    assert "real-time factor, whole run [x]" in text and "real-time factor, flight alone [x]" in text
    assert "CPU per node [s]" in text and "plant 33.5, camera 50.3" in text


@pytest.mark.parametrize("targets, needle", [({"pixel_rms_px": "< 2"}, "evaluation.targets.pixel_rms_px"),
                                             ({"happiness": ">= 1"}, "unknown key")])
def test_bad_targets_are_refused(targets, needle):
    import yaml

    data = yaml.safe_load((ROOT / "scenarios" / "paper-4.2.yaml").read_text())
    data["evaluation"]["targets"] = targets
    with pytest.raises(ScenarioError, match=needle):
        parse_scenario(data, "x.yaml")
