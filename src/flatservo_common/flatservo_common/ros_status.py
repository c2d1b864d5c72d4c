"""The node's status file: the control plane as data for run_graph and the tests."""
from __future__ import annotations

import os
from pathlib import Path


class StatusFile:
    """The node's account for run_graph and the tests -- the control plane as data, not log text: a
    JSON object at `path`, replaced atomically (write + rename), at every phase change and at most
    every `period_s` otherwise. Fields: node, phase, wall (steady clock s), plus what the node
    adds (plant: t, summary; ibvs: t, pixel_error_px, visible, target_state); at exit (write_status)
    also published and publish_failures per topic. '' = no file."""

    def __init__(self, path: str, name: str, period_s: float = 0.5):
        self.path, self.name, self.period = path, name, period_s
        self.fields = {"node": name, "phase": "starting"}
        self.last = -1e9

    def update(self, phase: str | None = None, force: bool = False, **fields) -> None:
        import time

        changed = phase is not None and phase != self.fields["phase"]
        if phase is not None:
            self.fields["phase"] = phase
        self.fields.update(fields)
        now = time.monotonic()
        if self.path and (changed or force or now - self.last >= self.period):
            self.last = now
            self.fields["wall"] = now
            write_json_atomic(self.path, self.fields)


def write_json_atomic(path: str, obj) -> None:
    import json

    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f)
    os.replace(tmp, path)


def read_status(path) -> dict:
    """A node's StatusFile, {} while it has none (not written yet, or no such node)."""
    import json

    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}


def write_status(node, phase: str = "exited", cpu_s: float | None = None, process: str = "", cpu_by_kind=None) -> None:
    """At exit: the node's final status with its publish counts (what run_graph checks the bag against),
    its CPU (cpu_s: the process's, or in a container the executor's account of its callbacks) and the
    process's (process_cpu_s; `process` names the nodes that shared it)."""
    r = getattr(node, "readiness", None)
    if r is None or not r.status.path:
        return
    if r.status.fields["phase"] in ("failed",):  # keep the reason; add the counts
        phase = "failed"
    import time

    proc = round(time.process_time(), 3)
    extra = {} if not cpu_by_kind else {"process_cpu_s_by_kind": {k: round(v, 3) for k, v in cpu_by_kind.items()}}
    r.status.update(phase, force=True, published=r.published, publish_failures=r.publish_failures,
                    cpu_s=proc if cpu_s is None else round(cpu_s, 3), process_cpu_s=proc, process=process or r.name, **extra)
