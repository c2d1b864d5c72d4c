"""flatservo_experiments.timing: end-to-end latency of a --realtime run from the plant's wall times and the
references' t_meas (synthetic runs whose latencies are known by construction)."""
import numpy as np

from flatservo_experiments.timing import frame_latencies

RATE = 200
STEP = 1_000_000_000 // RATE


def run(n_steps, frame_every, use_after, cmd_delay_ms, drop=()):
    """Poses published at 5 ms + 0.3 ms jitter-free; frame f (every `frame_every` steps) is first
    included in the reference `use_after` steps later; each command arrives cmd_delay_ms after its
    own step's pose. Frames in `drop` are never included (superseded)."""
    published = [1_000_000 + k * STEP for k in range(n_steps + 1)]
    commands = {k * STEP: published[k] + int(cmd_delay_ms * 1e6) for k in range(n_steps + 1)}
    frames = [k * STEP for k in range(0, n_steps - use_after, frame_every)]
    t_meas = np.full(n_steps + 1, np.nan)
    for f in frames:
        if f in drop:
            continue
        k = f // STEP + use_after
        t_meas[k:] = f / 1e9
    timing = {"control_rate": RATE, "published_ns": published, "command_ns": {str(k): v for k, v in commands.items()},
              "deadline_misses": 3, "overruns": 1, "steps": n_steps}
    return timing, np.arange(n_steps + 1) * STEP, t_meas, frames


def test_latency_is_pose_publication_to_the_first_command_that_includes_the_frame():
    timing, refs, t_meas, frames = run(600, 7, use_after=3, cmd_delay_ms=1.5)
    r = frame_latencies(timing, refs, t_meas, frames)
    # 3 control periods (15 ms) until the including step, + 1.5 ms until its command reached the plant
    assert abs(r["latency_ms_median"] - 16.5) < 1e-6 and abs(r["latency_ms_max"] - 16.5) < 1e-6
    assert r["frames_with_latency"] == len(frames) and r["frames_never_used"] == 0
    assert r["deadline_misses"] == 3 and r["plant_overruns"] == 1 and r["steps"] == 600


def test_superseded_frames_are_counted_not_measured():
    timing, refs, t_meas, frames = run(600, 7, use_after=3, cmd_delay_ms=0.5, drop={frames_k * STEP for frames_k in (7, 14)})
    r = frame_latencies(timing, refs, t_meas, frames)
    assert r["frames_never_used"] == 2 and r["frames_with_latency"] == len(frames) - 2
    assert abs(r["latency_ms_median"] - 15.5) < 1e-6
