"""Single-point hood detector: colour segmentation, largest valid blob, sub-pixel centroid by
image moments. No ROS imports.

Two passes keep it well under a millisecond at 640x480: the colour mask and the connected
components are computed on a 4x subsampled view to find the largest hood-coloured blob, then
the mask and its moments are computed at full resolution inside that blob's (padded) box.
Status: VISIBLE, PARTIAL (the blob touches the image border: its centroid is biased towards the
inside) or NOT_VISIBLE (no blob of at least min_area_px).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .encodings import BYTES_PER_PIXEL, EncodingError, colour_image

VISIBLE, PARTIAL, NOT_VISIBLE = "visible", "partial", "not_visible"
CHANNELS = BYTES_PER_PIXEL


class ImageError(ValueError):
    """An image that cannot be interpreted; `kind` is one of encoding, size, step, length,
    intrinsics (used as the rejection counter's name)."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Detection:
    u: float
    v: float
    area_px: float
    status: str

    @property
    def visible(self) -> bool:
        return self.status != NOT_VISIBLE


NONE = Detection(math.nan, math.nan, 0.0, NOT_VISIBLE)


def image_from_fields(height: int, width: int, encoding: str, step: int, data) -> np.ndarray:
    """sensor_msgs/Image fields -> HxW(xC) uint8 array view (zero-copy; padded rows allowed; C = the
    encoding's bytes per pixel, encodings.BYTES_PER_PIXEL: 2 for the YUV 4:2:2 encodings).

    Raises ImageError naming the problem for: unsupported encoding, zero size, step smaller
    than width * channels, or data length different from height * step.
    """
    if encoding not in CHANNELS:
        raise ImageError("encoding", f"unsupported encoding {encoding!r} (supported: {', '.join(CHANNELS)})")
    if height <= 0 or width <= 0:
        raise ImageError("size", f"zero-size image {width}x{height}")
    ch = CHANNELS[encoding]
    if step < width * ch:
        raise ImageError("step", f"step {step} < width*channels = {width * ch}")
    buf = np.frombuffer(data, dtype=np.uint8)
    if buf.size != height * step:
        raise ImageError("length", f"data length {buf.size} != height*step = {height * step}")
    rows = buf.reshape(height, step)[:, : width * ch]
    return rows.reshape(height, width, ch) if ch > 1 else rows


@dataclass
class HoodDetector:
    """Segments HOOD_RGB-coloured pixels (box thresholds in RGB, tolerant to noise and blur)."""

    lo_rgb: tuple = (170, 40, 0)
    hi_rgb: tuple = (255, 160, 90)
    min_area_px: float = 30.0
    coarse: int = 4

    def detect(self, img: np.ndarray, encoding: str = "rgb8") -> Detection:
        """The hood point in an image of `encoding` (encodings.py: rgb8, bgr8, the YUV 4:2:2 ones; ImageError
        'encoding' for mono8 or an unknown one)."""
        img, lo, hi = _colour_bounds(img, encoding, self.lo_rgb, self.hi_rgb)
        h, w = img.shape[:2]
        c = self.coarse
        small = cv2.inRange(np.ascontiguousarray(img[::c, ::c]), lo, hi)
        n, _, stats, _ = cv2.connectedComponentsWithStats(small, connectivity=8)
        if n <= 1:
            return NONE
        k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        x0, y0, bw, bh = (int(a) for a in stats[k, :4])
        X0, Y0 = max(0, (x0 - 1) * c), max(0, (y0 - 1) * c)
        X1, Y1 = min(w, (x0 + bw + 1) * c), min(h, (y0 + bh + 1) * c)
        mask = cv2.inRange(img[Y0:Y1, X0:X1], lo, hi)
        n2, lab, st2, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n2 <= 1:
            return NONE
        k2 = 1 + int(np.argmax(st2[1:, cv2.CC_STAT_AREA]))
        area = float(st2[k2, cv2.CC_STAT_AREA])
        if area < self.min_area_px:
            return NONE
        blob = (lab == k2).astype(np.uint8) if n2 > 2 else mask
        m = cv2.moments(blob, binaryImage=True)
        u, v = X0 + m["m10"] / m["m00"], Y0 + m["m01"] / m["m00"]
        bx, by, bw2, bh2 = (int(a) for a in st2[k2, :4])
        touches = X0 + bx <= 0 or Y0 + by <= 0 or X0 + bx + bw2 >= w or Y0 + by + bh2 >= h
        return Detection(float(u), float(v), area, PARTIAL if touches else VISIBLE)


def _colour_bounds(img: np.ndarray, encoding: str, lo_rgb, hi_rgb):
    """(3-channel image, lower, upper bound) for segmenting an RGB colour box in an image of `encoding`: the
    bounds swapped for bgr8 rather than the pixels (ImageError 'encoding' for one without colour)."""
    try:
        img, order = colour_image(img, encoding)
    except EncodingError as exc:
        raise ImageError("encoding", str(exc)) from None
    if img.ndim != 3 or img.shape[2] != 3:
        raise ImageError("encoding", f"a {encoding} image of shape {img.shape} is not 3-channel")
    lo, hi = tuple(lo_rgb), tuple(hi_rgb)
    return (img, lo[::-1], hi[::-1]) if order == "bgr8" else (img, lo, hi)


def hood_candidates(img: np.ndarray, encoding: str = "rgb8", lo_rgb=(170, 40, 0), hi_rgb=(255, 160, 90),
                    min_area_px: float = 30.0):
    """Every hood-coloured blob of at least min_area_px in the image (look-alike cars included), as
    identity.Candidate (centroid u, v [px], area [px^2], length and width of its minimum-area rectangle),
    largest first -- what the target lock chooses from. Full-resolution segmentation (HoodDetector.detect's
    coarse-to-fine path follows the largest blob only)."""
    from .identity import Candidate

    img, lo, hi = _colour_bounds(img, encoding, lo_rgb, hi_rgb)
    mask = cv2.inRange(img, lo, hi)
    n, lab, stats, cent = cv2.connectedComponentsWithStats(mask, connectivity=8)
    out = []
    for k in range(1, n):
        area = float(stats[k, cv2.CC_STAT_AREA])
        if area < min_area_px:
            continue
        x, y, w, h = (int(a) for a in stats[k, :4])
        contours, _ = cv2.findContours((lab[y:y + h, x:x + w] == k).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        (_, _), (a, b), _ = cv2.minAreaRect(np.vstack(contours).reshape(-1, 2).astype(np.float32))
        out.append(Candidate(float(cent[k, 0]), float(cent[k, 1]), area, float(max(a, b)), float(min(a, b))))
    out.sort(key=lambda c: -c.area)
    return out


def select_hood(selector, img: np.ndarray, encoding: str, det: "HoodDetector", t: float, near):
    """Among look-alikes: every hood blob of the image (hood_candidates with det's colour bounds and minimum area)
    and the identity selector's choice among them (identity.Selection) -- the detector node's and the in-process
    pipeline's one path."""
    cands = hood_candidates(img, encoding, det.lo_rgb, det.hi_rgb, det.min_area_px)
    return cands, selector.select(t, cands, near)


@dataclass
class MarkerDetector:
    """The image point P of a marker target (flatservo_common.world.car_model.TargetSpec kind "marker"): the AprilTag
    36h11 of id `marker_id` found by OpenCV's ArucoDetector (cv2.aruco, corners refined on the tag's contour), P the
    intersection of the tag's diagonals -- the projection of its centre under any perspective, not only the
    gimbal's similarity. area_px: the tag's image area (its corners' polygon); the ibvs node compares it with
    the tag's expected area as it does the hood's blob. Other tags in view are ignored. Works on grey images
    (mono8) and any colour encoding (encodings.grey_image). Status: VISIBLE, PARTIAL (a corner within
    `border_px` of the image edge) or NOT_VISIBLE. `last_corners`: the (4, 2) corners of the last detection
    (top-left, top-right, bottom-right, bottom-left of the tag; top = the car's front) -- the car's heading
    in the image is the direction from the bottom edge to the top edge."""

    marker_id: int = 0
    border_px: float = 2.0

    def __post_init__(self):
        d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        p = cv2.aruco.DetectorParameters()
        p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_CONTOUR  # measured best of NONE, SUBPIX, CONTOUR, APRILTAG
        self._det = cv2.aruco.ArucoDetector(d, p)
        self.last_corners = None

    def detect(self, img: np.ndarray, encoding: str = "rgb8") -> Detection:
        from .encodings import grey_image

        try:
            grey = grey_image(img, encoding)
        except EncodingError as exc:
            raise ImageError("encoding", str(exc)) from None
        corners, ids, _ = self._det.detectMarkers(np.ascontiguousarray(grey))
        self.last_corners = None
        if ids is None:
            return NONE
        for c, i in zip(corners, ids.ravel()):
            if int(i) != self.marker_id:
                continue
            q = c.reshape(4, 2).astype(float)
            self.last_corners = q
            u, v = _diagonals_cross(q)
            x, y = q[:, 0], q[:, 1]
            area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
            h, w = grey.shape[:2]
            b = self.border_px
            edge = (x <= b).any() or (y <= b).any() or (x >= w - 1 - b).any() or (y >= h - 1 - b).any()
            return Detection(float(u), float(v), area, PARTIAL if edge else VISIBLE)
        return NONE


def _diagonals_cross(q: np.ndarray) -> tuple[float, float]:
    """Intersection of the diagonals q0-q2 and q1-q3 of a quadrilateral (the image of a square's centre)."""
    p, r = q[0], q[2] - q[0]
    s0, s = q[1], q[3] - q[1]
    den = r[0] * s[1] - r[1] * s[0]
    if abs(den) < 1e-12:
        return float(q[:, 0].mean()), float(q[:, 1].mean())
    t = ((s0[0] - p[0]) * s[1] - (s0[1] - p[1]) * s[0]) / den
    return float(p[0] + t * r[0]), float(p[1] + t * r[1])


def make_detector(kind: str = "hood", marker_id: int = 0, **hood):
    """The detector of a target kind (car_model.TargetSpec.kind): HoodDetector(**hood) or MarkerDetector."""
    if kind == "hood":
        return HoodDetector(**hood)
    if kind == "marker":
        return MarkerDetector(marker_id)
    raise ValueError(f"unknown target kind {kind!r} (hood or marker)")
