"""Who may command the vehicle. No ROS imports.

Two layers, both the plant's (README "Security notes", docs/topics.md "Authenticated commands"):

* **every sample** -- `CommandGuard.check(stamp_ns, frame_id, doubles)`: with the run's key
  (flatservo_common.command_auth) a sample is applied only if its tag proves it comes from this run's
  controller and it is newer than the last one applied (FORGED, REPLAY and DUPLICATE samples are refused and
  counted). Without a key (a standalone plant nobody gave one) every sample is applied, as before, and the
  plant says so at start.
* **the graph's publisher list** -- `CommandGuard.watch(writers, step, now)`: a writer of the command topic
  that is not the vehicle's controller (by its fully qualified node name), or a second writer under that
  name, is an intrusion: reported once with its node name and namespace. rclpy gives no GID per sample, so
  this names writers, it does not attribute samples; a writer whose name the graph does not know yet is
  waited for up to `name_wait_s`, then reported as "unknown after N s" with its GID and host id.
"""
from __future__ import annotations

from flatservo_common.command_auth import ACCEPTED, DUPLICATE, FORGED, REPLAY, CommandVerifier

UNKNOWN_NAME = "_NODE_NAME_UNKNOWN_"
NAME_WAIT_S = 5.0


def host_id(gid: str) -> str:
    """The host part of a Fast DDS GUID prefix (bytes 2-3 of the GID, 'aa.bb.cc...' hex): the same for every
    participant of one network stack (one host), another on another host."""
    parts = gid.split(".")
    return "".join(parts[2:4]) if len(parts) >= 4 else "?"


class CommandGuard:
    def __init__(self, key: bytes | None, scope: str, controller: str, name_wait_s: float = NAME_WAIT_S):
        """scope: the command topic's full name; controller: the controller node's fully qualified name."""
        self.verifier = CommandVerifier(key, scope) if key else None
        self.scope, self.controller, self.name_wait_s = scope, controller, name_wait_s
        self.unauthenticated = 0     # samples applied without a key
        self.stale = 0               # authenticated and fresh, but not for the step the plant is at (lockstep)
        self.intrusions = {}         # gid -> record (node, namespace, gid, host_id, first_seen_step, ...)
        self._pending = {}           # gid -> wall time first seen without a name
        self.plant_host = None       # host id of the plant's own participant (set by the node)

    @property
    def authenticated(self) -> bool:
        return self.verifier is not None

    def check(self, stamp_ns: int, frame_id: str, doubles) -> str:
        """ACCEPTED (apply it), or FORGED / REPLAY / DUPLICATE (refused, counted)."""
        if self.verifier is None:
            self.unauthenticated += 1
            return ACCEPTED
        return self.verifier.check(stamp_ns, frame_id, doubles)

    def counts(self) -> dict:
        c = dict(self.verifier.counts) if self.verifier else {ACCEPTED: self.unauthenticated, FORGED: 0, REPLAY: 0,
                                                                DUPLICATE: 0}
        c["controller_refused"] = self.stale
        c["authenticated"] = self.authenticated
        return c

    @property
    def refused(self) -> int:
        """Samples not applied because they are not the controller's (forged, replayed)."""
        return self.verifier.counts[FORGED] + self.verifier.counts[REPLAY] if self.verifier else 0

    def _record(self, gid, node, ns, step, now, note=""):
        rec = {"node": node, "namespace": ns, "gid": gid, "host_id": host_id(gid), "first_seen_step": step,
               "same_host_as_plant": None if self.plant_host is None else host_id(gid) == self.plant_host}
        if note:
            rec["note"] = note
        self.intrusions[gid] = rec
        return rec

    def watch(self, writers, step: int, now: float) -> list[dict]:
        """writers: (gid, node, namespace) of every writer of the topic now -> the intrusions reported now
        (each once; an unnamed writer when its name arrives, or as unknown after name_wait_s)."""
        new = []
        named_ours = [w for w in writers if self._fqn(w) == self.controller]
        for gid, node, ns in writers:
            if gid in self.intrusions:
                continue
            if node == UNKNOWN_NAME or not node:
                first = self._pending.setdefault(gid, now)
                if now - first >= self.name_wait_s:
                    new.append(self._record(gid, f"unknown after {now - first:.1f} s", "?", step, now))
                continue
            self._pending.pop(gid, None)
            if self._fqn((gid, node, ns)) != self.controller:
                new.append(self._record(gid, node, ns, step, now))
        if len(named_ours) > 1:  # a writer under the controller's own name: which one is ours, the tags tell
            for gid, node, ns in named_ours:
                if gid not in self.intrusions:
                    new.append(self._record(gid, node, ns, step, now, note=f"{len(named_ours)} writers named "
                                            f"{self.controller} (one is the controller)"))
        return new

    @staticmethod
    def _fqn(w) -> str:
        _, node, ns = w
        return f"{(ns or '/').rstrip('/')}/{node}"

    def pending_names(self) -> int:
        return len(self._pending)
