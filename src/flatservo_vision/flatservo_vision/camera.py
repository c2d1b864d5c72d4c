"""Gimbaled, facing-down pinhole camera (paper Sec. 3.2, eq. 8). No ROS imports.

Frames (see docs/conventions.md):

* world: ENU, Z up.
* camera (optical, REP-103 style): origin at the quadrotor's centre (zero lever arm);
  the gimbal keeps the optical axis vertical, so only the pose (x, y, z, psi) matters
  (paper: x_c = x, y_c = y, z_c = z, psi_c = psi, theta_c = phi_c = 0).
  - z_c points DOWN (optical axis),
  - x_c points along the quadrotor heading h = (cos psi, sin psi, 0)  -> image u grows,
  - y_c points to the vehicle's RIGHT r = (sin psi, -cos psi, 0)      -> image v grows.
  x_c, y_c, z_c is right-handed (forward-right-down).

With these axes a yaw rate psi_dot about world Z (up) is a rotation of -psi_dot about the
optical axis: the paper's omega_r (eq. 12) equals -psi_dot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics a = (c_u, c_v, f*alpha_u, f*alpha_v) of eq. 8, in pixels.

    fx = f * alpha_u and fy = f * alpha_v; (cx, cy) = (c_u, c_v). No distortion.
    Defaults: 640x480, fx = fy = 400 px (about 77 deg horizontal FOV), principal point at
    the image centre.
    """

    width: int = 640
    height: int = 480
    fx: float = 400.0
    fy: float = 400.0
    cx: float = 320.0
    cy: float = 240.0

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            val = getattr(self, name)
            if not math.isfinite(val):
                raise ValueError(f"camera intrinsic {name} must be finite, got {val!r}")
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"camera focal lengths must be > 0, got fx={self.fx}, fy={self.fy}")

    @classmethod
    def from_params(cls, params: dict) -> "PinholeCamera":
        """From a scenario's camera block (width, height, fx, fy, cx, cy; any subset; the principal
        point defaults to the image centre). 'rate' and other keys are ignored."""
        d = cls()
        w, h = int(params.get("width", d.width)), int(params.get("height", d.height))
        return cls(width=w, height=h, fx=float(params.get("fx", d.fx)), fy=float(params.get("fy", d.fy)),
                   cx=float(params.get("cx", w / 2.0)), cy=float(params.get("cy", h / 2.0)))

    # ---- eq. 8 ---------------------------------------------------------------------------
    def pixel_to_metric(self, u: float, v: float) -> tuple[float, float]:
        """eq. 8: (u, v) [px] -> (x_m, y_m) = ((u - c_u)/(f alpha_u), (v - c_v)/(f alpha_v))."""
        return (u - self.cx) / self.fx, (v - self.cy) / self.fy

    def metric_to_pixel(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Inverse of eq. 8."""
        return self.cx + self.fx * x_m, self.cy + self.fy * y_m

    # ---- projection ------------------------------------------------------------------------
    @staticmethod
    def world_to_camera(point_w, pose) -> tuple[float, float, float]:
        """World point (X, Y, Z) -> camera coordinates (X_c, Y_c, Z_c) for pose (x, y, z, psi)."""
        x, y, z, psi = pose
        dx, dy = point_w[0] - x, point_w[1] - y
        c, s = math.cos(psi), math.sin(psi)
        return dx * c + dy * s, dx * s - dy * c, z - point_w[2]

    def project(self, point_w, pose) -> tuple[float, float, float]:
        """World point -> (u, v, depth Z_c). u, v are NaN when the point is not in front."""
        xc, yc, zc = self.world_to_camera(point_w, pose)
        if zc <= 1e-9:
            return math.nan, math.nan, zc
        return self.cx + self.fx * xc / zc, self.cy + self.fy * yc / zc, zc

    def project_many(self, points_w: np.ndarray, pose) -> np.ndarray:
        """Vectorised projection of an (N, 3) array -> (N, 3) array of (u, v, Z_c)."""
        x, y, z, psi = pose
        p = np.asarray(points_w, dtype=float)
        dx, dy = p[:, 0] - x, p[:, 1] - y
        c, s = math.cos(psi), math.sin(psi)
        xc, yc, zc = dx * c + dy * s, dx * s - dy * c, z - p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(zc > 1e-9, self.cx + self.fx * xc / zc, np.nan)
            v = np.where(zc > 1e-9, self.cy + self.fy * yc / zc, np.nan)
        return np.stack([u, v, zc], axis=1)

    def backproject_to_height(self, u: float, v: float, pose, height: float) -> tuple[float, float]:
        """Pixel (u, v) seen from pose -> world (X, Y) of the ray's hit with the plane Z = height.

        Uses eq. 8 and the known depth Z_c = z - height (the paper's known-altitude assumption).
        """
        x, y, z, psi = pose
        depth = z - height
        if depth <= 1e-6:
            raise ValueError(f"camera at z={z:.3f} m is not above the plane z={height:.3f} m")
        x_m, y_m = self.pixel_to_metric(u, v)
        xc, yc = x_m * depth, y_m * depth
        c, s = math.cos(psi), math.sin(psi)
        # inverse of world_to_camera: d = xc * h + yc * r, h = (c, s), r = (s, -c)
        return x + xc * c + yc * s, y + xc * s - yc * c

    def in_image(self, u: float, v: float) -> bool:
        """True when (u, v) lies on the sensor (pixel centres at integers, edges at -0.5, W-0.5)."""
        return (
            math.isfinite(u) and math.isfinite(v)
            and -0.5 <= u <= self.width - 0.5 and -0.5 <= v <= self.height - 0.5
        )

    # ---- sensor_msgs/CameraInfo -------------------------------------------------------------
    def camera_info_fields(self) -> dict:
        """Fields of sensor_msgs/CameraInfo (plumb_bob, zero distortion, monocular)."""
        return {
            "width": int(self.width),
            "height": int(self.height),
            "distortion_model": "plumb_bob",
            "d": [0.0, 0.0, 0.0, 0.0, 0.0],
            "k": [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0],
            "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "p": [self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        }


def interaction_matrix(x_m: float, y_m: float, depth: float) -> np.ndarray:
    """eq. 10: 2x6 interaction matrix L_s of an image point, S_dot = L_s V, V = (v_c, omega_c).

    V is the camera's velocity screw expressed in the camera frame.
    """
    x, y, Z = x_m, y_m, depth
    return np.array([
        [-1.0 / Z, 0.0, x / Z, x * y, -(1.0 + x * x), y],
        [0.0, -1.0 / Z, y / Z, 1.0 + y * y, -x * y, -x],
    ])


def interaction_matrix_planar(x_m: float, y_m: float, depth: float) -> np.ndarray:
    """eq. 11: reduction of eq. 10 to the virtual differential-drive robot (v_r, omega_r).

    v_r is the translation along x_c (the heading) and omega_r the rotation about z_c (the
    optical axis, pointing down): columns 1 and 6 of eq. 10. Lateral, vertical and tilt
    velocities are zero for the robot of eq. 6.
    """
    return np.array([[-1.0 / depth, y_m], [0.0, -x_m]])


def interaction_matrix_planar_inverse(x_m: float, y_m: float, depth: float) -> np.ndarray:
    """eq. 14: inverse of eq. 11, valid for x_m != 0."""
    if x_m == 0.0:
        raise ZeroDivisionError("eq. 14 needs x_m != 0 (P must not project on the principal point)")
    return np.array([[-depth, -depth * y_m / x_m], [0.0, -1.0 / x_m]])
