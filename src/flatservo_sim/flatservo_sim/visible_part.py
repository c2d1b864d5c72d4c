"""What pixels see of the hood, without pixels: the visible part of the hood polygon. No ROS imports.

The projection-only measurement model used to report the exact image of P whenever P itself was
visible (occlusion.hidden) and nothing otherwise. The renderer + hood detector see more: an
occluder's edge sliding over the hood moves the detected centroid towards the uncovered part long
before P is covered, the hood keeps being detected while P is hidden and a sliver is still in view,
and a hood cut by the image border has its centroid pulled inside. This module gives the projection
model the same measurement, in closed form:

- the hood rectangle (car frame x in [hood_start, hood_end], y in [-hood_width/2, hood_width/2] at
  hood_height) is projected through the pinhole camera (eq. 8); under the gimbal's nadir view a
  horizontal rectangle maps to a rectangle, so its area centroid is exactly the image of P;
- it is clipped by the sensor rectangle [-0.5, W - 0.5] x [-0.5, H - 0.5] (camera.in_image's edges);
- the car's own glass and roof, which the renderer draws over the hood (they cover its rear edge when the
  camera is far behind the car), are subtracted like occluders;
- every occluder strictly between the hood's and the camera's heights (the rule of
  occlusion.hidden) is projected (its corners at its own depth) and subtracted: a convex polygon
  minus a convex polygon is a set of disjoint convex pieces (cut by each of the hole's edge lines
  in turn), so the visible region is a list of disjoint convex pieces;
- pieces that share an edge are one blob (union-find), as the detector's connected components; the
  single-car detector (detector.HoodDetector) keeps the largest blob, the multi-car one
  (detector.hood_candidates) every blob of at least min_area_px;
- a blob's centroid is the area-weighted mean of its pieces' centroids (shoelace moments).

When nothing clips the hood (inside the sensor, no occluder over it) the result is the exact
projection of P, bit for bit the earlier model's, so runs without occlusions do not move.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

MIN_AREA_PX = 30.0
"""Smallest blob the detectors accept [px^2] (detector.HoodDetector.min_area_px's default)."""

_EPS_AREA = 1e-9  # px^2: pieces smaller than this are numerical slivers of a cut


@dataclass(frozen=True)
class Blob:
    """One connected visible part of a hood in the image: centroid (u, v) [px], area [px^2], and
    `full_area` [px^2], the whole hood's projected area (visible fraction = area / full_area)."""

    u: float
    v: float
    area: float
    full_area: float

    @property
    def fraction(self) -> float:
        return self.area / self.full_area if self.full_area > 0 else 0.0


# ---- convex polygons: (N, 2) arrays, counter-clockwise ---------------------------------------------------
@functools.lru_cache(maxsize=64)
def _next_index(n: int) -> np.ndarray:
    """[1, 2, ..., n - 1, 0]: a[_next_index(len(a))] is np.roll(a, -1), the same values, without np.roll's cost."""
    return np.r_[1:n, 0] if n else np.zeros(0, int)


def signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    nxt = _next_index(len(poly))
    return 0.5 * float(np.dot(x, y[nxt]) - np.dot(y, x[nxt]))


def ccw(poly: np.ndarray) -> np.ndarray:
    """The polygon counter-clockwise (the image's v axis points down, so eq. 8 mirrors orientation)."""
    return poly[::-1].copy() if signed_area(poly) < 0 else poly


def area_centroid(poly: np.ndarray) -> tuple[float, float, float]:
    """(area, c_u, c_v) of a simple polygon by the shoelace moments."""
    x, y = poly[:, 0], poly[:, 1]
    nxt = _next_index(len(poly))
    xn, yn = x[nxt], y[nxt]
    cross = x * yn - xn * y
    a = 0.5 * float(cross.sum())
    if abs(a) < _EPS_AREA:
        return 0.0, math.nan, math.nan
    return abs(a), float(((x + xn) * cross).sum() / (6 * a)), float(((y + yn) * cross).sum() / (6 * a))


def clip_half_plane(poly: np.ndarray, a: np.ndarray, b: np.ndarray, keep_left: bool = True) -> np.ndarray:
    """The part of a convex polygon left of the directed line a->b (right if keep_left is False); one
    Sutherland-Hodgman stage. May return an empty (0, 2) array."""
    if len(poly) == 0:
        return poly
    d = b - a
    s = d[0] * (poly[:, 1] - a[1]) - d[1] * (poly[:, 0] - a[0])
    if not keep_left:
        s = -s
    out = []
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        p, q, sp, sq = poly[i], poly[j], s[i], s[j]
        if sp >= 0:
            out.append(p)
        if (sp >= 0) != (sq >= 0):
            out.append(p + (q - p) * (sp / (sp - sq)))
    return np.array(out, float).reshape(-1, 2)


def clip_convex(poly: np.ndarray, window: np.ndarray) -> np.ndarray:
    """poly ∩ window, both convex and counter-clockwise."""
    for i in range(len(window)):
        poly = clip_half_plane(poly, window[i], window[(i + 1) % len(window)])
        if len(poly) < 3:
            return np.zeros((0, 2))
    return poly


def subtract_convex(poly: np.ndarray, hole: np.ndarray) -> list[np.ndarray]:
    """poly minus hole (both convex, counter-clockwise) as disjoint convex pieces: for the hole's
    edges e_1..e_n, piece i = poly ∩ inside(e_1..e_{i-1}) ∩ outside(e_i)."""
    pieces, rest = [], poly
    for i in range(len(hole)):
        a, b = hole[i], hole[(i + 1) % len(hole)]
        out = clip_half_plane(rest, a, b, keep_left=False)
        if len(out) >= 3 and area_centroid(out)[0] > _EPS_AREA:
            pieces.append(out)
        rest = clip_half_plane(rest, a, b, keep_left=True)
        if len(rest) < 3 or area_centroid(rest)[0] <= _EPS_AREA:
            return pieces
    return pieces  # what is left inside every edge is under the hole


def _separated(p: np.ndarray, q: np.ndarray) -> bool:
    """Do two convex counter-clockwise polygons overlap in no area? (Separating axis: all of one's vertices on
    or right of one of the other's edge lines.)"""
    for a, b in ((p, q), (q, p)):
        d = a[_next_index(len(a))] - a
        side = d[:, :1] * (b[None, :, 1] - a[:, None, 1]) - d[:, 1:] * (b[None, :, 0] - a[:, None, 0])
        if bool(np.any(np.all(side <= 0.0, axis=1))):
            return True
    return False


def _share_edge(p: np.ndarray, q: np.ndarray, tol: float = 1e-7) -> bool:
    """Do two convex pieces share a boundary segment of positive length?"""
    for i in range(len(p)):
        a, b = p[i], p[(i + 1) % len(p)]
        d = b - a
        L = math.hypot(*d)
        if L < tol:
            continue
        n = np.array([-d[1], d[0]]) / L
        for j in range(len(q)):
            c, e = q[j], q[(j + 1) % len(q)]
            if abs(float(np.dot(c - a, n))) > tol * max(1.0, L) or abs(float(np.dot(e - a, n))) > tol * max(1.0, L):
                continue
            t0, t1 = sorted((float(np.dot(c - a, d)) / L, float(np.dot(e - a, d)) / L))
            if min(L, t1) - max(0.0, t0) > tol:
                return True
    return False


def blobs_of(pieces: list[np.ndarray]) -> list[tuple[float, float, float]]:
    """Connected blobs of disjoint convex pieces: [(area, c_u, c_v)], largest first."""
    parent = list(range(len(pieces)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(len(pieces)):
        for j in range(i + 1, len(pieces)):
            if root(i) != root(j) and _share_edge(pieces[i], pieces[j]):
                parent[root(i)] = root(j)
    acc: dict[int, list[float]] = {}
    for i, p in enumerate(pieces):
        a, cu, cv = area_centroid(p)
        if a <= _EPS_AREA:
            continue
        s = acc.setdefault(root(i), [0.0, 0.0, 0.0])
        s[0] += a
        s[1] += a * cu
        s[2] += a * cv
    out = [(a, mu / a, mv / a) for a, mu, mv in acc.values()]
    return sorted(out, key=lambda b: -b[0])


@functools.lru_cache(maxsize=8)
def _hood_and_over(geom) -> tuple[np.ndarray, tuple]:
    """The renderer's hood face and every face it draws after it (the glass and the roof) stacked in one (N, 3)
    car-frame array (scene.car_faces), and each face's row span in it: one projection a call."""
    from flatservo_vision.scene import car_faces

    faces = [pts for _, pts in car_faces(geom)[3:]]
    ends = np.cumsum([len(f) for f in faces])
    return np.vstack(faces), tuple(zip(np.r_[0, ends[:-1]], ends))


# ---- the hood in the image ---------------------------------------------------------------------------------


def visible_blobs(camera, geom, occluders, quad_pose, car_pose, exact_uv=None) -> list[Blob]:
    """Connected visible parts of the car's hood seen from quad_pose = (x, y, z, psi), largest first
    (empty when none is left). exact_uv: the exact image of P (camera.project), returned unchanged as
    the centroid when nothing clips the hood."""
    from flatservo_vision.scene import car_to_world

    pts, spans = _hood_and_over(geom)
    all_uvz = camera.project_many(car_to_world(car_pose, pts), quad_pose)
    uvz = all_uvz[spans[0][0]:spans[0][1]]
    if not np.all(uvz[:, 2] > 1e-9):
        return []
    hood = ccw(uvz[:, :2])
    full = area_centroid(hood)[0]
    if full <= _EPS_AREA:
        return []
    lo_u, lo_v, hi_u, hi_v = -0.5, -0.5, camera.width - 0.5, camera.height - 0.5
    inside = bool(np.all((hood[:, 0] >= lo_u) & (hood[:, 0] <= hi_u) & (hood[:, 1] >= lo_v) & (hood[:, 1] <= hi_v)))
    holes = []
    for i0, i1 in spans[1:]:  # the glass and the roof, drawn over the hood (seen from far behind the car)
        fuvz = all_uvz[i0:i1]
        if np.all(fuvz[:, 2] > 1e-9):
            holes.append(ccw(fuvz[:, :2]))
    cam_z = quad_pose[2]
    for o in occluders or ():
        if not (geom.hood_height < o.height < cam_z):  # occlusion.hidden's rule
            continue
        holes.append(ccw(camera.project_many(o.corners(), quad_pose)[:, :2]))
    # the bounding boxes are enough to skip what is nowhere near the hood
    holes = [h for h in holes if not (h[:, 0].max() <= hood[:, 0].min() or h[:, 0].min() >= hood[:, 0].max()
                                       or h[:, 1].max() <= hood[:, 1].min() or h[:, 1].min() >= hood[:, 1].max())]
    if inside and exact_uv is not None and all(_separated(hood, h) for h in holes):  # nothing over it, at most touching
        return [Blob(float(exact_uv[0]), float(exact_uv[1]), full, full)]
    window = np.array([[lo_u, lo_v], [hi_u, lo_v], [hi_u, hi_v], [lo_u, hi_v]], float)  # counter-clockwise
    start = hood if inside else clip_convex(hood, window)
    if len(start) < 3:
        return []
    pieces = [start]
    for hole in holes:
        pieces = [q for p in pieces for q in subtract_convex(p, hole)]
        if not pieces:
            return []
    blobs = [Blob(cu, cv, a, full) for a, cu, cv in blobs_of(pieces)]
    if inside and exact_uv is not None and len(blobs) == 1 and blobs[0].area >= full * (1 - 1e-12):
        return [Blob(float(exact_uv[0]), float(exact_uv[1]), full, full)]  # holes that only touched it
    return blobs


def visible_fraction(blobs: list[Blob]) -> float:
    """Share of the whole hood in view, all blobs together."""
    return sum(b.area for b in blobs) / blobs[0].full_area if blobs else 0.0
