"""Metrics of a run, computed from its time series (the in-process SimLog or, later, a bag
converted to the same arrays). One implementation for simulate.py, run_graph.py and bag tools.
No ROS imports.
"""
from __future__ import annotations

import math

import numpy as np

from flatservo_common.world.geofence import MIN_ALTITUDE_M
from flatservo_control.modes import TILT_LIMIT_DEG, V_MAX_MPS
from flatservo_control.target_loss import SEARCHING, TRACKING

METRIC_KEYS = ("scenario", "controller", "duration_s", "frames", "fov_fraction", "pixel_rms_px",
               "pixel_max_px", "position_rms_m", "max_tilt_deg", "wall_s", "realtime_factor")
OCCLUSION_KEYS = ("occlusions", "occluded_s", "longest_occlusion_s", "lost_while_visible_s", "late_reacquisitions")
REACQUIRE_AFTER_OCCLUSION_S = 2.0
"""The issue's rule for occlusions: P re-acquired (the flight TRACKING) within this long after every occlusion ends."""
LOSS_KEYS = ("visible_fraction", "time_lost_s", "losses", "reacquire_s_max", "reacquired_all", "time_searching_s",
             "min_altitude_m", "max_altitude_m", "max_speed_mps")


TILT_MARGIN_DEG = 8.0
SPEED_MARGIN_MPS = 1.5
SAFETY_ENVELOPE = (  # (metric, "<=" | "<" | ">=", bound): docs/conventions.md, tests/test_safety_fuzz.py
    ("max_tilt_deg", "<=", TILT_LIMIT_DEG + TILT_MARGIN_DEG),
    ("rotor_saturation_fraction", "<", 0.01),
    ("min_altitude_m", ">=", MIN_ALTITUDE_M),
    ("max_speed_mps", "<=", V_MAX_MPS + SPEED_MARGIN_MPS),
)
"""The safety envelope: the reference's tilt limit + 8 deg (the controller's own correction and a
braking climb), rotor saturation < 1 % of the steps, altitude >= 2 m, horizontal speed <= the
reference's bound + 1.5 m/s (overshoot)."""


def safety_violations(metrics: dict) -> list[str]:
    """The SAFETY_ENVELOPE bounds a run's metrics break (a missing or NaN metric breaks its bound)."""
    out = []
    for key, op, bound in SAFETY_ENVELOPE:
        v = metrics.get(key)
        ok = v is not None and math.isfinite(v) and (v <= bound if op == "<=" else v < bound if op == "<" else v >= bound)
        if not ok:
            out.append(f"{key} {v!r} (must be {op} {bound:g})")
    return out


def success(metrics: dict) -> bool:
    """A run succeeded when P was never lost while it was not under an occluder, it was re-acquired within
    REACQUIRE_AFTER_OCCLUSION_S after every occlusion ended (occlusion_metrics), the quadrotor stayed in its safety
    envelope and no measurement came from a look-alike car (wrong_target_frames = 0). Without occluders (or
    without the metrics): P in the image on every frame (fov_fraction = 1), the same rule."""
    return not lost_view(metrics) and not safety_violations(metrics) and not metrics.get("wrong_target_frames")


def lost_view(metrics: dict) -> bool:
    """Did the run lose P by success's view rule: out of the image while not under an occluder, or not re-acquired
    within REACQUIRE_AFTER_OCCLUSION_S of an occlusion's end (occlusion_metrics); without those metrics (a row made
    before them), P out of the image on any frame (fov_fraction < 1)."""
    if metrics.get("lost_while_visible_s") is not None:
        return metrics["lost_while_visible_s"] != 0 or metrics.get("late_reacquisitions") != 0
    return metrics.get("fov_fraction") != 1.0


def strict_success(metrics: dict) -> bool:
    """The stricter rule the generated worlds were first reported with: P in the image on every frame, hidden
    under an occluder or not (fov_fraction = 1), envelope, no look-alike frame."""
    return (metrics.get("fov_fraction") == 1.0 and not safety_violations(metrics)
            and not metrics.get("wrong_target_frames"))


def occlusion_metrics(frames: dict, ticks: dict, meta: dict) -> dict:
    """The issue's success rule for occlusions, on the ground truth. A frame is *covered* when P is under an
    occluder (occlusion.covered: inside its rectangle, below its height -- wherever the camera is); an occlusion
    is a run of covered frames. While covered, P may leave the image (no camera sees through a bridge); every
    other frame, except the REACQUIRE_AFTER_OCCLUSION_S after an occlusion ends, is one where P must be in the
    image (lost_while_visible_s: their time with P out of it), and the flight must be TRACKING at some control
    step within REACQUIRE_AFTER_OCCLUSION_S of each occlusion's end that the run reaches (late_reacquisitions:
    those where it is not). Without occluders every frame is one where P must be in the image: the
    fov_fraction = 1 rule."""
    from flatservo_common.world.car_model import CarGeometry
    from flatservo_common.world.occlusion import Occluder, covered

    out = {k: None for k in OCCLUSION_KEYS}
    ft = np.asarray(frames["t"], float)
    if not ft.size or "car_x" not in frames:
        return out
    occluders = tuple(Occluder(*o[:6], kind=o[6]) for o in meta.get("occluders") or [])
    geom = CarGeometry()
    cov = np.array([bool(occluders) and covered(geom.hood_point((x, y, th)), occluders)
                    for x, y, th in zip(frames["car_x"], frames["car_y"], frames["car_theta"])], bool)
    in_view = np.asarray(frames["in_view"]) > 0.5
    period = float(np.median(np.diff(ft))) if ft.size > 1 else 0.0
    edges = np.diff(cov.astype(int))
    ends = ft[1:][edges == -1]
    grace = np.zeros(ft.size, bool)
    for e in ends:
        grace |= (ft >= e) & (ft < e + REACQUIRE_AFTER_OCCLUSION_S)
    due = ~cov & ~grace
    lengths = [len(r) for r in np.split(cov, np.flatnonzero(edges) + 1) if r.size and r[0]]
    late = 0
    tt, ts = np.asarray(ticks["t"], float), ticks.get("target_state")
    for e in ends:
        if e + REACQUIRE_AFTER_OCCLUSION_S > ft[-1]:
            continue  # the run ended first
        w = (tt >= e) & (tt <= e + REACQUIRE_AFTER_OCCLUSION_S)
        if ts is None or not np.any(np.asarray(ts)[w] == TRACKING):
            late += 1
    out.update(occlusions=len(lengths), occluded_s=float(cov.sum() * period),
               longest_occlusion_s=float(max(lengths, default=0) * period),
               lost_while_visible_s=float(np.count_nonzero(due & ~in_view) * period), late_reacquisitions=late)
    return out


IDENTITY_KEYS = ("wrong_target_frames", "id_switches", "time_on_wrong_target_s", "ambiguous_s", "lock_coasting_s")


def identity_metrics(frames: dict) -> dict:
    """Whose P the measurements were (look-alike traffic; docs/results.md 'Look-alike cars'), from the frames'
    ground truth: the target's image point (u, v) and every look-alike's (traffic_u, traffic_v; NaN off the
    image; a P hidden under an occluder counts: part of its hood may show). A measured frame is on the car whose
    true P is nearest the measured point.

    wrong_target_frames: measured frames on a look-alike; id_switches: changes of that car between consecutive
    measured frames; time_on_wrong_target_s: wrong frames times the frame period; ambiguous_s and
    lock_coasting_s: frames the identity lock held (two plausible candidates) or coasted (none in its gate)
    times the frame period. Without traffic all are zero."""
    from flatservo_vision.identity import AMBIGUOUS, COASTING, STATUS_CODES

    out = dict.fromkeys(IDENTITY_KEYS, 0)
    out.update(time_on_wrong_target_s=0.0, ambiguous_s=0.0, lock_coasting_s=0.0)
    ft = frames["t"]
    if ft.size < 2:
        return out
    period = float(np.median(np.diff(ft)))
    lock = frames.get("lock")
    if lock is not None and lock.size == ft.size:
        out["ambiguous_s"] = float(np.count_nonzero(lock == STATUS_CODES[AMBIGUOUS]) * period)
        out["lock_coasting_s"] = float(np.count_nonzero(lock == STATUS_CODES[COASTING]) * period)
    tu, tv = frames.get("traffic_u"), frames.get("traffic_v")
    if tu is None or tu.ndim != 2 or tu.shape[1] == 0 or tu.shape[0] != ft.size:
        return out
    um, vm = frames["u_meas"], frames["v_meas"]
    measured = np.isfinite(um) & np.isfinite(vm)
    d_target = np.hypot(um - frames["u"], vm - frames["v"])
    d_target = np.where(np.isfinite(d_target), d_target, np.inf)
    d_other = np.hypot(um[:, None] - tu, vm[:, None] - tv)
    d_other = np.where(np.isfinite(d_other), d_other, np.inf)
    nearest = np.argmin(d_other, axis=1)
    d_near = d_other[np.arange(ft.size), nearest]
    wrong = measured & (d_near < d_target)
    ids = np.where(wrong, nearest + 1, 0)[measured]
    out["wrong_target_frames"] = int(np.count_nonzero(wrong))
    out["id_switches"] = int(np.count_nonzero(np.diff(ids))) if ids.size > 1 else 0
    out["time_on_wrong_target_s"] = float(out["wrong_target_frames"] * period)
    return out


def loss_metrics(frames: dict, ticks: dict) -> dict:
    """Target-loss figures (flatservo_control.target_loss) from the per-step target_state and the
    frames' ground-truth visibility.

    A loss is a step out of TRACKING after the first acquisition; time_lost_s adds up the steps
    out of TRACKING after it. reacquire_s_max: per loss, time from the first delivered frame in which
    P is visible again (in the image, not occluded) to TRACKING again (a loss still open at the
    end counts up to the end, and reacquired_all is false). min/max altitude and the horizontal
    speed are over the whole run."""
    out = {k: None for k in LOSS_KEYS}
    st = ticks["state"]
    tt = ticks["t"]
    vis_f = frames.get("visible", frames["in_view"]) > 0.5
    out["visible_fraction"] = float(np.mean(vis_f)) if vis_f.size else math.nan
    out["min_altitude_m"] = float(np.min(st[:, 2])) if tt.size else math.nan
    out["max_altitude_m"] = float(np.max(st[:, 2])) if tt.size else math.nan
    out["max_speed_mps"] = float(np.max(np.hypot(st[:, 6], st[:, 7]))) if tt.size else math.nan
    ts = ticks.get("target_state")
    if ts is None or not len(ts):
        return out
    ts = np.asarray(ts)
    trk = ts == TRACKING
    if not np.any(trk):
        out.update(time_lost_s=float(tt[-1] - tt[0]), losses=0, reacquire_s_max=None, reacquired_all=False,
                   time_searching_s=float(np.count_nonzero(ts == SEARCHING) * (tt[1] - tt[0]) if tt.size > 1 else 0.0))
        return out
    first = int(np.argmax(trk))
    dt = float(np.median(np.diff(tt))) if tt.size > 1 else 0.0
    after = ts[first:]
    out["time_lost_s"] = float(np.count_nonzero(after != TRACKING) * dt)
    out["time_searching_s"] = float(np.count_nonzero(after == SEARCHING) * dt)
    # episodes [start, end) out of tracking
    t_after = tt[first:]
    d = np.diff((after != TRACKING).astype(int))
    starts = list(t_after[1:][d == 1])
    ends = list(t_after[1:][d == -1])
    out["losses"] = len(starts)
    reacq, closed = [], True
    ft = frames["t"]
    for i, a in enumerate(starts):
        b = ends[i] if i < len(ends) else None
        if b is None:
            closed = False
            b = float(tt[-1])
        seen = ft[(ft >= a) & (ft <= b) & vis_f]
        if seen.size:
            reacq.append(b - float(seen[0]))
    out["reacquire_s_max"] = float(max(reacq)) if reacq else None  # None: no loss, or P never visible again
    out["reacquired_all"] = closed
    return out


def _rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a * a))) if a.size else math.nan


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def car_camera_pose(ticks: dict, meta: dict):
    """Per tick, the camera pose (x, y, heading) that puts P at the desired image point when the
    camera is aligned with the car: the car's (x_v, y_v) moved along theta_v by L_P - x* Z (zero at
    the nominal altitude, see docs/conventions.md)."""
    car = ticks["car"]
    depth = ticks["ref_z"][:, 0] - meta["hood_height_m"]
    x_star = (meta["desired_px"][0] - meta["camera"]["k"][2]) / meta["camera"]["k"][0]
    lead = meta["hood_offset_m"] - x_star * depth
    return car[:, 0] + lead * np.cos(car[:, 2]), car[:, 1] + lead * np.sin(car[:, 2]), car[:, 2]


def evaluation_start(meta: dict, last_frame_t: float) -> tuple[float, str | None]:
    """Start of the metrics window, and a one-line note when it had to be moved: the scenario's
    window (eval_start_s: settle_s after the car starts) holds no frame in a short run -> from the car's
    start (motion_start_s); no frame after the car started either -> the whole run (hover only)."""
    t0 = float(meta["eval_start_s"])
    if last_frame_t >= t0:
        return t0, None
    dur = float(meta["duration_s"])
    m0 = meta.get("motion_start_s")
    if m0 is not None and last_frame_t >= float(m0):
        return float(m0), (f"the run ({dur:g} s) ends before the scenario's evaluation window (from t = {t0:g} s, "
                           f"after the car has settled): evaluated from the car's start, t = {float(m0):g} s")
    start = f" (the car starts at t = {float(m0):g} s)" if m0 is not None else ""
    return 0.0, f"no frames after the car started{start}: evaluated over the whole {dur:g} s run (hover only)"


def evaluate(frames: dict, ticks: dict, meta: dict) -> dict:
    """Summary metrics (the JSON keys of METRIC_KEYS plus extras).

    Window for pixel/position errors: t >= meta['eval_start_s'] (20 s after the car starts), or what
    a shorter run has (evaluation_start; the reason in eval_window_note).
    pixel error: Euclidean distance of P's image to the desired point, over the frames in which P is
    visible (in the image and not hidden by an occluder; dropped frames are not frames).
    position error: quadrotor (x, y) vs the reference it tracks (x_d, y_d).
    max tilt: over the whole run, acos(cos(theta) cos(phi)).
    """
    ft = frames["t"]
    in_view = frames["in_view"] > 0.5
    visible = frames.get("visible", frames["in_view"]) > 0.5
    u_star, v_star = meta["desired_px"]
    t0, window_note = evaluation_start(meta, float(ft[-1]) if ft.size else 0.0)
    win_f = ft >= t0
    sel = win_f & visible
    err = np.hypot(frames["u"][sel] - u_star, frames["v"][sel] - v_star)
    tt = ticks["t"]
    st = ticks["state"]
    win_t = tt >= t0
    pos_err = np.hypot(st[win_t, 0] - ticks["ref_x"][win_t, 0], st[win_t, 1] - ticks["ref_y"][win_t, 0])
    tilt = np.degrees(np.arccos(np.clip(np.cos(st[:, 3]) * np.cos(st[:, 4]), -1, 1)))
    out = {
        "scenario": meta["scenario"],
        "controller": meta["controller"],
        "duration_s": float(meta["duration_s"]),
        "frames": int(ft.size),
        "fov_fraction": float(np.mean(in_view)) if ft.size else math.nan,
        "pixel_rms_px": _rms(err),
        "pixel_max_px": float(np.max(err)) if err.size else math.nan,
        "position_rms_m": _rms(pos_err),
        "max_tilt_deg": float(np.max(tilt)) if tilt.size else math.nan,
        "wall_s": float(meta.get("wall_s", math.nan)),
    }
    out["realtime_factor"] = out["duration_s"] / out["wall_s"] if out["wall_s"] > 0 else math.nan
    # ---- extras ----------------------------------------------------------------------------
    out["eval_window_s"] = [float(t0), float(meta["duration_s"])]
    out["eval_window_note"] = window_note
    out["frames_in_window"] = int(np.count_nonzero(win_f))
    out["first_frame_out_of_view_s"] = float(ft[~in_view][0]) if np.any(~in_view) else None
    # generated trajectory and quadrotor vs the car
    cx, cy, cth = car_camera_pose(ticks, meta)
    gen = ticks["gen"]
    out["generated_vs_car_rms_m"] = _rms(np.hypot(cx - gen[:, 0], cy - gen[:, 1])[win_t])
    out["generated_heading_error_rms_deg"] = float(np.degrees(_rms(_wrap(gen[win_t, 2] - cth[win_t]))))
    out["quad_vs_car_rms_m"] = _rms(np.hypot(cx - st[:, 0], cy - st[:, 1])[win_t])
    out["altitude_rms_m"] = _rms((st[:, 2] - ticks["ref_z"][:, 0])[win_t])
    if "u_meas" in frames:  # measured (detected) vs true image point, over frames where both exist
        de = np.hypot(frames["u_meas"] - frames["u"], frames["v_meas"] - frames["v"])
        de = de[np.isfinite(de)]
        out["measurement_error_rms_px"] = _rms(de)
        out["frames_without_measurement"] = int(np.count_nonzero(~np.isfinite(frames["u_meas"])))
    out.update(loss_metrics(frames, ticks))
    out.update(occlusion_metrics(frames, ticks, meta))
    if meta.get("traffic"):  # look-alike cars: whose P the measurements were
        out.update(identity_metrics(frames))
    for k in ("rotor_saturation_fraction", "frames_rejected_by_generator", "rejections", "eq14_guard_hits",
              "reference_limited_steps"):
        if k in meta:
            out[k] = meta[k]
    return out


def closest_approach(tracks: dict) -> tuple[float, float, tuple]:
    """Several vehicles' flights {name: (t [s], states [x, y, z, ...] per step)} on one time grid ->
    (the smallest distance between two quadrotors [m], its time [s], the pair). Steps in common only."""
    names = sorted(tracks)
    best = (math.inf, math.nan, ())
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ta, sa = tracks[a]
            tb, sb = tracks[b]
            n = min(len(ta), len(tb))
            if n == 0:
                continue
            pa, pb = np.asarray(sa, float)[:n, :3], np.asarray(sb, float)[:n, :3]
            d = np.linalg.norm(pa - pb, axis=1)
            k = int(np.argmin(d))
            if d[k] < best[0]:
                best = (float(d[k]), float(np.asarray(ta)[k]), (a, b))
    return best
