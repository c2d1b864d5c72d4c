"""camera node: renders what the gimbaled down-camera sees and publishes sensor_msgs/Image and
sensor_msgs/CameraInfo with identical stamps (the pose's sim time). Thin wrapper over scene.py.

Two image streams, as a real driver with image_transport offers them: /camera/image_raw
(sensor_msgs/Image) and /camera/image_raw/compressed (sensor_msgs/CompressedImage: JPEG of quality
`jpeg_quality`, or PNG with `compressed_format` = png; format "rgb8; jpeg compressed bgr8"). Each is
published only while it has a subscriber (the start-up check matches the graph's before step 0, so a
lockstep run is still deterministic): the raw one for a detector over shared memory, the compressed one
for the recorder, a ground station or a detector with image_transport = compressed.

Subscribes /quad/odom and /car/odom (nav_msgs/Odometry) and /traffic/poses (geometry_msgs/PoseArray: the
look-alike cars, drawn as the target's twins; empty without). A frame is due every 1/rate seconds of
the poses' time stamps: the first /quad/odom whose stamp reaches the next frame time is rendered
with the car pose and the traffic of the same stamp (or the latest earlier ones), and both messages carry
that stamp. `ros2 run flatservo_vision camera_node` or `python -m flatservo_vision.camera_node`.

Odometry arrives at the control rate (200 Hz) but only ~1 in 7 messages starts a frame, so both
subscriptions are raw: the stamp is read from the CDR bytes (cdr.header_stamp_ns) and a
message is deserialised only when it is rendered.

Scenario content the camera needs comes as parameters (run_graph fills them from the scenario):
`occluders` (drawn over the car, occlusion.Occluder) and the camera faults `drop_rate`,
`drop_bursts`, `fault_seed` (occlusion.CameraFaults: a dropped frame is never published; which
frames drop depends only on the stamp). A dropped frame is announced on /camera/frame_dropped
(std_msgs/Header stamped with the frame's slot, frame_id the camera's): the ibvs node learns from the
wire, not from the scenario, that this frame's detection will never come.
"""
from __future__ import annotations

import bisect
from collections import deque

from flatservo_common import frames
from flatservo_common.world.car_model import MARKER_ID_MAX, MARKER_SIZE_MAX_M, TARGET_KINDS, TargetSpec
from flatservo_common.graph_table import CAMERA_INFO, CAR_ODOM, FRAME_DROPPED, IMAGE, IMAGE_COMPRESSED, QUAD_ODOM, TRAFFIC
from flatservo_common.cdr import CdrError, header_stamp_ns
from flatservo_common.image_cdr import encode_compressed_image, encode_image
from flatservo_common.timegrid import FrameSchedule
from flatservo_common.msg_cdr import StampPatcher, decode_odometry, decode_pose_array
from flatservo_common.world.occlusion import CameraFaults, occluders_from_flat
from flatservo_common.ros_endpoints import publisher, subscription
from flatservo_common.ros_parameters import (ParameterError, declare, declare_double_array, declare_image_streams, declare_nice,
                                             nonneg, positive)
from flatservo_common.ros_run import run_node
from flatservo_common.ros_conv import pose_from_odometry_tuples
from flatservo_common.frames import euler_from_quaternion
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header

from .camera import PinholeCamera
from .encodings import BYTES_PER_PIXEL, COMPRESSED_FORMATS, encode_compressed
from .ros_image import camera_info_msg
from .scene import ENCODINGS, RenderParams, SceneRenderer


class CameraNode(Node):
    def __init__(self):
        super().__init__("camera")
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        w = d("width", 640, "image width [px]", lambda v: 8 <= v <= 8192, "8..8192")
        h = d("height", 480, "image height [px]", lambda v: 8 <= v <= 8192, "8..8192")
        fx = d("fx", 400.0, "focal length f*alpha_u [px]", positive, "must be > 0")
        fy = d("fy", 400.0, "focal length f*alpha_v [px]", positive, "must be > 0")
        cx = d("cx", -1.0, "principal point u [px] (-1: width/2)", lambda v: v == -1.0 or 0 <= v < w, "in [0, width)")
        cy = d("cy", -1.0, "principal point v [px] (-1: height/2)", lambda v: v == -1.0 or 0 <= v < h, "in [0, height)")
        self.rate = d("rate", 30.0, "frame rate [Hz] of pose time", lambda v: positive(v) and v <= 1000, "in (0, 1000]")
        self.encoding = d("encoding", "rgb8", "rgb8, bgr8 or mono8", lambda v: v in ENCODINGS, f"one of {ENCODINGS}")
        noise = d("noise_sigma", 0.0, "Gaussian pixel noise std [grey levels]", nonneg, "must be >= 0")
        blur = d("motion_blur_px", 0.0, "motion blur length along u [px]", nonneg, "must be >= 0")
        seed = d("seed", 0, "seed of the scene texture and noise", lambda v: v >= 0, "must be >= 0")
        threads = d("render_threads", 1, "OpenCV threads for rendering (1: leave the other cores to the control loop)",
                    lambda v: v >= 1, "must be >= 1")
        import cv2

        cv2.setNumThreads(threads)
        declare_nice(self, 5)
        self.frame_id = d("frame_id", frames.named(frames.CAMERA_OPTICAL, self.get_namespace()),
                          "frame of the images (REP 103 optical: z along the optical axis (down), x right, y down in the image)",
                          lambda v: len(v) > 0, "non-empty")
        occ = declare_double_array(self, "occluders", "occluders, 6 numbers each: x, y, length, width, height [m], yaw [rad]")
        kinds = d("occluder_kinds", "", "comma-separated kinds of the occluders (bridge, gantry, trees; default bridge)")
        drop_rate = d("drop_rate", 0.0, "fraction of frames dropped at random", lambda v: 0.0 <= v < 1.0, "in [0, 1)")
        bursts = declare_double_array(self, "drop_bursts", "[t_start, t_end, ...] [s]: every frame in these intervals is dropped")
        fseed = d("fault_seed", 0, "seed of the random frame drops", lambda v: v >= 0, "must be >= 0")
        self.jpeg_quality = d("jpeg_quality", 90, "JPEG quality of /camera/image_raw/compressed (1..100)",
                              lambda v: 1 <= v <= 100, "in 1..100")
        self.compressed_format = d("compressed_format", "jpeg", "format of /camera/image_raw/compressed: jpeg or png",
                                   lambda v: v in COMPRESSED_FORMATS, " or ".join(COMPRESSED_FORMATS))
        self.compressed_every = d("compressed_every", 1, "publish /camera/image_raw/compressed every Nth frame (run_graph "
                                  "--hosts: the images for a ground station across a thin link, --ground-image-hz)",
                                  lambda v: v >= 1, ">= 1")
        self.image_streams = declare_image_streams(self)  # (the start-up check's pairs: who takes which stream)
        kind = d("target", "hood", "what marks P on the car: hood (orange) or marker (an AprilTag 36h11 on the hood)",
                 lambda v: v in TARGET_KINDS, " or ".join(TARGET_KINDS))
        mid = d("marker_id", 0, f"marker target: the AprilTag 36h11 id (0..{MARKER_ID_MAX})", lambda v: 0 <= v <= MARKER_ID_MAX,
                f"in 0..{MARKER_ID_MAX}")
        msize = d("marker_size_m", TargetSpec.size_m, "marker target: the tag's side [m] (its black square)",
                  lambda v: 0.1 <= v <= MARKER_SIZE_MAX_M, f"in [0.1, {MARKER_SIZE_MAX_M}]")
        self.traffic_cars = d("traffic_cars", 0, "look-alike cars on /traffic/poses: 0 = none (a frame never waits for "
                              "/traffic/poses), N = each frame waits for the poses of its stamp", lambda v: v >= 0, ">= 0")
        tids = declare_double_array(self, "traffic_marker_ids", "marker target: the tag id each look-alike car carries "
                                    "(in /traffic/poses order; [] = the target's id + 1 + i)")
        try:
            self.cam = PinholeCamera(w, h, fx, fy, w / 2 if cx == -1.0 else cx, h / 2 if cy == -1.0 else cy)
            self.faults = CameraFaults.from_flat(drop_rate, bursts, fseed)
            self.renderer = SceneRenderer(self.cam, params=RenderParams(
                encoding=self.encoding, noise_sigma=noise, motion_blur_px=blur, seed=seed),
                occluders=occluders_from_flat(occ, kinds), target=TargetSpec(kind, mid, msize),
                traffic_marker_ids=[int(i) for i in tids])
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self.frames_dropped = 0
        self.schedule = FrameSchedule(self.rate)
        self.car_stamps, self.car_raw = [], []
        self.traffic_stamps, self.traffic_raw = [], []
        self.pending = deque()  # (t, raw) of due frames whose car pose (same stamp) has not arrived yet
        self.frames = 0
        self.rejected = 0
        self.pub_img = publisher(self, IMAGE)
        self.pub_compressed = publisher(self, IMAGE_COMPRESSED)
        self.pub_info = publisher(self, CAMERA_INFO)
        self.pub_dropped = publisher(self, FRAME_DROPPED)
        subscription(self, CAR_ODOM, self.on_car, raw=True)
        subscription(self, TRAFFIC, self.on_traffic, raw=True)
        subscription(self, QUAD_ODOM, self.on_quad, raw=True)
        info = camera_info_msg(self.cam, CameraInfo().header, CameraInfo)
        info.header.frame_id = self.frame_id
        self._info_cdr = StampPatcher(serialize_message(info))  # the same every frame but for the stamp
        self._dropped_cdr = StampPatcher(serialize_message(Header(frame_id=self.frame_id)))
        self.get_logger().info(f"rendering {w}x{h} {self.encoding} at {self.rate:g} Hz of pose time")

    def diagnostic_sources(self):
        """/diagnostics: frames rendered and lost (WARN for a period after a drop), frames waiting for their car pose."""
        from flatservo_common.ros_diagnostics import OK, WARN, Growth

        drops = Growth()

        def frames():
            vals = {"frames": self.frames, "frames_dropped": self.frames_dropped, "waiting_for_car_pose": len(self.pending),
                    "rate_hz": self.rate, "encoding": self.encoding}
            if drops(self.frames_dropped, self.readiness.diagnostics.period_due()):
                return WARN, f"dropping frames ({self.frames_dropped} so far)", vals
            return OK, f"{self.frames} frames", vals

        return [("frames", frames)]

    def stamp(self, data):
        try:
            return header_stamp_ns(data)
        except CdrError:
            self.rejected += 1
            self.get_logger().warn("odometry rejected: not CDR with a header", throttle_duration_sec=2.0)
            return None

    @staticmethod
    def _keep(stamps, raws, t, data):
        if stamps and t < stamps[-1]:  # time went backwards (bag loop, restart)
            stamps.clear()
            raws.clear()
        stamps.append(t)
        raws.append(data)
        if len(stamps) > 512:
            del stamps[:256], raws[:256]

    def _poses_in(self, t) -> bool:
        """The car pose and the traffic stamped t (or later) are in."""
        return (bool(self.car_stamps) and self.car_stamps[-1] >= t
                and (not self.traffic_cars or (bool(self.traffic_stamps) and self.traffic_stamps[-1] >= t)))

    def _flush(self):
        while self.pending and self._poses_in(self.pending[0][0]):
            self.render(*self.pending.popleft())

    def on_car(self, data):
        t = self.stamp(data)
        if t is None:
            return
        self._keep(self.car_stamps, self.car_raw, t, data)
        self._flush()

    def on_traffic(self, data):
        t = self.stamp(data)
        if t is None:
            return
        self._keep(self.traffic_stamps, self.traffic_raw, t, data)
        self._flush()

    def on_quad(self, data):
        # DDS does not order messages of different writers: a frame at t waits for the car
        # pose stamped t (deterministic pairing), rendered from on_car if it comes later
        t = self.stamp(data)
        if t is None or not self.schedule.due(t):
            return
        if self.faults.dropped(t):  # a camera fault: this frame never exists -- said on the wire
            self.frames_dropped += 1
            self.pub_dropped.publish(self._dropped_cdr.encode(t))
            return
        if self.pending or not self._poses_in(t):
            self.pending.append((t, data))  # in stamp order, behind any earlier waiting frame
            return
        self.render(t, data)

    def render(self, t, raw):
        i = bisect.bisect_right(self.car_stamps, t) - 1
        j = bisect.bisect_right(self.traffic_stamps, t) - 1
        try:
            _, qp, qo, _, _ = decode_odometry(raw)
            _, cp, co, _, _ = decode_odometry(self.car_raw[i])
            _, others = decode_pose_array(self.traffic_raw[j]) if self.traffic_cars and j >= 0 else (None, [])
        except CdrError as exc:
            self.rejected += 1
            self.get_logger().warn(f"odometry rejected: {exc}", throttle_duration_sec=2.0)
            return
        x, y, _, yaw = pose_from_odometry_tuples(cp, co)
        ch = BYTES_PER_PIXEL[self.encoding]
        traffic = [(o[0], o[1], euler_from_quaternion(*o[3:])[2]) for o in others]  # (x_v, y_v, theta_v) each
        pixels = self.renderer.render(pose_from_odometry_tuples(qp, qo), (x, y, yaw), traffic)
        sec, nanosec = divmod(t, 1_000_000_000)
        # pre-serialised CDR: one copy instead of rclpy's generic conversion (image_cdr.py, msg_cdr.py)
        if self.pub_img.get_subscription_count():
            self.pub_img.publish(encode_image(sec, nanosec, self.frame_id, self.cam.height, self.cam.width,
                                              self.encoding, self.cam.width * ch, pixels))
        if self.pub_compressed.get_subscription_count() and self.frames % self.compressed_every == 0:
            img = pixels.reshape(self.cam.height, self.cam.width, ch) if ch > 1 else pixels.reshape(self.cam.height, self.cam.width)
            fmt, payload = encode_compressed(img, self.encoding, self.compressed_format, self.jpeg_quality)
            self.pub_compressed.publish(encode_compressed_image(sec, nanosec, self.frame_id, fmt, payload))
        self.pub_info.publish(self._info_cdr.encode(t))
        self.frames += 1


NODE = CameraNode  # for flatservo_common.ros_container


def main(argv=None) -> int:
    return run_node(CameraNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
