"""detector node: one hood-point answer per image. Thin wrapper over detector.py.

Subscribes /camera/image_raw (sensor_msgs/Image: rgb8, bgr8, yuv422_yuy2, yuv422) or, with parameter
image_transport = compressed, /camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or PNG:
flatservo_vision.encodings), and /camera/camera_info; publishes, stamped with
the image's header, /vision/target (geometry_msgs/PointStamped: point.x = u, point.y = v [px],
point.z = blob area [px]; all NaN when the hood is not visible or the image was rejected),
/vision/candidates (sensor_msgs/PointCloud2: every hood blob of the frame, ros_image.CANDIDATE_FIELDS) and
/vision/status (diagnostic_msgs/DiagnosticArray: the detection status, the identity lock's status and the
running counters). With look-alike cars (parameter identity = lock) the answer is the blob of the car the
lock keeps (flatservo_vision.identity.TargetLock), NaN while it holds between two plausible blobs or coasts.
Malformed input (unsupported encoding, step != width*channels with too short rows, data length
!= height*step, zero size, non-finite intrinsics) is rejected with a throttled log line naming
the problem and counted; the node keeps running.
"""
from __future__ import annotations

import math
from collections import Counter

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from flatservo_common.world.car_model import MARKER_ID_MAX, TARGET_KINDS
from flatservo_common.graph_table import CAMERA_INFO, CANDIDATES, TARGET, VISION_STATUS
from flatservo_common.cdr import CdrError
from flatservo_common.msg_cdr import PointStampedCodec
from flatservo_common.ros_endpoints import publisher, subscription
from flatservo_common.ros_parameters import declare, declare_image_streams, declare_nice, positive
from flatservo_common.ros_run import run_node
from flatservo_common.ros_conv import ns_to_stamp
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo

from .detector import NOT_VISIBLE, PARTIAL, VISIBLE, HoodDetector, ImageError, MarkerDetector, select_hood
from .identity import DETECTOR_MODES, SINGLE, STATUS_CODES, Candidate, make_selector
from .ros_image import CandidateCloud, RepeatedMessage, camera_from_info, decode_frame


def rgb_triplet(v):
    return isinstance(v, list) and len(v) == 3 and all(isinstance(a, int) and 0 <= a <= 255 for a in v)


class DetectorNode(Node):
    def __init__(self):
        super().__init__("detector")
        declare_nice(self, 5)
        lo = declare(self, "hood_rgb_min", [170, 40, 0], "lower RGB bound of the hood colour", rgb_triplet, "three ints 0..255")
        hi = declare(self, "hood_rgb_max", [255, 160, 90], "upper RGB bound of the hood colour", rgb_triplet, "three ints 0..255")
        area = declare(self, "min_area_px", 30.0, "smallest blob accepted [px]", positive, "must be > 0")
        kind = declare(self, "target", "hood", "what marks P: hood (its colour) or marker (an AprilTag 36h11: P its centre)",
                       lambda v: v in TARGET_KINDS, " or ".join(TARGET_KINDS))
        mid = declare(self, "marker_id", 0, f"marker target: the AprilTag 36h11 id to follow (0..{MARKER_ID_MAX}; others ignored)",
                      lambda v: 0 <= v <= MARKER_ID_MAX, f"in 0..{MARKER_ID_MAX}")
        modes = DETECTOR_MODES
        ident = declare(self, "identity", "lock",
                        "hood target: lock (keep the identity of the car locked onto, look-alikes in view or not: "
                        "flatservo_vision.identity.TargetLock), single (the one-car detector: the largest blob, PARTIAL at "
                        "the image edge), or the rivals nearest / largest", lambda v: v in modes, " or ".join(modes))
        au = declare(self, "acquire_u", -1.0, "identity lock: u [px] where the target is at the start (-1: the image centre)",
                     lambda v: v == -1.0 or v >= 0, ">= 0 or -1")
        av = declare(self, "acquire_v", -1.0, "identity lock: v [px] where the target is at the start (-1: the image centre)",
                     lambda v: v == -1.0 or v >= 0, ">= 0 or -1")
        self.target = kind
        self.det = HoodDetector(tuple(lo), tuple(hi), area) if kind == "hood" else MarkerDetector(mid)
        # a marker is told from look-alikes by its id: the selector is for the hood target
        self.selector = make_selector(ident) if kind == "hood" and ident != SINGLE else None
        self.acquire_at = (au, av)  # (-1: the image centre, resolved at the first image)
        self.image_streams = declare_image_streams(self)  # which image topic it takes (and the start-up check's pairs)
        self._compressed = self.image_streams.transport == "compressed"
        self.counts = Counter()
        self.info_error = None
        self.pub = publisher(self, TARGET)
        self.pub_status = publisher(self, VISION_STATUS)
        self.pub_candidates = publisher(self, CANDIDATES)
        self._cloud = CandidateCloud()
        subscription(self, CAMERA_INFO, self.on_info_raw, raw=True)  # deserialised only when its bytes change
        self._info = RepeatedMessage()
        self._target_cdr = PointStampedCodec()
        # raw=True: the callback gets the CDR bytes, decoded by hand (a raw Image into a zero-copy view)
        subscription(self, self.image_streams.detector_topic, self.on_image, raw=True)
        self._types = (DiagnosticArray, DiagnosticStatus, KeyValue)
        self._Time = type(DiagnosticArray().header.stamp)

    def diagnostic_sources(self):
        """/diagnostics: the detection counters (as on /vision/status, per frame), WARN while the hood is
        not visible or images are rejected, ERROR when the camera_info is refused."""
        from flatservo_common.ros_diagnostics import ERROR, OK, WARN, Growth

        rejected = Growth()

        def detection():
            vals = dict(sorted(self.counts.items()))
            period = self.readiness.diagnostics.period_due()
            if self.info_error:
                return ERROR, self.info_error, vals
            if rejected(self.counts["rejected"], period):
                return WARN, "images rejected", vals
            last = getattr(self, "last_status", None)
            return (OK if last in (None, VISIBLE) else WARN), f"hood {last or 'no image yet'}", vals

        return [("detection", detection)]

    def on_info_raw(self, data):
        if self._info.seen(data):
            return  # the same intrinsics as the last camera_info (only the stamp differs)
        try:
            msg = deserialize_message(data, CameraInfo)
        except Exception as exc:  # malformed CDR: rclpy raises several types
            self.info_error = f"camera_info rejected: {exc}"
            self._info.forget()
            return
        self.on_info(msg)
        self._info.keep(data)

    def on_info(self, msg):
        try:
            camera_from_info(msg)
            self.info_error = None
        except ValueError as exc:
            self.info_error = f"camera_info rejected: {exc}"

    def reject(self, reason: str, key: str):
        self.counts["rejected"] += 1
        self.counts[f"rejected_{key}"] += 1
        self.get_logger().warn(f"image rejected: {reason}", throttle_duration_sec=2.0)

    def on_image(self, data: bytes):
        DiagnosticArray, DiagnosticStatus, KeyValue = self._types
        r = getattr(self, "readiness", None)
        if r is not None and not r.check():
            # a camera outside the graph (--external-camera) streams before the graph is up: a frame answered
            # before the ibvs node and the recorder matched /vision/target would be lost to them (and the bag
            # reported incomplete), so it is not answered, only counted
            self.counts["before_ready"] += 1
            self.get_logger().info("image before the graph is ready: not answered", throttle_duration_sec=2.0)
            return
        self.counts["frames"] += 1
        u = v = area = math.nan
        status, text = "rejected", ""
        cands, index, lock = [], None, None
        try:
            stamp_ns, frame_id, img, encoding = decode_frame(data, self._compressed)
        except CdrError as exc:  # not the message: no stamp to answer under
            self.reject(str(exc), "cdr")
            return
        except ImageError as exc:  # the header was read: the frame is answered (NaN) under its stamp
            stamp_ns, frame_id, img, encoding = exc.stamp_ns, exc.frame_id, exc, None
        stamp = ns_to_stamp(stamp_ns, self._Time)
        try:
            if isinstance(img, ImageError):
                raise img
            if self.info_error:
                raise ImageError("intrinsics", self.info_error)
            if self.selector is None:
                d = self.det.detect(img, encoding)
                status = d.status
                if d.visible:  # the one blob it answers is the frame's one candidate
                    u, v, area = d.u, d.v, d.area_px
                    cands, index = [Candidate(u, v, area)], 0
            else:  # every hood blob a candidate; the selector keeps the target's
                if -1.0 in self.acquire_at:
                    h, w = img.shape[:2]
                    self.acquire_at = tuple(c if c != -1.0 else dim / 2 for c, dim in zip(self.acquire_at, (w, h)))
                cands, sel = select_hood(self.selector, img, encoding, self.det, stamp_ns / 1e9, self.acquire_at)
                index, lock = sel.index, sel.status
                self.counts[f"lock_{lock}"] += 1
                status = VISIBLE if sel.index is not None else NOT_VISIBLE
                if sel.index is not None:
                    c = cands[sel.index]
                    u, v, area = c.u, c.v, c.area
            self.counts[status] += 1
            self.last_status = status
        except ImageError as exc:
            text = str(exc)
            self.reject(text, exc.kind)
        self.pub.publish(self._target_cdr.encode(stamp_ns, frame_id, (float(u), float(v), float(area))))
        self.pub_candidates.publish(self._cloud.encode(stamp_ns, frame_id, cands, index))
        st = DiagnosticStatus()
        st.name, st.hardware_id = f"flatservo/{self.target}_detector", frame_id
        st.level = {VISIBLE: DiagnosticStatus.OK, PARTIAL: DiagnosticStatus.WARN,
                    NOT_VISIBLE: DiagnosticStatus.WARN}.get(status, DiagnosticStatus.ERROR)
        st.message = status if not text else f"{status}: {text}"
        st.values = [KeyValue(key="u", value=f"{u:.3f}"), KeyValue(key="v", value=f"{v:.3f}"),
                     KeyValue(key="area_px", value=f"{area:.0f}"), KeyValue(key="candidates", value=str(len(cands)))] + (
            [KeyValue(key="lock", value=lock), KeyValue(key="lock_code", value=str(STATUS_CODES[lock]))] if lock else []) + [
            KeyValue(key=k, value=str(n)) for k, n in sorted(self.counts.items())]
        arr = DiagnosticArray()
        arr.header.stamp, arr.header.frame_id = stamp, frame_id
        arr.status = [st]
        self.pub_status.publish(arr)


NODE = DetectorNode  # for flatservo_common.ros_container


def main(argv=None) -> int:
    return run_node(DetectorNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
