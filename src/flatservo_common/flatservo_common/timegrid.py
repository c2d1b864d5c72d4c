"""The time grid every node and the in-process simulator share (no ROS imports): control steps on
integer nanosecond stamps, and the fixed image-pipeline latency of the lockstep graph."""
from __future__ import annotations

LATENCY_STEPS = 1
"""Fixed image-pipeline latency [control steps] of the lockstep graph and the in-process simulator:
the reference for control step t_k uses the detections of the frames stamped t_f <= t_k - LATENCY_STEPS
control periods (5 ms at 200 Hz). The same rule in flatservo_sim.simulator and the ibvs node."""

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
