"""Scenario thresholds of the core issue, on the in-process simulator.

Fast tier: shortened runs (the evaluation window starts 20 s after the car starts). The full
200 s runs are marked slow.
"""
import math

import numpy as np
import pytest

from flatservo_sim.evaluation import METRIC_KEYS, evaluate
from flatservo_common.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run


def metrics(name, mode, duration=None, wind=None, seed=0):
    sc = load_scenario(name)
    if wind is not None:
        sc = sc.with_wind(wind)
    log = run(sc, SimConfig(mode=mode, duration=duration, seed=seed))
    return evaluate(log.frames, log.ticks, log.meta), log


def check_42_improved(m):
    assert m["fov_fraction"] == 1.0
    assert m["pixel_rms_px"] <= 2.0
    assert m["max_tilt_deg"] <= 35.0
    assert m["position_rms_m"] <= 0.05


def test_paper_42_improved_no_wind_short():
    m, _ = metrics("paper-4.2", "improved", duration=60)
    assert set(METRIC_KEYS) <= set(m) and m["frames"] == 60 * 30 + 1
    check_42_improved(m)


def test_paper_42_improved_wind_5_short():
    m, _ = metrics("paper-4.2", "improved", duration=60, wind=5.0, seed=1)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 5.0


def test_paper_41_generated_trajectory_follows_the_car_and_keeps_it_in_view():
    m, log = metrics("paper-4.1", "improved", duration=40)
    assert m["fov_fraction"] == 1.0
    tk = log.ticks
    # while the car first drives forward the generated pose converges to the car's
    i = np.searchsorted(tk["t"], 4.0)
    g, car = tk["gen"][i], tk["car"][i]
    assert math.hypot(g[0] - car[0], g[1] - car[1]) < 0.05
    assert abs(g[2] - car[2]) < 0.02
    assert m["generated_vs_car_rms_m"] < 2.0


def test_paper_mode_runs_and_is_reported_honestly():
    m, _ = metrics("paper-4.1", "paper", duration=40)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] > 2.0  # trails the car: no compensation
    m, _ = metrics("paper-4.2", "paper", duration=30)
    assert math.isfinite(m["max_tilt_deg"]) and m["frames"] == 901


def test_runs_are_deterministic_for_a_seed():
    a, la = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=7)
    b, lb = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=7)
    c, _ = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=8)
    assert np.array_equal(la.ticks["u_cmd"], lb.ticks["u_cmd"])
    assert a["pixel_rms_px"] == b["pixel_rms_px"] and a["pixel_max_px"] != c["pixel_max_px"]


@pytest.mark.slow
def test_paper_42_improved_full_run():
    check_42_improved(metrics("paper-4.2", "improved")[0])


@pytest.mark.slow
def test_paper_42_improved_full_run_wind_5():
    m, _ = metrics("paper-4.2", "improved", wind=5.0)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 5.0


@pytest.mark.slow
def test_paper_41_full_run_keeps_target_in_view():
    for mode in ("improved", "paper"):
        assert metrics("paper-4.1", mode)[0]["fov_fraction"] == 1.0
