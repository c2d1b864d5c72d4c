"""What every flatservo node shares at the ROS edge: transport profile, environment, domain
allocation, QoS choices, validated parameters and a clean run loop. Imports rclpy lazily so the
environment helpers can be used by launchers before any ROS library is loaded."""
from __future__ import annotations

import fcntl
import math
import os
import sys
from pathlib import Path

FASTDDS_PROFILE = Path(__file__).resolve().parent / "config" / "fastdds_shm.xml"
DOMAIN_RANGE = range(1, 102)  # ROS 2 domain ids usable on one host: 0..101 (0 left to the user)
MAX_DOMAIN_ID = 232  # the highest id whose ports fit in 16 bits (ROS 2 docs, "The ROS_DOMAIN_ID"); 102-214 may meet ephemeral ports
MALLOC_MMAP_THRESHOLD = 16 * 1024 * 1024
MALLOC_TRIM_THRESHOLD = 128 * 1024 * 1024


def tune_malloc() -> bool:
    """Same as the MALLOC_* variables of ros_env(), for a process that is already running
    (glibc reads the variables only at start-up): mallopt(M_MMAP_THRESHOLD), mallopt(M_TRIM_THRESHOLD)."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
        return bool(libc.mallopt(M_MMAP_THRESHOLD, MALLOC_MMAP_THRESHOLD)) and bool(libc.mallopt(M_TRIM_THRESHOLD, MALLOC_TRIM_THRESHOLD))
    except (OSError, AttributeError):  # not glibc: nothing to tune
        return False


def ros_env(domain_id: int | None = None, base=None) -> dict:
    """Environment for a flatservo process: its own domain, localhost-only discovery, Fast DDS with
    the shared-memory profile (unless the user configured Fast DDS themselves), synchronous
    publication."""
    env = dict(os.environ if base is None else base)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    # publish from the calling thread: no hand-off to Fast DDS's asynchronous writer thread
    # (measured: 640x480 image latency median 4.0 ms vs 5.3-5.6 ms asynchronous, docs/benchmarks.md)
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    # keep ~1 MB image buffers on the heap instead of a fresh mmap (and ~225 page faults) per
    # message and per copy along the path: measured median 2.9 ms vs 4.1 ms (docs/benchmarks.md)
    env.setdefault("MALLOC_MMAP_THRESHOLD_", str(MALLOC_MMAP_THRESHOLD))
    env.setdefault("MALLOC_TRIM_THRESHOLD_", str(MALLOC_TRIM_THRESHOLD))
    if "FASTRTPS_DEFAULT_PROFILES_FILE" not in env and "FASTDDS_DEFAULT_PROFILES_FILE" not in env:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)
    return env


def apply_transport_defaults() -> None:
    """Called by every node's main() before rclpy.init: same defaults as ros_env()."""
    for k, v in ros_env().items():
        if os.environ.get(k) != v:
            os.environ[k] = v
    tune_malloc()


class DomainLease:
    """An exclusive ROS domain id on this host, held by an flock'ed file until released, so that
    parallel runs and tests never share a domain."""

    def __init__(self, preferred: int | None = None, lock_dir: str = "/tmp"):
        self.fd = None
        ids = [preferred] if preferred is not None else list(DOMAIN_RANGE)
        if preferred is None:  # spread parallel callers: start at a pid-dependent offset
            k = os.getpid() % len(ids)
            ids = ids[k:] + ids[:k]
        for i in ids:
            fd = os.open(os.path.join(lock_dir, f"flatservo-ros-domain-{i}.lock"), os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            self.fd, self.domain_id = fd, i
            return
        raise RuntimeError("no free ROS domain id" if preferred is None else f"ROS domain {preferred} is in use by another flatservo run")

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


# ---- QoS ---------------------------------------------------------------------------------------
def qos(kind: str):
    """The project's QoS choices (docs/topics.md):
    state   reliable, keep all, volatile — odometry, references, commands, detections: every sample
            matters for determinism and for the bag; keep-all makes a slow reader (the recorder)
            throttle the writers instead of losing samples (keep-last lost ~4 % of them);
    image   reliable, keep all — lossless; in lockstep a slow reader throttles the camera (with keep
            last 5 the recorder lost ~1 % of the images while compressing chunks);
    latched reliable, keep last 1, transient local — camera_info-like configuration;
    clock   best effort, keep last 1 — what rclpy's TimeSource subscribes with;
    diagnostics reliable, keep last 100, volatile — /diagnostics (what diagnostic_updater and the
            aggregator use, deeper): monitoring at 1 Hz, never worth blocking a node for;
    link_image best effort, keep last 10 — images to a ground station across a radio link (run_graph --hosts):
            a reliable writer keeps nothing for a best-effort reader, so a thin or broken link never makes
            the camera wait; the ground records what arrives.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    if kind == "state":
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "image":
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "latched":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if kind == "clock":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    if kind == "link_image":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "diagnostics":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f"unknown QoS kind {kind!r}")


# ---- parameters ----------------------------------------------------------------------------------
def publisher(node, topic: str, namespace: str | None = None):
    """node's publisher of a topic of the table (graph_table.GRAPH_TOPICS): type and QoS from the table;
    in the node's namespace, or in `namespace` (the plant and the recorder serving several vehicles)."""
    from .graph_table import in_namespace, relative, topic_spec
    from .ros_introspect import message_class

    from rclpy.event_handler import PublisherEventCallbacks

    msgtype, kind = topic_spec(topic)
    # no QoS-event handlers (rclpy's default: an incompatible-QoS warning): the table fixes every graph
    # pair's QoS, a foreign endpoint with an incompatible QoS is warned about on its own side, and each
    # handler is an entity every wake-up of the executor has to look at (~3 us a handler in Python)
    name = relative(topic) if namespace is None else in_namespace(topic, namespace)
    return node.create_publisher(message_class(msgtype), name, qos(kind),
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def subscription(node, topic: str, callback, raw: bool = False, namespace: str | None = None):
    """node's subscription to a topic of the table: type and QoS from the table; raw=True hands the
    callback the CDR bytes (deserialise only what is used); in `namespace` as publisher()."""
    from .graph_table import in_namespace, relative, topic_spec
    from .ros_introspect import message_class

    from rclpy.event_handler import SubscriptionEventCallbacks

    msgtype, kind = topic_spec(topic)
    name = relative(topic) if namespace is None else in_namespace(topic, namespace)
    return node.create_subscription(message_class(msgtype), name, callback, qos(kind), raw=raw,
                                    event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))


class ParameterError(ValueError):
    pass


ROS_TYPE_NAMES = {bool: "bool", int: "integer", float: "double", str: "string"}


def declare(node, name: str, default, description: str = "", check=None, why: str = ""):
    """Declare a parameter and validate its value; a bad value raises ParameterError naming it.

    A double parameter takes an integer too (`k1:=20` on the command line, `k1: 20` in a params
    file: YAML and rcl type a number without a decimal point as an integer, which rclpy alone refuses
    with InvalidParameterTypeException); it is declared with dynamic typing and converted. Any other
    wrong type is a ParameterError naming the parameter, the expected type and the value given."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    is_float = isinstance(default, float)
    is_floats = isinstance(default, list) and bool(default) and all(isinstance(v, float) for v in default)
    kind = "double array" if is_floats else ROS_TYPE_NAMES.get(type(default), type(default).__name__)
    try:
        value = node.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                          dynamic_typing=is_float or is_floats)).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}: {exc}") from None
    number = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
    if is_floats:
        items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else None
        if items is None or not all(number(v) for v in items):
            raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}, got {value!r}")
        if not all(isinstance(v, float) for v in items):
            from rclpy.parameter import Parameter

            node.set_parameters([Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in items])])
        value = [float(v) for v in items]
    elif is_float and number(value) and not isinstance(value, float):
        from rclpy.parameter import Parameter

        value = float(value)
        node.set_parameters([Parameter(name, Parameter.Type.DOUBLE, value)])  # served (ros2 param get/dump) as the double it is
    if type(value) is not type(default) and not (isinstance(default, list)):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}, got {value!r}")
    if check is not None and not check(value):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' = {value!r} is refused: {why or 'invalid value'}")
    return value


def declare_image_streams(node):
    """The graph's image streams (graph_table.ImageStreams) from the parameters `image_transport` (raw |
    compressed: what the detector takes) and `record_raw` (the recorder records the raw images too),
    which run_graph sets on every node that handles images (camera, detector, recorder)."""
    from .graph_table import IMAGE_TRANSPORTS, ImageStreams

    transport = declare(node, "image_transport", "raw", "the images the detector takes: raw (sensor_msgs/Image, shared "
                        "memory) or compressed (sensor_msgs/CompressedImage JPEG on <image>/compressed)",
                        lambda v: v in IMAGE_TRANSPORTS, " or ".join(IMAGE_TRANSPORTS))
    record_raw = declare(node, "record_raw", False, "the recorder records the raw image stream as well as the compressed one")
    return ImageStreams(transport, record_raw)


class GraphReadiness:
    """Start-up check of one node of the graph (graph_table.py): every pair of the topic table this
    node is part of must be matched -- its publishers by all their subscribers in the graph, its
    subscriptions by their publisher. The node publishes its status on READY_TOPIC (reliable,
    transient local, so a late plant still gets it) whenever it changes, until it is ready; the plant
    starts step 0 when it and every other node of the graph are ready. Parameter `graph_nodes`
    (comma-separated node names, set by run_graph): empty = standalone node, no check."""

    def __init__(self, node, namespaces=None, streams=None):
        from std_msgs.msg import String

        from .graph_table import READY_TOPIC, node_expectations, relative

        self.namespaces = namespaces  # None: the node's own; else the vehicles' (the plant, the recorder of several)

        raw = declare(node, "graph_nodes", "", "comma-separated nodes of this graph (start-up check; '' = none)")
        path = declare(node, "status_file", "", "JSON status file for run_graph: phase, progress, publish counts at exit ('' = none)")
        policy = declare(node, "publish_policy", "block", "a publish that fails: block (retry; lockstep) or drop (count; realtime)",
                         lambda v: v in PUBLISH_POLICIES, " or ".join(PUBLISH_POLICIES))
        timeout = declare(node, "publish_timeout_s", 90.0, "block policy: wall seconds a publish may keep failing before the node stops",
                          positive, "> 0")
        self.policy, self.publish_timeout = policy, timeout
        self.status = StatusFile(path, node.get_name())
        self.published, self.publish_failures = count_publishes(node, policy, timeout, self.status)
        # after count_publishes: /diagnostics is monitoring, never blocked on (nor in the bag's completeness check)
        self.diagnostics = Diagnostics(node, self)
        for name, fn in getattr(node, "diagnostic_sources", lambda: [])():
            self.diagnostics.add(name, fn)
        self.node, self.name = node, node.get_name()
        self.nodes = [n.strip() for n in raw.split(",") if n.strip()]
        self.pubs, self.subs = node_expectations(self.name, self.nodes, streams)  # streams: graph_table.ImageStreams
        self.ready = not self.nodes
        self.last = None
        self._String = String
        if self.nodes:
            from rclpy.clock import Clock, ClockType

            self.pub = node.create_publisher(String, relative(READY_TOPIC), qos("latched"))
            self.timer = node.create_timer(0.05, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def missing(self) -> list[str]:
        """The pairs of this node not matched yet, as 'topic publisher -> subscriber (have/need)'."""
        from .graph_table import relative

        from .graph_table import in_namespace

        def names(topic):
            if self.namespaces is None:
                return [self.node.resolve_topic_name(relative(topic))]  # in the node's namespace
            return sorted({in_namespace(topic, ns) for ns in self.namespaces})

        out = []
        for topic, need in self.pubs.items():
            for full in names(topic):
                have = max((p.get_subscription_count() for p in self.node.publishers if p.topic_name == full), default=0)
                if have < need:
                    out.append(f"{full}: {self.name} -> subscribers matched {have}/{need}")
        for topic, need in self.subs.items():
            for full in names(topic):
                have = max((s.get_publisher_count() for s in self.node.subscriptions if s.topic_name == full), default=0)
                if have < need:
                    out.append(f"{full}: publisher -> {self.name} not matched")
        return out

    def check(self) -> bool:
        if self.ready:
            return True
        miss = self.missing()
        text = f"{self.name} ready" if not miss else f"{self.name} waiting: " + "; ".join(miss)
        if text != self.last:
            m = self._String()
            m.data = text
            self.pub.publish(m)
            self.last = text
            if self.status.fields["phase"] in ("starting", "waiting"):  # not over a later phase (the plant's running)
                self.status.update("ready" if not miss else "waiting", missing=miss)
        if not miss:
            self.ready = True
            self.timer.cancel()
        return self.ready


OK, WARN, ERROR, STALE = 0, 1, 2, 3
"""diagnostic_msgs/DiagnosticStatus levels."""
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


class Diagnostics:
    """The node's health on /diagnostics (diagnostic_msgs/DiagnosticArray, graph_table.DIAGNOSTICS): once a
    second and at once when a status's level changes (looked at every 0.1 s, steady clock: with
    use_sim_time a ROS-time timer would stop with the simulation).

    One status per source: `add(name, fn)`, fn() -> (level, message, {key: value}); the status is named
    'NODE: name' (the node's fully qualified name) with hardware_id the node's namespace or 'flatservo'.
    Stamped with the node's clock (sim time under use_sim_time), or node.diagnostics_time_ns() if the
    node has it (the plant and the recorder, which do not run on /clock). Every node has the status
    'publishing': messages and publish failures per topic and the publish rate
    over the last period [wall Hz]; WARN while a publish failed in the last period."""

    PERIOD_S = 1.0
    CHECK_S = 0.1

    def __init__(self, node, readiness=None):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        from rclpy.clock import Clock, ClockType

        from .graph_table import DIAGNOSTICS

        self.node, self.readiness = node, readiness
        self._types = (DiagnosticArray, DiagnosticStatus, KeyValue)
        self.pub = publisher(node, DIAGNOSTICS)
        self.sources = []
        self.levels = {}
        self.published = 0
        self.fqn = node.get_fully_qualified_name()
        ns = node.get_namespace().strip("/")
        self.hardware_id = ns or "flatservo"
        self._last_pub = -1e9
        self._last_counts, self._last_failures, self._last_t = {}, {}, None
        if readiness is not None:
            self.add("publishing", self._publishing)
        if hasattr(node, "rejected"):
            grew = Growth()

            def inputs():
                n = node.rejected
                if grew(n, self.period_due()):
                    return WARN, f"{n} malformed or inconsistent inputs rejected", {"rejected": n}
                return OK, "inputs well-formed", {"rejected": n}

            self.add("inputs", inputs)
        self.timer = node.create_timer(self.CHECK_S, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def add(self, name: str, fn) -> None:
        self.sources.append((name, fn))

    def _publishing(self):
        import time

        now = time.monotonic()
        r = self.readiness
        counts, failures = dict(r.published), dict(r.publish_failures)
        dt = None if self._last_t is None else now - self._last_t
        values = {}
        level, msg = OK, "publishing"
        for topic in sorted(counts):
            values[f"{topic} messages"] = counts[topic]
            if dt:
                values[f"{topic} rate [Hz wall]"] = round((counts[topic] - self._last_counts.get(topic, 0)) / dt, 2)
            if failures.get(topic):
                values[f"{topic} publish failures"] = failures[topic]
                if failures[topic] > self._last_failures.get(topic, 0):
                    level, msg = WARN, f"publish failing on {topic} (a reader not keeping up)"
        if self.period_due(now):
            self._last_counts, self._last_failures, self._last_t = counts, failures, now
        return level, msg, values

    def period_due(self, now=None) -> bool:
        import time

        return (time.monotonic() if now is None else now) - self._last_pub >= self.PERIOD_S

    def check(self, force: bool = False) -> bool:
        """Publish if a level changed or a period passed (or force). -> published."""
        import time

        now = time.monotonic()
        statuses = []
        for name, fn in self.sources:
            try:
                statuses.append((name, *fn()))
            except Exception as exc:  # a status must never take the node down: it is reported instead
                statuses.append(("diagnostics", ERROR, f"status '{name}' failed: {exc!r}", {}))
        changed = any(self.levels.get(name) != level for name, level, _, _ in statuses)
        if not (force or changed or self.period_due(now)):
            return False
        DiagnosticArray, DiagnosticStatus, KeyValue = self._types
        arr = DiagnosticArray()
        t_ns = self.node.diagnostics_time_ns() if hasattr(self.node, "diagnostics_time_ns") else None
        if t_ns is None:
            arr.header.stamp = self.node.get_clock().now().to_msg()
        else:  # a node off the sim clock (plant, recorder) stamps its reports in sim time too: one time line in the bag
            arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
        for name, level, message, values in statuses:
            st = DiagnosticStatus(level=bytes([level]), name=f"{self.fqn.lstrip('/')}: {name}", message=str(message),
                                  hardware_id=self.hardware_id)
            st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
            arr.status.append(st)
            self.levels[name] = level
        self._last_pub = now
        try:
            self.pub.publish(arr)
            self.published += 1
        except Exception:  # a context shutting down: monitoring is never worth a crash
            return False
        return True


class Growth:
    """grew(count, period_due) -> True while count has grown since the last period's end (WARN for a period
    after a new rejection, clamp, drop ...)."""

    def __init__(self):
        self.base = 0

    def __call__(self, count, period_due: bool) -> bool:
        out = count > self.base
        if period_due:
            self.base = count
        return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if v != v else f"{v:.6g}"
    return str(v)


EXIT_PUBLISH_FAILED = 5
PUBLISH_POLICIES = ("block", "drop")


class PublishFailed(SystemExit):
    """A publish that could not be completed (block policy, after publish_timeout_s): the node exits
    with EXIT_PUBLISH_FAILED after logging node and topic."""

    def __init__(self):
        super().__init__(EXIT_PUBLISH_FAILED)


def count_publishes(node, policy: str = "block", timeout_s: float = 90.0, status=None) -> tuple[dict, dict]:
    """Wrap every publisher the node has now: count what it publishes ({topic: n}, what run_graph
    compares with the bag) and handle a publish that fails ({topic: n failed attempts}).

    A reliable keep-all writer whose history is full of samples a reader has not acknowledged (a
    paused or slow recorder) blocks in publish for Fast DDS's max_blocking_time and then fails with
    RCLError "cannot publish data" (seen: the controller died of it behind the niced recorder).
    policy "block" (lockstep): the publish is attempted again -- each attempt itself waits inside the
    DDS writer for room in its history -- so the graph slows to the slowest reader's pace and loses
    nothing; after timeout_s of failing it logs node and topic and raises PublishFailed.
    policy "drop" (realtime): the message is dropped, counted and logged (throttled); the control
    loop goes on.
    """
    import time

    from rclpy._rclpy_pybind11 import RCLError

    from .ros_executor import PUBLISHED as published

    counts, failures = {}, {}
    log = node.get_logger()
    for pub in list(node.publishers):
        topic, inner = pub.topic_name, pub.publish
        counts.setdefault(topic, 0)
        failures.setdefault(topic, 0)

        def publish(msg, _inner=inner, _topic=topic):
            first = None
            while True:
                try:
                    _inner(msg)
                    break
                except RCLError as exc:
                    failures[_topic] += 1
                    now = time.monotonic()
                    first = first or now
                    if policy == "drop":
                        log.warn(f"{_topic}: publish failed ({exc}); dropped ({failures[_topic]} so far)",
                                 throttle_duration_sec=2.0)
                        return
                    if now - first > timeout_s:
                        log.error(f"{node.get_name()}: cannot publish on {_topic} for {timeout_s:g} s ({exc}): "
                                  "a subscriber stopped acknowledging; stopping")
                        if status is not None:
                            status.update("failed", reason="publish_failed", topic=_topic, force=True)
                        raise PublishFailed() from None
                    if failures[_topic] % 50 == 1:
                        log.warn(f"{_topic}: a subscriber is not keeping up (publish blocked); waiting for it")
                    if status is not None:  # alive, waiting: what run_graph's silence watchdog looks at
                        status.update(publish_blocked=_topic)
            counts[_topic] += 1  # after: a publish that failed was not sent
            published[_topic] = None  # this process's readers of it have it now (ros_executor.HOT_PASSES)
        pub.publish = publish
    return counts, failures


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


def declare_double_array(node, name: str, description: str = "") -> list:
    """A double-array parameter that may be left unset (-> []). rclpy cannot type an empty default
    (it becomes a byte array and refuses `-p name:=[1.0, 2.0]`), so it is declared without one. Integers
    in it (`[1, 2.5]` is a double array for YAML, `[1, 2]` an integer array) are taken as doubles;
    anything else is a ParameterError naming the parameter."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    try:  # no default, any type: what was given is checked here
        value = node.declare_parameter(name, None, ParameterDescriptor(description=description, dynamic_typing=True)).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be an array of numbers: {exc}") from None
    if value is None:
        return []
    items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else None
    if items is None or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be an array of numbers, got {value!r}")
    return [float(v) for v in items]


def declare_nice(node, default: int) -> int:
    """A `nice` parameter (0..19) added to the process's CPU niceness. The image pipeline and the
    recorder run nicer than the control loop (plant, ibvs, controller: 0) so that on a machine
    with few cores the 200 Hz loop is scheduled first; they have queues (reliable, keep-all)."""
    nice = declare(node, "nice", default, "added CPU niceness of this process (0: none; ignored in a container)",
                   lambda v: 0 <= v <= 19, "0..19")
    if nice and not _COMPOSED:
        os.nice(nice)
    return nice


def positive(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v > 0


def nonneg(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v >= 0


def deliver(node, timeout_s: float = 5.0) -> list[str]:
    """Before a node goes away: let its reliable publishers deliver what they sent (a subscriber
    that has not acknowledged the last messages would lose them with the writer: seen when the
    recorder was paused (SIGSTOP) for 20 s and the publishers exited after 5 s of waiting, 3201 of
    4001 odometry messages lost). At most timeout_s in all (a subscriber that died never
    acknowledges). -> the topics not acknowledged in time (logged)."""
    import time

    from rclpy.duration import Duration

    end = time.monotonic() + timeout_s
    late = []
    for pub in list(node.publishers):
        try:
            if not pub.wait_for_all_acked(Duration(seconds=max(0.0, end - time.monotonic()))):
                late.append(pub.topic_name)
                node.get_logger().error(f"{pub.topic_name}: not every subscriber acknowledged the last messages "
                                        f"within {timeout_s:g} s; what they did not take is lost")
        except Exception:  # a publisher already destroyed, or a context shut down
            pass
    return late


EXECUTORS = ("lean", "single")
_COMPOSED = []
"""Set by run_nodes when several nodes share this process (flatservo_common.container): a node's
`nice` parameter then does not renice the process (it would renice its neighbours too)."""


def run_node(make_node, argv=None, drain_s: float = 2.0) -> int:
    """rclpy.init -> make_node() (a node class, e.g. DetectorNode) -> spin until SIGINT/SIGTERM -> clean
    shutdown (exit 0). One node per process; run_nodes composes several.

    A ParameterError at start-up is printed and the process exits with status 2.
    Executor: ros_executor.LeanExecutor (FLATSERVO_EXECUTOR=lean, the default), or rclpy's
    SingleThreadedExecutor (=single, for comparison). (rclpy 7.1.6's experimental EventsExecutor is not
    offered: in our nodes its callbacks never ran, it spun one core at 100 % and ignored SIGINT/SIGTERM;
    seen on this platform, Dec 2026.)
    """
    return run_nodes([make_node], argv, drain_s)


def run_nodes(makers, argv=None, drain_s: float = 2.0) -> int:
    """run_node for several nodes in one process (a component container, flatservo_common.container):
    one rclpy context, one executor spinning every node, each node its own name, parameters
    (`--ros-args -p NODE:NAME:=VALUE`), start-up check, status file and publish counts. Messages
    between nodes of the same process are delivered by Fast DDS in-process (no transport, no
    wake-up of another process). The CPU of each node's callbacks is measured by the executor
    (thread time) and reported as the node's cpu_s; process_cpu_s is the whole process."""
    kind = os.environ.get("FLATSERVO_EXECUTOR", "lean")
    if kind not in EXECUTORS:
        print(f"[ERROR] FLATSERVO_EXECUTOR={kind!r}: expected one of {', '.join(EXECUTORS)}", file=sys.stderr, flush=True)
        return 2
    if kind == "single" and len(makers) > 1:
        print("[ERROR] FLATSERVO_EXECUTOR=single runs one node per process", file=sys.stderr, flush=True)
        return 2
    if len(makers) > 1:
        _COMPOSED.append(True)
    apply_transport_defaults()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    stop = []
    if kind == "lean":  # our handlers: a flag the executor looks at between callbacks
        import signal

        from rclpy.signals import SignalHandlerOptions

        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda signum, _frame: stop.append(signum))
        rclpy.init(args=sys.argv if argv is None else argv, signal_handler_options=SignalHandlerOptions.NO)
    else:
        rclpy.init(args=sys.argv if argv is None else argv)
    nodes = []
    executor = None
    try:
        try:
            for make_node in makers:
                node = make_node()
                nodes.append(node)
                if not hasattr(node, "readiness"):  # the plant makes its own (it waits on the others)
                    node.readiness = GraphReadiness(node, getattr(node, "readiness_namespaces", None),
                                                    getattr(node, "image_streams", None))
        except ParameterError as exc:
            print(f"[ERROR] {exc}", file=sys.stderr, flush=True)
            return 2
        if kind == "single":
            from rclpy.executors import SingleThreadedExecutor
            executor = SingleThreadedExecutor()
        else:
            from .ros_executor import LeanExecutor
            executor = LeanExecutor(account=True)  # (two thread-time reads per callback: ~1 us)
        for node in nodes:
            executor.add_node(node)
        import gc

        gc.collect()
        gc.freeze()  # start-up objects (modules, messages types, the scene texture) out of every later collection
        try:
            executor.spin(lambda: bool(stop), drain_s) if kind == "lean" else executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except SystemExit as exc:
            if exc.code not in (0, None) or len(nodes) == 1:
                raise
            # a node of a container finished its work (the plant at the end of the scenario): the others
            # still handle what is queued for them (the camera's last frame -> its detection), as they
            # would in processes of their own before being stopped; then the container exits 0
            executor.spin(lambda: True, drain_s)
            raise
        return 0
    finally:
        cpu = getattr(executor, "cpu_s", None) if len(nodes) > 1 else None
        kinds = getattr(executor, "cpu_by_kind", None)
        names = ",".join(n.get_name() for n in nodes)
        for node in nodes:
            r = getattr(node, "readiness", None)
            if r is not None and getattr(r, "diagnostics", None) is not None:
                r.diagnostics.check(force=True)  # the final report: what the node saw, up to its last message
            # lockstep (block): the run is not over until every reader has every message
            late = deliver(node, r.publish_timeout if r is not None and r.policy == "block" else 5.0)
            if late and r is not None:
                r.status.update(unacknowledged=late)
        for node in nodes:
            try:
                write_status(node, cpu_s=None if cpu is None else cpu.get(node.get_name(), 0.0),
                             process=names, cpu_by_kind=kinds if node is nodes[0] else None)
            except OSError as exc:
                print(f"[ERROR] cannot write the status file: {exc}", file=sys.stderr, flush=True)
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
