"""Look-alike cars (issue 24, part 3): the library's traffic scenarios in-process. On the exact projection (fast
tier) the identity lock keeps the target in all five and a rival without a gate is measured to fail where the
target is hidden next to its twin; with the renderer + detector in the loop (slow tier) the lock holds on real
pixels, where the single-car detector (the largest blob) is measured to switch cars."""
import pytest

from flatservo_common.world.scenario import load_scenario
from flatservo_experiments.evaluation import evaluate, safety_violations, success
from flatservo_sim.simulator import run
from flatservo_experiments.sweep import configure

LOOKALIKES = ("parallel-lanes", "overtake", "crossing", "convoy", "bridge-swap")


def simulate(name, identity="lock", render=False):
    sc, cfg = configure(load_scenario(name), "improved", {}, 0, None, render, identity)
    log = run(sc, cfg)
    return evaluate(log.frames, log.ticks, log.meta), log


@pytest.mark.parametrize("name", LOOKALIKES)
def test_the_lock_keeps_the_target_among_look_alikes(name):
    m, log = simulate(name)
    assert m["wrong_target_frames"] == 0 and m["id_switches"] == 0, m
    assert m["fov_fraction"] == 1.0 and not safety_violations(m) and success(m), m
    assert m["pixel_rms_px"] <= 2.0, m["pixel_rms_px"]
    # the look-alikes were there to be taken: some frame has a look-alike's P in the image
    tu = log.frames["traffic_u"]
    assert (tu == tu).any(), "no look-alike was ever in view"


def test_a_rival_without_a_gate_takes_the_twin_when_the_target_hides():
    """bridge-swap: the target under the bridge, its twin the only hood in view. Nearest-neighbour without a gate
    takes the twin (and the flight follows it); the lock coasts through the 1.7 s and re-locks on the target."""
    rival, _ = simulate("bridge-swap", "nearest")
    assert rival["wrong_target_frames"] > 100 and not success(rival), rival
    m, _ = simulate("bridge-swap")
    assert m["wrong_target_frames"] == 0 and 1.0 <= m["lock_coasting_s"] <= 2.5 and m["losses"] == 1, m


@pytest.mark.slow
@pytest.mark.parametrize("name", LOOKALIKES)
def test_the_lock_keeps_the_target_on_rendered_images(name):
    m, _ = simulate(name, render=True)
    assert m["wrong_target_frames"] == 0 and success(m), m
    assert m["pixel_rms_px"] <= 3.0, m["pixel_rms_px"]


@pytest.mark.slow
def test_the_single_car_detector_switches_cars_on_rendered_images():
    """What the lock is for: the largest blob, on the same frames, jumps between the target and its twin."""
    m, _ = simulate("parallel-lanes", "largest", render=True)
    assert m["wrong_target_frames"] > 100 and m["id_switches"] > 10 and not success(m), m
