"""End-to-end latency of a --realtime graph run (no ROS imports).

Inputs: the plant's timing file (steady-clock ns at which it published each step, and at which each
command arrived, keyed by the command's stamp) and, from the bag, each reference's t_meas (the stamp
of the newest frame whose detection it includes) plus the frame stamps. The latency of frame f is
    (arrival at the plant of the first command whose reference includes f) - (publication of the
    pose stamped t_f, from which the camera rendered f)
i.e. render + image transport + detection + ibvs + controller + the wait for the next control step.
A frame whose detection was never used (superseded by a newer one, or lost) has no latency; it is
counted. All processes read the same CLOCK_MONOTONIC, so the two wall times are comparable.
"""
from __future__ import annotations

import math

import numpy as np


def frame_latencies(timing: dict, ref_stamps_ns, ref_t_meas_s, frame_stamps_ns) -> dict:
    rate = int(timing["control_rate"])
    published = timing["published_ns"]
    commands = {int(k): v for k, v in timing["command_ns"].items()}
    order = np.argsort(ref_stamps_ns)
    refs = [(int(ref_stamps_ns[i]), ref_t_meas_s[i]) for i in order]
    lat, unused, j = [], 0, 0
    for tf in sorted(int(t) for t in frame_stamps_ns):
        while j < len(refs) and not (math.isfinite(refs[j][1]) and round(refs[j][1] * 1e9) >= tf - 1000):
            j += 1
        if j == len(refs):
            unused += 1
            continue
        tk, t_meas = refs[j]
        k_f = round(tf * rate / 1e9)
        if abs(round(t_meas * 1e9) - tf) > 1000 or tk not in commands or k_f >= len(published):
            unused += 1  # superseded by a newer frame before it was used, or its command never came
            continue
        lat.append((commands[tk] - published[k_f]) / 1e6)
    lat_a = np.asarray(lat, float)
    return {
        "latency_ms_median": float(np.median(lat_a)) if lat else None,
        "latency_ms_p99": float(np.percentile(lat_a, 99)) if lat else None,
        "latency_ms_max": float(np.max(lat_a)) if lat else None,
        "frames_with_latency": len(lat), "frames_never_used": unused,
        "deadline_misses": int(timing["deadline_misses"]), "plant_overruns": int(timing["overruns"]),
        "steps": int(timing["steps"]),
    }
