#!/usr/bin/env python3
"""The machine-speed probe: a fixed workload that imports nothing of the project.

FROZEN. This file is the yardstick every timing in the docs is divided by; a yardstick that moves
with the code it measures hides what the code did (the old "machine speed" ran the project's own
core, so a slower controller read as a slower machine). tests/test_machine_probe.py pins this file's
SHA-256 and the workload's checksum: any change to it -- a comment included -- fails the suite. To
change the probe, write a new file under a new name and keep this one for the old records.

The workload is what our core does, in the same interpreter, with none of its code: scalar float
arithmetic in plain Python (a fixed-step RK4 integration of a damped, driven 12-state chain -- the size
of the quadrotor's state), small list and dict traffic, and a loop of function calls. No transcendental
functions (libm could differ between machines), no numpy (its version would move the yardstick), no
allocation that grows. The result is the best of `repeats` timings (the least disturbed one).

    python3 scripts/machine_probe.py     # prints the probe as JSON
"""
import hashlib
import json
import time
from pathlib import Path

STEPS = 20000
"""RK4 steps per repetition (about 0.5 s of CPU on the 2-core machine of the records)."""


def _deriv(x, out):
    # a chain of 6 damped oscillators, each pulled by its neighbours and driven by a cubic term
    n = len(x) // 2
    for i in range(n):
        p, v = x[2 * i], x[2 * i + 1]
        left = x[2 * i - 2] if i > 0 else 0.0
        right = x[2 * i + 2] if i < n - 1 else 0.0
        out[2 * i] = v
        out[2 * i + 1] = -4.0 * p - 0.3 * v + 0.5 * (left + right - 2.0 * p) - 0.05 * p * p * p
    return out


def workload(steps: int = STEPS) -> float:
    """The fixed computation; returns a checksum of its final state (the same on every IEEE-754 machine)."""
    x = [0.1 * (i + 1) for i in range(12)]
    k1, k2, k3, k4, tmp = ([0.0] * 12 for _ in range(5))
    h = 0.001
    stats = {"max": 0.0, "n": 0}
    for s in range(steps):
        _deriv(x, k1)
        for i in range(12):
            tmp[i] = x[i] + 0.5 * h * k1[i]
        _deriv(tmp, k2)
        for i in range(12):
            tmp[i] = x[i] + 0.5 * h * k2[i]
        _deriv(tmp, k3)
        for i in range(12):
            tmp[i] = x[i] + h * k3[i]
        _deriv(tmp, k4)
        for i in range(12):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if s % 10 == 0:
            a = abs(x[0])
            if a > stats["max"]:
                stats["max"] = a
            stats["n"] += 1
    return sum(x) + stats["max"] + stats["n"]


def sha256() -> str:
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def probe(repeats: int = 5) -> dict:
    """{'probe_s': best wall time of one repetition [s], 'checksum', 'sha256' (of this file), 'what'}."""
    best, checksum = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        checksum = workload()
        best = min(best, time.perf_counter() - t0)
    return {"probe_s": round(best, 4), "checksum": checksum, "sha256": sha256()[:12],
            "what": f"scripts/machine_probe.py, best of {repeats}"}


if __name__ == "__main__":
    print(json.dumps(probe()))
