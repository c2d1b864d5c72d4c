"""The graph's processes: start them (one per node or composed in containers, on one host or two), wait for
the plant's step 0 and retry a start that did not connect, stop them, and the publishers' counts against
the bag."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from flatservo_common.ros_exits import EXIT_BAD_PARAMETER
from flatservo_common.params_file import write_params_file
from flatservo_common.ros_status import read_status

from .layouts import NODES, label_file, status_path


START_ATTEMPTS = 3


START_TIMEOUT_S = 30.0
"""A start whose graph does not connect within START_TIMEOUT_S (the plant exits 3 naming the unmatched
pairs) is retried on a fresh domain, at most START_ATTEMPTS times in all. Seen on this platform: a
publisher-subscription pair between two processes (ibvs -> recorder on /ibvs/reference) that Fast DDS
never matched within 60 s although both processes matched every other peer; the next start connects."""


PUBLISH_TIMEOUT_S = 90.0
"""Lockstep: how long a publish may keep failing (a reader not acknowledging: paused, stuck) before the
node stops naming the topic (ros_publishing.count_publishes), and how long a stopped node waits for its
readers to acknowledge everything it published. Longer than the DDS participant lease (60 s,
fastdds_shm.xml), after which a reader that died no longer holds a writer back."""


KEYED_NODES = {"plant", "controller"}
"""The nodes whose processes get the run's command key (flatservo_common.command_auth)."""


class StartError(RuntimeError):
    """The graph's start hung (run_graph exits 1)."""


def connect(env_for, params: dict, run_dir: Path, bag, interrupted: list, groups=None, namespace: str = ""):
    """Start the graph and wait for the plant to start step 0 (or to fail otherwise, which the main
    loop reports); retry a start that did not connect. -> (lease, graph) of the attempt that stands."""
    for attempt in range(1, START_ATTEMPTS + 1):
        lease, env = env_for()
        graph = Graph(env, run_dir, params, groups=groups, namespace=namespace)
        (run_dir / "pids.json").write_text(json.dumps({n: p.pid for n, (p, _) in graph.procs.items()}))
        (run_dir / "graph.json").write_text(json.dumps({"domain_id": lease.domain_id, "attempt": attempt,
                                                        "pids": {n: p.pid for n, (p, _) in graph.procs.items()}}))
        plant = graph.procs["plant"][0]
        deadline = time.monotonic() + START_TIMEOUT_S + 60.0  # the plant gives up after START_TIMEOUT_S itself
        while True:
            if interrupted:
                return lease, graph
            if graph.status("plant").get("phase") in ("running", "done", "idle"):
                return lease, graph
            if EXIT_BAD_PARAMETER in graph.poll().values():
                return lease, graph  # a node refused its parameters: no retry (the main loop names it, exit 2)
            try:  # block on the plant's exit; between exits, look at its status file
                status = plant.wait(timeout=0.1)
            except subprocess.TimeoutExpired:
                status = None
                if time.monotonic() > deadline:
                    graph.stop()
                    lease.release()
                    raise StartError(f"the plant neither started step 0 nor gave up within "
                                     f"{START_TIMEOUT_S + 60.0:g} s (domain {lease.domain_id}):\n{graph.tail('plant')}") from None
            if status is not None:
                st = graph.status("plant")
                if status != 3 or st.get("reason") != "not_connected" or attempt == START_ATTEMPTS:
                    return lease, graph  # the main loop reports it
                why = " | ".join(st.get("missing", []))
                print(f"\nstart attempt {attempt} in domain {lease.domain_id}: the graph did not connect: {why}; "
                      "retrying in a fresh domain", file=sys.stderr, flush=True)
                graph.stop()
                lease.release()
                # keep the failed attempt's logs and status files
                for f in [run_dir / f"{label}.log" for label in graph.logs] + [status_path(run_dir, n) for n in graph.procs]:
                    if f.exists():
                        f.rename(f.with_name(f"{f.stem}.attempt{attempt}{f.suffix}"))
                if bag is not None and Path(bag).exists():  # the recorder of that attempt recorded nothing
                    import shutil

                    shutil.rmtree(bag)
                break
    raise AssertionError("unreachable")


def published_counts(run_dir: Path, nodes, namespace: str = "", streams=None) -> tuple[dict, list[str]]:
    """{topic: messages sent} from the `published` counts of the nodes' final status files, for the
    topics of graph_table.GRAPH_TOPICS whose publisher is in the graph and that the recorder records
    (streams: graph_table.ImageStreams; /clock is best effort: not checked), and the topics whose
    publisher left no final status. Topics by their name in `namespace`."""
    from flatservo_common.graph_table import GRAPH_TOPICS, ImageStreams, in_namespace

    streams = streams or ImageStreams()
    published, missing = {}, []
    vehicles = sorted({n.rpartition("/")[0] for n in nodes if "/" in n})  # a multi-vehicle graph's stacks: NAME/ibvs ...
    for topic, _, kind, pub, _ in GRAPH_TOPICS:
        if kind in ("clock", "diagnostics") or not streams.recorded(topic):
            continue
        # (label of the publishing node, the topic's name) for each vehicle, or the one of a single-vehicle graph
        where = ([(pub if pub == "plant" else f"{v}/{pub}", in_namespace(topic, v)) for v in vehicles] if vehicles
                 else [(pub, in_namespace(topic, namespace))])
        for label, full in where:
            if label not in nodes:
                continue
            counts = read_status(status_path(run_dir, label)).get("published")
            if not isinstance(counts, dict):
                missing.append(f"{full}: {label} reported no publish count (no final status file)")
            else:
                published[full] = counts.get(full, 0)
    return published, missing


def bag_shortfall(run_dir: Path, nodes, recorded: dict, namespace: str = "", streams=None, sampled=()) -> tuple[list[str], dict]:
    """Every recorded topic's count in the bag against what its publisher says it published: (problems, [] =
    complete; the publishers' counts, which go into the bag's metadata). `sampled`: topics recorded best effort
    by design (--hosts: the images to the ground), reported but not a shortfall."""
    from flatservo_bags.tools import shortfall

    published, missing = published_counts(run_dir, nodes, namespace, streams)
    checked = {t: n for t, n in published.items() if t not in sampled}
    return missing + shortfall(checked, recorded), published


class Graph:
    """The graph's processes: one per node, or nodes composed into containers (`groups`, e.g.
    [("control", ["plant", "ibvs", "controller"]), ...]: flatservo_common.ros_container). `procs` maps
    every node to its process (nodes of one container share it); a container's log is LABEL.log and
    each of its nodes' NODE.log links to it."""

    def __init__(self, env, log_dir: Path, params: dict, groups=None, namespace: str = ""):
        """env: the processes' environment, or (--hosts) a function label -> (command prefix, environment)
        that starts a process on its host."""
        from flatservo_common import command_auth

        self.env, self.log_dir, self.procs, self.logs, self.labels = env, log_dir, {}, [], {}
        self.died = {}  # nodes that died while the flight went on (realtime: a controller; the plant's failsafe)
        # this run's command key (command_auth): to the processes of the plant and the controllers only, through a
        # pipe each inherits (never a parameter, a file or an argument); the other processes never see it
        key = command_auth.new_key()
        where = env if callable(env) else (lambda label: ([], env))
        ns_args = ["-r", f"__ns:=/{namespace}"] if namespace else []  # every node, topic and service under /NAMESPACE
        modules = dict(NODES)
        groups = groups or [(name, [name]) for name, _ in NODES]
        # every node's parameters in one standard ROS 2 parameter file (what `ros2 param dump` gives back)
        pfile = log_dir / "params.yaml"
        write_params_file(pfile, params, namespace)
        for label, members, *nice in groups:
            members = [m for m in members if m in params]
            if not members:
                continue
            own_ns = {m.rpartition("/")[0] for m in members}.pop()  # a vehicle's stack: all under /NAME
            margs = ["-r", f"__ns:=/{own_ns}"] if own_ns else ns_args
            if len(members) == 1:
                name = members[0]
                node = name.split("/")[-1]
                args = [sys.executable, "-m", modules[node], "--ros-args", "-r", f"__node:={node}", *margs, "--params-file", str(pfile)]
            else:  # one params file for every node: each takes its own entry (by its fully qualified name)
                args = [sys.executable, "-m", "flatservo_common.ros_container", *(["--nice", str(nice[0])] if nice else []),
                        *(modules[m.split("/")[-1]] for m in members), "--ros-args", *margs, "--params-file", str(pfile)]
            (log_dir / f"{label}.log").unlink(missing_ok=True)  # never through a link left by an earlier run in this directory
            log = open(log_dir / f"{label}.log", "w")
            self.logs.append(label)
            prefix, penv = where(label)  # `ip netns exec HOST` execs the program: the pid is the node process's
            fds = ()
            penv = {k: v for k, v in penv.items() if k not in (command_auth.ENV_FD, command_auth.ENV_FILE)}
            if {m.split("/")[-1] for m in members} & KEYED_NODES:
                fds = (command_auth.key_pipe(key),)
                penv = {**penv, command_auth.ENV_FD: str(fds[0])}
            try:
                proc = subprocess.Popen(prefix + args, env=penv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                        pass_fds=fds)
            finally:
                for fd in fds:
                    os.close(fd)
            for m in members:
                if m != label:
                    link = log_dir / f"{label_file(m)}.log"
                    link.unlink(missing_ok=True)
                    link.symlink_to(f"{label}.log")
                    self.logs.append(label_file(m))
                self.procs[m], self.labels[m] = (proc, log), label
        self.pidfds = {}
        for name, (proc, _) in self.procs.items():  # readable when the process exits (Linux >= 5.3)
            try:
                self.pidfds[name] = os.pidfd_open(proc.pid)
            except (AttributeError, OSError):
                self.pidfds[name] = None

    def describe(self, name) -> str:
        """'node NAME', or for a node of a container 'process LABEL (its nodes)'."""
        proc = self.procs[name][0]
        mates = [n for n, (p, _) in self.procs.items() if p is proc]
        if len(mates) == 1:
            return f"node '{name}'"
        return f"process '{self.labels[name]}' ({', '.join(mates)})"

    def status(self, name) -> dict:
        """The node's status file (ros_status.StatusFile): phase, progress, at exit its publish counts."""
        return read_status(status_path(self.log_dir, name))

    def progress(self):
        """(sim t, pixel error or None, target visible) from the ibvs node's status, or None."""
        st = self.status(next((n for n in self.procs if n.split("/")[-1] == "ibvs"), "ibvs"))  # (the first vehicle's)
        return (st["t"], st.get("pixel_error_px"), bool(st.get("visible"))) if "t" in st else None

    def wait_any(self, timeout: float, wake_fd: int) -> None:
        """Block until a node exits, a signal arrives (wake_fd: signal.set_wakeup_fd) or timeout."""
        import select

        fds = [wake_fd] + [fd for fd in self.pidfds.values() if fd is not None]
        r, _, _ = select.select(fds, [], [], timeout)
        if wake_fd in r:
            os.read(wake_fd, 512)

    def poll(self):
        return {n: p.poll() for n, (p, _) in self.procs.items()}

    def tail(self, name, n=12):
        try:
            return "".join((self.log_dir / f"{label_file(name)}.log").read_text().splitlines(True)[-n:])
        except OSError:
            return ""

    def stop(self, names=None, timeout=15.0):
        names = names or list(self.procs)
        once = list({id(self.procs[n][0]): n for n in names}.values())  # one node per process (a container's nodes share it)
        for n in once:
            p, _ = self.procs[n]
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                    os.killpg(p.pid, signal.SIGCONT)  # a stopped process (SIGSTOP) handles the SIGINT only when continued
                except ProcessLookupError:
                    pass
        end = time.monotonic() + timeout
        for n in once:
            p, log = self.procs[n]
            try:
                p.wait(max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                print(f"{self.describe(n)} did not stop within {timeout:g} s of SIGINT: killed", file=sys.stderr)
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
            log.close()
        for n in names:
            fd = self.pidfds.pop(n, None) if hasattr(self, "pidfds") else None
            if fd is not None:
                os.close(fd)
