"""Two hosts on one machine (docs/decisions.md, *Two hosts*): Linux network namespaces joined by a veth pair, for the onboard /
ground split of the graph (`run_graph.py --hosts onboard,ground`). No ROS imports; runs `ip` and `tc` (root).

Each namespace has its own network stack: its own loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST finds
only the processes of that host) and one end of the veth pair with a private test address
(10.213.N.1 onboard, 10.213.N.2 ground, N = the run's ROS domain, so parallel runs never share a subnet; the
addresses exist inside the namespaces only, never on the machine's own interfaces). Discovery across the link
is by static peers: each host's processes get ROS_STATIC_PEERS = the other host's address (unicast to the
peer's well-known discovery ports) and ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, whose subnet is the veth pair
alone (see `env`); nothing is announced beyond the pair. Shared memory stays
inside a host: Fast DDS uses it only between participants of the same host id, and the two namespaces'
participants reach each other over UDP on the veth (measured: every byte of the ground's data crosses it).

Faults that this kernel can make for real: the link down and up (`set_link`), a rate cap with `tbf`
(`set_rate`). It has no `netem` (no delay, no random loss). `remove()` deletes both namespaces (and with them
the veth pair); a namespace left by a killed run of the same domain is removed before a new one is made.
"""
from __future__ import annotations

import os
import re
import subprocess

HOSTS = ("onboard", "ground")
SUBNET = "10.213.{}.0/24"


class NetnsError(RuntimeError):
    pass


def _ip(*args, check=True) -> subprocess.CompletedProcess:
    r = subprocess.run(["ip", *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise NetnsError(f"ip {' '.join(args)}: {r.stderr.strip() or r.stdout.strip()}")
    return r


def available() -> str | None:
    """None when this process can make network namespaces, else why not."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns); run as root, or without --hosts"
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    if r.returncode != 0:
        return f"`ip netns` does not work here: {r.stderr.strip()}"
    return None


class TwoHosts:
    """The onboard and ground namespaces of run `index` (0..254, the ROS domain)."""

    def __init__(self, index: int):
        if not 0 <= int(index) <= 254:
            raise ValueError(f"host pair index must be in 0..254, got {index}")
        self.index = int(index)
        self.ns = {h: f"flatservo{self.index}-{h}" for h in HOSTS}
        self.veth = {h: f"fsv{self.index}{h[0]}" for h in HOSTS}  # <= 15 characters (IFNAMSIZ)
        self.addr = {"onboard": f"10.213.{self.index}.1", "ground": f"10.213.{self.index}.2"}
        self.created = False

    def peer(self, host: str) -> str:
        return self.addr["ground" if host == "onboard" else "onboard"]

    def create(self) -> "TwoHosts":
        self.remove()  # a pair left by a killed run of this domain (we hold the domain's lease)
        try:
            for h in HOSTS:
                _ip("netns", "add", self.ns[h])
            self.created = True
            _ip("link", "add", self.veth["onboard"], "type", "veth", "peer", "name", self.veth["ground"])
            for h in HOSTS:
                _ip("link", "set", self.veth[h], "netns", self.ns[h])
                _ip("-n", self.ns[h], "addr", "add", f"{self.addr[h]}/24", "dev", self.veth[h])
                _ip("-n", self.ns[h], "link", "set", "lo", "up")
                _ip("-n", self.ns[h], "link", "set", self.veth[h], "up")
        except NetnsError:
            self.remove()
            raise
        return self

    def prefix(self, host: str) -> list[str]:
        """The command prefix that runs a program on `host`."""
        return ["ip", "netns", "exec", self.ns[host]]

    def env(self, host: str, base: dict) -> dict:
        """A flatservo process's environment on `host`: localhost discovery on its own loopback plus the other
        host as a static peer."""
        env = dict(base)
        # SUBNET, not LOCALHOST: with LOCALHOST every sample to the other host crossed the link twice (measured:
        # 20 x 100 kB published, 4.3 MB on the veth with LOCALHOST, 1.95 MB with SUBNET). The namespace has no
        # interface but its loopback and the veth to the other host, and no multicast crossed it (the veth's
        # multicast counters stayed 0): the peers find each other by the static peer's unicast.
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
        env["ROS_STATIC_PEERS"] = self.peer(host)
        return env

    def set_link(self, up: bool) -> None:
        """The veth link down (an outage: both directions) or up again."""
        for h in HOSTS:
            _ip("-n", self.ns[h], "link", "set", self.veth[h], "up" if up else "down")

    def set_rate(self, rate: str, burst: str = "64kb", latency: str = "200ms") -> None:
        """A token-bucket rate cap (tc tbf, e.g. rate "20mbit") on both ends of the link (both directions)."""
        if not re.fullmatch(r"\d+(\.\d+)?(bit|kbit|mbit|gbit|bps|kbps|mbps)", rate):
            raise ValueError(f"link rate {rate!r}: expected a number and a unit (kbit, mbit, gbit, bps, kbps, mbps)")
        for h in HOSTS:
            r = subprocess.run(["ip", "netns", "exec", self.ns[h], "tc", "qdisc", "replace", "dev", self.veth[h], "root", "tbf",
                                "rate", rate, "burst", burst, "latency", latency], capture_output=True, text=True)
            if r.returncode != 0:
                raise NetnsError(f"tc tbf on {self.veth[h]}: {r.stderr.strip()}")

    def counters(self) -> dict:
        """{host: (tx_bytes, rx_bytes)} of each end of the link."""
        out = {}
        for h in HOSTS:
            vals = []
            for k in ("tx_bytes", "rx_bytes"):
                r = subprocess.run(["ip", "netns", "exec", self.ns[h], "cat", f"/sys/class/net/{self.veth[h]}/statistics/{k}"],
                                   capture_output=True, text=True)
                vals.append(int(r.stdout.strip()) if r.returncode == 0 and r.stdout.strip().isdigit() else -1)
            out[h] = tuple(vals)
        return out

    def remove(self) -> None:
        """Delete both namespaces (idempotent; the veth pair goes with them)."""
        listed = _ip("netns", "list", check=False).stdout
        for h in HOSTS:
            if re.search(rf"^{re.escape(self.ns[h])}(\s|$)", listed, re.M):
                _ip("netns", "del", self.ns[h], check=False)
        self.created = False

    def exists(self) -> dict:
        listed = _ip("netns", "list", check=False).stdout
        return {h: bool(re.search(rf"^{re.escape(self.ns[h])}(\s|$)", listed, re.M)) for h in HOSTS}
