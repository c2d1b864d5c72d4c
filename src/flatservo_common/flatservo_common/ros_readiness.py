"""The graph's start-up check (GraphReadiness): every pair of the topic table a node is part of is
matched before the plant starts step 0; and the run-level parameters every node of the graph takes."""
from __future__ import annotations

from .ros_diagnostics import Diagnostics
from .ros_parameters import declare, positive
from .ros_publishing import PUBLISH_POLICIES, HandOff, count_publishes
from .ros_qos import qos
from .ros_status import StatusFile


class GraphReadiness:
    """Start-up check of one node of the graph (graph_table.py): every pair of the topic table this
    node is part of must be matched -- its publishers by all their subscribers in the graph, its
    subscriptions by their publisher. The node publishes its status on READY_TOPIC (reliable,
    transient local, so a late plant still gets it) whenever it changes, until it is ready; the plant
    starts step 0 when it and every other node of the graph are ready. Parameter `graph_nodes`
    (comma-separated node names, set by run_graph): empty = standalone node, no check."""

    def __init__(self, node, namespaces=None, streams=None):
        from std_msgs.msg import String

        from flatservo_common.graph_table import READY_TOPIC, node_expectations, relative

        self.namespaces = namespaces  # None: the node's own; else the vehicles' (the plant, the recorder of several)

        raw = declare(node, "graph_nodes", "", "comma-separated nodes of this graph (start-up check; '' = none)")
        path = declare(node, "status_file", "", "JSON status file for run_graph: phase, progress, publish counts at exit ('' = none)")
        policy = declare(node, "publish_policy", "block", "a publish that fails: block (retry; lockstep) or drop (count; realtime)",
                         lambda v: v in PUBLISH_POLICIES, " or ".join(PUBLISH_POLICIES))
        timeout = declare(node, "publish_timeout_s", 90.0, "block policy: wall seconds a publish may keep failing before the node stops",
                          positive, "> 0")
        self.policy, self.publish_timeout = policy, timeout
        self.status = StatusFile(path, node.get_name())
        self.handoff = HandOff()  # the executor that spins the node attaches to it (LeanExecutor.add_node)
        self.published, self.publish_failures = count_publishes(node, policy, timeout, self.status, self.handoff)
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
        from flatservo_common.graph_table import relative

        from flatservo_common.graph_table import in_namespace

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
