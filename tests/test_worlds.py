"""Generated worlds (flatservo_common.world.generate) and the plausibility and reachability rules
(flatservo_common.world.plausibility): valid, plausible, reachable, reproducible; the rules catch what
they promise to catch."""
import dataclasses
import math

import pytest
import yaml

from flatservo_common.world.generate import DIFFICULTIES, WorldError, generate_world, knobs
from flatservo_common.world.plausibility import (AirframeLimits, CarLimits, body_gap, bodies_overlap, car_track,
                                                 motion_figures, plausibility_problems, reachability_problems,
                                                 scenario_tracks, world_problems)
from flatservo_common.world.scenario import ScenarioError, load_scenario, parse_scenario

SEEDS = {"default": (0, 1, 2, 3, 4, 5), "easy": (0, 1), "hard": (0, 1)}


@pytest.fixture(scope="module")
def worlds():
    return {(d, s): generate_world(s, d) for d, seeds in SEEDS.items() for s in seeds}


def test_generated_worlds_are_valid_plausible_reachable_and_inside_their_knobs(worlds):
    for (difficulty, seed), w in worlds.items():
        sc = parse_scenario(w, f"generated:{difficulty}:{seed}")
        assert world_problems(sc) == [], (difficulty, seed)
        k = knobs(difficulty)
        tracks = scenario_tracks(sc)
        f = motion_figures(tracks[0])
        assert f["v_max"] <= k.v_max + 1e-6 and f["brake"] <= k.brake_hard + 0.05 and f["lat"] <= k.lat_max + 1e-6, (difficulty, seed)
        assert len(sc.occluders) <= k.occluders_max and len(sc.traffic) <= k.traffic_max
        assert math.hypot(*sc.wind.mean[:2]) <= k.wind_max + 1e-9 and sc.wind.gusts
        assert 0 <= sc.latency_steps(200, 0) <= k.latency_steps_max and sc.camera_faults.drop_rate <= k.drop_rate_max
        assert 0 <= sc.point_noise_px <= k.noise_px_max
        for o in sc.occluders:  # across the road within angle_max of square, or beside it: under the quadrotor
            assert o.height <= sc.altitude.offset - sum(abs(t.amp) for t in sc.altitude.terms) - 1.5 + 1e-9


def test_a_world_is_reproducible_from_its_seed_and_through_its_file(worlds, tmp_path):
    assert generate_world(3) == worlds[("default", 3)]
    assert generate_world(4) != worlds[("default", 3)]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(worlds[("default", 3)], sort_keys=False))
    a, b = load_scenario(str(path)), load_scenario("generated:default:3")
    assert dataclasses.replace(a, source="") == dataclasses.replace(b, source="")


def test_the_default_difficulty_draws_what_the_issue_asks_for(worlds):
    """Over the fixed seeds: occluders and look-alikes appear, manoeuvres vary, and the knobs order the
    difficulties (easy <= default <= hard on every range)."""
    descs = " ".join(w["description"] for (d, _), w in worlds.items() if d == "default")
    assert "occluder(s) (" in descs and "look-alike(s) (" in descs
    assert sum(m in descs for m in ("u_turn", "figure_eight", "lane_change", "weave", "hard_brake", "stop")) >= 4
    e, d, h = (knobs(x) for x in ("easy", "default", "hard"))
    for name in ("v_max", "accel", "brake_hard", "jerk", "lat_max", "occluders_max", "angle_max_deg", "traffic_max",
                 "wind_max", "latency_steps_max", "drop_rate_max", "noise_px_max"):
        assert getattr(e, name) <= getattr(d, name) <= getattr(h, name), name
    assert set(DIFFICULTIES) == {"easy", "default", "hard"}


def test_bad_seeds_and_difficulties_are_refused_with_the_reason():
    with pytest.raises(WorldError, match="seed"):
        generate_world(-1)
    with pytest.raises(WorldError, match="difficulty"):
        generate_world(0, "brutal")
    with pytest.raises(ScenarioError, match="difficulty"):
        load_scenario("generated:brutal:1")
    with pytest.raises(ScenarioError, match="generated:DIFFICULTY:SEED"):
        load_scenario("generated:default:x")


def test_the_airframe_limits_are_the_controllers_and_the_airframes():
    from flatservo_common.world.vehicle import QuadrotorParams
    from flatservo_common.world.wind import WindParams
    from flatservo_control.modes import PSI_DD_MAX, REF_TILT_DEG, V_MAX_MPS

    a = AirframeLimits()
    assert (a.tilt_limit_deg, a.v_max, a.yaw_acc_max) == (REF_TILT_DEG, V_MAX_MPS, PSI_DD_MAX)
    assert (a.mass, a.cda, a.rho) == (QuadrotorParams().mass, WindParams().cda, WindParams().rho)


BASE = {"name": "t", "model": "dynamic", "duration": 20.0, "altitude": {"offset": 8.0},
        "quad_initial": {"x": 0, "y": 0, "z": 8}, "car_initial": {"x": 0, "y": 0, "theta": 0}}


def _sc(**kw):
    return parse_scenario({**BASE, **kw})


def test_the_rules_catch_what_they_promise():
    ramp = [[0, 0, 0], [2, 0, 0], [6, 8, 0], [20, 8, 0]]  # 2 m/s^2 to 8 m/s, then cruise: plausible
    assert world_problems(_sc(motion={"table": ramp})) == []
    fast = _sc(motion={"table": [[0, 0, 0], [2, 0, 0], [3, 11, 0], [20, 11, 0]]})
    why = " ".join(plausibility_problems(fast))
    assert "speed 11.00" in why and "acceleration 11.00" in why
    assert any("P needs" in p for p in reachability_problems(fast))
    spin = _sc(motion={"table": [[0, 0, 0], [2, 0, 0], [4, 1.0, 0], [6, 1.0, 0.8], [20, 1.0, 0.8]]})  # 1.25 m radius
    assert any("turning radius" in p for p in plausibility_problems(spin))
    windy = _sc(motion={"table": ramp}, wind={"speed": 14.0, "direction_deg": 180.0})  # 8 m/s into 14 m/s of wind
    assert any("drag" in p for p in reachability_problems(windy)) and plausibility_problems(windy) == []
    crash = _sc(motion={"table": ramp}, traffic=[{"name": "ahead", "car_initial": {"x": 30, "y": 0},
                                                  "motion": {"table": [[0, 0, 0], [20, 0, 0]]}}])
    assert any("overlap" in p for p in plausibility_problems(crash))
    low = _sc(motion={"table": ramp}, occluders=[{"kind": "bridge", "x": 60, "y": 0, "length": 20, "width": 8, "height": 7.0}])
    assert any("under the lowest altitude" in p for p in plausibility_problems(low))
    start = _sc(motion={"table": ramp}, occluders=[{"kind": "bridge", "x": 0, "y": 0, "length": 20, "width": 8, "height": 5.0}])
    assert any("before the target can be acquired" in p for p in plausibility_problems(start))
    near = _sc(motion={"table": ramp}, traffic=[{"name": "twin", "car_initial": {"x": 0, "y": 3.5},
                                                 "motion": {"table": ramp}}])
    assert any("while it is acquired" in p for p in plausibility_problems(near))


def test_body_gap_and_overlap():
    assert bodies_overlap((0, 0, 0), (4.0, 0, 0)) and body_gap((0, 0, 0), (4.0, 0, 0)) == 0.0
    assert body_gap((0, 0, 0), (5.2, 0, 0)) == pytest.approx(1.0)       # bumper to bumper
    assert body_gap((0, 0, 0), (0, 3.5, 0)) == pytest.approx(1.7)       # side by side, adjacent lanes
    assert body_gap((0, 0, 0), (0, 4.0, math.pi / 2)) == pytest.approx(4.0 - 0.9 - 2.1)


def test_car_track_is_the_plants_integrator():
    from flatservo_sim.car import Car

    sc = load_scenario("generated:default:2")
    tr = car_track(sc.wheels, sc.car_initial, 30.0)
    car = Car(sc.wheels, pose=sc.car_initial)
    x, y, _ = car.advance_to(30.0)
    assert math.hypot(x - tr["x"][-1], y - tr["y"][-1]) < 1e-3


def test_the_look_alike_library_never_overlaps():
    """The library's look-alike scenarios: no two bodies ever overlap (the schema's check, not a test's copy)."""
    from flatservo_common.world.plausibility import first_overlap

    for name in ("parallel-lanes", "overtake", "crossing", "convoy", "bridge-swap"):
        tracks = scenario_tracks(load_scenario(name))
        assert all(first_overlap(tracks[i], tracks[j]) is None for i in range(len(tracks)) for j in range(i + 1, len(tracks))), name


def test_car_limits_defaults_are_plausible_road_values():
    c = CarLimits()
    assert c.lat_max == pytest.approx(0.5 * 9.81) and c.turn_radius_min == 5.0 and c.brake_max <= 0.85 * 9.81


@pytest.mark.slow
@pytest.mark.parametrize("seed", (0, 1, 2, 3))
def test_a_handful_of_generated_worlds_fly_as_their_sweep_record_says(seed):
    """Flies the tuning set's first worlds in-process, exactly as `sweep.py --worlds` does (the row's own seed),
    and finds the record's figures again (docs/data/sweep-worlds-tune.json: a flight change that did not rerun the
    sweep fails here), inside the safety envelope and never on a look-alike, whether the world succeeded or not."""
    import json
    from pathlib import Path

    from flatservo_experiments.sweep import run_point

    rec = json.loads((Path(__file__).resolve().parents[1] / "docs" / "data" / "sweep-worlds-tune.json").read_text())
    want = next(r for r in rec["figures"]["rows"] if r["scenario"] == f"generated:default:{seed}")
    got = run_point({k: want[k] for k in ("scenario", "controller", "run", "seed")})
    assert got["status"] == "ok", got.get("error")
    assert got["success"] == want["success"] and not got["safety_violations"], (got["success"], got["safety_violations"])
    assert not got.get("wrong_target_frames"), got.get("wrong_target_frames")
    for key in ("fov_fraction", "pixel_rms_px", "max_tilt_deg", "min_altitude_m"):
        g, w = (math.nan if x is None else float(x) for x in (got.get(key), want.get(key)))  # a record keeps NaN as null
        assert (math.isnan(g) and math.isnan(w)) or math.isclose(g, w, rel_tol=1e-6, abs_tol=1e-9), (key, g, w)


@pytest.mark.slow
def test_a_re_acquired_track_on_noisy_detections_does_not_tumble():
    """Generated world hard:1171 (1.2 px point noise, 28 % frame drops, gantries): the car is lost at ~11 s and
    found again at 12.05 s. When a new track restarted from the nominal noise (0.02 px), the noise schedule gave
    the reference its fast gains and full feed-forward on 1.2 px detections; the reference chattered, the rotors
    ran out of authority and the quadrotor tumbled (tilt 179 deg, altitude 0; sweep-worlds-hard at 5c94d9b). Run
    as the hard sweep runs it (its row's seed)."""
    from flatservo_experiments.sweep import run_point

    got = run_point({"scenario": "generated:hard:1171", "controller": "improved", "run": 0, "seed": 143566837})
    assert got["status"] == "ok", got.get("error")
    assert not got["safety_violations"], got["safety_violations"]
