"""In-process closed loop on the core library (no middleware, no ROS imports).

Time runs on an integer tick grid at the plant rate (default 1 kHz). The generator and the
controller run every plant_rate / control_rate ticks with a zero-order hold on the command. The
camera samples at `camera_rate` on the control grid, with the graph's timegrid.FrameSchedule (frame k
at the first control step at or after k / camera_rate), so the in-process loop and the lockstep
node graph see the same frames. A frame's
measurement reaches the generator `latency_steps` control periods after its stamp (the first control
step t_k >= t_f + latency_steps / control_rate), the same fixed latency as the lockstep node graph.

paper-4.1 style (model: kinematic): no quadrotor; the camera is at the generated pose
(x_r, y_r, z_d, psi_r) at every instant, as in Sec. 4.1. Ticks are the control ticks.
paper-4.2 style (model: dynamic): the full eq. 1-2 plant with rotor limits and wind.
"""
from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from flatservo_common.run_meta import run_metadata
from flatservo_common.timegrid import LATENCY_STEPS, FrameSchedule, Latency, step_stamp_ns
from flatservo_common.world.car_model import CarGeometry
from flatservo_common.world.occlusion import hidden
from flatservo_common.world.scenario import Scenario
from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_common.world.wind import Wind
from flatservo_control.generator import make_generator
from flatservo_control.modes import ModeConfig, mode_config
from flatservo_vision.camera import PinholeCamera
from flatservo_vision.identity import SINGLE, STATUS_CODES, Candidate, LockParams, make_selector

from .car import Car
from .quadrotor import Quadrotor
from .visible_part import MIN_AREA_PX, visible_blobs, visible_fraction


@dataclass
class SimConfig:
    mode: object = "improved"  # a mode name ("paper", "improved") or a ModeConfig (ablations)
    plant_rate: int = 1000
    control_rate: int = 200
    camera_rate: float = 30.0
    seed: int = 0
    latency_steps: int | None = None  # image-pipeline latency [control steps]; None: the scenario's
    #                                   camera.latency_s, else timegrid.LATENCY_STEPS (as the graph)
    duration: float | None = None  # None: the scenario's
    camera: PinholeCamera = field(default_factory=PinholeCamera)
    quad: QuadrotorParams = field(default_factory=QuadrotorParams)
    car: CarGeometry = field(default_factory=CarGeometry)
    point_noise_px: float = 0.0  # projection only: Gaussian noise [px, 1 sigma] on the measured image point (seeded by seed)
    measure_fn: object = None  # optional (t, quad_pose, car_pose) -> measured (u, v) or (u, v, area), NaN if not found;
    #                            default: the exact projection of P (projection only)
    identity: str = "lock"  # how the target's blob is chosen among the hood blobs, look-alikes or not
    #                         (flatservo_vision.identity.DETECTOR_MODES; "single": the one-car detector, no selector)
    meas_sigma_px: float | None = None  # the detections' nominal noise for the improved estimator; None: exact
    #                                     projections (modes.MEAS_SIGMA_PX), with measure_fn the hood detector's

    def __post_init__(self):
        if self.plant_rate <= 0 or self.control_rate <= 0 or self.camera_rate <= 0:
            raise ValueError("rates must be positive")
        if not (math.isfinite(self.point_noise_px) and self.point_noise_px >= 0):
            raise ValueError(f"point_noise_px must be >= 0, got {self.point_noise_px}")
        if self.latency_steps is not None and self.latency_steps < 0:
            raise ValueError(f"latency_steps must be >= 0, got {self.latency_steps}")
        if self.control_rate < 200:
            raise ValueError(f"control_rate must be >= 200 Hz, got {self.control_rate}")
        if self.plant_rate % self.control_rate:
            raise ValueError(f"plant_rate ({self.plant_rate}) must be a multiple of control_rate ({self.control_rate})")


@dataclass
class SimLog:
    """Time series of one run. Frames: one row per camera frame. Ticks: one per control step."""

    frames: dict
    ticks: dict
    meta: dict


def frame_visibility(camera: PinholeCamera, geom: CarGeometry, occluders, quad_pose, car_pose):
    """Ground truth of one frame: (u, v, depth, in_image, visible) of P; visible = in the image and
    not hidden by an occluder (occlusion.hidden). u, v are NaN off the image. Shared with bag_eval."""
    point = geom.hood_point(car_pose)
    u, v, depth = camera.project(point, quad_pose)
    seen = camera.in_image(u, v)
    if not seen:
        u = v = math.nan
    vis = seen and not (occluders and hidden(quad_pose[:3], point, occluders))
    return u, v, depth, seen, vis


def projected_candidate(camera: PinholeCamera, geom: CarGeometry, area_m2: float, u: float, v: float, depth: float,
                        fraction: float = 1.0):
    """The projection-only model's blob of a car's hood seen at (u, v) from `depth` [m]: the hood's image
    under the gimbal's similarity (area area_m2 (f/Z)^2, length and width the hood's times f/Z), times the visible
    `fraction` of it (visible_part) for the area, as identity.Candidate."""
    k = math.sqrt(camera.fx * camera.fy) / depth
    a, b = geom.hood_end - geom.hood_start, geom.hood_width
    full = area_m2 * k * k
    return Candidate(u, v, full if fraction >= 1.0 else full * fraction, max(a, b) * k, min(a, b) * k)


def detected_blobs(camera: PinholeCamera, geom: CarGeometry, occluders, quad_pose, car_pose, u: float, v: float) -> list:
    """The projection-only model's detections of one car's hood: its visible parts (visible_part.visible_blobs) of
    at least the detector's smallest blob (visible_part.MIN_AREA_PX), largest first; (u, v) the exact image of P
    (NaN off the image), kept as the centroid when nothing clips the hood."""
    return [b for b in visible_blobs(camera, geom, occluders, quad_pose, car_pose, exact_uv=(u, v)) if b.area >= MIN_AREA_PX]


class _Recorder:
    def __init__(self):
        self.frames = {k: [] for k in ("t", "u", "v", "depth", "in_view", "visible", "u_meas", "v_meas", "area", "car_x",
                                       "car_y", "car_theta", "lock", "traffic_u", "traffic_v", "fraction")}
        self.ticks = {k: [] for k in ("t", "state", "ref_x", "ref_y", "ref_z", "ref_psi", "gen", "u_cmd",
                                      "u_applied", "car", "target_state", "target_sigma")}

    def arrays(self):
        return ({k: np.asarray(v, dtype=float) for k, v in self.frames.items()},
                {k: np.asarray(v, dtype=float) for k, v in self.ticks.items()})


def run(scenario: Scenario, cfg: SimConfig | None = None, progress=None) -> SimLog:
    cfg = cfg or SimConfig()
    mode = cfg.mode if isinstance(cfg.mode, ModeConfig) else mode_config(cfg.mode)
    duration = scenario.duration if cfg.duration is None else float(cfg.duration)
    if not duration > 0:
        raise ValueError(f"duration must be > 0, got {duration}")
    cam, geom = cfg.camera, cfg.car
    kinematic = scenario.model == "kinematic"
    tick_rate = cfg.control_rate if kinematic else cfg.plant_rate
    dt = 1.0 / tick_rate
    ctrl_every = 1 if kinematic else cfg.plant_rate // cfg.control_rate
    dt_c = ctrl_every * dt
    n_ticks = int(round(duration * tick_rate))

    x0, y0, z0, psi0 = scenario.quad_initial
    car = Car(scenario.wheels, geom, pose=scenario.car_initial)
    traffic = [Car(tc.wheels, geom, pose=tc.initial) for tc in scenario.traffic]  # look-alikes (scenario.TrafficCar)
    latency_steps = scenario.latency_steps(cfg.control_rate, LATENCY_STEPS) if cfg.latency_steps is None else cfg.latency_steps
    latency = Latency(latency_steps, cfg.control_rate)  # the graph's rule (timegrid): frame t_f for step t_k >= t_f + latency
    sigma = cfg.meas_sigma_px
    if sigma is None and cfg.measure_fn is not None:  # the renderer + hood detector (or another detector)
        from flatservo_control.modes import DETECTOR_SIGMA_PX

        sigma = DETECTOR_SIGMA_PX
    loop2 = make_generator(cam, mode, (x0, y0, psi0), geom.hood_height, kinematic, meas_sigma_px=sigma,
                           latency_s=latency.seconds, hood_area=scenario.target.area_m2(geom))
    gen = loop2.ibvs
    quad = Quadrotor(cfg.quad)
    quad.state = [x0, y0, z0, 0.0, 0.0, psi0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    ctrl = mode.controller(u1_max=cfg.quad.u1_max, g=cfg.quad.g, vehicle=cfg.quad)
    wind = Wind(scenario.wind, seed=cfg.seed)
    windy = wind.active and not kinematic
    rec = _Recorder()
    fr, tk = rec.frames, rec.ticks
    alt = scenario.altitude
    u_cmd = (cfg.quad.g, 0.0, 0.0, 0.0)
    schedule = FrameSchedule(cfg.camera_rate)
    faults = scenario.camera_faults
    noise_rng = np.random.default_rng([cfg.seed, 0x9E3779B9]) if cfg.point_noise_px > 0 else None  # own stream (not the gusts')
    # look-alikes and the hood target: every visible car's blob is a candidate, the identity lock picks one (the
    # detector node's flatservo_vision.identity.TargetLock); a marker target is told by its tag id
    lock = None
    if cfg.measure_fn is None and scenario.target.kind == "hood" and cfg.identity != SINGLE:
        # the lock's measurement model is the measurement's noise: a gate drawn for 0.5 px refuses 2 px noisy points
        lock = make_selector(cfg.identity, LockParams(meas_sigma_px=max(LockParams.meas_sigma_px, cfg.point_noise_px)))
    area_m2 = scenario.target.area_m2(geom)
    hood_target = scenario.target.kind == "hood"
    measurements = deque()  # (stamp t_f [ns], t_f, u, v, pose at t_f, area)
    wall0 = time.perf_counter()

    def noisy(u_px, v_px):
        """The point with the configured point noise (its own stream, one draw of two a point), or as it is."""
        if noise_rng is None:
            return u_px, v_px
        du, dv = noise_rng.normal(0.0, cfg.point_noise_px, 2)
        return u_px + du, v_px + dv

    def camera_pose():
        if kinematic:
            return gen.x, gen.y, alt.value(t) + loop2.climb.s[0], gen.psi
        return quad.pose

    n = 0
    while True:
        t = n * dt
        # ---- camera frame (on the control grid, as the graph's camera) -------------------
        if (n % ctrl_every == 0 and schedule.due(t_ns := step_stamp_ns(n // ctrl_every, cfg.control_rate))
                and not faults.dropped(t_ns)):  # a dropped frame is never seen (as the camera node)
            car.advance_to(t)
            poses = [c.advance_to(t) for c in traffic]
            pose = camera_pose()
            u, v, depth, seen, vis = frame_visibility(cam, geom, scenario.occluders, pose, car.pose)  # ground truth
            others = [frame_visibility(cam, geom, scenario.occluders, pose, cp) for cp in poses]
            area, code, fraction = math.nan, 0, (1.0 if vis else 0.0)
            if cfg.measure_fn is None:
                # what the detector would see: the largest visible part of the hood (visible_part), P's exact image
                # when nothing clips the hood; a marker target is its point, seen or not
                blobs = detected_blobs(cam, geom, scenario.occluders, pose, car.pose, u, v) if hood_target else None
                if blobs is not None:
                    fraction = visible_fraction(blobs)
                found = bool(blobs) if blobs is not None else vis
                um, vm = ((blobs[0].u, blobs[0].v) if blobs else (u, v)) if found else (math.nan, math.nan)
                if blobs:  # the blob's area, as the detector's (the estimator refuses a partial one: ibvs min_area_ratio)
                    area = blobs[0].area
                if found:
                    um, vm = noisy(um, vm)
                if lock is not None:  # the target first, then the look-alikes: each visible blob a candidate
                    cands = [projected_candidate(cam, geom, area_m2, um, vm, depth, blobs[0].fraction)] if found else []
                    if found:  # the target's other blobs (an occluder cut its hood in two), as hood_candidates sees them
                        cands += [projected_candidate(cam, geom, area_m2, *noisy(b.u, b.v), depth, b.fraction)
                                  for b in blobs[1:]]
                    for cp, (ou, ov, od, _, _) in zip(poses, others):
                        cands += [projected_candidate(cam, geom, area_m2, *noisy(b.u, b.v), od, b.fraction)
                                  for b in detected_blobs(cam, geom, scenario.occluders, pose, cp, ou, ov)]
                    sel = lock.select(t, cands, gen.desired_px)
                    code = STATUS_CODES[sel.status]
                    um, vm = (cands[sel.index].u, cands[sel.index].v) if sel.index is not None else (math.nan, math.nan)
                    area = cands[sel.index].area if sel.index is not None else math.nan
            else:
                um, vm, *rest = cfg.measure_fn(t, pose, car.pose, poses) if traffic else cfg.measure_fn(t, pose, car.pose)
                area = rest[0] if rest else math.nan
                code = int(rest[1]) if len(rest) > 1 else 0
            fr["lock"].append(code)
            fr["traffic_u"].append([o[0] for o in others])  # in the image (NaN off it), hidden or not, as u, v
            fr["traffic_v"].append([o[1] for o in others])
            fr["t"].append(t); fr["u"].append(u); fr["v"].append(v)
            fr["depth"].append(depth); fr["in_view"].append(1.0 if seen else 0.0); fr["visible"].append(1.0 if vis else 0.0)
            fr["u_meas"].append(um); fr["v_meas"].append(vm); fr["fraction"].append(fraction)
            fr["car_x"].append(car.pose[0]); fr["car_y"].append(car.pose[1]); fr["car_theta"].append(car.pose[2])
            fr["area"].append(area)
            measurements.append((t_ns, t, um, vm, pose, area))
        if n >= n_ticks:
            break
        # ---- generator + controller ---------------------------------------------------
        if n % ctrl_every == 0:
            t_k = step_stamp_ns(n // ctrl_every, cfg.control_rate)
            while measurements and latency.usable(measurements[0][0], t_k):  # frames old enough (fixed latency)
                loop2.measure(*measurements.popleft()[1:])
            zd = alt.derivatives(t, 4)
            ref, out = loop2.step(t, dt_c, zd)
            rx, ry, rpsi = ref.x, ref.y, ref.psi
            if kinematic:
                state = [out.x, out.y, ref.z[0], 0.0, 0.0, out.psi, out.x_dot, out.y_dot, ref.z[1], 0.0, 0.0, out.psi_dot]
                u_applied = u_cmd = (0.0, 0.0, 0.0, 0.0)
            else:
                state = quad.state
                u_cmd = ctrl.compute(state, ref, dt_c)
                u_applied = quad.realisable(u_cmd)[0]  # what the rotors will produce (logged)
            car.advance_to(t)
            tk["t"].append(t); tk["state"].append(list(state)); tk["ref_x"].append(rx); tk["ref_y"].append(ry)
            tk["ref_z"].append(ref.z); tk["ref_psi"].append(rpsi)
            tk["target_state"].append(out.target_state); tk["target_sigma"].append(out.target_sigma)
            tk["gen"].append((out.x, out.y, out.psi, out.v_r, out.omega_r, out.x_m, out.y_m))
            tk["u_cmd"].append(u_cmd); tk["u_applied"].append(u_applied); tk["car"].append(car.pose)
            if progress is not None and n % (ctrl_every * 200) == 0:
                progress(t, duration)
        # ---- plant ---------------------------------------------------------------------
        if kinematic:
            n += 1
        else:  # integrate up to the next event (control step or the end) in one compiled call
            nxt = min((n // ctrl_every + 1) * ctrl_every, n_ticks)
            k = max(1, nxt - n)
            if windy:  # the gusts advance and the drag is taken on the velocity at every RK4 step, inside the kernel
                quad.step_wind(u_cmd, dt, wind, steps=k)
            else:
                quad.step(u_cmd, dt, steps=k)
            n += k
    wall = time.perf_counter() - wall0
    frames, ticks = rec.arrays()
    meta = run_metadata(
        scenario, mode.name, duration, cam, gen.desired_px, geom, latency_steps, cfg.seed,
        wall_s=wall, rotor_saturation_fraction=quad.sat.fraction if not kinematic else 0.0,
        frames_rejected_by_generator=gen.rejected, rejections=dict(gen.rejections),
        tracker_counts=dict(gen.tracker.counts), eq14_guard_hits=gen.guard_hits,
        target_transitions=[[round(a, 6), b, c] for a, b, c in gen.tracker.transitions],
        lock_counts=dict(lk.counts) if (lk := lock or getattr(cfg.measure_fn, "lock", None)) is not None else None,
        reference_limited_steps=loop2.smoother.limited_steps,
        rates_hz={"plant": cfg.plant_rate if not kinematic else None, "control": cfg.control_rate, "camera": cfg.camera_rate},
        wind_mean_mps=list(scenario.wind.mean), wind_gusts=scenario.wind.gusts)
    return SimLog(frames, ticks, meta)

