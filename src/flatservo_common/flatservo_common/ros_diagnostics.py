"""The node's health on /diagnostics (diagnostic_msgs/DiagnosticArray): one status per source."""
from __future__ import annotations

from .ros_endpoints import publisher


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

        from flatservo_common.graph_table import DIAGNOSTICS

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
