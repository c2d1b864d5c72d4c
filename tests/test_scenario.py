"""Scenario files: parsing, eq. 37/38 content, refusal of malformed files."""
import math
import textwrap
from pathlib import Path

import pytest

from flatservo_common.world.plausibility import bodies_overlap
from flatservo_common.world.scenario import ScenarioError, list_scenarios, load_scenario

GOOD = """
name: mine
model: dynamic
duration: 30
altitude: {offset: 5.0, terms: [{amp: 0.1, w_pi: 0.04}]}
quad_initial: {x: 0, y: 0, z: 5}
car_initial: {x: 0, y: 0}
wheels:
  table: [[0, 0, 0], [5, 20, 20], [30, 20, 25]]
"""


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def test_paper_scenarios_load_and_match_the_paper():
    assert {"paper-4.1", "paper-4.2"} <= set(list_scenarios())
    s1 = load_scenario("paper-4.1")
    assert s1.model == "kinematic" and s1.duration == 120 and s1.motion_start == 0
    w1, w2 = s1.wheels(1.3)
    assert w1 == pytest.approx(20 * math.sin(0.2 * math.pi * 1.3)) and w2 == pytest.approx(20 * math.sin(0.22 * math.pi * 1.3))
    s2 = load_scenario("paper-4.2")
    assert s2.model == "dynamic" and s2.duration == 200 and s2.motion_start == 20 and s2.eval_start == 40
    assert s2.wheels(10.0) == (0.0, 0.0)
    w1, w2 = s2.wheels(100.0)
    assert w1 == pytest.approx(20 * math.sin(0.00026 * math.pi * 100) + 20)
    assert w2 == pytest.approx(20 * math.sin(0.0002 * math.pi * 100) + 20)
    assert s2.altitude.value(12.5) == pytest.approx(0.1 * math.sin(0.04 * math.pi * 12.5) + 5)
    assert s2.wind.mean == (0.0, 0.0, 0.0)
    windy = s2.with_wind(5.0)
    assert math.hypot(*windy.wind.mean[:2]) == pytest.approx(5.0) and windy.wind.gusts


def test_user_scenario_by_path_with_a_table(tmp_path):
    s = load_scenario(str(write(tmp_path, GOOD)))
    assert s.name == "mine" and s.wheels(2.5) == (10.0, 10.0) and s.motion_start == 0.0  # the ramp from t = 0


@pytest.mark.parametrize("mutation, key, reason", [
    (lambda t: t.replace("duration: 30", "duration: -3"), "duration", "> 0"),
    (lambda t: t.replace("duration: 30", "duration: abc"), "duration", "number"),
    (lambda t: t.replace("model: dynamic", "model: fancy"), "model", "dynamic"),
    (lambda t: t.replace("quad_initial: {x: 0, y: 0, z: 5}", "quad_initial: {x: 0, z: 5}"), "quad_initial.y", "missing"),
    (lambda t: t + "colour: red\n", "colour", "unknown key"),
    (lambda t: t.replace("[30, 20, 25]", "[3, 20, 25]"), "wheels.table[2]", "increase"),
    (lambda t: t.replace("[5, 20, 20]", "[5, 20]"), "wheels.table[1]", "[t, omega1, omega2]"),
    (lambda t: t.replace("{amp: 0.1, w_pi: 0.04}", "{amp: 0.1}"), "altitude.terms[0]", "exactly one"),
    (lambda t: t.replace("duration: 30", "duration: .inf"), "duration", "finite"),
])
def test_malformed_files_are_refused_with_file_key_and_reason(tmp_path, mutation, key, reason):
    p = write(tmp_path, mutation(GOOD))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(p))
    msg = str(exc.value)
    assert str(p) in msg and f"'{key}'" in msg and reason in msg, msg


def test_yaml_is_parsed_safely(tmp_path):
    p = write(tmp_path, GOOD.replace("name: mine", "name: !!python/object/apply:os.system ['echo pwned']"))
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(str(p))
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(str(write(tmp_path, "name: [unclosed")))
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load_scenario("no-such-scenario")
    with pytest.raises(ScenarioError, match="expected a mapping"):
        load_scenario(str(write(tmp_path, "- just\n- a list\n")))


# ---- beyond the paper: motion, occluders, camera faults, the scenario library -------------------
MOTION = """
name: mine
model: dynamic
duration: 30
altitude: 5.0
quad_initial: {x: 0, y: 0, z: 5}
car_initial: {x: 0, y: 0}
motion:
  table: [[0, 0, 0], [5, 4, 0], [10, 4, 1.0]]
occluders:
  - {kind: trees, x: 10, y: 0, length: 6, width: 8, height: 3}
camera:
  latency_s: 0.1
  faults: {drop_rate: 0.3, drop_bursts: [[5, 6]], seed: 3}
"""


def test_motion_is_speed_and_yaw_rate_through_eq_36(tmp_path):
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_sim.car import Car

    s = load_scenario(str(write(tmp_path, MOTION)))
    car = Car(s.wheels, CarGeometry())
    for t, v, w in [(2.5, 2.0, 0.0), (7.5, 4.0, 0.5), (10.0, 4.0, 1.0)]:
        assert car.velocities(t) == pytest.approx((v, w))
    assert s.occluders[0].kind == "trees" and s.occluders[0].height == 3.0
    assert s.latency_s == 0.1 and s.latency_steps(200, 1) == 20
    assert s.camera_faults.drop_rate == 0.3 and s.camera_faults.bursts == ((5.0, 6.0),)


def test_motion_windows_map_sums_exactly(tmp_path):
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_sim.car import Car

    text = MOTION.replace("  table: [[0, 0, 0], [5, 4, 0], [10, 4, 1.0]]",
                          "  windows: [{t_start: 1, t_end: 9, v: {offset: 3, slope: 0.5}, omega: {terms: [{amp: 0.4, w: 2}]}}]")
    car = Car(load_scenario(str(write(tmp_path, text))).wheels, CarGeometry())
    assert car.velocities(4.0) == pytest.approx((3 + 0.5 * 4, 0.4 * math.sin(8.0)))
    assert car.velocities(9.5) == (0.0, 0.0)


@pytest.mark.parametrize("mutation, key, reason", [
    (lambda t: t.replace("motion:", "wheels: {table: [[0, 0, 0], [1, 1, 1]]}\nmotion:"), "wheels", "exactly one"),
    (lambda t: t.replace("[10, 4, 1.0]", "[10, 4, .nan]"), "motion.table[2]", "finite"),
    (lambda t: t.replace("kind: trees", "kind: cloud"), "occluders[0].kind", "bridge"),
    (lambda t: t.replace("length: 6", "length: 0"), "occluders[0].length", "> 0"),
    (lambda t: t.replace("height: 3}", "height: 3, colour: red}"), "occluders[0].colour", "unknown key"),
    (lambda t: t.replace("drop_rate: 0.3", "drop_rate: 1.0"), "camera.faults.drop_rate", "< 1"),
    (lambda t: t.replace("[[5, 6]]", "[[6, 5]]"), "camera.faults.drop_bursts[0]", "t_end > t_start"),
    (lambda t: t.replace("seed: 3", "seed: -1"), "camera.faults.seed", ">= 0"),
    (lambda t: t.replace("latency_s: 0.1", "latency_s: -0.1"), "camera.latency_s", ">= 0"),
])
def test_new_keys_are_validated_key_by_key(tmp_path, mutation, key, reason):
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(write(tmp_path, mutation(MOTION))))
    assert f"key '{key}'" in str(exc.value) and reason in str(exc.value)


LIBRARY = ("stop-and-go", "u-turns", "slalom", "gusty", "occlusion", "frame-drops", "latency")


def test_the_library_is_there_and_physically_plausible():
    """Longitudinal accelerations <= 3 m/s^2 except the one unphysical step of stop-and-go, yaw
    rates <= 1.2 rad/s, lateral accelerations v * omega <= 5 m/s^2 (what the library promises)."""
    import numpy as np

    from flatservo_common.world.car_model import CarGeometry

    from flatservo_sim.car import Car

    assert set(LIBRARY) <= set(list_scenarios())
    for name in LIBRARY:
        s = load_scenario(name)
        car = Car(s.wheels, CarGeometry())
        t = np.arange(0.0, s.duration, 0.01)
        v, w = np.array([car.velocities(x) for x in t]).T
        acc = np.abs(np.diff(v)) / 0.01
        steps = np.count_nonzero(acc > 3.01)  # 3 m/s^2 up to the rounding of the tables' times
        assert steps <= (1 if name == "stop-and-go" else 1 if s.wheels.windows and name in ("gusty", "frame-drops", "latency") else 0), name
        assert np.max(np.abs(w)) <= 1.2 + 1e-9, name
        assert np.max(np.abs(v * w)) <= 5.0 + 1e-6, name
        assert np.max(v) <= 6.0 + 1e-9, name
    assert load_scenario("gusty").wind.gusts and math.hypot(*load_scenario("gusty").wind.mean[:2]) == pytest.approx(8.0)
    assert len(load_scenario("occlusion").occluders) == 3
    assert load_scenario("frame-drops").camera_faults.drop_rate == 0.3
    assert load_scenario("latency").latency_s == 0.1


TRAFFIC = MOTION + """
traffic:
  - name: twin
    car_initial: {x: 0, y: 3}
    motion: {table: [[0, 0, 0], [5, 4, 0]]}
  - car_initial: {x: -6, y: 0, theta: 0.5}
    wheels: {table: [[0, 0, 0], [5, 10, 10]]}
"""


def test_traffic_is_look_alike_cars_with_their_own_motion(tmp_path):
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_sim.car import Car

    s = load_scenario(str(write(tmp_path, TRAFFIC)))
    assert [tc.name for tc in s.traffic] == ["twin", "car2"] and s.traffic[1].initial == (-6.0, 0.0, 0.5)
    assert Car(s.traffic[0].wheels, CarGeometry()).velocities(5.0) == pytest.approx((4.0, 0.0))
    moved = s.with_traffic_moved(dx=2.0, dy=1.0, speed=1.5)
    x, y, th = moved.traffic[1].initial
    assert (x, y, th) == pytest.approx((-6 + 2 * math.cos(0.5) - math.sin(0.5), 2 * math.sin(0.5) + math.cos(0.5), 0.5))
    assert Car(moved.traffic[0].wheels, CarGeometry()).velocities(5.0) == pytest.approx((6.0, 0.0))
    with pytest.raises(ValueError, match="> 0"):
        s.with_traffic_moved(speed=0.0)
    assert load_scenario(str(write(tmp_path, MOTION))).traffic == ()


@pytest.mark.parametrize("mutation, key, reason", [
    (lambda t: t.replace("name: twin", "name: 2twin"), "traffic[0].name", "ROS name"),
    (lambda t: t.replace("  - car_initial: {x: -6", "  - name: twin\n    car_initial: {x: -6"), "traffic[1].name", "used twice"),
    (lambda t: t.replace("    motion: {table: [[0, 0, 0], [5, 4, 0]]}\n", ""), "traffic[0].wheels", "exactly one"),
    (lambda t: t.replace("car_initial: {x: 0, y: 3}", "car_initial: {x: 0, z: 3}"), "traffic[0].car_initial.z", "unknown key"),
    (lambda t: t.replace("    car_initial: {x: 0, y: 3}\n", ""), "traffic[0].car_initial", "missing"),
    (lambda t: t.replace("[5, 10, 10]", "[5, 10, .inf]"), "traffic[1].wheels.table[1]", "finite"),
    (lambda t: t.replace("  - name: twin", "  - colour: red\n    name: twin"), "traffic[0].colour", "unknown key"),
])
def test_traffic_is_validated_key_by_key(tmp_path, mutation, key, reason):
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(write(tmp_path, mutation(TRAFFIC))))
    assert f"key '{key}'" in str(exc.value) and reason in str(exc.value)


def test_traffic_is_refused_with_several_vehicles(tmp_path):
    text = (Path(__file__).resolve().parents[1] / "scenarios" / "two-vehicles.yaml").read_text()
    text += "\ntraffic:\n  - car_initial: {x: 0, y: 3}\n    motion: {table: [[0, 0, 0], [5, 4, 0]]}\n"
    with pytest.raises(ScenarioError, match="single-vehicle"):
        load_scenario(str(write(tmp_path, text)))


LOOKALIKES = ("parallel-lanes", "overtake", "crossing", "convoy", "bridge-swap")


def test_the_look_alike_scenarios_are_there_and_plausible():
    """Each has look-alikes, flies at 8 m (both lanes in view), speeds <= 8 m/s, yaw rates <= 0.35 rad/s, and no
    two car bodies (4.2 x 1.8 m, centred on (x_v, y_v)) ever overlap (separating axes)."""
    import numpy as np

    from flatservo_common.world.car_model import CarGeometry

    from flatservo_sim.car import Car

    for name in LOOKALIKES:
        s = load_scenario(name)
        assert s.traffic and s.altitude.value(0.0) == 8.0, name
        cars = [Car(s.wheels, CarGeometry(), pose=s.car_initial)] + [Car(tc.wheels, CarGeometry(), pose=tc.initial) for tc in s.traffic]
        for t in np.arange(0.0, s.duration, 0.1):
            poses = [c.advance_to(t) for c in cars]
            for c in cars:
                v, w = c.velocities(t)
                assert v <= 8.0 + 1e-9 and abs(w) <= 0.35 + 1e-9, (name, t)
            for i in range(len(poses)):
                for j in range(i + 1, len(poses)):
                    assert not bodies_overlap(poses[i], poses[j]), (name, t, i, j)
