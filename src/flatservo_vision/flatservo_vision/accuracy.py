"""Detector accuracy against the exact projection of P over random views. No ROS imports.
Shared by tests/test_vision.py and `scripts/bench.py vision`."""
from __future__ import annotations

import math
import time

import numpy as np

from .detector import VISIBLE, HoodDetector
from .scene import SceneRenderer


def random_views(renderer: SceneRenderer, n: int, seed: int, margin: float = 1.0):
    """n random (camera pose, car pose, P) with the hood fully inside the frame and unoccluded.

    Car anywhere within +-80 m, any heading; camera within +-2.5 m of P horizontally, 3.5-8 m
    high, any yaw."""
    cam, car = renderer.camera, renderer.car
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        th = rng.uniform(-math.pi, math.pi)
        cp = (rng.uniform(-80, 80), rng.uniform(-80, 80), th)
        P = car.hood_point(cp)
        pose = (P[0] + rng.uniform(-2.5, 2.5), P[1] + rng.uniform(-2.5, 2.5), rng.uniform(3.5, 8.0), rng.uniform(-math.pi, math.pi))
        poly = renderer.hood_polygon_px(pose, cp)
        if (poly.min(axis=0) < margin).any() or poly[:, 0].max() > cam.width - 1 - margin \
                or poly[:, 1].max() > cam.height - 1 - margin or renderer.hood_occluded(pose, cp):
            continue
        out.append((pose, cp, P))
    return out


def measure(renderer: SceneRenderer, detector: HoodDetector, n: int, seed: int) -> dict:
    """Render + detect n random views; errors [px] and per-frame timings [ms]."""
    errs, t_render, t_detect, statuses = [], [], [], {}
    for pose, cp, P in random_views(renderer, n, seed):
        t0 = time.perf_counter()
        img = renderer.render(pose, cp)
        t1 = time.perf_counter()
        d = detector.detect(img, renderer.p.encoding)
        t2 = time.perf_counter()
        t_render.append(1e3 * (t1 - t0))
        t_detect.append(1e3 * (t2 - t1))
        statuses[d.status] = statuses.get(d.status, 0) + 1
        u, v, _ = renderer.camera.project(P, pose)
        errs.append(math.hypot(d.u - u, d.v - v) if d.visible else math.inf)
    e = np.array(errs)
    return {"n": int(e.size), "median_px": float(np.median(e)), "max_px": float(np.max(e)),
            "p99_px": float(np.percentile(e, 99)), "render_ms_median": float(np.median(t_render)),
            "detect_ms_median": float(np.median(t_detect)), "all_visible": statuses.get(VISIBLE, 0) == e.size,
            "statuses": statuses}


def measure_compressed(renderer: SceneRenderer, detector: HoodDetector, n: int, seed: int, kind: str = "jpeg",
                       quality: int = 90) -> dict:
    """As measure(), through the compressed image stream: render, encode (encodings.encode_compressed, as
    the camera node), decode (as the detector node), detect. Errors [px] against the exact projection,
    encode / decode timings [ms] and payload bytes per frame."""
    from .encodings import decode_compressed, encode_compressed

    errs, t_enc, t_dec, sizes = [], [], [], []
    for pose, cp, P in random_views(renderer, n, seed):
        img = renderer.render(pose, cp)
        t0 = time.perf_counter()
        fmt, payload = encode_compressed(img, renderer.p.encoding, kind, quality)
        t1 = time.perf_counter()
        back, enc = decode_compressed(fmt, payload)
        t2 = time.perf_counter()
        d = detector.detect(back, enc)
        t_enc.append(1e3 * (t1 - t0))
        t_dec.append(1e3 * (t2 - t1))
        sizes.append(len(payload))
        u, v, _ = renderer.camera.project(P, pose)
        errs.append(math.hypot(d.u - u, d.v - v) if d.visible else math.inf)
    e = np.array(errs)
    return {"n": int(e.size), "median_px": float(np.median(e)), "max_px": float(np.max(e)),
            "encode_ms_median": float(np.median(t_enc)), "decode_ms_median": float(np.median(t_dec)),
            "bytes_median": int(np.median(sizes)), "bytes_max": int(np.max(sizes)),
            "raw_bytes": int(img.nbytes)}
