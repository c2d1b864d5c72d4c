"""Generated worlds: a scenario file drawn from a distribution, reproducible from its seed. No ROS.

`generate_world(seed, difficulty)` returns the content of a scenario file (the schema of scenario.py, so
it is written out and read back like any hand-written one); `load_scenario("generated:DIFFICULTY:SEED")`
parses it directly (simulate.py, run_graph.py and the sweeps take that name). Draws use numpy's PCG64
seeded with (seed, attempt, difficulty): a draw that fails the plausibility or reachability rules
(plausibility.py) is thrown away and the next attempt drawn, so a seed always gives the same world.

What is drawn (the ranges are the difficulty's Knobs; docs/conventions.md "Generated worlds"):
- the target car: still for 1-3 s, then a sequence of manoeuvres until the end -- cruise, curve, weave,
  lane change, U-turn, figure-eight, stop (some of them hard brakes) -- through a speed loop with bounded
  acceleration and jerk and a yaw-rate loop with bounded yaw acceleration, every yaw rate capped by the
  lateral acceleration (lat_max / v) and the turning radius (v / R_min); written as a `motion: table`
  (speed, yaw rate) every 0.1 s;
- the road is the target's own path; look-alike cars (0..traffic_max) drive it too: a follower in the
  target's lane (its arclength s_T(t - tau) - gap: never closer than the gap, whatever the target does),
  some pulling out into the next lane; a leader ahead; a car in a parallel lane at k times the target's
  speed (k > 1 overtakes); a crossing car on a straight road across the target's path, timed to pass
  within 2 m of it (bumper to bumper), under an occluder when there is one (while the target is hidden);
- occluders (0..occluders_max) across the road at 0..angle_max deg from square (bridges, gantries) or
  beside it (tree rows overhanging the road), under the lowest altitude setpoint minus 1.5 m;
- the altitude profile (an offset and up to two sinusoids inside the geofence), wind with gusts, camera
  latency in control steps, random frame drops and drop bursts, Gaussian noise on the image point.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .car_model import CarGeometry
from .geofence import altitude_floor
from .occlusion import Occluder
from .plausibility import (ACQUIRE_S, OCCLUDER_QUAD_CLEARANCE_M, OCCLUDER_ROOF_CLEARANCE_M, AirframeLimits, CarLimits,
                           body_gap, car_track, world_problems)
from .vehicle import G

ROW_S = 0.1
"""Rows of the generated motion tables [s]."""
STEP_S = 0.01
"""The motion synthesiser's step [s]."""
LANE_M = 3.5
CONTROL_RATE = 200
"""Latency steps are control steps at the default 200 Hz (scenario camera.latency_s = steps / 200)."""
MAX_ATTEMPTS = 200


@dataclass(frozen=True)
class Knobs:
    """One difficulty's ranges (generate.py docstring; docs/conventions.md "Generated worlds")."""

    duration: float = 60.0
    v_max: float = 8.0            # cruise speeds are drawn in [v_min, v_max] [m/s]
    v_min: float = 0.0
    accel: float = 3.0            # ordinary acceleration / braking [m/s^2]
    brake_hard: float = 6.0       # a hard brake [m/s^2]
    jerk: float = 10.0            # [m/s^3]
    lat_max: float = 0.5 * G      # lateral acceleration [m/s^2]
    yaw_acc: float = 1.4          # [rad/s^2]
    occluders_max: int = 3
    angle_max_deg: float = 75.0
    traffic_max: int = 3
    wind_max: float = 8.0
    latency_steps_max: int = 16
    drop_rate_max: float = 0.15
    noise_px_max: float = 3.0
    altitude: tuple = (5.0, 10.0)  # the profile's offset [m]
    altitude_amp_max: float = 1.5
    manoeuvres: tuple = (("cruise", 3), ("curve", 2), ("weave", 2), ("lane_change", 2), ("u_turn", 1),
                         ("figure_eight", 1), ("stop", 1), ("hard_brake", 1))


DIFFICULTIES = {
    "easy": Knobs(v_max=5.0, accel=2.0, brake_hard=3.0, jerk=4.0, lat_max=0.25 * G, yaw_acc=0.8, occluders_max=1,
                  angle_max_deg=30.0, traffic_max=1, wind_max=3.0, latency_steps_max=4, drop_rate_max=0.05, noise_px_max=1.0,
                  manoeuvres=(("cruise", 4), ("curve", 2), ("weave", 1), ("lane_change", 1), ("stop", 1))),
    "default": Knobs(),
    "hard": Knobs(v_max=9.5, accel=3.8, brake_hard=7.5, jerk=18.0, lat_max=0.5 * G, yaw_acc=1.5, occluders_max=5,
                  traffic_max=4, wind_max=10.0, latency_steps_max=24, drop_rate_max=0.3, noise_px_max=4.0,
                  altitude=(4.5, 12.0), altitude_amp_max=2.5,
                  manoeuvres=(("cruise", 2), ("curve", 2), ("weave", 3), ("lane_change", 3), ("u_turn", 2),
                              ("figure_eight", 2), ("stop", 1), ("hard_brake", 2))),
}
"""--difficulty easy | default | hard."""

OCCLUDER_SIZES = {  # kind: (length, width, height) ranges [m]; bridge and gantry span the road, trees line it
    "bridge": ((18.0, 40.0), (6.0, 14.0), (4.5, 7.0)),
    "gantry": ((14.0, 24.0), (0.8, 2.0), (5.0, 7.0)),
    "trees": ((10.0, 30.0), (3.0, 7.0), (3.5, 9.0)),
}


class WorldError(ValueError):
    pass


def knobs(difficulty: str) -> Knobs:
    if difficulty not in DIFFICULTIES:
        raise WorldError(f"difficulty must be one of {', '.join(DIFFICULTIES)}, got {difficulty!r}")
    return DIFFICULTIES[difficulty]


# ---- the target's motion -------------------------------------------------------------------------------------

class _Driver:
    """The speed loop (bounded acceleration and jerk) and the yaw-rate loop (bounded yaw acceleration, capped
    yaw rate) the manoeuvres drive; one step of STEP_S at a time."""

    def __init__(self, k: Knobs, cars: CarLimits):
        self.k, self.cars = k, cars
        self.v = self.a = self.w = 0.0
        self.turned = 0.0  # heading change since the manoeuvre began [rad]

    def cap(self, v: float) -> float:
        """The largest yaw rate at speed v: lateral acceleration and turning radius, 5 % inside their bounds."""
        v = max(v, 0.0)
        return 0.95 * min(self.k.lat_max / max(v, 1e-3), v / self.cars.turn_radius_min)

    def step(self, v_set: float, w_set: float, brake: float | None = None) -> None:
        dt, k = STEP_S, self.k
        lo = -(brake if brake is not None else k.accel)
        a_des = min(max(1.2 * (v_set - self.v), lo), k.accel)
        self.a += min(max(a_des - self.a, -k.jerk * dt), k.jerk * dt)
        self.v += self.a * dt
        if self.v < 0.0:
            self.v, self.a = 0.0, 0.0
        c = self.cap(self.v)
        w_des = min(max(w_set, -c), c)
        self.w += min(max(w_des - self.w, -k.yaw_acc * dt), k.yaw_acc * dt)
        self.w = min(max(self.w, -c), c)
        self.turned += self.w * dt


def _target_motion(rng: np.random.Generator, k: Knobs, cars: CarLimits) -> tuple[list, list]:
    """(rows [[t, v, omega], ...] every ROW_S, names of the manoeuvres driven)."""
    d = _Driver(k, cars)
    n = int(round(k.duration / STEP_S))
    every = int(round(ROW_S / STEP_S))
    rows, names = [], []
    start = float(rng.uniform(1.0, 3.0))
    kinds = [m for m, _ in k.manoeuvres]
    weights = np.array([wt for _, wt in k.manoeuvres], float)
    weights /= weights.sum()
    cruise = float(rng.uniform(max(k.v_min, 2.0), k.v_max))
    man, state = None, {}
    for i in range(n + 1):
        t = i * STEP_S
        if i % every == 0:
            rows.append([round(t, 3), round(d.v, 5), round(d.w, 5)])
        if t < start:
            continue
        if man is None:  # the next manoeuvre
            man = str(rng.choice(kinds, p=weights))
            names.append(man)
            d.turned = 0.0
            sign = float(rng.choice([-1.0, 1.0]))
            state = {"t0": t, "sign": sign}
            if man == "cruise":
                cruise = float(rng.uniform(max(k.v_min, 2.0), k.v_max))
                state.update(T=float(rng.uniform(3.0, 8.0)), drift=float(rng.uniform(-0.02, 0.02)))
            elif man == "curve":
                state.update(angle=math.radians(float(rng.uniform(20.0, 100.0))), w=float(rng.uniform(0.1, 0.5)))
            elif man == "weave":
                state.update(T=float(rng.uniform(6.0, 14.0)), P=float(rng.uniform(2.5, 6.0)), A=float(rng.uniform(0.15, 0.6)))
            elif man == "lane_change":
                P = float(rng.uniform(2.5, 5.0))
                state.update(P=P, A=LANE_M * 2 * math.pi / (max(d.v, 2.0) * P * P))
            elif man in ("u_turn", "figure_eight"):
                state.update(v=float(rng.uniform(2.5, 4.5)), phase=0, slow=True)
            elif man in ("stop", "hard_brake"):
                state.update(hold=float(rng.uniform(1.0, 4.0)), stopped=None)
        el = t - state["t0"]
        done = False
        if man == "cruise":
            d.step(cruise, state["drift"])
            done = el >= state["T"]
        elif man == "curve":
            turn = abs(d.turned) < state["angle"] - d.w * d.w / (2 * k.yaw_acc)
            d.step(cruise, state["sign"] * state["w"] if turn else 0.0)
            done = not turn and abs(d.w) < 1e-3
        elif man == "weave":
            d.step(cruise, state["A"] * math.sin(2 * math.pi * el / state["P"]))
            done = el >= state["T"] and abs(d.w) < 0.02
        elif man == "lane_change":
            on = el < state["P"]
            d.step(cruise, state["sign"] * state["A"] * math.sin(2 * math.pi * el / state["P"]) if on else 0.0)
            done = not on and abs(d.w) < 1e-3
        elif man in ("u_turn", "figure_eight"):
            v_u = state["v"]
            if state["slow"]:  # slow down first, then turn
                d.step(v_u, 0.0)
                if d.v <= v_u + 0.2 and abs(d.w) < 1e-3:
                    state["slow"], d.turned = False, 0.0
            else:
                wu = d.cap(d.v) * 0.97
                goal = math.pi if man == "u_turn" else 2 * math.pi
                sign = state["sign"] if state["phase"] == 0 else -state["sign"]
                remaining = goal - abs(d.turned)
                turn = remaining > d.w * d.w / (2 * k.yaw_acc)
                d.step(v_u, sign * wu if turn else 0.0)
                if not turn and abs(d.w) < 1e-3:
                    if man == "figure_eight" and state["phase"] == 0:
                        state["phase"], d.turned = 1, 0.0
                    else:
                        done = True
        elif man in ("stop", "hard_brake"):
            if state["stopped"] is None:
                if abs(d.w) > 1e-3:  # straighten before braking
                    d.step(d.v, 0.0)
                else:
                    d.step(0.0, 0.0, k.brake_hard if man == "hard_brake" else k.accel)
                    if d.v <= 1e-3:
                        state["stopped"] = t
            else:
                d.step(0.0, 0.0)
                done = t - state["stopped"] >= state["hold"]
        if done:
            man = None
    return rows, names


# ---- the road and the cars on it ---------------------------------------------------------------------------

class _Road:
    """The target's path as a road: pose at arclength s (straight beyond both ends)."""

    def __init__(self, track: dict):
        x, y, th, v = track["x"], track["y"], track["theta"], track["v"]
        dt = float(track["t"][1] - track["t"][0])
        s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
        keep = np.concatenate([[True], np.diff(s) > 1e-6])
        self.s, self.x, self.y, self.th = s[keep], x[keep], y[keep], np.unwrap(th[keep])
        self.kappa = np.gradient(self.th, self.s) if self.s.size > 1 else np.zeros(1)  # dtheta/ds
        self.track_s = s  # s_T(t) on the track's times
        self.t = track["t"]

    def s_at(self, t) -> np.ndarray:
        """s_T(t): held at 0 before the start; beyond the end at the last speed."""
        t = np.asarray(t, float)
        out = np.interp(t, self.t, self.track_s)
        v_end = (self.track_s[-1] - self.track_s[-2]) / (self.t[-1] - self.t[-2])
        return np.where(t > self.t[-1], self.track_s[-1] + v_end * (t - self.t[-1]), out)

    def pose(self, s, d=0.0) -> tuple:
        """(x, y, theta) at arclength s, offset d to the left (both arrays)."""
        s = np.asarray(s, float)
        th = np.interp(s, self.s, self.th)
        x, y = np.interp(s, self.s, self.x), np.interp(s, self.s, self.y)
        th0, th1 = self.th[0], self.th[-1]
        lo, hi = s < self.s[0], s > self.s[-1]
        x = np.where(lo, self.x[0] + (s - self.s[0]) * math.cos(th0), np.where(hi, self.x[-1] + (s - self.s[-1]) * math.cos(th1), x))
        y = np.where(lo, self.y[0] + (s - self.s[0]) * math.sin(th0), np.where(hi, self.y[-1] + (s - self.s[-1]) * math.sin(th1), y))
        d = np.broadcast_to(np.asarray(d, float), s.shape)
        return x - d * np.sin(th), y + d * np.cos(th), th


def _rows_from_path(t: np.ndarray, x: np.ndarray, y: np.ndarray, th: np.ndarray) -> tuple[list, tuple]:
    """A car's sampled positions -> (motion table rows [t, v, omega], initial pose): the speed along the heading
    and the heading's rate (central differences)."""
    dt = float(t[1] - t[0])
    vx, vy = np.gradient(x, dt), np.gradient(y, dt)
    v = np.maximum(vx * np.cos(th) + vy * np.sin(th), 0.0)
    w = np.gradient(np.unwrap(th), dt)
    rows = [[round(float(a), 3), round(float(b), 5), round(float(c), 5)] for a, b, c in zip(t, v, w)]
    return rows, (float(x[0]), float(y[0]), float(th[0]))


def _smoothstep(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


IDM = {"T": 1.2, "s0": 2.0, "b": 2.0}
"""The look-alikes' car-following model (the Intelligent Driver Model, Treiber et al. 2000): time headway T [s],
standstill bumper gap s0 [m], comfortable deceleration b [m/s^2]; its acceleration is the knobs' `accel`."""
CURVE_LAT = 0.8
"""A look-alike takes a curve at most at this fraction of lat_max (it brakes for it ahead, at CURVE_BRAKE)."""
CURVE_BRAKE = 1.5


def _drive(road: "_Road", t: np.ndarray, s0: float, v_des: np.ndarray, lane_d, k: Knobs, lead_s=None,
           lead_until: float = math.inf) -> np.ndarray:
    """A look-alike's arclength s(t) along the road, in the lane at offset lane_d (a number, or an array on t: a
    lane change): its speed v in its lane (ds/dt = v / (1 - kappa d)) follows IDM behind the car at lead_s(t)
    (until lead_until), else free at v_des(t); never faster than the curve ahead allows (lateral acceleration
    CURVE_LAT lat_max on the lane's curvature kappa / (1 - kappa d), yaw acceleration 0.6 yaw_acc on its rate
    of change, braking for them ahead at CURVE_BRAKE); acceleration in [-brake_hard, accel], jerk <= the knobs'."""
    ds = 0.25
    grid = np.arange(min(road.s[0], s0) - 50.0, road.s[-1] + 400.0, ds)
    kappa = np.interp(grid, road.s, road.kappa, left=0.0, right=0.0)
    dkappa = np.abs(np.gradient(kappa, ds))
    d_arr = np.broadcast_to(np.asarray(lane_d, float), t.shape)
    lanes = sorted({0.0, float(d_arr.min()), float(d_arr.max())})
    caps = []
    for d in lanes:  # the most restrictive of the lanes it uses
        stretch = np.maximum(1.0 - kappa * d, 0.05)
        lane_k = np.abs(kappa) / stretch
        v_c = np.minimum(np.sqrt(CURVE_LAT * k.lat_max / np.maximum(lane_k, 1e-6)),
                         stretch * np.sqrt(0.6 * k.yaw_acc / np.maximum(dkappa, 1e-6)))
        for i in range(grid.size - 2, -1, -1):  # brake ahead of a curve
            v_c[i] = min(v_c[i], math.sqrt(v_c[i + 1] ** 2 + 2 * CURVE_BRAKE * ds * stretch[i]))
        caps.append(v_c)
    v_cap = np.min(caps, axis=0).tolist()
    kap = kappa.tolist()
    g0, gn = float(grid[0]), grid.size - 1

    def on_grid(arr, x):  # linear interpolation on the uniform s grid
        u = (x - g0) / ds
        i = min(max(int(u), 0), gn - 1)
        f = min(max(u - i, 0.0), 1.0)
        return arr[i] + f * (arr[i + 1] - arr[i])
    vd = np.broadcast_to(np.asarray(v_des, float), t.shape).tolist()
    dl = d_arr.tolist()
    ls = None if lead_s is None else np.asarray(lead_s, float).tolist()
    dt = STEP_S
    every = int(round(ROW_S / STEP_S))
    s, v, a = s0, 0.0, 0.0
    out = np.empty_like(t)
    amax, b = k.accel, IDM["b"]
    for n in range(t.size * every):
        tn = n * dt
        if n % every == 0:
            out[n // every] = s
        j, f = min(n // every, t.size - 2), (n % every) / every  # t is on the ROW_S grid
        vc = on_grid(v_cap, s)
        v0 = max(min(vd[j] + f * (vd[j + 1] - vd[j]), vc), 0.1)
        acc = min(amax * (1.0 - (v / v0) ** 4), 3.0 * (vc - v))
        if ls is not None and tn < lead_until:
            sl = ls[j] + f * (ls[j + 1] - ls[j])
            vl = (ls[j + 1] - ls[j]) / ROW_S
            gap = max(sl - s - 4.2, 0.1)
            star = IDM["s0"] + v * IDM["T"] + v * (v - vl) / (2 * math.sqrt(amax * b))
            acc -= amax * (max(star, 0.0) / gap) ** 2
        acc = min(max(acc, -k.brake_hard), amax)
        a += min(max(acc - a, -k.jerk * dt), k.jerk * dt)
        v = max(v + a * dt, 0.0)
        if v == 0.0:
            a = max(a, 0.0)
        d = dl[j] + f * (dl[j + 1] - dl[j])
        s += v / max(1.0 - on_grid(kap, s) * d, 0.05) * dt
    return out


def _traffic_car(rng, k: Knobs, road: "_Road", target_track: dict, hidden_times: list, t: np.ndarray, s_T: np.ndarray):
    """One look-alike drawn: (kind, x, y, theta sampled on t) or None (a crossing that found no timing)."""
    kind = str(rng.choice(("follower", "leader", "parallel", "crossing")))
    v_typ = float(max(np.percentile(target_track["v"], 90), 2.0))
    v_top = 0.9 * CarLimits().v_max
    moving = target_track["t"][np.argmax(target_track["v"] > 0.01)]
    go = (t >= moving).astype(float)  # look-alikes wait while the target does (it is acquired first)
    if kind == "follower":  # behind the target in its lane (IDM); half of them pull out and overtake
        s0 = -float(rng.uniform(11.0, 25.0))  # out of the acquisition zone (plausibility.ACQUIRE_SEPARATION_M)
        v_des = go * min(v_typ * float(rng.uniform(1.0, 1.3)), v_top)
        if rng.random() < 0.5:
            tp, T = float(rng.uniform(8.0, k.duration - 15.0)), float(rng.uniform(3.0, 5.0))
            side = float(rng.choice([-1.0, 1.0]))
            d = side * LANE_M * _smoothstep((t - tp) / T)
            s = _drive(road, t, s0, np.minimum(v_des * np.where(t > tp, 1.25, 1.0), v_top), d, k, s_T, tp + T)
            x, y, th = road.pose(s, d)
            th = th + np.arctan2(np.gradient(d, ROW_S), np.maximum(np.gradient(s, ROW_S), 0.5))  # the lane change's heading
            return "pull-out", x, y, th
        x, y, th = road.pose(_drive(road, t, s0, v_des, 0.0, k, s_T))
        return kind, x, y, th
    if kind == "leader":  # ahead of the target in its lane, a little faster
        s = _drive(road, t, float(rng.uniform(15.0, 35.0)), go * min(v_typ * float(rng.uniform(1.2, 1.5)), v_top), 0.0, k)
        x, y, th = road.pose(s)
        return kind, x, y, th
    if kind == "parallel":  # the next lane, slower or faster (an overtake)
        kf = float(rng.uniform(0.8, 1.3))
        d = float(rng.choice([-1.0, 1.0])) * LANE_M
        s0 = float(rng.choice([-1.0, 1.0]) * rng.uniform(9.0, 25.0))  # out of the acquisition zone
        s = _drive(road, t, s0, go * min(v_typ * kf, v_top), d, k)
        x, y, th = road.pose(s, d)
        return ("overtake" if kf > 1.05 else "parallel"), x, y, th
    # crossing: a straight road across the target's path, timed to pass within 2 m of it (bumper to bumper)
    tt = target_track["t"]
    tc = float(rng.choice(hidden_times)) if hidden_times else float(rng.uniform(10.0, k.duration - 5.0))
    cx, cy, _ = road.pose(np.array([float(np.interp(tc, t, s_T))]))
    th_c = float(np.interp(tc, tt, np.unwrap(target_track["theta"])))
    beta = th_c + math.radians(float(rng.uniform(50.0, 130.0))) * float(rng.choice([-1.0, 1.0]))
    vc = float(rng.uniform(3.0, 8.0))
    win = np.abs(t - tc) < 6.0
    tx, ty = np.interp(t[win], tt, target_track["x"]), np.interp(t[win], tt, target_track["y"])
    tth = np.interp(t[win], tt, np.unwrap(target_track["theta"]))
    for delta in rng.permutation(np.arange(-3.0, 3.01, 0.1)):
        along = vc * (t - tc - delta)
        x, y = cx[0] + along * math.cos(beta), cy[0] + along * math.sin(beta)
        th = np.full_like(t, beta)
        near = np.hypot(x[win] - tx, y[win] - ty) < 2 * math.hypot(2.1, 0.9) + 2.0  # else the gap is > 2 m
        if not near.any():
            continue
        gap = min(body_gap((a, b, c), (e, f, g)) for a, b, c, e, f, g in
                  zip(x[win][near], y[win][near], th[win][near], tx[near], ty[near], tth[near]))
        if 0.3 <= gap <= 2.0:
            return "crossing", x, y, th
    return None


def _traffic(rng, k: Knobs, road: _Road, target_track: dict, hidden_times: list, n: int, motion_start: float,
             cars: CarLimits) -> list[dict]:
    """n look-alikes, each redrawn (up to 8 times, else left out) until its own motion is plausible, it overlaps
    no car already there and it is ACQUIRE_SEPARATION_M from the target while the target is acquired."""
    from .plausibility import ACQUIRE_SEPARATION_M, acquire_distance, car_problems, first_overlap
    from .scenario import _Reader

    t = np.arange(0.0, k.duration + 1e-9, ROW_S)
    s_T = road.s_at(t)
    out, tracks = [], [target_track]
    for i in range(n):
        for _ in range(8):
            drawn = _traffic_car(rng, k, road, target_track, hidden_times, t, s_T)
            if drawn is None:
                continue
            kind, x, y, th = drawn
            rows, pose = _rows_from_path(t, x, y, th)
            wheels = _Reader("generated").motion({"table": rows}, "motion")
            tr = car_track(wheels, pose, k.duration, geom=CarGeometry())
            if (car_problems(tr, kind, cars) or any(first_overlap(o, tr) is not None for o in tracks)
                    or acquire_distance(target_track, tr, motion_start) < ACQUIRE_SEPARATION_M):
                continue
            tracks.append(tr)
            out.append({"name": f"{kind.replace('-', '_')}{i + 1}",
                        "car_initial": {"x": round(pose[0], 4), "y": round(pose[1], 4), "theta": round(pose[2], 6)},
                        "motion": {"table": rows}, "_kind": kind})
            break
    return out


def _occluders(rng, k: Knobs, track: dict, start: float, z_min: float, geom: CarGeometry) -> tuple[list, list]:
    """(occluder entries, times at which P passes under the middle of one)."""
    n = int(rng.integers(0, k.occluders_max + 1))
    out, times = [], []
    lo_h = geom.roof_height + OCCLUDER_ROOF_CLEARANCE_M
    sel = track["t"] <= start + ACQUIRE_S
    early = list(zip(track["x"][sel], track["y"][sel], track["theta"][sel]))
    for _ in range(n):
        kind = str(rng.choice(list(OCCLUDER_SIZES)))
        (l0, l1), (w0, w1), (h0, h1) = OCCLUDER_SIZES[kind]
        h_hi = min(h1, z_min - OCCLUDER_QUAD_CLEARANCE_M)
        h_lo = max(h0, lo_h)
        if h_hi < h_lo:
            continue
        tt = track["t"]
        ok = np.nonzero((tt > start + ACQUIRE_S + 5.0) & (tt < k.duration - 4.0) & (track["v"] > 0.5))[0]
        if ok.size == 0:
            continue
        j = int(rng.choice(ok))
        th = float(track["theta"][j])
        px, py, _ = geom.hood_point((track["x"][j], track["y"][j], th))
        alpha = math.radians(float(rng.uniform(0.0, k.angle_max_deg))) * float(rng.choice([-1.0, 1.0]))
        length, width, height = float(rng.uniform(l0, l1)), float(rng.uniform(w0, w1)), float(rng.uniform(h_lo, h_hi))
        if kind == "trees":  # beside the road, overhanging it by up to 1.5 m, at alpha to it
            yaw = th + alpha
            side = float(rng.choice([-1.0, 1.0]))
            off = side * (width / 2 + float(rng.uniform(-1.5, 0.5)))
            cx, cy = px - off * math.sin(th), py + off * math.cos(th)
        else:  # across the road, alpha from square
            yaw = th + math.pi / 2 + alpha
            shift = float(rng.uniform(-length / 4, length / 4))
            cx, cy = px + shift * math.cos(yaw), py + shift * math.sin(yaw)
            times.append(float(tt[j]))
        o = Occluder(cx, cy, length, width, height, yaw, kind)
        if any(o.contains_xy(*geom.hood_point(p)[:2]) for p in early):  # P must be seen while it is acquired
            continue
        out.append({"kind": kind, "x": round(cx, 3), "y": round(cy, 3), "length": round(length, 3), "width": round(width, 3),
                    "height": round(height, 3), "yaw_deg": round(math.degrees(yaw), 3)})
    return out, times


def _draw(seed: int, difficulty: str, attempt: int, cars: CarLimits | None = None) -> dict:
    from .scenario import parse_scenario

    k = knobs(difficulty)
    cars = cars or CarLimits()
    geom = CarGeometry()
    rng = np.random.default_rng([int(seed), int(attempt), list(DIFFICULTIES).index(difficulty)])
    rows, names = _target_motion(rng, k, cars)
    theta0 = float(rng.uniform(-math.pi, math.pi))
    car0 = {"x": 0.0, "y": 0.0, "theta": round(theta0, 6)}
    # the altitude: an offset and up to two sinusoids, inside the geofence
    z0 = float(rng.uniform(*k.altitude))
    amp_room = max(0.0, min(k.altitude_amp_max, z0 - altitude_floor() - 0.3))
    terms = []
    for _ in range(int(rng.integers(0, 3))):
        if amp_room <= 0.05:
            break
        a = float(rng.uniform(0.0, amp_room))
        amp_room -= a
        terms.append({"amp": round(a, 4), "w": round(2 * math.pi / float(rng.uniform(10.0, 40.0)), 5),
                      "phase": round(float(rng.uniform(0.0, 2 * math.pi)), 4)})
    z_min = z0 - sum(t["amp"] for t in terms)
    altitude = {"offset": round(z0, 4), "terms": terms}
    motion = {"table": rows}
    wheels_probe = parse_scenario({"name": "probe", "model": "dynamic", "duration": k.duration, "altitude": altitude,
                                   "quad_initial": {"x": 0, "y": 0, "z": z0}, "car_initial": car0, "motion": motion}).wheels
    track = car_track(wheels_probe, (0.0, 0.0, theta0), k.duration, geom=geom)
    start = float(rows[next(i for i, r in enumerate(rows) if r[1] > 1e-6) - 1][0]) if any(r[1] > 1e-6 for r in rows) else 0.0
    occluders, hidden_times = _occluders(rng, k, track, start, z_min, geom)
    road = _Road(track)
    traffic = _traffic(rng, k, road, track, hidden_times, int(rng.integers(0, k.traffic_max + 1)), start, cars)
    wind = float(rng.uniform(0.0, k.wind_max))
    latency = int(rng.integers(0, k.latency_steps_max + 1))
    faults = {"drop_rate": round(float(rng.uniform(0.0, k.drop_rate_max)), 4), "seed": int(rng.integers(0, 2 ** 31))}
    bursts = []
    for _ in range(int(rng.integers(0, 3))):
        b0 = float(rng.uniform(start + ACQUIRE_S + 3.0, k.duration - 2.0))
        bursts.append([round(b0, 3), round(b0 + float(rng.uniform(0.1, 0.8)), 3)])
    if bursts:
        faults["drop_bursts"] = sorted(bursts)
    noise = round(float(rng.uniform(0.0, k.noise_px_max)), 4)
    kinds = [e.pop("_kind") for e in traffic]
    desc = (f"Generated world (flatservo_common.world.generate, difficulty {difficulty}, seed {seed}, attempt {attempt}): "
            f"the car {', '.join(names) or 'still'}; {len(occluders)} occluder(s)"
            f"{' (' + ', '.join(o['kind'] for o in occluders) + ')' if occluders else ''}; "
            f"{len(traffic)} look-alike(s){' (' + ', '.join(kinds) + ')' if kinds else ''}; wind {wind:.1f} m/s; "
            f"latency {latency} steps; drops {faults['drop_rate']:.2f}{' + bursts' if bursts else ''}; point noise {noise:.2f} px.")
    world = {
        "name": f"world-{difficulty}-{seed}",
        "description": desc,
        "model": "dynamic",
        "duration": k.duration,
        "altitude": altitude,
        "quad_initial": {"x": 0.0, "y": 0.0, "z": round(z0 + sum(t["amp"] * math.sin(t["phase"]) for t in terms), 4),
                         "psi": round(theta0, 6)},
        "car_initial": car0,
        "motion": motion,
        "wind": {"speed": round(wind, 4), "direction_deg": round(float(rng.uniform(0.0, 360.0)), 3), "gusts": True},
        "camera": {"latency_s": latency / CONTROL_RATE, "faults": faults, "point_noise_px": noise},
        "evaluation": {"settle_s": 10.0},
    }
    if occluders:
        world["occluders"] = occluders
    if traffic:
        world["traffic"] = traffic
    return world


def _plain(x):
    """numpy scalars -> Python numbers, recursively (the world is written as YAML)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def generate_world(seed: int, difficulty: str = "default", cars: CarLimits | None = None,
                   airframe: AirframeLimits | None = None) -> dict:
    """The scenario file content of world `seed` at `difficulty`: the first draw (attempt 0, 1, ...) that is
    plausible and reachable (plausibility.world_problems). WorldError after MAX_ATTEMPTS draws."""
    from .scenario import parse_scenario

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise WorldError(f"seed must be an integer >= 0, got {seed!r}")
    knobs(difficulty)
    last = []
    for attempt in range(MAX_ATTEMPTS):
        world = _plain(_draw(int(seed), difficulty, attempt, cars))
        problems = world_problems(parse_scenario(world, f"generated:{difficulty}:{seed}"), cars, airframe)
        if not problems:
            return world
        last = problems
    raise WorldError(f"generated:{difficulty}:{seed}: no plausible, reachable draw in {MAX_ATTEMPTS} attempts; the last: "
                     f"{'; '.join(last[:3])}")


def knobs_table() -> list[dict]:
    """Every difficulty's knobs (docs/conventions.md renders them)."""
    return [{"difficulty": name, **asdict(k)} for name, k in DIFFICULTIES.items()]


__all__ = ["DIFFICULTIES", "Knobs", "WorldError", "generate_world", "knobs", "knobs_table"]
