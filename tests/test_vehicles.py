"""Several vehicles in one scenario (scenario.py `vehicles`): the schema, and simulate.py flying each
vehicle with the closest approach of the quadrotors (fast: in-process). Through the graph:
tests/test_graph_vehicles.py (slow)."""
import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from flatservo_common.world.scenario import ScenarioError, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]


def two_vehicles() -> dict:
    return yaml.safe_load((ROOT / "scenarios" / "two-vehicles.yaml").read_text())


def test_each_vehicle_is_the_file_with_its_own_entries():
    sc = load_scenario("two-vehicles")
    (n1, v1, c1), (n2, v2, c2) = sc.vehicles
    assert (n1, n2) == ("uav1", "uav2") and sc.vehicle == "uav1" and c1 is c2 is None
    assert v1.quad_initial == (0.4, 0.3, 5.9, 0.0) and v1.altitude.offset == 6.0
    assert v2.quad_initial[:2] == (45.3, -29.6) and v2.car_initial[2] == pytest.approx(1.5708) and v2.altitude.offset == 7.0
    assert v1.duration == v2.duration == 60.0 and v1.wheels == v2.wheels  # shared: the file's; own: the entry's


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d.update(vehicles=[{"name": "uav1"}]), "at least two vehicles"),
    (lambda d: d["vehicles"][1].update(name="uav1"), "'uav1' is used twice"),
    (lambda d: d["vehicles"][1].update(name="2nd"), "expected a ROS name"),
    (lambda d: d["vehicles"][1].update(wind={"speed": 3}), "wind"),
    (lambda d: d["vehicles"][1].update(altitude={"offset": 1.0}), "vehicles[1] (uav2): key 'altitude': z_d(t) dips below"),
])
def test_the_vehicles_schema_refuses_naming_the_entry(edit, needle):
    d = copy.deepcopy(two_vehicles())
    edit(d)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, "tv.yaml")
    assert needle in str(e.value) and "tv.yaml" in str(e.value), str(e.value)


def test_simulate_flies_every_vehicle_and_reports_the_closest_approach(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "simulate.py"), "--scenario", "two-vehicles", "--duration", "30",
                        "--summary-json", str(tmp_path / "s.json"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "s.json").read_text())
    assert set(m["vehicles"]) == {"uav1", "uav2"}
    for name, v in m["vehicles"].items():
        assert v["fov_fraction"] == 1.0 and v["pixel_rms_px"] < 1.0 and v["min_altitude_m"] > 5.0, (name, v)
    # the paths cross 5 s apart: the closest approach is near the crossing, well apart
    assert 5.0 < m["min_vehicle_distance_m"] < 20.0 and 10.0 < m["min_vehicle_distance_t_s"] < 25.0, m
    assert "== vehicle uav2 ==" in r.stdout and "closest approach" in r.stdout


def test_closest_approach():
    import numpy as np

    from flatservo_experiments.evaluation import closest_approach

    t = np.arange(5) * 1.0
    a = np.array([[x, 0.0, 5.0] for x in range(5)])
    b = np.array([[4.0 - x, 1.0, 5.0] for x in range(5)])
    d, tt, pair = closest_approach({"b": (t, b), "a": (t, a)})
    assert d == pytest.approx(1.0) and tt == 2.0 and pair == ("a", "b")


def test_sweep_refuses_a_multi_vehicle_scenario(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "sweep.py"), "--scenario", "two-vehicles", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "2 vehicles cannot be swept" in r.stderr, r.stdout + r.stderr
