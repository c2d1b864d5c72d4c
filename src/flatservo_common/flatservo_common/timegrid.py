"""The time grid every node and the in-process simulator share (no ROS imports): control steps on
integer nanosecond stamps, and the fixed image-pipeline latency of the lockstep graph."""
from __future__ import annotations

LATENCY_STEPS = 1
"""Fixed image-pipeline latency [control steps] of the lockstep graph and the in-process simulator:
the reference for control step t_k uses the detections of the frames stamped t_f <= t_k - LATENCY_STEPS
control periods (5 ms at 200 Hz). The same rule in flatservo_sim.simulator and the ibvs node."""



def step_stamp_ns(k: int, control_rate: int) -> int:
    """Stamp [ns] of control step k on the lockstep grid (what the plant stamps, the ibvs node
    schedules on and the in-process simulator samples frames at)."""
    return k * 1_000_000_000 // control_rate
