"""Is a world plausible, and can the quadrotor follow its car? Decided from the world alone. No ROS.

The checks a scenario file (hand-written or generated: generate.py) must pass to be a world a user could
meet, and the reachability rule: a world whose car the airframe cannot physically follow inside its
envelope is not a test of the controller but of physics, so the generator never writes one. Every rule
reads the scenario only (the cars' wheel profiles integrated by car_motion.Car, the occluders, the
altitude profile, the wind) -- never how a flight in it went.

Plausible (`plausibility_problems`), each car (the target and every look-alike), sampled every SAMPLE_S:
- speed 0 <= v <= CarLimits.v_max (no reversing), |dv/dt| <= a_max (longitudinal; a hard brake is
  allowed up to brake_max), |d^2v/dt^2| <= jerk_max (on a 0.2 s window: the tables are interpolated
  linearly, so their jerk is a series of steps), lateral acceleration |v omega| <= lat_max (0.5 g), yaw rate
  |omega| <= v / turn_radius_min + OMEGA_SLACK (a car cannot turn on the spot: 5 m turning radius) and
  |d omega/dt| <= yaw_acc_max;
- no two car bodies (CarGeometry's 4.2 m x 1.8 m rectangle) ever overlap (separating axes);
- every occluder at least OCCLUDER_ROOF_CLEARANCE_M above the cars' roofs (a bridge or gantry a car drives
  under; a tree row's crowns) and OCCLUDER_QUAD_CLEARANCE_M under the lowest altitude setpoint (the
  quadrotor flies over them: nothing collides in the simulation, so a world where it would is refused);
- at the start (until ACQUIRE_S after the car first moves) P is under no occluder and every look-alike is at
  least ACQUIRE_SEPARATION_M from the target: which car is the target is defined by the first image.

Reachable (`reachability_problems`), the rule: at every sample, the horizontal acceleration of P (the hood
centre the image point is: a_long, v omega, and the L_P omega_dot and L_P omega^2 terms of a point ahead of
the axle) plus the drag the airframe must hold against (wind.py's quadratic drag at |v_P| + |mean wind| +
2 sigma_h of gusts, on the airframe's mass) is at most `margin` (1.0) of a_max = g tan(tilt_limit) with the
improved reference's tilt limit (33 deg: 6.37 m/s^2); the speed of P is at most v_max; the heading's
acceleration (omega_dot) at most the reference's yaw-acceleration bound. The rule is conservative: the
camera's field of view forgives a lag, and the library's hand-written lane-change, slalom and u-turns ask
P for 5.8-7.3 m/s^2 for a moment and are followed -- a generated world never asks that.
AirframeLimits' defaults are the improved controller's (flatservo_control.modes: REF_TILT_DEG,
V_MAX_MPS, PSI_DD_MAX) and the airframe's (vehicle.QuadrotorParams.mass, wind.WindParams.cda);
tests/test_worlds.py checks they agree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .car_model import CarGeometry
from .car_motion import Car
from .geofence import profile_extremes
from .vehicle import G

SAMPLE_S = 0.05
"""The checks' sampling period [s] (the tables' rows are 0.1 s apart)."""
INTEGRATION_S = 0.02
"""car_motion.Car's RK4 step for the checks (the plant's is 5 ms: on 0.1 s tables the poses agree to 1 mm)."""
JERK_WINDOW_S = 0.2
OMEGA_SLACK = 0.02
"""rad/s allowed over v / turn_radius_min (the tables' linear interpolation of v and omega)."""
OCCLUDER_ROOF_CLEARANCE_M = 2.0
OCCLUDER_QUAD_CLEARANCE_M = 1.5
ACQUIRE_S = 2.0
ACQUIRE_SEPARATION_M = 8.0


@dataclass(frozen=True)
class CarLimits:
    """What a road car does (plausibility): speeds [m/s], accelerations [m/s^2], jerk [m/s^3], turning."""

    v_max: float = 10.0
    a_max: float = 4.0          # launch and ordinary braking
    brake_max: float = 8.0      # a hard brake (about 0.8 g, dry asphalt)
    jerk_max: float = 20.0
    lat_max: float = 0.5 * G    # 0.5 g
    turn_radius_min: float = 5.0
    yaw_acc_max: float = 1.5    # rad/s^2


@dataclass(frozen=True)
class AirframeLimits:
    """What the quadrotor can follow (the reachability rule, module docstring)."""

    tilt_limit_deg: float = 33.0   # flatservo_control.modes.REF_TILT_DEG
    v_max: float = 12.0            # flatservo_control.modes.V_MAX_MPS
    yaw_acc_max: float = 2.0       # flatservo_control.modes.PSI_DD_MAX
    mass: float = 1.5              # vehicle.QuadrotorParams.mass
    cda: float = 0.05              # wind.WindParams.cda [m^2]
    rho: float = 1.225
    margin: float = 1.0

    @property
    def a_max(self) -> float:
        return G * math.tan(math.radians(self.tilt_limit_deg))

    def drag_acc(self, v_rel: float) -> float:
        """wind.py's drag at relative air speed v_rel [m/s], over the mass [m/s^2]."""
        return 0.5 * self.rho * self.cda * v_rel * v_rel / self.mass


def car_track(wheels, pose0, duration: float, dt: float = SAMPLE_S, geom: CarGeometry | None = None) -> dict:
    """A car's motion sampled every dt on [0, duration]: t, x, y, theta, v, omega (eq. 36 integrated by car_motion.Car)."""
    car = Car(wheels, geom or CarGeometry(), pose=tuple(pose0), dt=INTEGRATION_S)
    t = np.arange(0.0, duration + 1e-9, dt)
    pose = np.array([car.advance_to(float(x)) for x in t])
    vw = np.array([car.velocities(float(x)) for x in t])
    return {"t": t, "x": pose[:, 0], "y": pose[:, 1], "theta": pose[:, 2], "v": vw[:, 0], "omega": vw[:, 1]}


def _deriv(a: np.ndarray, dt: float) -> np.ndarray:
    return np.gradient(a, dt) if a.size > 1 else np.zeros_like(a)


def motion_figures(track: dict, geom: CarGeometry | None = None) -> dict:
    """The extremes of one car's motion: v_min, v_max, accel, brake (max deceleration), jerk (0.2 s window),
    lat (|v omega|), omega_excess (|omega| - v / R_min, with R_min from CarLimits at the call site: here |omega|
    and v are returned as arrays), yaw_acc, and P's speed and horizontal acceleration (the hood centre)."""
    geom = geom or CarGeometry()
    t, v, w, th = track["t"], track["v"], track["omega"], track["theta"]
    dt = float(t[1] - t[0]) if t.size > 1 else SAMPLE_S
    a = _deriv(v, dt)
    k = max(1, int(round(JERK_WINDOW_S / dt)))
    jerk = np.abs(a[k:] - a[:-k]) / (k * dt) if a.size > k else np.zeros(1)
    wd = _deriv(w, dt)
    L = geom.hood_offset
    c, s = np.cos(th), np.sin(th)
    vp = np.stack([v * c - L * w * s, v * s + L * w * c], axis=1)  # velocity of P
    ap = np.stack([a * c - v * w * s - L * wd * s - L * w * w * c,
                   a * s + v * w * c + L * wd * c - L * w * w * s], axis=1)
    return {"v_min": float(v.min()), "v_max": float(v.max()), "accel": float(max(a.max(), 0.0)),
            "brake": float(max(-a.min(), 0.0)), "jerk": float(jerk.max()), "lat": float(np.abs(v * w).max()),
            "yaw_acc": float(np.abs(wd).max()), "v": v, "omega": w,
            "p_speed": np.hypot(vp[:, 0], vp[:, 1]), "p_acc": np.hypot(ap[:, 0], ap[:, 1])}


def _corners(pose, half) -> np.ndarray:
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return np.array([(x + c * dx - s * dy, y + s * dx + c * dy) for dx, dy in
                     ((-half[0], -half[1]), (half[0], -half[1]), (half[0], half[1]), (-half[0], half[1]))])


def bodies_overlap(a, b, half=(2.1, 0.9)) -> bool:
    """Whether two car bodies (rectangles of half-sizes `half`, centred on (x_v, y_v), along theta) overlap."""
    ca, cb = _corners(a, half), _corners(b, half)
    for th in (a[2], a[2] + math.pi / 2, b[2], b[2] + math.pi / 2):
        axis = np.array([math.cos(th), math.sin(th)])
        pa, pb = ca @ axis, cb @ axis
        if pa.max() < pb.min() or pb.max() < pa.min():
            return False
    return True


def _seg_dist(p, q, a, b) -> float:
    """Distance between segments pq and ab (no intersection assumed: the caller checks overlap first)."""
    def pt_seg(x, u, w):
        d = w - u
        n = float(d @ d)
        s = 0.0 if n == 0 else min(1.0, max(0.0, float((x - u) @ d) / n))
        return float(np.hypot(*(u + s * d - x)))
    return min(pt_seg(p, a, b), pt_seg(q, a, b), pt_seg(a, p, q), pt_seg(b, p, q))


def body_gap(a, b, half=(2.1, 0.9)) -> float:
    """The distance between two car bodies [m] (bumper to bumper, side to side): 0 when they overlap."""
    if bodies_overlap(a, b, half):
        return 0.0
    ca, cb = _corners(a, half), _corners(b, half)
    return min(_seg_dist(ca[i], ca[(i + 1) % 4], cb[j], cb[(j + 1) % 4]) for i in range(4) for j in range(4))


def _half(geom: CarGeometry) -> tuple:
    return geom.length / 2, geom.width / 2


def scenario_tracks(scenario, dt: float = SAMPLE_S, geom: CarGeometry | None = None) -> list[dict]:
    """The target's track, then each look-alike's."""
    tracks = [car_track(scenario.wheels, scenario.car_initial, scenario.duration, dt, geom)]
    tracks += [car_track(tc.wheels, tc.initial, scenario.duration, dt, geom) for tc in scenario.traffic]
    return tracks


def plausibility_problems(scenario, limits: CarLimits | None = None, geom: CarGeometry | None = None,
                          tracks: list | None = None) -> list[str]:
    """What makes the world implausible (module docstring); [] when nothing does."""
    limits = limits or CarLimits()
    geom = geom or CarGeometry()
    tracks = tracks if tracks is not None else scenario_tracks(scenario, geom=geom)
    names = ["target"] + [tc.name for tc in scenario.traffic]
    out = []
    for name, tr in zip(names, tracks):
        out += car_problems(tr, name, limits, geom)
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            t = first_overlap(tracks[i], tracks[j], geom)
            if t is not None:
                out.append(f"{names[i]} and {names[j]} overlap at t = {t:.2f} s")
    z_min = profile_extremes(scenario.altitude, scenario.duration)[0]
    for n, o in enumerate(scenario.occluders):
        if o.height < geom.roof_height + OCCLUDER_ROOF_CLEARANCE_M:
            out.append(f"occluder {n} ({o.kind}) at {o.height:.2f} m is under the cars' roofs + "
                       f"{OCCLUDER_ROOF_CLEARANCE_M:g} m ({geom.roof_height + OCCLUDER_ROOF_CLEARANCE_M:.2f} m)")
        if o.height > z_min - OCCLUDER_QUAD_CLEARANCE_M:
            out.append(f"occluder {n} ({o.kind}) at {o.height:.2f} m is not {OCCLUDER_QUAD_CLEARANCE_M:g} m under the "
                       f"lowest altitude setpoint ({z_min:.2f} m)")
    t = tracks[0]["t"]
    early = t <= scenario.motion_start + ACQUIRE_S if math.isfinite(scenario.motion_start) else np.ones_like(t, bool)
    tr = tracks[0]
    for k in np.nonzero(early)[0]:
        p = geom.hood_point((tr["x"][k], tr["y"][k], tr["theta"][k]))
        if any(o.contains_xy(p[0], p[1]) for o in scenario.occluders):
            out.append(f"P is under an occluder at t = {t[k]:.2f} s, before the target can be acquired")
            break
    for name, b in zip(names[1:], tracks[1:]):
        d = acquire_distance(tr, b, scenario.motion_start)
        if d < ACQUIRE_SEPARATION_M:
            out.append(f"{name} is {d:.2f} m from the target while it is acquired (< {ACQUIRE_SEPARATION_M:g} m)")
    return out


def acquire_distance(target: dict, other: dict, motion_start: float) -> float:
    """The closest another car comes to the target [m, centre to centre] until ACQUIRE_S after the target moves."""
    t = target["t"]
    early = t <= motion_start + ACQUIRE_S if math.isfinite(motion_start) else np.ones_like(t, bool)
    d = np.hypot(target["x"][early] - other["x"][early], target["y"][early] - other["y"][early])
    return float(d.min()) if d.size else math.inf


def car_problems(tr: dict, name: str, limits: CarLimits | None = None, geom: CarGeometry | None = None) -> list[str]:
    """What is implausible in one car's motion (module docstring: speed, accelerations, jerk, turning)."""
    limits = limits or CarLimits()
    f = motion_figures(tr, geom or CarGeometry())
    out = []
    if f["v_min"] < -1e-6:
        out.append(f"{name}: drives backwards ({f['v_min']:.2f} m/s)")
    if f["v_max"] > limits.v_max + 1e-6:
        out.append(f"{name}: speed {f['v_max']:.2f} m/s > {limits.v_max:g}")
    if f["accel"] > limits.a_max + 1e-3:
        out.append(f"{name}: acceleration {f['accel']:.2f} m/s^2 > {limits.a_max:g}")
    if f["brake"] > limits.brake_max + 1e-3:
        out.append(f"{name}: braking {f['brake']:.2f} m/s^2 > {limits.brake_max:g}")
    if f["jerk"] > limits.jerk_max + 1e-3:
        out.append(f"{name}: jerk {f['jerk']:.2f} m/s^3 > {limits.jerk_max:g}")
    if f["lat"] > limits.lat_max + 1e-3:
        out.append(f"{name}: lateral acceleration {f['lat']:.2f} m/s^2 > {limits.lat_max:.2f}")
    excess = np.abs(f["omega"]) - np.maximum(f["v"], 0.0) / limits.turn_radius_min - OMEGA_SLACK
    if excess.max() > 0:
        i = int(np.argmax(excess))
        out.append(f"{name}: turns at {abs(f['omega'][i]):.2f} rad/s at {f['v'][i]:.2f} m/s at t = {tr['t'][i]:.2f} s "
                   f"(a turning radius under {limits.turn_radius_min:g} m)")
    if f["yaw_acc"] > limits.yaw_acc_max + 1e-3:
        out.append(f"{name}: yaw acceleration {f['yaw_acc']:.2f} rad/s^2 > {limits.yaw_acc_max:g}")
    return out


def first_overlap(a: dict, b: dict, geom: CarGeometry | None = None) -> float | None:
    """The first sample time at which the two cars' bodies overlap (None: never)."""
    half = _half(geom or CarGeometry())
    d = np.hypot(a["x"] - b["x"], a["y"] - b["y"])
    for k in np.nonzero(d < 2 * math.hypot(*half))[0]:  # only where the bodies' circles meet
        if bodies_overlap((a["x"][k], a["y"][k], a["theta"][k]), (b["x"][k], b["y"][k], b["theta"][k]), half):
            return float(a["t"][k])
    return None


def reachability_problems(scenario, limits: AirframeLimits | None = None, geom: CarGeometry | None = None,
                          track: dict | None = None) -> list[str]:
    """Why the quadrotor cannot follow the target car inside its envelope (the rule: module docstring); []: it can."""
    limits = limits or AirframeLimits()
    geom = geom or CarGeometry()
    track = track if track is not None else car_track(scenario.wheels, scenario.car_initial, scenario.duration, geom=geom)
    f = motion_figures(track, geom)
    w = scenario.wind
    wind = math.hypot(*w.mean[:2])
    sigma = (w.sigma_h if w.sigma_h is not None else 0.2 * wind) if w.gusts else 0.0
    need = f["p_acc"] + limits.drag_acc(1.0) * (f["p_speed"] + wind + 2.0 * sigma) ** 2
    budget = limits.margin * limits.a_max
    out = []
    if need.max() > budget:
        i = int(np.argmax(need))
        out.append(f"P needs {need[i]:.2f} m/s^2 at t = {track['t'][i]:.2f} s (its own {f['p_acc'][i]:.2f}, the rest "
                   f"drag at {f['p_speed'][i]:.1f} m/s in {wind:.1f} m/s wind) > {limits.margin:g} x "
                   f"g tan({limits.tilt_limit_deg:g} deg) = {budget:.2f}")
    if f["p_speed"].max() > limits.v_max:
        out.append(f"P moves at {f['p_speed'].max():.2f} m/s > {limits.v_max:g}")
    if f["yaw_acc"] > limits.yaw_acc_max:
        out.append(f"the car's heading accelerates at {f['yaw_acc']:.2f} rad/s^2 > {limits.yaw_acc_max:g}")
    return out


def world_problems(scenario, cars: CarLimits | None = None, airframe: AirframeLimits | None = None) -> list[str]:
    """plausibility_problems + reachability_problems, the cars integrated once."""
    geom = CarGeometry()
    tracks = scenario_tracks(scenario, geom=geom)
    return plausibility_problems(scenario, cars, geom, tracks) + reachability_problems(scenario, airframe, geom, tracks[0])


__all__ = ["AirframeLimits", "CarLimits", "acquire_distance", "body_gap", "bodies_overlap", "car_problems", "car_track",
           "first_overlap", "motion_figures", "plausibility_problems", "reachability_problems", "scenario_tracks",
           "world_problems"]
