"""The lockstep rule of frames and latency (flatservo_common.timegrid), the one implementation the in-process
simulator and the ibvs node share (fast)."""
import pytest

from flatservo_common.timegrid import FrameSchedule, Latency, step_stamp_ns


@pytest.mark.parametrize("rate", [200, 250, 300, 333, 1000])
@pytest.mark.parametrize("steps", [0, 1, 3, 20])
def test_the_stamp_rule_is_the_step_rule(rate, steps):
    """On the grid's integer stamps, 't_f <= t_k - latency' holds exactly when step k is `steps` or more after the
    frame's step -- also at rates whose period is not a whole number of nanoseconds (300, 333 Hz)."""
    lat = Latency(steps, rate)
    for kf in (0, 1, 7, 199, 12345):
        for k in range(kf, kf + steps + 3):
            assert lat.usable(step_stamp_ns(kf, rate), step_stamp_ns(k, rate)) == (k - kf >= steps), (kf, k)
    assert lat.seconds == steps / rate


def test_a_negative_latency_is_refused():
    with pytest.raises(ValueError, match="latency"):
        Latency(-1, 200)


def test_frames_are_due_on_the_first_step_at_or_after_each_period():
    """30 Hz on the 200 Hz grid: frame k at the first step stamped >= k/30 s (33.33 ms: steps 0, 7, 14, 20, 27 ...)."""
    sched = FrameSchedule(30.0)
    due = [k for k in range(60) if sched.due(step_stamp_ns(k, 200))]
    assert due == [0, 7, 14, 20, 27, 34, 40, 47, 54]
    with pytest.raises(ValueError):
        FrameSchedule(0.0)
