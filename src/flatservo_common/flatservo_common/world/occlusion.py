"""Things between the camera and the car: occluders and camera faults. No ROS imports.

Occluder: a horizontal rectangle at a height (a bridge deck, a gantry sign, a row of tree
crowns), visual only (nothing collides with it). It hides P when the ray from the camera centre to
P crosses the rectangle (`hidden`: the ground truth of the evaluation). The renderer draws the same
rectangle (scene.SceneRenderer), and the projection-only measurement model subtracts its image from the
hood's (flatservo_sim.visible_part), so `simulate.py` with and without `--render` sees the same partial
occlusions: the centroid biased towards the uncovered part, the hood still found while P is covered.

CameraFaults: frames the camera drops (never published). Whether a frame is dropped depends only
on (seed, frame stamp) through a fixed hash, so the in-process simulator, the camera node and the
ibvs node (which must know, in lockstep, that a frame will not come) agree without sharing state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OCCLUDER_KINDS = {"bridge": (128, 124, 118), "gantry": (170, 170, 160), "trees": (40, 92, 38)}
"""Kinds of occluder and the colour the renderer gives them (none near the hood's orange)."""


@dataclass(frozen=True)
class Occluder:
    """Rectangle centred at (x, y) [m], `length` along its yaw direction, `width` across, at `height` [m]."""

    x: float
    y: float
    length: float
    width: float
    height: float
    yaw: float = 0.0  # rad
    kind: str = "bridge"

    def __post_init__(self):
        for n in ("x", "y", "length", "width", "height", "yaw"):
            v = getattr(self, n)
            if not math.isfinite(v):
                raise ValueError(f"occluder {n} must be finite, got {v!r}")
        if self.length <= 0 or self.width <= 0 or self.height <= 0:
            raise ValueError("occluder length, width and height must be > 0")
        if self.kind not in OCCLUDER_KINDS:
            raise ValueError(f"occluder kind must be one of {', '.join(OCCLUDER_KINDS)}, got {self.kind!r}")

    def contains_xy(self, px: float, py: float) -> bool:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = px - self.x, py - self.y
        return abs(dx * c + dy * s) <= self.length / 2 and abs(-dx * s + dy * c) <= self.width / 2

    def corners(self) -> np.ndarray:
        """(4, 3) world corners."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        a, b = self.length / 2, self.width / 2
        return np.array([[self.x + c * u - s * v, self.y + s * u + c * v, self.height]
                         for u, v in ((-a, -b), (a, -b), (a, b), (-a, b))])

    def as_list(self) -> list:
        """Flat parameter form [x, y, length, width, height, yaw] (the camera node's `occluders`)."""
        return [self.x, self.y, self.length, self.width, self.height, self.yaw]


def covered(point, occluders) -> bool:
    """True when the world point is under an occluder: inside its rectangle, below its height. The ground truth
    of an occlusion that does not depend on where the camera is (a car under a bridge is under it wherever the
    camera looks from; evaluation.occlusion_metrics)."""
    px, py, pz = point
    return any(pz < o.height and o.contains_xy(px, py) for o in occluders)


def hidden(camera_xyz, point, occluders) -> bool:
    """True when an occluder lies between the camera centre and the world point (strictly between
    their heights) and contains the ray's crossing of its plane."""
    cx, cy, cz = camera_xyz
    px, py, pz = point
    for o in occluders:
        if not (pz < o.height < cz):
            continue
        s = (cz - o.height) / (cz - pz)
        if o.contains_xy(cx + s * (px - cx), cy + s * (py - cy)):
            return True
    return False


def occluders_from_flat(values, kinds: str = "") -> tuple:
    """Inverse of Occluder.as_list for N occluders: 6 N numbers, kinds comma-separated (default bridge)."""
    values = [float(v) for v in values]
    if len(values) % 6:
        raise ValueError(f"occluders: expected 6 numbers per occluder (x, y, length, width, height, yaw), got {len(values)}")
    names = [k.strip() for k in kinds.split(",")] if kinds else []
    n = len(values) // 6
    if names and len(names) != n:
        raise ValueError(f"occluder_kinds: {len(names)} kinds for {n} occluders")
    return tuple(Occluder(*values[6 * i:6 * i + 6], kind=names[i] if names else "bridge") for i in range(n))


def _mix64(z: int) -> int:
    """splitmix64 finaliser: a fixed, well-mixed 64-bit hash."""
    z = (z + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return z ^ (z >> 31)


@dataclass(frozen=True)
class CameraFaults:
    """drop_rate: probability that a frame is dropped at random; bursts: ((t_start, t_end), ...) [s]
    during which every frame is dropped; seed: of the random drops."""

    drop_rate: float = 0.0
    bursts: tuple = ()
    seed: int = 0

    def __post_init__(self):
        if not (math.isfinite(self.drop_rate) and 0.0 <= self.drop_rate < 1.0):
            raise ValueError(f"drop_rate must be in [0, 1), got {self.drop_rate!r}")
        for b in self.bursts:
            if len(b) != 2 or not (math.isfinite(b[0]) and math.isfinite(b[1]) and b[1] > b[0]):
                raise ValueError(f"a drop burst must be (t_start, t_end) with t_end > t_start, got {b!r}")
        if self.seed < 0:
            raise ValueError(f"fault seed must be >= 0, got {self.seed}")

    @property
    def active(self) -> bool:
        return self.drop_rate > 0 or bool(self.bursts)

    def dropped(self, t_ns: int) -> bool:
        """Is the frame stamped t_ns dropped?"""
        if not self.active:
            return False
        t = t_ns / 1e9
        if any(a <= t < b for a, b in self.bursts):
            return True
        return _mix64(_mix64(self.seed) ^ int(t_ns)) / 2.0 ** 64 < self.drop_rate

    def bursts_flat(self) -> list:
        return [float(a) for b in self.bursts for a in b]

    @staticmethod
    def from_flat(drop_rate: float, bursts_flat, seed: int) -> "CameraFaults":
        v = [float(a) for a in bursts_flat]
        if len(v) % 2:
            raise ValueError("drop_bursts: expected pairs [t_start, t_end, ...]")
        return CameraFaults(float(drop_rate), tuple((v[i], v[i + 1]) for i in range(0, len(v), 2)), int(seed))
