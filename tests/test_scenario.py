"""Scenario files: parsing, eq. 37/38 content, refusal of malformed files."""
import math
import textwrap

import pytest

from flatservo_sim.scenario import ScenarioError, list_scenarios, load_scenario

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
    assert s.name == "mine" and s.wheels(2.5) == (10.0, 10.0) and s.motion_start == 5.0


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
