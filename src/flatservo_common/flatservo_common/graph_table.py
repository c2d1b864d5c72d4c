"""The node graph's topics as data (docs/topics.md): type, QoS kind, publishing node and
subscribing nodes. No ROS imports. Used by the recorder (what to record), bag.py (QoS of a topic)
and the start-up check: nothing runs until every publisher-subscription pair of the graph that is
in this table is matched (ros_readiness.GraphReadiness), so a new topic or node cannot be forgotten
-- add it here and the start waits for it.

The recorder subscribes every topic; /clock is best effort (losing a clock sample before the match
is harmless) and is left out of the start-up check.
"""
from __future__ import annotations

RECORDER = "recorder"

# The topic names, one constant each: nodes, the bag evaluation and the scripts use these (a rename is
# one edit here; tests keep the literal names, which are the public contract of docs/topics.md).
CLOCK = "/clock"
QUAD_ODOM = "/quad/odom"
CAR_ODOM = "/car/odom"
TRAFFIC = "/traffic/poses"
IMAGE = "/camera/image_raw"
IMAGE_COMPRESSED = "/camera/image_raw/compressed"
CAMERA_INFO = "/camera/camera_info"
FRAME_DROPPED = "/camera/frame_dropped"
TARGET = "/vision/target"
CANDIDATES = "/vision/candidates"
VISION_STATUS = "/vision/status"
REFERENCE = "/ibvs/reference"
COMMAND = "/controller/command"
DIAGNOSTICS = "/diagnostics"
ANY_NODE = "*"
"""Publisher of /diagnostics: every node (ros_diagnostics.Diagnostics)."""

GRAPH_TOPICS = (
    # topic, type, QoS kind, publisher, subscribers (besides the recorder)
    (CLOCK, "rosgraph_msgs/msg/Clock", "clock", "plant", ()),
    (QUAD_ODOM, "nav_msgs/msg/Odometry", "state", "plant", ("camera", "ibvs", "controller")),
    (CAR_ODOM, "nav_msgs/msg/Odometry", "state", "plant", ("camera",)),
    # the look-alike cars (the scenario's traffic:, in its order; empty without), stamped as /car/odom
    (TRAFFIC, "geometry_msgs/msg/PoseArray", "state", "plant", ("camera",)),
    # the two image streams: who takes which is the graph's ImageStreams (below), not this table's subscribers
    (IMAGE, "sensor_msgs/msg/Image", "image", "camera", ("detector",)),
    (IMAGE_COMPRESSED, "sensor_msgs/msg/CompressedImage", "image", "camera", ("detector",)),
    (CAMERA_INFO, "sensor_msgs/msg/CameraInfo", "image", "camera", ("detector", "ibvs")),
    (FRAME_DROPPED, "std_msgs/msg/Header", "state", "camera", ("ibvs",)),
    (TARGET, "geometry_msgs/msg/PointStamped", "state", "detector", ("ibvs",)),
    (VISION_STATUS, "diagnostic_msgs/msg/DiagnosticArray", "state", "detector", ()),
    # every hood blob of a frame (u, v, area, length, width, selected), for monitoring and evaluation
    (CANDIDATES, "sensor_msgs/msg/PointCloud2", "state", "detector", ()),
    (REFERENCE, "trajectory_msgs/msg/JointTrajectory", "state", "ibvs", ("controller",)),
    (COMMAND, "geometry_msgs/msg/AccelStamped", "state", "controller", ("plant",)),
    # every node's health, 1 Hz + level changes (wall clock): recorded, but monitoring -- neither in the
    # start-up check nor in the bag's completeness check (a keep-last writer that never blocks a node)
    (DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", "diagnostics", ANY_NODE, ()),
)
_BY_TOPIC = {row[0]: row for row in GRAPH_TOPICS}


def topic_spec(topic: str) -> tuple[str, str]:
    """(message type 'pkg/msg/Name', QoS kind) of a topic of the table (KeyError naming it if not)."""
    try:
        _, msgtype, kind, _, _ = _BY_TOPIC[topic]
    except KeyError:
        raise KeyError(f"{topic!r} is not a topic of flatservo_common.graph_table.GRAPH_TOPICS") from None
    return msgtype, kind


TF, TF_STATIC = "/tf", "/tf_static"
GLOBAL_TOPICS = (CLOCK, DIAGNOSTICS, TF, TF_STATIC)
"""Topics that stay global under a namespace (REP 105 / ROS conventions: one clock, one /tf tree with
prefixed frames, one /diagnostics whose statuses name their node). Every other name of the table is
the canonical (root-namespace) form of a relative name: `run_graph.py --namespace uav1` puts
/quad/odom at /uav1/quad/odom."""


def relative(topic: str) -> str:
    """The name a node creates its endpoint with: relative (resolved in the node's namespace) unless global."""
    return topic if topic in GLOBAL_TOPICS else topic.lstrip("/")


def in_namespace(topic: str, namespace: str = "") -> str:
    """The fully qualified name of a table topic in `namespace` ('' or '/': the root)."""
    ns = namespace.strip("/")
    return topic if not ns or topic in GLOBAL_TOPICS else f"/{ns}{topic}"


def namespace_of(topics) -> str:
    """The namespace a bag's topics were recorded in ('' = root), from its odometry topic (QUAD_ODOM)."""
    for t in topics:
        if t == QUAD_ODOM:
            return ""
        if t.endswith(QUAD_ODOM):
            return t[: -len(QUAD_ODOM)].strip("/")
    return ""


def canonical(topic: str, namespace: str = "") -> str:
    """Inverse of in_namespace: /uav1/quad/odom -> /quad/odom (a topic outside the namespace unchanged)."""
    ns = namespace.strip("/")
    prefix = f"/{ns}/"
    return topic[len(prefix) - 1:] if ns and topic.startswith(prefix) else topic


READY_TOPIC = "/flatservo/ready"
"""std_msgs/String, reliable + transient local: each node's start-up status ("NAME ready" or
"NAME waiting: pair, pair ..."), which the plant waits on (relative: one per namespaced graph)."""


IMAGE_TRANSPORTS = ("raw", "compressed")
IMAGE_TOPICS = (IMAGE, IMAGE_COMPRESSED)


class ImageStreams:
    """Which image stream goes where (docs/topics.md 'Images'): the detector takes `transport` (raw
    sensor_msgs/Image on IMAGE over shared memory, or JPEG sensor_msgs/CompressedImage on IMAGE_COMPRESSED,
    as image_transport's `compressed` plugin names it); the recorder records the compressed stream, and the
    raw one too only with `record_raw` (a 640x480 rgb8 stream is ~27 MB/s). The camera publishes a stream
    when someone of the graph takes it. Every node that handles images gets both settings (parameters
    `image_transport`, `record_raw`: run_graph sets them), so that all agree on the start-up check's pairs."""

    def __init__(self, transport: str = "raw", record_raw: bool = False):
        if transport not in IMAGE_TRANSPORTS:
            raise ValueError(f"image transport must be one of {', '.join(IMAGE_TRANSPORTS)}, got {transport!r}")
        self.transport, self.record_raw = transport, bool(record_raw)

    def __repr__(self):
        return f"ImageStreams({self.transport!r}, record_raw={self.record_raw})"

    def __eq__(self, other):
        return isinstance(other, ImageStreams) and (self.transport, self.record_raw) == (other.transport, other.record_raw)

    @property
    def detector_topic(self) -> str:
        return IMAGE if self.transport == "raw" else IMAGE_COMPRESSED

    def subscribers(self, topic: str, table_subs: tuple) -> tuple:
        """The subscribers of `topic` in the graph, the recorder included (every topic but the raw images
        unless record_raw is recorded)."""
        if topic not in IMAGE_TOPICS:
            return table_subs + (RECORDER,)
        out = ("detector",) if topic == self.detector_topic else ()
        return out + ((RECORDER,) if topic == IMAGE_COMPRESSED or self.record_raw else ())

    def recorded(self, topic: str) -> bool:
        return topic != IMAGE or self.record_raw


def expected_pairs(graph_nodes, streams: ImageStreams | None = None) -> list[tuple[str, str, str]]:
    """(topic, publisher node, subscriber node) of every pair that must be matched before the start,
    for the nodes of this graph (a node not in graph_nodes has no pairs) and its image streams."""
    nodes = set(graph_nodes)
    streams = streams or ImageStreams()
    out = []
    for topic, _, kind, pub, subs in GRAPH_TOPICS:
        if kind in ("clock", "diagnostics") or pub not in nodes:
            continue
        for s in streams.subscribers(topic, subs):
            if s in nodes:
                out.append((topic, pub, s))
    return out


def node_expectations(name: str, graph_nodes, streams: ImageStreams | None = None) -> tuple[dict, dict]:
    """For node `name`: ({topic: subscribers its publisher must have matched}, {topic: publishers its
    subscription must have matched})."""
    pubs, subs = {}, {}
    for topic, pub, sub in expected_pairs(graph_nodes, streams):
        if pub == name:
            pubs[topic] = pubs.get(topic, 0) + 1
        if sub == name:
            subs[topic] = subs.get(topic, 0) + 1
    return pubs, subs
