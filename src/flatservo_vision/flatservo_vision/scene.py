"""What the gimbaled down-camera sees: a procedural ground and the car. No ROS imports.

Perspective-correct via the pinhole model of camera.py. Because the gimbal keeps the optical
axis vertical, every horizontal plane maps to the image by a similarity (rotation, scale
f/depth, translation): the ground is one affine warp of a tiled texture, and each horizontal
face of the car (body top, hood, roof) is an exact polygon; the sloped glass faces are planar
quads whose corners are projected individually, which is also exact for planar faces.
Faces are drawn in painter's order (lower first), with 1/16-px sub-pixel, anti-aliased edges.

The hood has a colour used nowhere else in the scene (HOOD_RGB), and the centroid of its
projection is exactly the projection of its centre P (similarity: centroids map to centroids).
With a marker target (car_model.TargetSpec kind "marker") the hood is the body's colour and an AprilTag
36h11 with a one-cell white quiet zone lies on it, centred on P: the tag's image (cv2.aruco's own
pattern) is warped onto its projected square by the same similarity, with anti-aliased edges.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from .camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry, TargetSpec
from flatservo_common.world.occlusion import OCCLUDER_KINDS

HOOD_RGB = (235, 95, 15)       # orange: not used by anything else in the scene
BODY_RGB = (35, 70, 150)
BODY_SIDE_RGB = (22, 45, 100)
GLASS_RGB = (40, 48, 58)
ROOF_RGB = (45, 85, 170)
SHADOW_RGB = (38, 38, 40)
ENCODINGS = ("rgb8", "bgr8", "mono8")


@dataclass(frozen=True)
class RenderParams:
    encoding: str = "rgb8"
    noise_sigma: float = 0.0     # std of additive Gaussian pixel noise [grey levels]
    motion_blur_px: float = 0.0  # length of a linear motion-blur kernel along the image's u axis
    seed: int = 0
    texture_m_per_px: float = 0.02
    tile_px: int = 2048          # texture tile: 2048 px * 2 cm = 41 m, repeated

    def __post_init__(self):
        if self.encoding not in ENCODINGS:
            raise ValueError(f"encoding must be one of {', '.join(ENCODINGS)}, got {self.encoding!r}")
        if not (math.isfinite(self.noise_sigma) and self.noise_sigma >= 0):
            raise ValueError(f"noise_sigma must be >= 0, got {self.noise_sigma}")
        if not (math.isfinite(self.motion_blur_px) and self.motion_blur_px >= 0):
            raise ValueError(f"motion_blur_px must be >= 0, got {self.motion_blur_px}")
        if not self.texture_m_per_px > 0 or self.tile_px < 64:
            raise ValueError("texture_m_per_px must be > 0 and tile_px >= 64")


WRAP_MARGIN_PX = 768
"""Wrapped margin of the padded ground texture [px]: views up to ~15 m above the ground at the default
camera (footprint half-diagonal = z * 400 px / fx in metres, 50 px per metre) use the fast path."""


@functools.lru_cache(maxsize=4)
def ground_texture(tile_px: int, m_per_px: float, seed: int) -> np.ndarray:
    """A seeded, tileable ground: asphalt with lane markings, a grass border and stains.
    Cached per (size, resolution, seed) and returned read-only."""
    rng = np.random.default_rng(seed)
    n = tile_px
    # asphalt: grey base + tileable low-frequency variation + fine grain
    low = rng.normal(0, 1, (n // 64, n // 64)).astype(np.float32)
    low = cv2.resize(np.tile(low, (3, 3)), (3 * n, 3 * n), interpolation=cv2.INTER_CUBIC)[n:2 * n, n:2 * n]
    grain = rng.normal(0, 1, (n, n)).astype(np.float32)
    base = 92 + 7 * low + 9 * grain
    tex = np.repeat(base[:, :, None], 3, axis=2)
    tex[..., 2] += 3  # slightly blue-grey asphalt
    px = lambda m: max(1, int(round(m / m_per_px)))  # noqa: E731
    # grass band along one edge of the tile (a verge between road blocks)
    g0, g1 = int(0.80 * n), int(0.92 * n)
    grass_noise = rng.normal(0, 1, (g1 - g0, n)).astype(np.float32)
    tex[g0:g1, :, 0] = 60 + 10 * grass_noise
    tex[g0:g1, :, 1] = 118 + 16 * grass_noise
    tex[g0:g1, :, 2] = 45 + 8 * grass_noise
    # lane markings: dashed white lines every 3.5 m, a yellow centre line, a stop-line grid
    for k in range(int(0.8 * n * m_per_px / 3.5)):
        y = px(1.75 + 3.5 * k)
        w = px(0.12)
        if y + w >= g0:
            break
        colour = (225, 190, 40) if k == 2 else (230, 230, 225)
        for x0 in range(0, n, px(9.0)):
            tex[y:y + w, x0:x0 + px(3.0)] = colour
    for x in range(px(5.0), n, px(20.0)):  # crossing lines
        tex[:g0, x:x + px(0.3)] = (220, 220, 215)
    # oil stains / patches
    for _ in range(40):
        c = (int(rng.integers(0, n)), int(rng.integers(0, g0)))
        cv2.circle(tex, c, int(rng.integers(px(0.2), px(0.8))), (70, 70, 72), -1, lineType=cv2.LINE_AA)
    out = np.clip(tex, 0, 255).astype(np.uint8)
    out.setflags(write=False)
    return out


MARKER_CELLS, MARKER_CELLS_QUIET, MARKER_PX_PER_CELL = 8, 10, 8
"""AprilTag 36h11: 6 x 6 data cells in a black border, 8 cells a side; with its white quiet zone, 10."""


@functools.lru_cache(maxsize=8)
def marker_texture(marker_id: int) -> np.ndarray:
    """The tag `marker_id` of cv2.aruco's DICT_APRILTAG_36h11 with a one-cell white quiet zone, RGB,
    MARKER_PX_PER_CELL pixels a cell (read-only, cached)."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    k = MARKER_PX_PER_CELL
    tag = cv2.aruco.generateImageMarker(d, int(marker_id), MARKER_CELLS * k)
    full = cv2.copyMakeBorder(tag, k, k, k, k, cv2.BORDER_CONSTANT, value=255)
    out = np.ascontiguousarray(np.repeat(full[:, :, None], 3, axis=2))
    out.setflags(write=False)
    return out


def car_faces(g: CarGeometry) -> list:
    """The car's faces in drawing order: (colour, (N, 3) corners in the car frame: x forward from the axle, y left,
    z up); the hood is face 3, the glass and the roof (drawn over it) follow. Shared with the projection model's
    visible part of the hood (flatservo_sim.visible_part)."""
    L0, L1 = -g.rear_overhang, g.length - g.rear_overhang
    hw = g.width / 2
    hh, rh = g.hood_height, g.roof_height
    ws = 0.55                      # windshield / rear window run
    cowl = g.hood_start - 0.05     # windshield base: 5 cm behind the hood (wiper cowl)
    r0, r1 = L0 + 0.75, cowl - ws  # roof from r0 to r1
    rw = hw - 0.2

    def box(x0, x1, y, z):
        return np.array([[x0, -y, z], [x1, -y, z], [x1, y, z], [x0, y, z]], float)

    faces = [
        (SHADOW_RGB, box(L0 + 0.15, L1 + 0.15, hw + 0.05, 0.0) + [0.25, -0.25, 0.0]),
        (BODY_SIDE_RGB, box(L0, L1, hw, 0.35)),
        (BODY_RGB, box(L0 + 0.05, L1 - 0.05, hw - 0.04, hh)),
        (HOOD_RGB, box(g.hood_start, g.hood_end, g.hood_width / 2, hh)),
        (GLASS_RGB, np.array([[cowl, -rw - 0.05, hh], [cowl, rw + 0.05, hh],
                              [r1, rw, rh], [r1, -rw, rh]], float)),                 # windshield
        (GLASS_RGB, np.array([[r0 - ws, -rw - 0.05, hh], [r0 - ws, rw + 0.05, hh],
                              [r0, rw, rh], [r0, -rw, rh]], float)),                 # rear window
        (GLASS_RGB, np.array([[r0, rw + 0.05, hh], [r1, rw + 0.05, hh], [r1, rw, rh], [r0, rw, rh]], float)),
        (GLASS_RGB, np.array([[r0, -rw - 0.05, hh], [r1, -rw - 0.05, hh], [r1, -rw, rh], [r0, -rw, rh]], float)),
        (ROOF_RGB, box(r0, r1, rw, rh)),
    ]
    return faces


def car_to_world(car_pose, pts: np.ndarray) -> np.ndarray:
    """(N, 3) car-frame points (car_faces) -> world, for the car at car_pose (x_v, y_v, theta_v)."""
    x, y, th = car_pose
    c, s = math.cos(th), math.sin(th)
    return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1], pts[:, 2]])


class SceneRenderer:
    """render(quad_pose (x, y, z, psi), car_pose (x_v, y_v, theta_v)) -> HxWxC uint8 image."""

    def __init__(self, camera: PinholeCamera | None = None, car: CarGeometry | None = None,
                 params: RenderParams | None = None, occluders=(), target: TargetSpec | None = None,
                 traffic_marker_ids=()):
        """traffic_marker_ids: with a marker target, the tag of each look-alike car (render's `traffic`, in order)."""
        self.camera = camera or PinholeCamera()
        self.traffic_marker_ids = tuple(int(i) for i in traffic_marker_ids)
        self.target = target or TargetSpec()
        self.occluders = tuple(occluders)  # occlusion.Occluder: drawn over the car
        self.car = car or CarGeometry()
        self.p = params or RenderParams()
        self.texture = ground_texture(self.p.tile_px, self.p.texture_m_per_px, self.p.seed)
        # the texture with a wrapped-around margin on every side: a view whose footprint stays inside
        # it is sampled with BORDER_REPLICATE, which never reads the border -- the pixels of BORDER_WRAP
        # on the tile within one grey level (the rounding of a shifted coordinate; tested), at a third
        # of the cost (1.9 -> 0.7 ms a frame)
        m = self._margin = min(WRAP_MARGIN_PX, self.p.tile_px)
        self._padded = cv2.copyMakeBorder(self.texture, m, m, m, m, cv2.BORDER_WRAP)
        w, h = self.camera.width - 1, self.camera.height - 1
        self._corners = np.array([[0.0, w, 0.0, w], [0.0, 0.0, h, h], [1.0, 1.0, 1.0, 1.0]])  # image corners, homogeneous
        self._tile_m = self.p.tile_px * self.p.texture_m_per_px
        self._rng = np.random.default_rng(self.p.seed + 1)
        self._noise_bank = None
        self._faces = self._car_faces()
        self._all_pts = np.vstack([f[1] for f in self._faces])   # one projection per frame
        ends = np.cumsum([len(f[1]) for f in self._faces])
        self._spans = list(zip(np.r_[0, ends[:-1]], ends))
        self._colours = [f[0] for f in self._faces]
        self._tag = marker_texture(self.target.marker_id) if self.target.kind == "marker" else None
        if self._tag is not None:  # no orange hood on a car that carries a tag
            self._colours[3] = BODY_RGB

    # ---- car model --------------------------------------------------------------------------
    def _car_faces(self):
        return car_faces(self.car)

    def _world(self, car_pose, pts):
        return car_to_world(car_pose, pts)

    def hood_polygon_px(self, quad_pose, car_pose) -> np.ndarray:
        """(4, 2) exact image corners of the hood (for tests and evaluation)."""
        return self.camera.project_many(self._world(car_pose, self._faces[3][1]), quad_pose)[:, :2]

    def hood_occluded(self, quad_pose, car_pose) -> bool:
        """True when a face drawn after the hood (glass, roof) covers part of it in the image
        (seen from far behind the car at low altitude). Rasterised check, for tests/benchmarks."""
        hood = self.hood_polygon_px(quad_pose, car_pose)
        x0, y0 = np.floor(hood.min(axis=0)).astype(int) - 2
        x1, y1 = np.ceil(hood.max(axis=0)).astype(int) + 2
        size = (int(y1 - y0), int(x1 - x0))
        a = np.zeros(size, np.uint8)
        cv2.fillPoly(a, [np.round((hood - [x0, y0]) * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
        a = cv2.dilate(a, np.ones((3, 3), np.uint8))
        for _, pts in self._faces[4:]:
            uv = self.camera.project_many(self._world(car_pose, pts), quad_pose)[:, :2]
            b = np.zeros(size, np.uint8)
            cv2.fillPoly(b, [np.round((uv - [x0, y0]) * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
            if np.any(a & b):
                return True
        return False

    # ---- rendering --------------------------------------------------------------------------
    def _ground(self, quad_pose, out):
        cam = self.camera
        x, y, z, psi = quad_pose
        if z <= 0.05:
            out[:] = 0
            return
        c, s = math.cos(psi), math.sin(psi)
        r = self.p.texture_m_per_px
        x, y = x % self._tile_m, y % self._tile_m  # the texture repeats: keep coordinates small
        a, b = z / cam.fx, z / cam.fy
        # texture (col, row) = (X, Y)/r with X = x + a(u - cx) c + b(v - cy) s, Y = y + a(u - cx) s - b(v - cy) c
        M = np.array([[a * c / r, b * s / r, (x - a * cam.cx * c - b * cam.cy * s) / r],
                      [a * s / r, -b * c / r, (y - a * cam.cx * s + b * cam.cy * c) / r]])
        # texture coordinates of the image corners: inside the padded texture (+2 px for the bilinear
        # neighbours), the padded copy without border handling; else the tile with BORDER_WRAP
        uv = M @ self._corners
        m, n = self._margin, self.p.tile_px
        if uv.min() >= 2 - m and uv.max() <= n + m - 3:
            M[:, 2] += m
            cv2.warpAffine(self._padded, M, (cam.width, cam.height), dst=out,
                           flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)
        else:
            cv2.warpAffine(self.texture, M, (cam.width, cam.height), dst=out,
                           flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_WRAP)

    def render(self, quad_pose, car_pose, traffic=()) -> np.ndarray:
        """Image seen from quad_pose of the car at car_pose (and of the look-alike cars at the poses `traffic`,
        drawn first, the same car: a marker target's look-alikes carry the tags traffic_marker_ids), in the
        configured encoding.

        Returns a new array each call (safe to hand to a publisher)."""
        out = np.empty((self.camera.height, self.camera.width, 3), np.uint8)
        self._ground(quad_pose, out)
        z = quad_pose[2]
        if self._all_pts[:, 2].max() < z - 0.05:  # every face below the camera
            for i, pose in enumerate(traffic):
                tag = None
                if self._tag is not None:
                    tag = marker_texture(self.traffic_marker_ids[i] if i < len(self.traffic_marker_ids) else
                                         self.target.look_alike_id(i))
                self._draw_car(out, quad_pose, tuple(pose), tag)
            self._draw_car(out, quad_pose, car_pose, self._tag)
        for o in self.occluders:  # horizontal rectangles above the car, below the camera
            if o.height < z - 0.05:
                uv = self.camera.project_many(o.corners(), quad_pose)[:, :2]
                if np.all(np.isfinite(uv)) and np.max(np.abs(uv)) < 2 ** 22:
                    cv2.fillPoly(out, [np.round(uv * 16).astype(np.int32)], OCCLUDER_KINDS[o.kind],
                                 lineType=cv2.LINE_AA, shift=4)
        img = out
        if self.p.motion_blur_px >= 1.0:
            k = int(round(self.p.motion_blur_px))
            img = cv2.blur(img, (k, 1))
        if self.p.noise_sigma > 0:
            img = self._add_noise(img)
        if self.p.encoding == "bgr8":
            return cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        if self.p.encoding == "mono8":
            return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
        return img

    def _draw_car(self, out, quad_pose, car_pose, tag):
        uv = self.camera.project_many(self._world(car_pose, self._all_pts), quad_pose)[:, :2]
        if np.all(np.isfinite(uv)) and np.max(np.abs(uv)) < 2 ** 22:
            fixed = np.round(uv * 16).astype(np.int32)
            for k, (colour, (i0, i1)) in enumerate(zip(self._colours, self._spans)):
                cv2.fillPoly(out, [fixed[i0:i1]], colour, lineType=cv2.LINE_AA, shift=4)
                if k == 3 and tag is not None:  # the tag lies on the hood, under the glass faces
                    self._draw_tag(out, quad_pose, car_pose, tag)

    def marker_corners_px(self, quad_pose, car_pose) -> np.ndarray:
        """(4, 2) exact image corners of the tag's black square (TargetSpec.corners' order)."""
        return self.camera.project_many(self.target.corners(self.car, car_pose), quad_pose)[:, :2]

    def _draw_tag(self, out, quad_pose, car_pose, tex):
        n = tex.shape[0]
        side = self.target.size_m * MARKER_CELLS_QUIET / MARKER_CELLS
        dst = self.camera.project_many(self.target.corners(self.car, car_pose, side), quad_pose)[:, :2].astype(np.float32)
        h, w = out.shape[:2]
        x0, y0 = np.floor(dst.min(axis=0)).astype(int) - 1
        x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 2
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 <= x0 or y1 <= y0:
            return
        # texture corners (continuous) -> OpenCV's pixel-centre coordinates: -0.5 and n - 0.5
        src = np.float32([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5]])
        M = cv2.getAffineTransform(src, dst[:3] - np.float32([x0, y0]))
        size = (int(x1 - x0), int(y1 - y0))
        pix = cv2.warpAffine(tex, M, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))
        alpha = cv2.warpAffine(np.ones((n, n), np.float32), M, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=0.0)[..., None]
        roi = out[y0:y1, x0:x1]
        roi[:] = np.clip(roi * (1.0 - alpha) + pix * alpha + 0.5, 0, 255).astype(np.uint8)

    def _add_noise(self, img):
        h, w = img.shape[:2]
        if self._noise_bank is None:  # 4 pre-drawn noise fields, offset at random each frame
            self._noise_bank = np.clip(self._rng.normal(0, self.p.noise_sigma, (4, h + 64, w + 64, 3)), -127, 127).astype(np.int16)
        k, dy, dx = self._rng.integers(0, 4), self._rng.integers(0, 64), self._rng.integers(0, 64)
        noisy = img.astype(np.int16) + self._noise_bank[k, dy:dy + h, dx:dx + w]
        return np.clip(noisy, 0, 255).astype(np.uint8)
