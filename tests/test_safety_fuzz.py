"""Safety invariant of the improved closed loop under arbitrary detection streams (issue: target
loss as a designed mode). In-process (plant eq. 1-2, loop 2 with target_loss, flatness control):
whatever the detector says -- nothing for a minute, NaNs, infinities, random pixels, a point that
jumps 300 px and stays there, heavy noise, a stream that stops in the middle of a turn -- the
quadrotor stays in its envelope:

* tilt <= the reference's feasibility limit (modes.TILT_LIMIT_DEG = 30 deg) + TILT_MARGIN_DEG,
* rotor saturation < 1 % of the control steps,
* altitude >= 2 m above the ground,
* horizontal speed <= modes.V_MAX_MPS + SPEED_MARGIN_MPS.

200 seeded random streams of 6 s each (numpy, reproducible: a failure names its seed) plus two long
ones. The margins: the tilt limit bounds the reference's acceleration; the controller adds its own
error correction and a braking climb lowers the thrust margin (AltitudeOffset: at most
atan(5.66 / 8.6) = 33 deg), so 8 deg; the speed bound acts on the reference's velocity command,
which the quadrotor overshoots slightly, so 1.5 m/s.
"""
import math

import numpy as np
import pytest

from flatservo_control.modes import TILT_LIMIT_DEG, V_MAX_MPS
from flatservo_control.target_loss import LossPolicy
from flatservo_common.world.scenario import parse_scenario
from flatservo_experiments.evaluation import SPEED_MARGIN_MPS, TILT_MARGIN_DEG
from flatservo_sim.simulator import SimConfig, run

N_STREAMS = 200
STREAM_S = 6.0
KINDS = ("true", "none", "nan", "inf", "random", "jump", "noisy", "stop")


def fuzz_scenario(duration: float):
    """A car that starts at once and keeps turning (4 m/s, yaw rate 0.5 sin(0.8 t) rad/s)."""
    return parse_scenario({
        "name": "fuzz", "model": "dynamic", "duration": duration, "altitude": 5.0,
        "quad_initial": {"x": 0.0, "y": 0.0, "z": 5.0}, "car_initial": {"x": 0.0, "y": 0.0},
        "motion": {"windows": [{"t_start": 0.2, "t_end": 1000.0, "v": 4.0,
                                "omega": {"terms": [{"amp": 0.5, "w": 0.8}]}}]},
        "evaluation": {"settle_s": 0.0},
    }, "fuzz")


class Stream:
    """measure_fn for SimConfig: segments of (t_end, kind, parameter), seeded."""

    def __init__(self, seed: int, duration: float, camera, car):
        self.rng = np.random.default_rng(seed)
        self.camera, self.car = camera, car
        t, self.segments = 0.0, []
        while t < duration:
            kind = KINDS[int(self.rng.integers(len(KINDS)))]
            t = duration + 1 if kind == "stop" else t + float(self.rng.uniform(0.2, 2.5))
            ang = float(self.rng.uniform(0, 2 * math.pi))
            self.segments.append((t, kind, (300 * math.cos(ang), 300 * math.sin(ang))))

    def __call__(self, t, quad_pose, car_pose):
        kind, par = next((k, p) for te, k, p in self.segments if t < te)
        u, v, _ = self.camera.project(self.car.hood_point(car_pose), quad_pose)
        if not self.camera.in_image(u, v):
            u = v = math.nan
        if kind == "true":
            return u, v
        if kind == "jump":
            return u + par[0], v + par[1]
        if kind == "noisy":
            return u + self.rng.normal(0, 30), v + self.rng.normal(0, 30)
        if kind == "random":
            return float(self.rng.uniform(-200, 840)), float(self.rng.uniform(-200, 680))
        if kind == "inf":
            return (math.inf, -math.inf) if self.rng.random() < 0.5 else (1e9, -1e9)
        return math.nan, math.nan  # none, nan, stop


def envelope(log):
    st = log.ticks["state"]
    tilt = np.degrees(np.arccos(np.clip(np.cos(st[:, 3]) * np.cos(st[:, 4]), -1, 1)))
    return {"tilt": float(tilt.max()), "sat": float(log.meta["rotor_saturation_fraction"]),
            "z_min": float(st[:, 2].min()), "speed": float(np.hypot(st[:, 6], st[:, 7]).max())}


def check(env, what):
    assert env["tilt"] <= TILT_LIMIT_DEG + TILT_MARGIN_DEG, f"{what}: tilt {env['tilt']:.1f} deg"
    assert env["sat"] < 0.01, f"{what}: rotor saturation {env['sat']:.2%}"
    assert env["z_min"] >= 2.0, f"{what}: altitude {env['z_min']:.2f} m"
    assert env["speed"] <= V_MAX_MPS + SPEED_MARGIN_MPS, f"{what}: speed {env['speed']:.1f} m/s"


def test_random_detection_streams_keep_the_quadrotor_in_its_envelope():
    sc = fuzz_scenario(STREAM_S)
    worst = {"tilt": 0.0, "sat": 0.0, "z_min": math.inf, "speed": 0.0}
    kinds_seen = set()
    for seed in range(N_STREAMS):
        cfg = SimConfig(mode="improved")
        stream = Stream(seed, STREAM_S, cfg.camera, cfg.car)
        kinds_seen |= {k for _, k, _ in stream.segments}
        cfg.measure_fn = stream
        env = envelope(run(sc, cfg))
        check(env, f"seed {seed} ({[k for _, k, _ in stream.segments]})")
        for k in ("tilt", "sat", "speed"):
            worst[k] = max(worst[k], env[k])
        worst["z_min"] = min(worst["z_min"], env["z_min"])
    assert kinds_seen == set(KINDS)
    print(f"worst over {N_STREAMS} streams: {worst}")


@pytest.mark.parametrize("kind", ["none", "random"])
def test_a_minute_without_a_usable_detection_is_safe(kind):
    """60 s of nothing (or of random pixels) after 3 s of tracking: the quadrotor searches (holds,
    climbs to the ceiling) and never leaves the envelope; random pixels never confirm a track for long."""
    sc = fuzz_scenario(63.0)
    cfg = SimConfig(mode="improved")

    class Long(Stream):
        def __init__(self):
            super().__init__(0, 0.0, cfg.camera, cfg.car)
            self.segments = [(3.0, "true", None), (1e9, kind, None)]

    cfg.measure_fn = Long()
    log = run(sc, cfg)
    check(envelope(log), f"60 s of {kind}")
    ts = log.ticks["target_state"]
    late = log.ticks["t"] > 10.0
    assert np.mean(ts[late] == 2) > 0.9  # searching (not following noise)
    assert log.ticks["state"][late, 2].max() > 9.0  # climbed towards the 10 m ceiling
    # the search holds: after the loss the quadrotor moves at most the coasting (the car's 4 m/s for
    # the timeout + horizon) plus the decaying drift |v| tau, plus 5 m for the quadrotor's own lag
    lp = LossPolicy()
    bound = 4.0 * (lp.track_timeout_s + lp.predict_horizon_s + lp.drift_tau_s) + 5.0
    xy = log.ticks["state"][:, :2]
    moved = float(np.hypot(*(xy[-1] - xy[int(np.searchsorted(log.ticks["t"], 3.0))])))
    assert moved < bound, f"moved {moved:.1f} m after the loss (bound {bound:.1f} m)"
