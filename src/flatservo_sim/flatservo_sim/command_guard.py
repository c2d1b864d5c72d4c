"""Who may command the vehicle (issue 25, part 3). No ROS imports.

The Fast DDS of our wheels has no DDS-Security (no authentication, no access control: README "Security
notes"), and rclpy 7.1.6 gives a subscription callback no publisher identity per message (its message info
has the writer's sequence number, not its GID). What the plant can still enforce:

* **the graph's publisher list** -- `CommandGuard.watch(publishers)`: the writers of /controller/command seen
  when the vehicle started (the graph's start-up check matched exactly its own controller) are the trusted
  ones; any other writer that appears later (a participant on the ground, a stray tool) is an intrusion:
  logged, counted, reported (its node name, namespace and GID);
* **every message** -- `CommandGuard.accept(sequence_number)`: the trusted controller's writer numbers its
  samples 1, 2, 3, ... (RTPS sequence numbers, delivered in order by a reliable keep-all reader), so a sample
  whose number does not continue that chain is not from it: refused and counted. A foreign writer's chain
  starts at 1; it could only slip one in by guessing the next number, and then the trusted sample with that
  number is refused as a duplicate and counted too (`clashes`) -- not cryptography (DDS-Security would be),
  but no outsider's command is applied unnoticed.
"""
from __future__ import annotations


class CommandGuard:
    def __init__(self):
        self.trusted = None      # {gid: (node, namespace)} at the start, then fixed
        self.last_sn = None      # the trusted chain's last sequence number
        self.refused = 0
        self.clashes = 0
        self.intrusions = {}     # gid -> {"node", "namespace", "first_seen_step"}

    def trust(self, publishers) -> None:
        """The writers of the command topic at the vehicle's start: (gid, node, namespace) each."""
        self.trusted = {gid: (node, ns) for gid, node, ns in publishers}

    def watch(self, publishers, step: int) -> list[dict]:
        """The command topic's writers now -> the intrusions first seen now (each once)."""
        if self.trusted is None:
            return []
        new = []
        for gid, node, ns in publishers:
            if gid not in self.trusted and gid not in self.intrusions:
                self.intrusions[gid] = {"node": node, "namespace": ns, "gid": gid, "first_seen_step": step}
                new.append(self.intrusions[gid])
        return new

    def accept(self, sn) -> bool:
        """A command's writer sequence number: True if it continues the trusted chain (the first one starts it)."""
        if sn is None:  # an rmw without sequence numbers: only the publisher list protects
            return True
        if self.last_sn is None or sn == self.last_sn + 1:
            self.last_sn = sn
            return True
        if sn <= self.last_sn:
            self.clashes += 1 if sn == self.last_sn else 0
        self.refused += 1
        return False
