"""ibvs node: loop 2 (Dynamic IBVS eq. 6-17 + loop closure + target-motion compensation +
reference smoothing) over flatservo_control.generator. Publishes /ibvs/reference per odometry
step (trajectory_msgs/JointTrajectory, names in generator.REFERENCE_NAMES).

Synchronisation by stamps, with a fixed latency: the reference for step t_k uses every detection
of a frame stamped t_f <= t_k - latency_steps / control_rate (flatservo_common.timegrid.LATENCY_STEPS by default). The
node replays the camera's frame schedule (timegrid.FrameSchedule) on the odometry stamps, so it
knows which detections must exist and waits for them: the result does not depend on how long
rendering and detection took. A detection that does not come within detection_timeout_s of wall
time stops the node with an error naming the frame (exit 3).

Publishing ahead: the reference for t_k needs nothing newer than the odometry of t_(k-latency)
(the poses of the frames it uses) and their detections, so on the lockstep grid (stamps
k / control_rate, as the plant publishes them) it is published as soon as those are in, before
the odometry of t_k exists. The values are the same; the reference is simply off the plant ->
ibvs -> controller -> plant critical path on steps without a due frame. Odometry off that grid
(a real vehicle) turns this off: one reference per odometry stamp, after it. `duration` (from
run_graph) stops at the scenario's last step. Odometry is subscribed raw and deserialised only
for the first message and the frames' poses.

sync = latest (run_graph --realtime): never wait long. Each reference is computed when the odometry
of the step before arrives (off the plant -> controller critical path) and includes every detection
that has arrived by then -- except the references after a frame's pose: they wait for that frame's
detection, at most hold_max_s (1 ms) after the next odometry, so that the detection
reaches the next command (its deadline is one step later) instead of the one two or three steps on
(measured: docs/benchmarks.md 'graph').
(in stamp order; one older than a detection already used is dropped and counted). The reference's t_meas says which frame it
includes, so the end-to-end latency can be measured.

Once per second of sim time it logs `progress: t = ... s, e = ... px, target visible|not visible, STATE`
(e: distance of the newest detection from the desired image point; also in its status file, which
run_graph shows), and each
change of the target state (tracking / predicting / searching, flatservo_control.target_loss) as
`target A -> B at t = ... s`; the state is also in every reference (joint target_state).

Camera: the intrinsics come from /camera/camera_info, the one source (the node waits for the first
one before it starts the generator; later ones that differ are refused and counted; none within
detection_timeout_s of the first odometry stops the node, exit 3); the desired image point follows
from them (ibvs.desired_px). Detections carry the blob area (point.z) for the partial-hood check. The pipeline latency
(latency_steps) is passed to the target-loss timeouts. A frame the camera lost (a fault) is announced
on /camera/frame_dropped (std_msgs/Header stamped with the frame's slot): in lockstep its detection is
not waited for; a camera that simply stops publishing is the target-loss mode's business (and, in
lockstep, the stall watchdog's).

Nothing here describes the simulated world: the desired altitude z_d(t) (eq. 3-5) is parameters
(altitude_offset, altitude_slope, altitude_amp/w/phase: profiles.sinsum_from_params; run_graph fills
them from the scenario), the target's geometry is parameters (target_hood_height, target_hood_area,
target_roof_height). The altitude geofence (flatservo_common.world.geofence): a z_d(t) that leaves
[altitude_floor, altitude_ceiling] during the run (unbounded: ever) is refused at declaration (exit 2),
and every commanded altitude (z_d plus the search climb) is clamped into it at run time, counted.
"""
from __future__ import annotations

import math
import time
from collections import deque

from flatservo_common import frames
from flatservo_common.world.geofence import (
    MAX_ALTITUDE_M, MIN_ALTITUDE_M, ROOF_CLEARANCE_M, AltitudeFence, altitude_floor, check_profile,
)
from flatservo_common.graph_table import CAMERA_INFO, FRAME_DROPPED, QUAD_ODOM, REFERENCE, TARGET
from flatservo_common.world.car_model import CarGeometry
from flatservo_common.cdr import CdrError, header_stamp_ns
from flatservo_common.msg_cdr import JointTrajectoryCodec, decode_odometry, decode_point_stamped, finite_or_nan
from flatservo_common.world.profiles import sinsum_from_params
from flatservo_common.ros_exits import EXIT_STALL
from flatservo_common.ros_endpoints import publisher, subscription
from flatservo_common.ros_parameters import declare, declare_nice, declare_double_array, nonneg, ParameterError, positive
from flatservo_common.ros_run import run_node
from flatservo_common.ros_conv import pose_from_odometry_tuples, stamp_to_ns
from flatservo_common.timegrid import LATENCY_STEPS, UNMATCHED_RETENTION_NS, FrameSchedule, Latency, step_stamp_ns
from flatservo_vision.ros_image import RepeatedMessage, camera_from_info
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo

from .gains import GainError
from .generator import REFERENCE_NAMES, make_generator, pack_reference
from .ibvs import desired_px
from .modes import DETECTOR_SIGMA_PX, MODES, mode_config
from .taylor import trailer_feedforward
from .target_loss import STATE_NAMES

HOLD_MAX_S = 0.001
"""Default of `hold_max_s` (sync=latest): how long the reference of the step after a frame's pose may
wait for that frame's detection [wall s]."""


class IBVSNode(Node):
    def __init__(self):
        super().__init__("ibvs")
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        mode = d("mode", "improved", "controller mode", lambda v: v in MODES, f"one of {MODES}")
        declare_nice(self, 0)  # (--realtime: ros_process.CONTROL_NICE, above the rest of the machine)
        self.control_rate = d("control_rate", 200, "odometry/control rate [Hz]", lambda v: v >= 200, ">= 200")
        cam_rate = d("camera_rate", 30.0, "camera frame rate [Hz of pose time]", positive, "> 0")
        latency = d("latency_steps", LATENCY_STEPS, "fixed image-pipeline latency [control steps]", lambda v: v >= 0, ">= 0")
        self.timeout = d("detection_timeout_s", 20.0, "wall seconds to wait for a detection", positive, "> 0")
        dur = d("duration", -1.0, "last reference stamp [s] (-1: unbounded)", lambda v: v == -1.0 or positive(v), "> 0 or -1")
        self.ahead = d("publish_ahead", True, "publish each reference as soon as its inputs are in (lockstep grid)")
        self.hold_max = d("hold_max_s", HOLD_MAX_S, "sync=latest: how long after the next odometry the reference of the step "
                          "after a frame's pose may wait for that frame's detection [wall s] (0: not at all)", nonneg, ">= 0")
        self.hold = None  # sync=latest: the frame stamp whose detection the held references wait for
        self.sync = d("sync", "stamps", "stamps: wait for each due detection (lockstep); latest: use what has arrived (realtime)",
                      lambda v: v in ("stamps", "latest"), "'stamps' or 'latest'")
        self.meas_sigma = d("meas_sigma_px", DETECTOR_SIGMA_PX, "the detector's nominal noise [px, 1 sigma] (improved's "
                            "target estimator; noisier detections are learnt from the innovations)", positive, "> 0")
        k1 = d("k1", 28.0, "eq. 17 gain k1 (live: applied from the next reference on)", positive, "must be > 0 (eq. 17)",
               live=lambda v: self.set_ibvs_gain("k1", v))
        k2 = d("k2", 28.0, "eq. 17 gain k2 (live: applied from the next reference on)", positive, "must be > 0 (eq. 17)",
               live=lambda v: self.set_ibvs_gain("k2", v))
        # the target: what the node knows of the car it follows (its geometry; not the simulated world)
        geom = CarGeometry()
        self.hood_height = d("target_hood_height", geom.hood_height, "height of the tracked point (hood centre) above "
                             "the ground [m] (the depth Z = z - this, eq. 8-12)", positive, "> 0")
        self.hood_area = d("target_hood_area", geom.hood_area, "area of the hood [m^2] (the partial-hood check)", positive, "> 0")
        roof = d("target_roof_height", geom.roof_height, "the car's roof height [m] (the altitude floor keeps "
                 f"{ROOF_CLEARANCE_M:g} m above it)", nonneg, ">= 0")
        # z_d(t) (eq. 3-5's reference): offset + slope t + sum amp_i sin(w_i t + phase_i)
        z_off = d("altitude_offset", 5.0, "z_d(t): offset [m]", lambda v: math.isfinite(v), "finite")
        z_slope = d("altitude_slope", 0.0, "z_d(t): slope [m/s]", lambda v: math.isfinite(v), "finite")
        z_terms = [declare_double_array(self, f"altitude_{k}", f"z_d(t): the sinusoids' {what}, one per term")
                   for k, what in (("amp", "amplitudes [m]"), ("w", "angular rates [rad/s]"), ("phase", "phases [rad]"))]
        floor = d("altitude_floor", altitude_floor(roof), "geofence: no commanded altitude below this [m] "
                  f"(default max({MIN_ALTITUDE_M:g} m, roof + {ROOF_CLEARANCE_M:g} m))", positive, "> 0")
        ceiling = d("altitude_ceiling", MAX_ALTITUDE_M, "geofence: no commanded altitude above this [m]",
                    lambda v: positive(v) and v > floor, "> altitude_floor")
        if floor < altitude_floor(roof):
            raise ParameterError(f"{self.get_name()}: parameter 'altitude_floor' = {floor!r} is refused: below the safe minimum "
                                 f"{altitude_floor(roof):g} m (max({MIN_ALTITUDE_M:g} m, target_roof_height + {ROOF_CLEARANCE_M:g} m))")
        try:
            import dataclasses

            from .gains import IBVSGains
            self.mode = dataclasses.replace(mode_config(mode), ibvs_gains=IBVSGains(k1, k2))
            self.alt = sinsum_from_params(z_off, z_slope, *z_terms)
        except (ValueError, GainError) as exc:
            what = str(exc) if isinstance(exc, GainError) else f"parameters 'altitude_*': {exc}"
            raise ParameterError(f"{self.get_name()}: {what}") from None
        why = check_profile(self.alt, None if dur == -1.0 else dur, floor, ceiling)
        if why:
            raise ParameterError(f"{self.get_name()}: parameters 'altitude_*' are refused: {why}")
        self.fence = AltitudeFence(floor, ceiling)
        trailer_feedforward(((0.0, 0.0), (1.0, 0.0), (0.0, 0.0)), [1.0], 0.0)  # its kernel loaded now, not in the first step
        self.dropped_frames = set()  # stamps the camera said it lost (/camera/frame_dropped), not yet consumed
        self.frames_dropped = 0
        self.camera = None  # the intrinsics: from /camera/camera_info (one source)
        self.last_odom_wall = None  # wall time of the newest odometry (/diagnostics: stale inputs)
        self.state = 0             # the target state (target_loss), as of the newest reference
        self.pose0 = None          # the first odometry pose (the generator starts there once the camera is known)
        self.odom_since = None     # wall time of the first odometry, for the camera_info watchdog
        self.schedule = FrameSchedule(cam_rate)
        self.lag = Latency(latency, self.control_rate)  # the in-process simulator's rule (timegrid)
        self.dt = 1.0 / self.control_rate
        self.gen = None
        self.k_max = None if dur == -1.0 else int(round(dur * self.control_rate))
        self.poses = {}            # frame t_ns -> (x, y, z, psi) measured at that stamp
        self.pending = deque()     # reference stamps to publish, in order
        self.k_sched = -1          # grid index of the newest scheduled reference
        self.rejected = 0
        self.frames = deque()      # due frame stamps, in order
        self.detections = {}       # t_ns -> (u, v)
        self.wait_since = None
        self.dropped = 0           # sync=latest: detections older than one already used
        self.last_uv = (math.nan, math.nan)
        self.pub = publisher(self, REFERENCE)
        # raw, CDR by hand (flatservo_common.msg_cdr); camera_info deserialised only when its bytes change
        subscription(self, QUAD_ODOM, self.on_odom, raw=True)
        subscription(self, TARGET, self.on_target, raw=True)
        subscription(self, CAMERA_INFO, self.on_info_raw, raw=True)
        subscription(self, FRAME_DROPPED, self.on_dropped, raw=True)
        self._ref_cdr = JointTrajectoryCodec(frames.WORLD, REFERENCE_NAMES)
        self._info = RepeatedMessage()
        # wall-clock (steady) watchdog: with use_sim_time a ROS-time timer would wait for /clock,
        # which only advances once the run has started
        from rclpy.clock import Clock as RosClock
        from rclpy.clock import ClockType
        self.create_timer(0.1, self.watchdog, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        # sync=latest: the end of a wait for a frame's detection (hold_max_s); armed by reset(), one shot
        self.hold_timer = self.create_timer(max(self.hold_max, 1e-4), self.release_hold, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.hold_timer.cancel()

    def set_ibvs_gain(self, name: str, value: float) -> None:
        """A live set of k1 or k2 (eq. 17): the mode's gains and, once it runs, the generator's law take it."""
        import dataclasses

        gains = dataclasses.replace(self.mode.ibvs_gains, **{name: value})  # GainError (a ValueError) if refused
        self.mode = dataclasses.replace(self.mode, ibvs_gains=gains)
        if self.gen is not None:
            self.gen.ibvs.p = dataclasses.replace(self.gen.ibvs.p, gains=gains)

    def diagnostic_sources(self):
        """/diagnostics (ros_diagnostics.Diagnostics): the target, the altitude geofence, the inputs' freshness."""
        from flatservo_common.ros_diagnostics import ERROR, OK, STALE, WARN, Growth

        clamps, drops = Growth(), Growth()

        def target():
            if self.gen is None:
                return WARN, "waiting for /camera/camera_info and the first odometry", {}
            u, v = self.last_uv
            us, vs = self.gen.ibvs.desired_px
            err = math.hypot(u - us, v - vs) if math.isfinite(u) else math.nan
            name = STATE_NAMES[self.state]
            level = {"tracking": OK, "predicting": WARN}.get(name, ERROR)
            period = self.readiness.diagnostics.period_due()
            lost = drops(self.frames_dropped, period)
            return (WARN if lost and level == OK else level, f"target {name}" + (" (camera dropping frames)" if lost else ""),
                    {"target_state": name, "pixel_error_px": err, "t_meas_s": self.gen.t_meas, "frames_dropped": self.frames_dropped,
                     "latency_steps": self.lag.steps, "sync": self.sync})

        def fence():
            f = self.fence
            vals = {"floor_m": f.floor, "ceiling_m": f.ceiling, "clamped_steps": f.clamped, "last_clamped_z_m": f.last}
            if clamps(f.clamped, self.readiness.diagnostics.period_due()):
                return WARN, f"altitude setpoint {f.last:.2f} m clamped into [{f.floor:g}, {f.ceiling:g}] m", vals
            return OK, "altitude setpoints inside the geofence", vals

        def freshness():
            if self.odom_since is None:
                return OK, "no odometry yet", {}
            age = time.monotonic() - self.last_odom_wall
            if age > 2.0 and (self.k_max is None or self.k_sched < self.k_max):
                return STALE, f"no /quad/odom for {age:.1f} s (wall)", {"odometry_age_s": round(age, 2)}
            return OK, "odometry arriving", {"odometry_age_s": round(age, 3)}

        return [("target", target), ("geofence", fence), ("odometry", freshness)]

    def grid(self, k):
        return step_stamp_ns(k, self.control_rate)

    def on_odom(self, data):
        self.last_odom_wall = time.monotonic()
        try:
            t = header_stamp_ns(data)
            due = self.schedule.due(t)
            pose = pose_from_odometry_tuples(*decode_odometry(data)[1:3]) if (due or self.gen is None) else None
        except CdrError as exc:
            self.rejected += 1
            self.get_logger().warn(f"odometry rejected: {exc}", throttle_duration_sec=2.0)
            return
        if self.pose0 is None:
            self.pose0, self.odom_since = pose, time.monotonic()
            self.start_generator()
        if due:
            self.poses[t] = pose
            if self.sync == "stamps":
                self.frames.append(t)  # due frames, awaited in order
        k = round(t * self.control_rate / 1e9)
        if self.ahead and self.grid(k) != t:
            self.ahead = False
            self.get_logger().warn(f"odometry stamp {t} ns is off the {self.control_rate} Hz grid: "
                                   "publishing one reference per odometry message")
        if self.ahead:
            look = self.lag.steps if self.sync == "stamps" else 1  # latest: the next step, with what has arrived
            last = k + look if self.k_max is None else min(k + look, self.k_max)
            while self.k_sched < last:
                self.k_sched += 1
                self.pending.append(self.grid(self.k_sched))
        elif self.k_max is None or t <= self.grid(self.k_max):
            self.pending.append(t)
        if self.sync == "latest" and self.hold_max > 0:
            if due:
                if self.hold is not None:  # (a newer frame: the older one's wait is over)
                    self.release_hold()
                self.hold = t
            elif self.hold is not None and self.hold_timer.is_canceled():
                self.hold_timer.reset()  # the next step's command waits for the detection at most hold_max_s more
        self.process()

    def start_generator(self):
        """The generator starts at the first pose, once the camera's intrinsics are known."""
        if self.gen is not None or self.camera is None or self.pose0 is None:
            return
        pose = self.pose0
        self.gen = make_generator(self.camera, self.mode, (pose[0], pose[1], pose[3]), self.hood_height,
                                  latency_s=self.lag.seconds, hood_area=self.hood_area,
                                  meas_sigma_px=self.meas_sigma, fence=self.fence)
        self.state = self.gen.ibvs.tracker.state

    def on_info_raw(self, data):
        """The same intrinsics arrive with every frame: only a change of the bytes after the stamp is
        deserialised and checked."""
        if self._info.seen(data):
            return
        try:
            msg = deserialize_message(data, CameraInfo)
        except Exception as exc:  # malformed CDR: rclpy raises several types
            self.rejected += 1
            self.get_logger().warn(f"camera_info rejected: {exc}", throttle_duration_sec=2.0)
            return
        if self.on_info(msg):
            self._info.keep(data)

    def on_info(self, msg) -> bool:
        """-> True when msg holds the intrinsics in use."""
        try:
            cam = camera_from_info(msg)
        except ValueError as exc:
            self.rejected += 1
            self.get_logger().warn(f"camera_info rejected: {exc}", throttle_duration_sec=2.0)
            return False
        if self.camera is None:
            self.camera = cam
            self.get_logger().info(f"camera from /camera/camera_info (stamped {stamp_to_ns(msg.header.stamp) / 1e9:.3f} s): "
                                   f"{cam.width}x{cam.height}, fx {cam.fx:g}, fy {cam.fy:g}, "
                                   f"c ({cam.cx:g}, {cam.cy:g}); desired point {desired_px(cam)}")
            self.start_generator()
            self.process()
            return True
        if cam != self.camera:
            self.rejected += 1
            self.get_logger().warn("camera_info changed during the run: ignored (the generator keeps the first)",
                                   throttle_duration_sec=2.0)
            return False
        return True

    def on_dropped(self, data):
        """The camera lost the frame of this slot (a fault): its detection will never come."""
        try:
            t = header_stamp_ns(data)
        except CdrError as exc:
            self.rejected += 1
            self.get_logger().warn(f"frame_dropped rejected: {exc}", throttle_duration_sec=2.0)
            return
        self.frames_dropped += 1
        if self.sync == "stamps":
            # (notices for slots never scheduled here -- a camera_rate that differs -- go after the retention window)
            self.dropped_frames = {s for s in self.dropped_frames if s >= t - UNMATCHED_RETENTION_NS} | {t}
            self.process()
        else:
            self.poses.pop(t, None)
            if self.hold is not None and t == self.hold:  # nothing to wait for
                self.release_hold()

    def on_target(self, data):
        try:
            t, point = decode_point_stamped(data)
        except CdrError as exc:
            self.rejected += 1
            self.get_logger().warn(f"detection rejected: {exc}", throttle_duration_sec=2.0)
            return
        self.detections[t] = point
        if self.sync == "stamps":
            self.process()
        elif self.hold is not None and t >= self.hold:  # the awaited frame: the held references go now, with it
            self.release_hold()

    def release_hold(self):
        self.hold_timer.cancel()
        if self.hold is not None:
            self.hold = None
            self.process()

    def use_arrived(self, tk):
        """sync=latest: apply every detection that has arrived with a stamp <= tk, oldest first."""
        for tf in sorted(s for s in self.detections if s <= tk):
            u, v, area = self.detections.pop(tf)
            pose = self.poses.pop(tf, None)
            if pose is None or tf / 1e9 <= self.gen.t_meas:
                self.dropped += 1
                continue
            self.gen.measure(tf / 1e9, u, v, pose, area)
            self.last_uv = (u, v)
        for old in [s for s in self.poses if s < tk - UNMATCHED_RETENTION_NS]:
            del self.poses[old]

    def process(self):
        if self.gen is None:
            return  # waiting for /camera/camera_info (watchdog)
        while self.pending:
            tk = self.pending[0]
            if self.sync == "latest":
                if self.hold is not None and tk > self.hold:
                    return  # after a frame's pose: wait for its detection (on_target) or hold_max_s (release_hold)
                self.use_arrived(tk)
            while self.frames and self.lag.usable(self.frames[0], tk):
                tf = self.frames[0]
                if tf in self.dropped_frames:  # lost by the camera: no measurement (as in-process)
                    self.dropped_frames.discard(tf)
                    self.poses.pop(tf, None)
                    self.frames.popleft()
                    continue
                if tf not in self.detections:
                    self.wait_since = self.wait_since or time.monotonic()
                    return  # wait for the detection of frame tf
                u, v, area = self.detections.pop(tf)
                self.gen.measure(tf / 1e9, u, v, self.poses.pop(tf), area)
                self.last_uv = (u, v)
                self.frames.popleft()
            self.pending.popleft()
            self.wait_since = None
            t = tk / 1e9
            ref, out = self.gen.step(t, self.dt, self.alt.derivatives(t, 4))
            self.pub.publish(self._ref_cdr.encode(tk, finite_or_nan(pack_reference(ref, out, self.gen.t_meas))))
            if out.target_state != self.state:
                self.get_logger().info(f"target {STATE_NAMES[self.state]} -> {STATE_NAMES[out.target_state]} at t = {t:.3f} s "
                                       f"(z_d {ref.z[0]:.2f} m, rejections {self.gen.ibvs.rejections})")
                self.state = out.target_state
            if tk % 1_000_000_000 == 0:
                u, v = self.last_uv
                us, vs = self.gen.ibvs.desired_px
                seen = math.isfinite(u)
                err = math.hypot(u - us, v - vs) if seen else None
                self.get_logger().info(f"progress: t = {t:.1f} s, e = {err if seen else math.nan:.2f} px, "
                                       f"target {'visible' if seen else 'not visible'}, {STATE_NAMES[out.target_state]}")
                r = getattr(self, "readiness", None)
                if r is not None:  # the same, as data (ros_status.StatusFile): run_graph's progress line
                    r.status.update("running", t=t, pixel_error_px=err, visible=seen,
                                    target_state=STATE_NAMES[out.target_state])

    def watchdog(self):
        if self.camera is None and self.odom_since is not None and time.monotonic() - self.odom_since > self.timeout:
            self.get_logger().error(f"stalled: no /camera/camera_info within {self.timeout:g} s of the first odometry "
                                    "(the camera intrinsics come from it)")
            raise SystemExit(EXIT_STALL)
        if self.wait_since is not None and time.monotonic() - self.wait_since > self.timeout:
            self.get_logger().error(f"stalled: no /vision/target for the frame stamped {self.frames[0] / 1e9:.3f} s "
                                    f"within {self.timeout:g} s (camera or detector not answering)")
            raise SystemExit(EXIT_STALL)


NODE = IBVSNode  # for flatservo_common.ros_container


def main(argv=None) -> int:
    return run_node(IBVSNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
