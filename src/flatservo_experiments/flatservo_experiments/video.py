"""A video of a recorded run, from the bag alone (`bag.py video BAG --out run.webm`). No ROS.

Each video frame: left, the newest camera image with the detection (green circle), the desired image
point (white cross), P's recent image track and the target state; right, a top-down map following the
quadrotor (car and quadrotor trajectories so far, the look-alike cars in grey, the camera footprint on the
ground, the wind); below,
a strip with sim time, pixel error, altitude and tilt. A bag without images still gets the map and the
strip (the left panel says so).

The bag is streamed in time order (rosbags AnyReader.messages): memory stays flat for a 200 s,
1.3 GB bag; an image is decoded only when a video frame shows it. Video time: one frame every
speed / fps seconds of sim time. Containers: .webm (VP9; plays in browsers) or .mp4 (MPEG-4 part 2,
'mp4v': the only MP4 codec of the opencv-python wheels, which have no H.264 encoder; plays in VLC and
most players, not in every browser) or .avi (MJPG).
"""
from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np

from flatservo_common.graph_table import (
    CAR_ODOM, IMAGE, IMAGE_COMPRESSED, QUAD_ODOM, REFERENCE, TARGET, TRAFFIC, canonical, namespace_of,
)
from flatservo_common.cdr import CdrError, header_stamp_ns
from flatservo_common.ros_conv import planar_poses
from flatservo_common.frames import euler_from_quaternion

CODECS = {".webm": "VP90", ".mp4": "mp4v", ".avi": "MJPG"}
ANIMATIONS = (".webp", ".gif")   # animated images (Pillow): the README's preview; held in memory, keep them short
MAX_ANIMATION_FRAMES = 600
STATE_NAMES = {0: "tracking", 1: "predicting", 2: "searching"}
STATE_COLOURS = {0: (80, 200, 80), 1: (0, 200, 255), 2: (60, 60, 230)}  # BGR
MAP_SPAN_M = 40.0          # the map shows this many metres across, centred on the quadrotor
TRACK_S = 2.0              # P's image track: the detections of the last TRACK_S seconds
TRAJ_EVERY_NS = 50_000_000  # trajectories sampled at 20 Hz of sim time
STALE_IMAGE_NS = 500_000_000  # an image older than this is not shown (a bag whose images stop, dropped frames)


class VideoError(ValueError):
    pass


def _stamp(m) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


class _Run:
    """What the video knows at the current sim time, updated message by message."""

    def __init__(self, meta: dict):
        from flatservo_bags.bag_eval import camera_of

        self.cam = camera_of(meta)
        self.desired = tuple(meta.get("desired_px") or (self.cam.cx, self.cam.cy))
        self.meta = meta
        self.quad = None            # (x, y, z, psi, tilt_deg)
        self.car = None             # (x, y, theta)
        self.traffic = []           # (x, y, theta) of each look-alike car
        self.image = None           # (stamp, CDR bytes, compressed?) of the newest image, decoded lazily
        self.target = None          # (stamp, u, v)
        self.track = deque()        # (stamp, u, v) of the last TRACK_S s
        self.state = None
        self.quad_traj, self.car_traj = [], []
        self.last_q = self.last_c = -10**18

    def on_quad(self, m, t):
        p, o = m.pose.pose.position, m.pose.pose.orientation
        roll, pitch, yaw = euler_from_quaternion(o.x, o.y, o.z, o.w)
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch)))))
        self.quad = (p.x, p.y, p.z, yaw, tilt)
        if t - self.last_q >= TRAJ_EVERY_NS:
            self.quad_traj.append((p.x, p.y))
            self.last_q = t

    def on_car(self, m, t):
        o = m.pose.pose.orientation
        self.car = (m.pose.pose.position.x, m.pose.pose.position.y, euler_from_quaternion(o.x, o.y, o.z, o.w)[2])
        if t - self.last_c >= TRAJ_EVERY_NS:
            self.car_traj.append(self.car[:2])
            self.last_c = t

    def on_traffic(self, m, t):
        self.traffic = planar_poses(m)

    def on_target(self, m, t):
        if math.isfinite(m.point.x) and math.isfinite(m.point.y):
            self.target = (t, m.point.x, m.point.y)
            self.track.append(self.target)
        else:
            self.target = (t, math.nan, math.nan)
        while self.track and self.track[0][0] < t - TRACK_S * 1e9:
            self.track.popleft()


def _image_bgr(raw, compressed: bool = False):
    """BGR array of an Image's (or a CompressedImage's) CDR bytes, by the detector's own path
    (ros_image.decode_frame); None when it cannot be read."""
    import cv2
    from flatservo_vision.detector import ImageError
    from flatservo_vision.encodings import EncodingError, colour_image
    from flatservo_vision.ros_image import decode_frame

    try:
        _, _, a, encoding = decode_frame(raw, compressed)
        if encoding == "mono8":
            return cv2.cvtColor(a, cv2.COLOR_GRAY2BGR)
        a, order = colour_image(a, encoding)
    except (CdrError, ImageError, EncodingError):
        return None
    return cv2.cvtColor(a, cv2.COLOR_RGB2BGR) if order == "rgb8" else a.copy()


def _camera_panel(run: _Run, img, h: int, w: int):
    import cv2

    cam = run.cam
    if img is None:
        panel = np.full((h, w, 3), 40, np.uint8)
        cv2.putText(panel, "no camera image in the bag" if run.image is None else "no current camera image", (20, h // 2),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.6, (200, 200, 200), 1, cv2.LINE_AA)
        sx, sy = w / cam.width, h / cam.height
    else:
        panel = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        sx, sy = w / img.shape[1], h / img.shape[0]
    pts = [(int(u * sx), int(v * sy)) for _, u, v in run.track]
    for a, b in zip(pts, pts[1:]):
        cv2.line(panel, a, b, (255, 200, 0), 1, cv2.LINE_AA)
    du, dv = int(run.desired[0] * sx), int(run.desired[1] * sy)
    cv2.drawMarker(panel, (du, dv), (255, 255, 255), cv2.MARKER_CROSS, 18, 2)
    if run.target is not None and math.isfinite(run.target[1]):
        cv2.circle(panel, (int(run.target[1] * sx), int(run.target[2] * sy)), 9, (0, 255, 0), 2, cv2.LINE_AA)
    if run.state is not None:
        cv2.putText(panel, STATE_NAMES.get(run.state, "?"), (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7,
                    STATE_COLOURS.get(run.state, (255, 255, 255)), 2, cv2.LINE_AA)
    return panel


def _map_panel(run: _Run, h: int, w: int):
    import cv2

    panel = np.full((h, w, 3), 245, np.uint8)
    if run.quad is None:
        return panel
    qx, qy = run.quad[0], run.quad[1]
    scale = w / MAP_SPAN_M

    def px(x, y):
        return int(w / 2 + (x - qx) * scale), int(h / 2 - (y - qy) * scale)

    grid = 10.0
    for gx in np.arange(math.floor((qx - MAP_SPAN_M) / grid) * grid, qx + MAP_SPAN_M, grid):
        cv2.line(panel, px(gx, qy - MAP_SPAN_M), px(gx, qy + MAP_SPAN_M), (225, 225, 225), 1)
    for gy in np.arange(math.floor((qy - MAP_SPAN_M) / grid) * grid, qy + MAP_SPAN_M, grid):
        cv2.line(panel, px(qx - MAP_SPAN_M, gy), px(qx + MAP_SPAN_M, gy), (225, 225, 225), 1)
    for traj, colour in ((run.car_traj, (200, 90, 30)), (run.quad_traj, (30, 140, 255))):
        if len(traj) > 1:
            cv2.polylines(panel, [np.array([px(x, y) for x, y in traj], np.int32)], False, colour, 2, cv2.LINE_AA)
    cam = run.cam
    x, y, z, psi, _ = run.quad
    hood = float(run.meta.get("hood_height_m", 0.0))
    if z - hood > 0.1:  # the camera footprint on the hood plane
        corners = [(0, 0), (cam.width, 0), (cam.width, cam.height), (0, cam.height)]
        poly = [px(*cam.backproject_to_height(u, v, (x, y, z, psi), hood)) for u, v in corners]
        cv2.polylines(panel, [np.array(poly, np.int32)], True, (90, 90, 90), 1, cv2.LINE_AA)
    for cx, cy, th in run.traffic:  # the look-alikes: grey, the target's shape
        cv2.circle(panel, px(cx, cy), 6, (150, 150, 150), -1)
        cv2.line(panel, px(cx, cy), px(cx + 2.5 * math.cos(th), cy + 2.5 * math.sin(th)), (150, 150, 150), 2)
    if run.car is not None:
        cx, cy, th = run.car
        cv2.circle(panel, px(cx, cy), 6, (200, 90, 30), -1)
        cv2.line(panel, px(cx, cy), px(cx + 2.5 * math.cos(th), cy + 2.5 * math.sin(th)), (200, 90, 30), 2)
    cv2.circle(panel, px(x, y), 6, (30, 140, 255), -1)
    cv2.line(panel, px(x, y), px(x + 2.5 * math.cos(psi), y + 2.5 * math.sin(psi)), (30, 140, 255), 2)
    wind = run.meta.get("wind_mean_mps") or None
    speed = run.meta.get("wind_mps")
    if wind and math.hypot(wind[0], wind[1]) > 0:
        wx, wy = wind[0], wind[1]
        speed = math.hypot(wx, wy)
    elif speed:
        wx, wy = float(speed), 0.0  # run_graph's wind: the scenario's direction is not in the metadata; drawn along +x
    if speed:
        n = math.hypot(wx, wy)
        a = (w - 60, 40)
        b = (int(a[0] + 30 * wx / n), int(a[1] - 30 * wy / n))
        cv2.arrowedLine(panel, a, b, (120, 60, 160), 2, cv2.LINE_AA, tipLength=0.3)
        cv2.putText(panel, f"wind {speed:.1f} m/s", (w - 130, 80), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (120, 60, 160), 1, cv2.LINE_AA)
    others = "look-alikes (grey)  " if run.traffic else ""
    cv2.putText(panel, f"car (blue)  quadrotor (orange)  {others}{MAP_SPAN_M:.0f} m across", (8, h - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                (80, 80, 80), 1, cv2.LINE_AA)
    return panel


def _strip(run: _Run, t_s: float, h: int, w: int):
    import cv2

    panel = np.full((h, w, 3), 25, np.uint8)
    err = "-"
    if run.target is not None and math.isfinite(run.target[1]):
        err = f"{math.hypot(run.target[1] - run.desired[0], run.target[2] - run.desired[1]):6.1f} px"
    alt = f"{run.quad[2]:5.2f} m" if run.quad else "-"
    tilt = f"{run.quad[4]:4.1f} deg" if run.quad else "-"
    text = f"t = {t_s:6.2f} s    pixel error {err}    altitude {alt}    tilt {tilt}    {run.meta.get('scenario', '')} / " \
           f"{run.meta.get('controller', '')}"
    cv2.putText(panel, text, (10, h // 2 + 6), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (230, 230, 230), 1, cv2.LINE_AA)
    return panel


class _Animation:
    """cv2.VideoWriter's interface for an animated WebP or GIF (Pillow)."""

    def __init__(self, out: Path, fps: float):
        self.out, self.fps, self.frames = out, fps, []

    def isOpened(self) -> bool:
        return True

    def write(self, frame):
        from PIL import Image

        if len(self.frames) >= MAX_ANIMATION_FRAMES:
            raise VideoError(f"{self.out}: an animation holds at most {MAX_ANIMATION_FRAMES} frames: use --end, --speed or a video")
        self.frames.append(Image.fromarray(frame[:, :, ::-1].copy()))

    def release(self):
        if self.frames:
            kw = {"quality": 60, "method": 4} if self.out.suffix.lower() == ".webp" else {"optimize": True}
            self.frames[0].save(self.out, save_all=True, append_images=self.frames[1:], duration=int(1000 / self.fps), loop=0, **kw)


def write_video(bag, out, speed: float = 4.0, fps: float = 25.0, start: float = 0.0, end: float | None = None,
                size: tuple = (1280, 560), progress=None, vehicle: str | None = None) -> dict:
    """Render the bag's run to `out` -> {'frames', 'size', 'codec', 'sim_s'}. Raises VideoError with a
    clear message for an unreadable bag, an unknown container or a writer that cannot open. vehicle: the
    one to show of a multi-vehicle bag (its topics under /NAME)."""
    import cv2
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from flatservo_bags.tools import load_metadata

    out = Path(out)
    codec = CODECS.get(out.suffix.lower())
    animation = out.suffix.lower() in ANIMATIONS
    if codec is None and not animation:
        raise VideoError(f"{out}: unknown container {out.suffix!r}; use one of {', '.join(CODECS)}, or {', '.join(ANIMATIONS)}")
    if not (speed > 0 and fps > 0 and start >= 0 and (end is None or end > start)):
        raise VideoError(f"need speed > 0, fps > 0, 0 <= start < end; got speed {speed}, fps {fps}, start {start}, end {end}")
    W, H = (int(size[0]) // 2 * 2, int(size[1]) // 2 * 2)
    if W < 320 or H < 200:
        raise VideoError(f"--size must be at least 320x200, got {W}x{H}")
    bag = Path(bag)
    try:
        import json

        info = load_metadata(bag).get("custom_data") or {}
        run_meta = json.loads(info.get("flatservo", "{}")) if isinstance(info, dict) else {}
        reader = AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except Exception as exc:  # rosbags and yaml raise several types for damaged bags
        raise VideoError(f"{bag}: cannot open the bag: {exc} (if its recorder was killed: `bag.py reindex {bag}`)") from None
    if "vehicles" in run_meta:
        if vehicle not in run_meta["vehicles"]:
            reader.close()
            raise VideoError(f"{bag}: a bag of vehicles {', '.join(run_meta['vehicles'])}: name one (--vehicle), got {vehicle!r}")
        run_meta = run_meta["vehicles"][vehicle]
    strip_h = 40
    body_h = H - strip_h
    cam_w = W // 2
    run = _Run(run_meta)
    if animation:
        writer = _Animation(out, fps)
        codec = out.suffix.lower()[1:]
    else:
        writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*codec), fps, (W, H))
    if not writer.isOpened():
        reader.close()
        raise VideoError(f"{out}: OpenCV cannot write {codec} into {out.suffix} on this platform")
    step_ns = int(round(speed / fps * 1e9))
    t_first = None
    next_ns = None
    end_ns = None
    frames = 0
    t_last = 0
    ns = namespace_of(c.topic for c in reader.connections) if vehicle is None else vehicle  # /NS/quad/odom ...
    recorded = {canonical(c.topic, ns) for c in reader.connections}
    image_topic = IMAGE if IMAGE in recorded else IMAGE_COMPRESSED  # the raw frames if the bag has them (--record-raw)
    topics = {QUAD_ODOM, CAR_ODOM, TRAFFIC, image_topic, TARGET, REFERENCE}
    conns = [c for c in reader.connections if canonical(c.topic, ns) in topics]
    total_ns = max(1, reader.end_time - reader.start_time)

    def emit(t_ns):
        nonlocal frames
        img = None
        if run.image is not None and t_ns - run.image[0] <= STALE_IMAGE_NS:
            img = _image_bgr(run.image[1], run.image[2])
        frame = np.empty((H, W, 3), np.uint8)
        frame[:body_h, :cam_w] = _camera_panel(run, img, body_h, cam_w)
        frame[:body_h, cam_w:] = _map_panel(run, body_h, W - cam_w)
        frame[body_h:] = _strip(run, t_ns / 1e9, strip_h, W)
        writer.write(frame)
        frames += 1

    try:
        try:
            for conn, _, raw in reader.messages(connections=conns):
                topic = canonical(conn.topic, ns)
                if topic == image_topic:
                    t = header_stamp_ns(raw)  # deserialised only when a video frame shows it
                else:
                    m = reader.deserialize(raw, conn.msgtype)
                    t = _stamp(m)
                if t_first is None:
                    t_first = t
                    next_ns = int(t_first + start * 1e9)
                    end_ns = None if end is None else int(t_first + end * 1e9)
                while t > next_ns and (end_ns is None or next_ns <= end_ns):
                    if next_ns >= t_first + start * 1e9 and run.quad is not None:
                        emit(next_ns)
                    next_ns += step_ns
                    if progress is not None:
                        progress(min(1.0, (next_ns - t_first) / total_ns))
                if end_ns is not None and t > end_ns:
                    break
                t_last = t
                if topic == QUAD_ODOM:
                    run.on_quad(m, t)
                elif topic == CAR_ODOM:
                    run.on_car(m, t)
                elif topic == TRAFFIC:
                    run.on_traffic(m, t)
                elif topic == TARGET:
                    run.on_target(m, t)
                elif topic == image_topic:
                    run.image = (t, raw, topic == IMAGE_COMPRESSED)
                elif topic == REFERENCE:
                    try:
                        run.state = int(m.points[0].positions[list(m.joint_names).index("target_state")])
                    except (ValueError, IndexError):
                        run.state = None
            if run.quad is not None and (frames == 0 or next_ns <= t_last):
                emit(t_last)
        except VideoError:
            raise
        except Exception as exc:
            raise VideoError(f"{bag}: cannot read the messages ({type(exc).__name__}: {exc}); "
                             f"if its recorder was killed: `bag.py reindex {bag}`") from None
    finally:
        writer.release()
        reader.close()
    if frames == 0:
        raise VideoError(f"{bag}: no odometry in the bag (or none in the chosen --start/--end window): nothing to draw")
    return {"frames": frames, "size": [W, H], "codec": codec, "sim_s": (t_last - (t_first or 0)) / 1e9, "file": str(out)}
