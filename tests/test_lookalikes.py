"""Look-alike cars (docs/decisions.md): the library's traffic scenarios in-process. On the exact projection (fast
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


def test_the_locks_motion_model_covers_the_image_acceleration_of_p_on_generated_worlds():
    """identity.LockParams.accel_px: the white-acceleration model's sigma over one frame, sqrt(q * rate), is above the
    99th percentile of the true image acceleration of P (second differences of its exact image over consecutive visible
    frames) on three worlds of the tuning set, and the gate (gate_sigma of it) above the largest; the old
    1,500 px^2/s^3 (212 px/s^2 at 30 Hz) is below that percentile."""
    import numpy as np

    from flatservo_common.world.scenario import generated_name
    from flatservo_vision.identity import LockParams

    acc = []
    for seed in (0, 1, 2):
        sc, cfg = configure(load_scenario(generated_name("default", seed)), "improved", {}, seed)
        fr = run(sc, cfg).frames
        t, u, v, ok = fr["t"], fr["u"], fr["v"], fr["visible"] > 0.5
        for i in range(1, len(t) - 1):
            if ok[i - 1] and ok[i] and ok[i + 1]:
                d0, d1 = t[i] - t[i - 1], t[i + 1] - t[i]
                a = [2 * ((x[i + 1] - x[i]) / d1 - (x[i] - x[i - 1]) / d0) / (d0 + d1) for x in (u, v)]
                acc.append(float(np.hypot(*a)))
        rate = cfg.camera_rate
    p99, worst = float(np.percentile(acc, 99)), max(acc)
    lock = LockParams()
    sigma_a = float(np.sqrt(lock.accel_px * rate))
    assert len(acc) > 3000
    assert sigma_a > p99 > np.sqrt(1500.0 * rate), (p99, sigma_a)
    assert lock.gate_sigma * sigma_a > worst, (worst, sigma_a)


def test_the_lock_is_the_default_without_traffic_too():
    """Issue 33: a real detector cannot know whether a look-alike will drive into view, so the lock runs on a
    single-car scenario too -- in the simulator's projection model, the rendered pipeline and the detector node's
    parameters run_graph gives -- and `single` (the one-car detector) is asked for by name."""
    from flatservo_bringup.scenario_params import detector_target_params
    from flatservo_vision.identity import LOCKED, STATUS_CODES, TargetLock
    from flatservo_vision.pipeline import RenderedMeasurement

    sc = load_scenario("paper-4.2")
    assert not sc.traffic and sc.target.kind == "hood"
    assert detector_target_params(sc)["identity"] == "lock"
    assert detector_target_params(sc, "single")["identity"] == "single"
    _, cfg = configure(sc, "improved", {}, 0, 3.0, True)
    assert isinstance(cfg.measure_fn, RenderedMeasurement) and isinstance(cfg.measure_fn.lock, TargetLock)
    _, cfg = configure(sc, "improved", {}, 0, 3.0, True, "single")
    assert cfg.measure_fn.lock is None
    sc2, cfg = configure(sc, "improved", {}, 0, 3.0)
    log = run(sc2, cfg)
    codes = log.frames["lock"]
    assert codes.size > 60 and (codes == STATUS_CODES[LOCKED]).all(), "the projection model ran without the lock"
    sc2, cfg = configure(sc, "improved", {}, 0, 3.0, False, "single")
    assert (run(sc2, cfg).frames["lock"] == 0).all()
