"""Scenario thresholds of the core issue, on the in-process simulator.

Fast tier: shortened runs (the evaluation window starts 20 s after the car starts). The full
200 s runs are marked slow.
"""
import math

import numpy as np
import pytest

from flatservo_experiments.evaluation import METRIC_KEYS, evaluate
from flatservo_common.world.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run


def metrics(name, mode, duration=None, wind=None, seed=0):
    sc = load_scenario(name)
    if wind is not None:
        sc = sc.with_wind(wind)
    log = run(sc, SimConfig(mode=mode, duration=duration, seed=seed))
    return evaluate(log.frames, log.ticks, log.meta), log


def check_42_improved(m, px_bound):
    """The core issue's targets (fov 1.0, <= 35 deg, <= 0.05 m) and a regression bound on the pixel
    error: px_bound is about 2x what the run measures (docs/results.md): a real change of behaviour,
    not a change of the last digits, fails it."""
    assert m["fov_fraction"] == 1.0
    assert m["pixel_rms_px"] <= px_bound
    assert m["max_tilt_deg"] <= 35.0
    assert m["position_rms_m"] <= 0.05


def test_paper_42_improved_no_wind_short():
    m, _ = metrics("paper-4.2", "improved", duration=60)
    assert set(METRIC_KEYS) <= set(m) and m["frames"] == 60 * 30 + 1
    check_42_improved(m, px_bound=0.006)  # measured 0.0027 px


def test_paper_42_improved_wind_5_short():
    m, _ = metrics("paper-4.2", "improved", duration=60, wind=5.0, seed=1)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 0.3  # the target: <= 5; measured 0.13 (2x margin)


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
    """The paper as published, as docs/results.md documents it: on paper-4.1 it keeps P in view but
    trails the car; on paper-4.2 it loses P at the car's step (t = 20 s): the first frame out of view
    at 20.7 s, tilting past 45 deg (measured 20.735 s, 45.3 deg; the margins: +-0.2 s, 5 deg)."""
    m, _ = metrics("paper-4.1", "paper", duration=40)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] > 2.0  # trails the car: no compensation
    m, _ = metrics("paper-4.2", "paper", duration=30)
    assert m["frames"] == 901 and m["fov_fraction"] < 0.8
    assert 20.5 <= m["first_frame_out_of_view_s"] <= 20.9 and m["max_tilt_deg"] > 40.0


def test_runs_are_deterministic_for_a_seed():
    a, la = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=7)
    b, lb = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=7)
    c, _ = metrics("paper-4.2", "improved", duration=45, wind=4.0, seed=8)
    assert np.array_equal(la.ticks["u_cmd"], lb.ticks["u_cmd"])
    assert a["pixel_rms_px"] == b["pixel_rms_px"] and a["pixel_max_px"] != c["pixel_max_px"]


@pytest.mark.slow
def test_paper_42_improved_full_run():
    check_42_improved(metrics("paper-4.2", "improved")[0], px_bound=0.01)  # measured 0.0043 px


@pytest.mark.slow
def test_paper_42_improved_full_run_wind_5():
    m, _ = metrics("paper-4.2", "improved", wind=5.0)
    assert m["fov_fraction"] == 1.0 and m["pixel_rms_px"] <= 0.7  # the target: <= 5; measured 0.35 (2x margin)


@pytest.mark.slow
def test_paper_41_full_run_keeps_target_in_view():
    for mode in ("improved", "paper"):
        assert metrics("paper-4.1", mode)[0]["fov_fraction"] == 1.0
