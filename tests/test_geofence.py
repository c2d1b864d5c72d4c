"""The altitude geofence (flatservo_common.world.geofence): the scenario schema, the ibvs node's parameters
and the run-time clamp refuse or stop any altitude setpoint under the floor (the envelope's 2 m, the
car's roof + clearance) or over the ceiling. Fast: the core in-process, the nodes for seconds."""
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from flatservo_common.world.geofence import (
    MAX_ALTITUDE_M, MIN_ALTITUDE_M, ROOF_CLEARANCE_M, AltitudeFence, altitude_floor, check_profile, profile_extremes,
)
from flatservo_common.world.profiles import SineTerm, SinusoidSum, sinsum_from_params, sinsum_to_params
from flatservo_common.world.scenario import ScenarioError, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]


def scenario_with_altitude(alt: dict, duration=60.0) -> dict:
    data = yaml.safe_load((ROOT / "scenarios" / "paper-4.2.yaml").read_text())
    data["altitude"], data["duration"] = alt, duration
    return data


def test_the_floor_is_the_envelope_or_the_roof_plus_clearance():
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_experiments.evaluation import SAFETY_ENVELOPE

    assert ("min_altitude_m", ">=", MIN_ALTITUDE_M) in SAFETY_ENVELOPE  # one number for both
    assert altitude_floor() == pytest.approx(CarGeometry().roof_height + ROOF_CLEARANCE_M) == pytest.approx(2.95)
    assert altitude_floor(0.2) == MIN_ALTITUDE_M  # a low car: the envelope's floor


@pytest.mark.parametrize("alt, why", [({"offset": -3.0}, "below the altitude floor"), ({"offset": 0.5}, "below the altitude floor"),
                                      ({"offset": 5.0, "terms": [{"amp": 2.5, "w": 0.5}]}, "first at t = 8.2"),
                                      ({"offset": 5.0, "slope": -0.05}, "first at t = 41"),
                                      ({"offset": 150.0}, "above the altitude ceiling")])
def test_the_scenario_schema_refuses_a_profile_outside_the_fence(alt, why):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(scenario_with_altitude(alt), "x.yaml")
    assert "x.yaml" in str(e.value) and "altitude" in str(e.value) and why in str(e.value), str(e.value)


def test_every_library_scenario_is_inside_the_fence():
    from flatservo_common.world.scenario import list_scenarios

    for name in list_scenarios():
        sc = load_scenario(name)
        lo, _, hi, _ = profile_extremes(sc.altitude, sc.duration)
        assert altitude_floor() <= lo <= hi <= MAX_ALTITUDE_M, name


def test_profile_extremes_bounded_and_unbounded():
    z = SinusoidSum(5.0, (SineTerm(1.0, 2.0, 0.0),), 0.0)
    lo, tlo, hi, thi = profile_extremes(z, 10.0)
    assert lo == pytest.approx(4.0, abs=1e-3) and math.sin(2.0 * tlo) == pytest.approx(-1.0, abs=1e-3)
    assert hi == pytest.approx(6.0, abs=1e-3)
    assert profile_extremes(z, None)[0] == 4.0 and profile_extremes(z, None)[2] == 6.0
    down = SinusoidSum(5.0, (), -0.01)
    assert check_profile(down, 100.0, 2.95) is None  # 4 m at 100 s: fine on that run
    assert "negative slope" in check_profile(down, None, 2.95)  # unbounded: it will cross
    assert sinsum_from_params(**{k.split("_", 1)[1]: v for k, v in sinsum_to_params(z, "altitude").items()}) == z
    with pytest.raises(ValueError, match="one value per term"):
        sinsum_from_params(5.0, 0.0, [1.0], [], [0.0])


def test_the_fence_clamps_and_counts():
    f = AltitudeFence(3.0, 50.0)
    assert f.apply((5.0, 1.0, 0.5, 0.0, 0.0)) == (5.0, 1.0, 0.5, 0.0, 0.0) and f.clamped == 0
    assert f.apply((1.0, -2.0, 0.0, 0.0, 0.0)) == (3.0, 0.0, 0.0, 0.0, 0.0) and f.clamped == 1 and f.last == 1.0
    assert f.apply((60.0, 2.0, 0.0, 0.0, 0.0)) == (50.0, 0.0, 0.0, 0.0, 0.0) and f.clamped == 2
    assert f.apply((math.nan,) * 5)[0] == 3.0
    for bad in ((0.0, 10.0), (5.0, 4.0), (math.nan, 10.0)):
        with pytest.raises(ValueError):
            AltitudeFence(*bad)


@pytest.mark.parametrize("mode", ["improved", "classic"])
def test_the_generator_never_commands_below_the_floor(mode):
    """A z_d(t) that (bypassing the schema) goes to -3 m: every reference z stays at the floor, counted."""
    from flatservo_control.generator import make_generator
    from flatservo_control.modes import mode_config
    from flatservo_vision.camera import PinholeCamera

    gen = make_generator(PinholeCamera(640, 480, 400.0, 400.0, 320.0, 240.0), mode_config(mode), (0.0, 0.0, 0.0), 0.9)
    z = SinusoidSum(-3.0)
    zs = [gen.step(k * 0.005, 0.005, z.derivatives(k * 0.005, 4))[0].z for k in range(50)]
    assert all(r[0] == pytest.approx(altitude_floor()) and r[1:] == (0.0,) * 4 for r in zs)
    assert gen.fence.clamped == 50


def run_node(module, params, timeout=60):
    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env

    with DomainLease() as lease:
        args = ["--ros-args"] + sum((["-p", f"{k}:={v}"] for k, v in params.items()), [])
        return subprocess.run([sys.executable, "-m", module, *args], env=ros_env(lease.domain_id), capture_output=True,
                              text=True, timeout=timeout)


@pytest.mark.parametrize("params, needle", [({"altitude_offset": 1.0}, "below the altitude floor 2.95 m"),
                                            ({"altitude_offset": 5.0, "altitude_slope": -0.1}, "negative slope"),
                                            ({"altitude_offset": 5.0, "altitude_slope": -0.1, "duration": 40.0}, "first at t = 20.5"),
                                            ({"altitude_offset": 5.0, "altitude_amp": "[1.0]"}, "one value per term"),
                                            ({"altitude_floor": 1.0}, "below the safe minimum 2.95"),
                                            ({"altitude_ceiling": 2.0}, "parameter 'altitude_ceiling'")])
def test_the_ibvs_node_refuses_an_altitude_outside_the_fence(params, needle):
    r = run_node("flatservo_control.ibvs_node", params)
    assert r.returncode == 2 and needle in r.stderr and "ibvs:" in r.stderr and "Traceback" not in r.stderr, r.stdout + r.stderr


def test_simulate_and_run_graph_refuse_a_scenario_under_the_floor(tmp_path):
    """Tried as a new user would: an altitude offset of -3 m, or 0.5 m (below the car's roof)."""
    for offset in (-3.0, 0.5):
        f = tmp_path / f"low{offset}.yaml"
        f.write_text(yaml.safe_dump(scenario_with_altitude({"offset": offset}, 20.0)))
        for script in ("simulate.py", "run_graph.py"):
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / script), "--scenario", str(f)], capture_output=True,
                               text=True, timeout=120)
            assert r.returncode == 2 and "below the altitude floor 2.95 m" in r.stderr and "Traceback" not in r.stderr, (script, r.stderr)
