"""recorder node: subscribes every graph topic serialized (raw=True, no re-encoding) -- the images as the
compressed stream (/camera/image_raw/compressed), the raw one too only with parameter record_raw
(graph_table.ImageStreams) -- and writes a
rosbag2 directory: metadata.yaml (version 9, storage mcap, topics with types, counts and offered
QoS) + one .mcap (profile ros2, ros2msg schemas, cdr messages, chunks compressed with COMPRESSION,
lz4, by default; parameter `compression`), written with `rosbags`. The log time of a message is its
sim-time stamp (every recorded type starts with a Header or is a Clock, so the stamp is read from the
raw bytes: cdr.header_stamp_ns; a message without one is rejected, counted and logged).
SIGINT/SIGTERM close the bag cleanly.

/tf and /tf_static (tf2_msgs/TFMessage) are *derived* by the recorder from /quad/odom and /car/odom
(flatservo_common.frames: world -> quad/base_link -> quad/gimbal -> camera_optical, world ->
car/base_link), one TFMessage per odometry message with its stamp, so the images and /vision/target
resolve to world coordinates in Foxglove or RViz. No node publishes them live: the pip-installed
Jazzy wheels have no tf2_msgs typesupport (docs/topics.md). The bag's metadata says so
(custom_data['flatservo_derived']). Parameter `tf` (default true) turns it off.

Crash safety (for `bag.py reindex`): a preliminary metadata.yaml (zero counts, the run metadata in
custom_data) is written at start-up and replaced at close, and the file is flushed to the kernel
every time a chunk is closed, so a SIGKILLed recorder loses at most the chunk it was filling.
"""
from __future__ import annotations

import json
from pathlib import Path

from flatservo_common import frames
from flatservo_common.graph_table import CAR_ODOM, DIAGNOSTICS, GRAPH_TOPICS, IMAGE_TOPICS, QUAD_ODOM, TRAFFIC, in_namespace, relative
from flatservo_common.cdr import CdrError, header_stamp_ns
from flatservo_common.msg_cdr import encode_tf_message
from flatservo_common.msg_cdr import decode_odometry, decode_pose_array
from flatservo_common.ros_parameters import declare, declare_image_streams, declare_nice, ParameterError
from flatservo_common.ros_qos import qos
from flatservo_common.ros_run import run_node
from flatservo_common.ros_introspect import message_class
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from .reindex import metadata_dict, write_metadata


def _rosbags_qos(kind: str):
    """The offered QoS written into metadata.yaml for a QoS kind of ros_qos.qos."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    keep_last = kind in ("clock", "latched", "diagnostics")
    rel = QosReliability.BEST_EFFORT if kind == "clock" else QosReliability.RELIABLE
    inf = QosTime(sec=0x7FFFFFFF, nsec=0xFFFFFFFF)
    depth = 100 if kind == "diagnostics" else 1 if keep_last else 0
    return Qos(history=QosHistory.KEEP_LAST if keep_last else QosHistory.KEEP_ALL, depth=depth, reliability=rel,
               durability=QosDurability.TRANSIENT_LOCAL if kind == "latched" else QosDurability.VOLATILE,
               deadline=inf, lifespan=inf, liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=inf,
               avoid_ros_namespace_conventions=False)


DERIVED_KEY = "flatservo_derived"
DERIVED = {"/tf": "derived by the recorder from /quad/odom and /car/odom (flatservo_common.frames), one per odometry message",
           "/tf_static": "derived by the recorder: quad/base_link -> quad/gimbal (identity)"}
COMPRESSION = "lz4"
"""Chunk compression of the bag. lz4 by default: the recorder is the graph's biggest CPU user
(docs/benchmarks.md, 'graph') and shares 2 cores with the control loop, and lz4 compresses a frame in a
fraction of zstd's time for a larger bag; `compression:=zstd` (+ `compression_level`) for smaller bags.
(rosbag2's own default is no compression.)"""
ZSTD_LEVEL = 3


def set_chunk_compressor(storage, kind: str, level: int) -> None:
    """The chunk compressor of rosbags' McapWriter (which only knows zstd at its default level 3):
    zstd at `level`, or lz4 frames (both are standard MCAP chunk compressions, read by rosbags,
    the mcap library and rosbag2)."""
    if kind == "none":
        return
    if kind == "lz4":
        import lz4.frame

        storage.compression, storage.compressor = "lz4", lz4.frame.compress
        return
    try:
        from compression import zstd
    except ImportError:
        from backports import zstd
    if level != 3:
        storage.compressor = lambda data: zstd.compress(data, level=level)


class RecorderNode(Node):
    def diagnostics_time_ns(self):
        """/diagnostics stamps: the newest recorded stamp (the recorder records /clock, it does not run on it)."""
        return self.last_stamp_ns

    def diagnostic_sources(self):
        """/diagnostics: messages written per topic, rejected ones (WARN)."""
        from flatservo_common.ros_diagnostics import OK, WARN

        def bag():
            vals = {f"{t} messages": n for t, n in self.counts.items()}
            vals["rejected"] = self.rejected
            return (WARN, f"{self.rejected} messages rejected", vals) if self.rejected else (OK, "recording", vals)

        return [("bag", bag)]

    def __init__(self):
        super().__init__("recorder")
        bag = declare(self, "bag", "", "rosbag2 directory to create (must not exist)", lambda v: len(v) > 0, "non-empty")
        meta = declare(self, "run_metadata", "{}", "JSON stored in the bag's custom_data['flatservo']")
        declare_nice(self, 10)
        comp = declare(self, "compression", COMPRESSION, "MCAP chunk compression: zstd, lz4 or none",
                       lambda v: v in ("zstd", "lz4", "none"), "zstd, lz4 or none")
        level = declare(self, "compression_level", ZSTD_LEVEL, "zstd level (1 fastest .. 19; negative: faster still)",
                        lambda v: -7 <= v <= 19 and v != 0, "-7..19, not 0")
        self.tf = declare(self, "tf", True, "derive /tf and /tf_static from the odometry into the bag")
        nss = declare(self, "namespaces", "", "several vehicles: their namespaces, comma-separated (every topic recorded in "
                      "each); '' = the node's own")
        self.image_streams = declare_image_streams(self)  # the raw images only with record_raw
        self.sampled = declare(self, "link_images", False, "a ground station across a link (run_graph --hosts): the "
                               "images best effort (QoS link_image: what arrives is recorded, the camera never waits)")

        if Path(bag).exists():
            raise ParameterError(f"parameter 'bag': {bag} already exists")
        try:
            parsed = json.loads(meta)
        except ValueError as exc:
            raise ParameterError(f"parameter 'run_metadata': not JSON: {exc}") from None
        self.traffic_names = list(parsed.get("traffic") or []) if isinstance(parsed, dict) else []
        ts = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
        if comp != "none":
            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.set_custom_data("flatservo", meta)
        if self.tf:
            self.writer.set_custom_data(DERIVED_KEY, json.dumps(DERIVED))
        self.writer.open()
        set_chunk_compressor(self.writer.storage, comp, level)
        write_metadata(Path(bag), metadata_dict(f"{Path(bag).name}.mcap", [], [], 0, 0, {"flatservo": meta}))
        self._chunks = 0
        self.counts = {}
        self.last_stamp_ns = 0
        self.rejected = 0
        # the topics in this node's namespace, or (several vehicles: `namespaces`) in each vehicle's; global ones once
        self.namespaces = [n.strip().strip("/") for n in nss.split(",") if n.strip()] or [None]
        self.readiness_namespaces = None if self.namespaces == [None] else self.namespaces  # (the start-up check's)
        subscribed = set()
        for ns in self.namespaces:
            for topic, msgtype, kind, _, _ in GRAPH_TOPICS:
                full = self.resolve_topic_name(relative(topic)) if ns is None else in_namespace(topic, ns)
                if full in subscribed or not self.image_streams.recorded(topic):
                    continue
                subscribed.add(full)
                conn = self.writer.add_connection(full, msgtype, typestore=ts, offered_qos_profiles=[_rosbags_qos(kind)])
                self.counts[full] = 0
                sub_kind = "link_image" if self.sampled and kind == "image" and topic in IMAGE_TOPICS else kind
                self.create_subscription(message_class(msgtype), full,
                                         lambda data, c=conn, t=topic, f=full, n=ns: self.write(c, t, data, f, n),
                                         qos(sub_kind), raw=True, event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        if self.tf:
            self._tf_setup(ts)
        self.get_logger().info(f"recording {len(subscribed)} topics to {bag}" + (" (+ /tf derived from the odometry)" if self.tf else ""))

    def _tf_setup(self, ts):
        self.tf_conn = self.writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts,
                                                  offered_qos_profiles=[_rosbags_qos("state")])
        self.tf_static_conn = self.writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=ts,
                                                         offered_qos_profiles=[_rosbags_qos("latched")])
        self.counts["/tf"] = self.counts["/tf_static"] = 0
        self._static_done = set()  # the namespaces whose /tf_static is written

    def _derive_tf(self, topic, stamp, data, ns=None):
        # by hand from the CDR bytes (image_cdr): ~10x cheaper than deserialising and rosbags' serialiser
        try:
            _, pos, q, _, _ = decode_odometry(data)
        except CdrError:  # malformed: written raw as it came; no transform from it
            return
        prefix = self.get_namespace() if ns is None else ns
        if topic == QUAD_ODOM:
            if prefix not in self._static_done:
                self.writer.write(self.tf_static_conn, stamp, encode_tf_message(stamp, frames.static_transforms(prefix)))
                self.counts["/tf_static"] += 1
                self._static_done.add(prefix)
            tfs = frames.quad_transforms(pos, q, prefix)
        else:
            tfs = frames.car_transforms(pos, q, prefix)
        self.writer.write(self.tf_conn, stamp, encode_tf_message(stamp, tfs))
        self.counts["/tf"] += 1

    def _derive_traffic_tf(self, stamp, data, ns=None):
        """/tf of the look-alike cars: world -> traffic/NAME/base_link (the run metadata's names, else traffic/I)."""
        try:
            _, poses = decode_pose_array(data)
        except CdrError:
            return
        if not poses:
            return
        names = self.traffic_names
        tfs = [t for i, p in enumerate(poses)
               for t in frames.traffic_transforms(names[i] if i < len(names) else str(i), p[:3], p[3:],
                                                  self.get_namespace() if ns is None else ns)]
        self.writer.write(self.tf_conn, stamp, encode_tf_message(stamp, tfs))
        self.counts["/tf"] += 1

    def write(self, conn, topic, data: bytes, full: str, ns=None):
        try:
            stamp = header_stamp_ns(data)
        except CdrError:  # not a CDR message with a stamp: not written (the bag stays readable)
            self.rejected += 1
            self.get_logger().warn(f"{topic}: message rejected, not CDR with a header stamp", throttle_duration_sec=2.0)
            return
        self.writer.write(conn, stamp, data)
        self.counts[full] += 1
        if topic != DIAGNOSTICS:
            self.last_stamp_ns = max(self.last_stamp_ns, stamp)
        if self.tf and topic in (QUAD_ODOM, CAR_ODOM):
            self._derive_tf(topic, stamp, data, ns)
        elif self.tf and topic == TRAFFIC:
            self._derive_traffic_tf(stamp, data, ns)
        storage = self.writer.storage  # rosbags' McapWriter: flush each closed chunk to the kernel
        if len(storage.chunks) != self._chunks:
            self._chunks = len(storage.chunks)
            storage.bio.flush()

    def destroy_node(self):
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            self.get_logger().info("bag closed: " + ", ".join(f"{t} {n}" for t, n in self.counts.items()))
        return super().destroy_node()


NODE = RecorderNode  # for flatservo_common.ros_container
DRAIN_S = 60.0  # on SIGINT/SIGTERM: write everything already queued before closing (up to a minute)


def main(argv=None) -> int:
    return run_node(RecorderNode, argv, drain_s=DRAIN_S)


if __name__ == "__main__":
    raise SystemExit(main())
