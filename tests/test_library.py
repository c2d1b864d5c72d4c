"""The scenario library against its targets (slow tier), in-process on the exact projection and,
for the scenarios where the rendered detector matters (occlusion: partly covered hoods), with the
renderer + detector in the loop. Targets (issue: target loss as a designed mode):

* stop-and-go, u-turns, slalom, gusty, latency and the harder fast-weave and lane-change: fov_fraction
  1.0 and px RMS <= 10 (stop-and-go's unphysical step is measured on its own: the rest of the run is
  held to 3 px, about 2x what it measures);
* occlusion, frame-drops: tracking again <= 1.0 s after P is visible again, px RMS <= 10 over the
  frames where P is visible;
* every scenario: inside the safety envelope (evaluation.SAFETY_ENVELOPE: tilt <= 38 deg, rotor
  saturation < 1 %, altitude >= 2 m, speed <= 13.5 m/s).
"""
import math

import numpy as np
import pytest

from flatservo_experiments.evaluation import evaluate, safety_violations
from flatservo_common.world.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run

pytestmark = pytest.mark.slow


def simulate(name, render=False):
    sc = load_scenario(name)
    cfg = SimConfig(mode="improved")
    if render:
        from flatservo_vision.pipeline import RenderedMeasurement

        cfg.measure_fn = RenderedMeasurement(cfg.camera, cfg.car, occluders=sc.occluders)
    log = run(sc, cfg)
    return evaluate(log.frames, log.ticks, log.meta), log


def envelope(m):
    assert not safety_violations(m), safety_violations(m)


@pytest.mark.parametrize("name", ["u-turns", "slalom", "gusty", "latency", "fast-weave", "lane-change"])
def test_tracked_without_loss(name):
    m, _ = simulate(name)
    envelope(m)
    assert m["fov_fraction"] == 1.0 and m["losses"] == 0 and m["pixel_rms_px"] <= 10.0, m


def test_stop_and_go_tracked_and_the_unphysical_step_recovered():
    m, log = simulate("stop-and-go")
    envelope(m)
    assert m["fov_fraction"] == 1.0 and m["losses"] == 0, m
    f = log.frames
    e = np.hypot(f["u"] - 428.0, f["v"] - 240.0)
    t = f["t"]
    after_step = (t >= 55.0) & (t < 58.0)
    rest = (t >= log.meta["eval_start_s"]) & ~after_step
    assert math.sqrt(np.mean(e[rest] ** 2)) <= 3.0  # measured 1.37 px
    assert np.max(e[t >= 58.0]) <= 10.0  # back within 10 px 3 s after the step (measured 4.3)
    assert m["pixel_rms_px"] <= 10.0, m  # the whole run, the step included (the target)


@pytest.mark.parametrize("name, render", [("occlusion", False), ("occlusion", True), ("frame-drops", False)])
def test_losses_are_recovered_within_a_second(name, render):
    m, _ = simulate(name, render)
    envelope(m)
    assert m["losses"] >= 1 and m["reacquired_all"] and m["reacquire_s_max"] <= 1.0, m
    assert m["pixel_rms_px"] <= 10.0 and m["fov_fraction"] == 1.0, m


def test_a_step_to_6_mps_is_lost_and_recovered_safely(tmp_path):
    """Twice eq. 38's step (the case that used to fly the quadrotor away): beyond what the reference's
    tilt limit can follow at 5 m, so P leaves the image -- once -- and is found again within a second,
    inside the envelope."""
    (tmp_path / "step6.yaml").write_text(
        "name: step6\nmodel: dynamic\nduration: 30\naltitude: 5.0\n"
        "quad_initial: {x: 0.4, y: 0.3, z: 4.6}\ncar_initial: {x: 0.0, y: 0.0}\n"
        "motion: {table: [[0, 0, 0], [5, 0, 0], [5.001, 6, 0], [30, 6, 0]]}\nevaluation: {settle_s: 0}\n")
    m, _ = simulate(str(tmp_path / "step6.yaml"))
    envelope(m)
    assert m["fov_fraction"] < 1.0 and m["losses"] == 1, m
    assert m["reacquired_all"] and m["reacquire_s_max"] <= 1.0, m
    assert m["max_speed_mps"] <= 13.5


def test_paper_mode_stays_the_paper_as_published():
    """paper mode has none of the target-loss machinery (reported in docs/results.md, not
    required): under the occluders it holds the last detection, never searches, never climbs."""
    log = run(load_scenario("occlusion"), SimConfig(mode="paper"))
    m = evaluate(log.frames, log.ticks, log.meta)
    assert m["time_searching_s"] == 0.0 and m["max_altitude_m"] <= 5.2, m
    assert log.meta["tracker_counts"]["gated"] == 0 and log.meta["rejections"]["partial"] == 0
    assert m["time_lost_s"] > 3.0  # the occluded stretches are counted all the same


def test_hard_braking_is_followed_inside_the_envelope_and_closer_than_the_classic_baseline():
    """hard-brake (8 m/s -> 0 at 7 m/s^2, faster than the reference's tilt limit can brake): P stays in
    the image, the run stays in the envelope, and the pixel error is below the classic cascade's on the
    same car (which leaves the envelope: its rotors saturate)."""
    m, _ = simulate("hard-brake")
    envelope(m)
    assert m["fov_fraction"] == 1.0 and m["losses"] == 0, m
    log = run(load_scenario("hard-brake"), SimConfig(mode="classic"))
    c = evaluate(log.frames, log.ticks, log.meta)
    assert m["pixel_rms_px"] < c["pixel_rms_px"], (m["pixel_rms_px"], c["pixel_rms_px"])
