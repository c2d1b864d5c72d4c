"""The time grid every node and the in-process simulator share (no ROS imports): control steps on
integer nanosecond stamps, and the lockstep rule of frames and latency, one implementation for the
in-process simulator (flatservo_sim.simulator) and the graph (the camera node renders on FrameSchedule,
the ibvs node replays it and applies Latency):

    frame k is taken at the first control step stamped >= k / camera_rate      (FrameSchedule)
    the reference of control step t_k uses the detection of every frame stamped
    t_f <= t_k - latency_steps control periods                                (Latency.usable)
"""
from __future__ import annotations

import math

LATENCY_STEPS = 1
"""Fixed image-pipeline latency [control steps] of the lockstep graph and the in-process simulator:
the reference for control step t_k uses the detections of the frames stamped t_f <= t_k - LATENCY_STEPS
control periods (5 ms at 200 Hz): Latency.usable, in flatservo_sim.simulator and the ibvs node."""

NS_PER_S = 1_000_000_000

UNMATCHED_RETENTION_NS = 2 * NS_PER_S
"""How long [ns of stamp time] a node keeps a message waiting for its partner of the same stamp (the
controller: odometry for its reference; the ibvs node: the pose of a frame for its detection) before
dropping it: 2 s, 20x the largest image latency of the scenario library (latency.yaml: 0.1 s), so only a partner
that will never come (a dropped frame, a restart) is given up."""


def step_stamp_ns(k: int, control_rate: int) -> int:
    """Stamp [ns] of control step k on the lockstep grid (what the plant stamps, the ibvs node
    schedules on and the in-process simulator samples frames at)."""
    return k * NS_PER_S // control_rate


class FrameSchedule:
    """When a camera frame is due on a stream of pose time stamps [ns]: frame k at the first stamp
    >= k / rate. The camera node renders on it; in lockstep the ibvs node replays the same
    schedule to know which detections it must wait for."""

    def __init__(self, rate_hz: float):
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"frame rate must be > 0, got {rate_hz}")
        self.period_ns = int(round(1e9 / rate_hz))
        self.next_ns = 0

    def due(self, t_ns: int) -> bool:
        """True (and advance) when a frame is due at t_ns; restarts if time went backwards."""
        if t_ns + self.period_ns < self.next_ns:
            self.next_ns = 0
        if t_ns < self.next_ns:
            return False
        self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
        return True


class Latency:
    """The fixed image-pipeline latency of the lockstep graph and the in-process simulator, `steps`
    control periods (LATENCY_STEPS by default; a scenario's camera.latency_s): the reference of the
    control step stamped t_step uses the detection of a frame stamped t_frame iff
    t_frame <= t_step - steps / control_rate (usable), the stamps on the grid of step_stamp_ns."""

    def __init__(self, steps: int, control_rate: int):
        if steps < 0:
            raise ValueError(f"latency must be >= 0 control steps, got {steps}")
        self.steps, self.control_rate = int(steps), control_rate
        self.ns = step_stamp_ns(self.steps, control_rate)

    @property
    def seconds(self) -> float:
        return self.steps / self.control_rate

    def usable(self, t_frame_ns: int, t_step_ns: int) -> bool:
        """May the reference of the step stamped t_step_ns use the frame stamped t_frame_ns?"""
        return t_frame_ns <= t_step_ns - self.ns
