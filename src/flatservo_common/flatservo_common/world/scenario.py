"""Scenario files: one YAML document per flight (scenarios/*.yaml). No ROS imports.

Parsed with yaml.safe_load (no tags, no eval) and validated key by key: a malformed file is
refused with a ScenarioError naming the file, the key and the reason. Schema (see
scenarios/paper-4.2.yaml for a commented example):

    name: str                      model: dynamic | kinematic        duration: s (> 0)
    altitude:   {offset: m, slope: m/s, terms: [{amp, w | w_pi, phase}]}   # z_d(t), inside the geofence
                                   # (geofence.py: >= 2.95 m with the default car, <= 120 m) all the run
    quad_initial: {x, y, z, psi}    car_initial: {x, y, theta}
    wheels: {windows: [{t_start, t_end, omega1: SUM, omega2: SUM}]} | {table: [[t, w1, w2], ...]}
    motion: {windows: [{t_start, t_end, v: SUM, omega: SUM}]} | {table: [[t, v, omega], ...]}
                                   # instead of wheels: car speed [m/s] and yaw rate [rad/s], turned
                                   # into wheel speeds by eq. 36 with the default CarGeometry (exact)
    wind: {speed, direction_deg, gusts, sigma_h, sigma_w, tau}           # optional
    occluders: [{kind: bridge|gantry|trees, x, y, length, width, height, yaw_deg}]   # optional
    camera: {latency_s, faults: {drop_rate, drop_bursts: [[t0, t1], ...], seed}, point_noise_px,
             width, height, fx, fy, cx, cy [px], rate [Hz]}                   # optional
    evaluation: {settle_s, targets: {METRIC: "<= X" | ">= X"}}            # optional; targets: the verdict
    target: {kind: hood | marker, id: 0..586, size_m: 0.1..0.8}         # optional: what marks P (car_model.TargetSpec;
                                   # marker: an AprilTag 36h11 on the hood, centred on P)
    traffic: [{name, car_initial: {x, y, theta}, wheels | motion}, ...]   # optional: look-alike cars, identical
                                   # to the target (same body, same hood colour; with a marker target each
                                   # carries another tag, id + 1 + i), each with its own motion
    vehicles: [{name, quad_initial, car_initial, wheels | motion, altitude, camera, controller}, ...]
                                   # optional, >= 2: several quadrotors, each following its own car; each
                                   # vehicle is the file with its own entries (scenarios/two-vehicles.yaml)

SUM is a number or {offset, slope, terms: [{amp, w | w_pi, phase}]} (profiles.SinusoidSum).
camera.latency_s is the image pipeline latency (rounded to control steps; simulate.py and
run_graph.py --latency-steps override it). camera.point_noise_px: Gaussian noise [px, 1 sigma per axis] on
the measured image point of the projection model (the in-process simulator without --render; a sweep's
pixel_noise axis overrides it).

`load_scenario("generated:DIFFICULTY:SEED")` is the generated world of that seed (generate.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from .car_model import CarGeometry, TargetSpec
from .geofence import altitude_floor, check_profile
from .occlusion import OCCLUDER_KINDS, CameraFaults, Occluder

from .profiles import SineTerm, SinusoidSum, WheelProfile, Window
from .wind import WindParams

SCENARIO_DIR = Path(__file__).resolve().parents[4] / "scenarios"


TARGET_METRICS = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "altitude_rms_m", "max_tilt_deg",
                  "visible_fraction", "time_lost_s", "reacquire_s_max", "min_altitude_m", "max_altitude_m",
                  "rotor_saturation_fraction")
"""Metrics (flatservo_experiments.evaluation) a scenario's evaluation.targets may bound."""


CAMERA_KEYS = ("width", "height", "fx", "fy", "cx", "cy", "rate")
"""camera: keys of a scenario: the camera model [px] and its frame rate [Hz]; cx, cy default to the centre."""


class ScenarioError(ValueError):
    pass


@dataclass(frozen=True)
class TrafficCar:
    """A look-alike car of a scenario's `traffic:` (the target's twin: same CarGeometry, same colours):
    its name (a ROS name: its /tf frame `traffic/NAME`), initial pose (x_v, y_v, theta_v) and wheel profile."""

    name: str
    initial: tuple
    wheels: WheelProfile


@dataclass(frozen=True)
class Scenario:
    name: str
    model: str
    duration: float
    altitude: SinusoidSum
    quad_initial: tuple  # (x, y, z, psi)
    car_initial: tuple   # (x, y, theta)
    wheels: WheelProfile
    wind: WindParams = field(default_factory=WindParams)
    settle_s: float = 20.0
    description: str = ""
    source: str = ""
    occluders: tuple = ()                                       # occlusion.Occluder
    camera_faults: CameraFaults = field(default_factory=CameraFaults)
    latency_s: float | None = None                              # None: the default pipeline latency
    targets: tuple = ()                                         # ((metric, "<=" | ">=", bound), ...): summary verdict
    camera_model: tuple = ()                                    # ((key, value), ...) of CAMERA_KEYS: the camera of the run
    vehicles: tuple = ()                                        # ((name, Scenario, controller or None), ...): several vehicles
    vehicle: str = ""                                           # this scenario's vehicle name in a multi-vehicle file
    target: TargetSpec = field(default_factory=TargetSpec)      # what marks P: the orange hood or an AprilTag
    traffic: tuple = ()                                         # TrafficCar: look-alike cars (identity lock)
    point_noise_px: float = 0.0                                 # camera.point_noise_px: noise on the projected point

    def traffic_marker_ids(self) -> tuple:
        """With a marker target: the tag id each look-alike carries (TargetSpec.look_alike_id)."""
        return tuple(self.target.look_alike_id(i) for i in range(len(self.traffic)))

    def camera_params(self) -> dict:
        """The scenario's camera (width, height, fx, fy, cx, cy [px], rate [Hz]); {} = the defaults
        (flatservo_vision.camera.PinholeCamera, 30 Hz). run_graph and simulate.py pass it to every user."""
        return dict(self.camera_model)

    def latency_steps(self, control_rate: int, default: int) -> int:
        """The scenario's image latency in control steps (default when it sets none)."""
        return default if self.latency_s is None else int(round(self.latency_s * control_rate))

    @property
    def motion_start(self) -> float:
        return self.wheels.first_motion_time()

    @property
    def eval_start(self) -> float:
        """Metrics window start: settle_s after the car starts moving."""
        return self.motion_start + self.settle_s

    def with_target(self, kind: str | None) -> "Scenario":
        """This scenario with P marked by `kind` ("hood" or "marker"; None: as the file says): a file's own
        marker (its id and size) is kept, else the default tag (car_model.TargetSpec)."""
        if kind is None or kind == self.target.kind:
            return self
        return replace(self, target=TargetSpec(kind))

    def with_traffic_moved(self, dx: float = 0.0, dy: float = 0.0, speed: float = 1.0) -> "Scenario":
        """This scenario with every look-alike moved dx [m] along its initial heading and dy [m] to its left, and
        its wheel speeds times `speed` (> 0: the same path, driven faster or slower)."""
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"traffic speed factor must be > 0, got {speed!r}")
        out = []
        for tc in self.traffic:
            x, y, th = tc.initial
            c, s = math.cos(th), math.sin(th)
            out.append(replace(tc, initial=(x + dx * c - dy * s, y + dx * s + dy * c, th), wheels=tc.wheels.scaled(speed)))
        return replace(self, traffic=tuple(out))

    def with_wind(self, speed: float, seed_gusts: bool = True, direction_deg: float | None = None) -> "Scenario":
        """This scenario with a mean wind of `speed` [m/s] (gusts on) blowing towards direction_deg
        (None: the scenario's direction, else 0 = +x)."""
        m = self.wind.mean
        if direction_deg is not None:
            direction = float(direction_deg)
        else:
            direction = math.degrees(math.atan2(m[1], m[0])) if math.hypot(m[0], m[1]) > 0 else 0.0
        return replace(self, wind=replace(WindParams.from_speed(speed, direction, gusts=seed_gusts),
                                          tau=self.wind.tau))


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, reason: str):
        raise ScenarioError(f"{self.source}: key '{key}': {reason}")

    def mapping(self, data, key, allowed, required=()):
        if not isinstance(data, dict):
            self.fail(key, f"expected a mapping, got {type(data).__name__}")
        for k in data:
            if k not in allowed:
                self.fail(f"{key}.{k}" if key else str(k), f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in required:
            if k not in data:
                self.fail(f"{key}.{k}" if key else k, "missing")
        return data

    def number(self, data, key, name, default=None, positive=False, nonneg=False):
        full = f"{key}.{name}" if key else name
        if name not in data:
            if default is None:
                self.fail(full, "missing")
            return float(default)
        v = data[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(full, f"expected a number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            self.fail(full, f"must be finite, got {v}")
        if positive and v <= 0:
            self.fail(full, f"must be > 0, got {v:g}")
        if nonneg and v < 0:
            self.fail(full, f"must be >= 0, got {v:g}")
        return v

    def sinsum(self, data, key) -> SinusoidSum:
        if isinstance(data, (int, float)) and not isinstance(data, bool):
            return SinusoidSum(offset=float(data))
        self.mapping(data, key, {"offset", "slope", "terms"})
        terms = data.get("terms", [])
        if not isinstance(terms, list):
            self.fail(f"{key}.terms", "expected a list of {amp, w | w_pi, phase}")
        out = []
        for i, tm in enumerate(terms):
            tk = f"{key}.terms[{i}]"
            self.mapping(tm, tk, {"amp", "w", "w_pi", "phase"}, ("amp",))
            if ("w" in tm) == ("w_pi" in tm):
                self.fail(tk, "give exactly one of 'w' (rad/s) or 'w_pi' (multiples of pi rad/s)")
            w = self.number(tm, tk, "w") if "w" in tm else math.pi * self.number(tm, tk, "w_pi")
            out.append(SineTerm(self.number(tm, tk, "amp"), w, self.number(tm, tk, "phase", 0.0)))
        return SinusoidSum(self.number(data, key, "offset", 0.0), tuple(out), self.number(data, key, "slope", 0.0))

    def table(self, rows, key, shape: str) -> list:
        """At least two rows of three finite numbers, the first (t) strictly increasing."""
        if not isinstance(rows, list) or len(rows) < 2:
            self.fail(key, f"expected a list of at least two {shape} rows")
        out = []
        for i, row in enumerate(rows):
            if (not isinstance(row, list) or len(row) != 3
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in row)):
                self.fail(f"{key}[{i}]", f"expected {shape} finite numbers, got {row!r}")
            if out and row[0] <= out[-1][0]:
                self.fail(f"{key}[{i}]", "times must increase strictly")
            out.append(tuple(float(x) for x in row))
        return out

    def wheels(self, data, key) -> WheelProfile:
        self.mapping(data, key, {"windows", "table"})
        if ("windows" in data) == ("table" in data):
            self.fail(key, "give exactly one of 'windows' or 'table'")
        if "table" in data:
            table = self.table(data["table"], f"{key}.table", "[t, omega1, omega2]")
            return WheelProfile(table=tuple(table))
        wins = data["windows"]
        if not isinstance(wins, list):
            self.fail(f"{key}.windows", "expected a list")
        out = []
        for i, w in enumerate(wins):
            wk = f"{key}.windows[{i}]"
            self.mapping(w, wk, {"t_start", "t_end", "omega1", "omega2"}, ("t_start", "t_end", "omega1", "omega2"))
            t0, t1 = self.number(w, wk, "t_start"), self.number(w, wk, "t_end")
            if t1 <= t0:
                self.fail(f"{wk}.t_end", f"must be > t_start ({t0:g}), got {t1:g}")
            out.append(Window(t0, t1, self.sinsum(w["omega1"], f"{wk}.omega1"), self.sinsum(w["omega2"], f"{wk}.omega2")))
        return WheelProfile(windows=tuple(out))


    def motion(self, data, key) -> WheelProfile:
        """Car speed v [m/s] and yaw rate omega [rad/s] -> wheel speeds, eq. 36 inverted with r a
        diameter: omega1 = 2 v / r - R omega / r, omega2 = 2 v / r + R omega / r (linear, so sums
        of sinusoids and interpolated tables map exactly)."""
        g = CarGeometry()
        a, b = 2.0 / g.r, g.R / g.r
        self.mapping(data, key, {"windows", "table"})
        if ("windows" in data) == ("table" in data):
            self.fail(key, "give exactly one of 'windows' or 'table'")
        if "table" in data:
            table = [(t, a * v - b * w, a * v + b * w) for t, v, w in self.table(data["table"], f"{key}.table", "[t, v, omega]")]
            return WheelProfile(table=tuple(table))
        wins = data["windows"]
        if not isinstance(wins, list):
            self.fail(f"{key}.windows", "expected a list")
        out = []

        def lin(p: SinusoidSum, q: SinusoidSum, ca: float, cb: float) -> SinusoidSum:
            return SinusoidSum(ca * p.offset + cb * q.offset,
                               tuple(SineTerm(ca * k.amp, k.w, k.phase) for k in p.terms)
                               + tuple(SineTerm(cb * k.amp, k.w, k.phase) for k in q.terms),
                               ca * p.slope + cb * q.slope)
        for i, w in enumerate(wins):
            wk = f"{key}.windows[{i}]"
            self.mapping(w, wk, {"t_start", "t_end", "v", "omega"}, ("t_start", "t_end", "v"))
            t0, t1 = self.number(w, wk, "t_start"), self.number(w, wk, "t_end")
            if t1 <= t0:
                self.fail(f"{wk}.t_end", f"must be > t_start ({t0:g}), got {t1:g}")
            v, om = self.sinsum(w["v"], f"{wk}.v"), self.sinsum(w.get("omega", 0.0), f"{wk}.omega")
            out.append(Window(t0, t1, lin(v, om, a, -b), lin(v, om, a, b)))
        return WheelProfile(windows=tuple(out))

    def occluders(self, data, key) -> tuple:
        if not isinstance(data, list):
            self.fail(key, "expected a list of {kind, x, y, length, width, height, yaw_deg}")
        out = []
        for i, o in enumerate(data):
            ok = f"{key}[{i}]"
            self.mapping(o, ok, {"kind", "x", "y", "length", "width", "height", "yaw_deg"},
                         ("x", "y", "length", "width", "height"))
            kind = o.get("kind", "bridge")
            if kind not in OCCLUDER_KINDS:
                self.fail(f"{ok}.kind", f"expected one of {', '.join(OCCLUDER_KINDS)}, got {kind!r}")
            out.append(Occluder(self.number(o, ok, "x"), self.number(o, ok, "y"),
                                self.number(o, ok, "length", positive=True), self.number(o, ok, "width", positive=True),
                                self.number(o, ok, "height", positive=True),
                                math.radians(self.number(o, ok, "yaw_deg", 0.0)), kind))
        return tuple(out)

    def camera(self, data, key):
        self.mapping(data, key, {"latency_s", "faults", "point_noise_px"} | set(CAMERA_KEYS))
        latency = self.number(data, key, "latency_s", nonneg=True) if "latency_s" in data else None
        model = {}
        for k in CAMERA_KEYS:
            if k in data:
                v = self.number(data, key, k, positive=k != "cx" and k != "cy", nonneg=True)
                if k in ("width", "height"):
                    if v != int(v):
                        self.fail(f"{key}.{k}", f"expected a whole number of pixels, got {v!r}")
                    v = int(v)
                model[k] = v
        faults = CameraFaults()
        if data.get("faults") is not None:
            fk = f"{key}.faults"
            f = self.mapping(data["faults"], fk, {"drop_rate", "drop_bursts", "seed"})
            rate = self.number(f, fk, "drop_rate", 0.0, nonneg=True)
            if rate >= 1.0:
                self.fail(f"{fk}.drop_rate", f"must be < 1, got {rate:g}")
            bursts = f.get("drop_bursts", [])
            if not isinstance(bursts, list):
                self.fail(f"{fk}.drop_bursts", "expected a list of [t_start, t_end]")
            bl = []
            for i, b in enumerate(bursts):
                if (not isinstance(b, list) or len(b) != 2
                        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in b)
                        or b[1] <= b[0]):
                    self.fail(f"{fk}.drop_bursts[{i}]", f"expected [t_start, t_end] with t_end > t_start, got {b!r}")
                bl.append((float(b[0]), float(b[1])))
            seed = f.get("seed", 0)
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                self.fail(f"{fk}.seed", f"expected an integer >= 0, got {seed!r}")
            faults = CameraFaults(rate, tuple(bl), seed)
        noise = self.number(data, key, "point_noise_px", 0.0, nonneg=True)
        return latency, faults, model, noise

    def traffic(self, data, key) -> tuple:
        import re

        if not isinstance(data, list):
            self.fail(key, "expected a list of {name, car_initial, wheels | motion}")
        out, names = [], set()
        for i, e in enumerate(data):
            k = f"{key}[{i}]"
            self.mapping(e, k, {"name", "car_initial", "wheels", "motion"}, ("car_initial",))
            name = e.get("name", f"car{i + 1}")
            if not isinstance(name, str) or not re.fullmatch(VEHICLE_NAME, name):
                self.fail(f"{k}.name", f"expected a ROS name (letters, digits, _; a letter first), got {name!r}")
            if name in names:
                self.fail(f"{k}.name", f"{name!r} is used twice")
            names.add(name)
            c = self.mapping(e["car_initial"], f"{k}.car_initial", {"x", "y", "theta"}, ("x", "y"))
            pose = (self.number(c, f"{k}.car_initial", "x"), self.number(c, f"{k}.car_initial", "y"),
                    self.number(c, f"{k}.car_initial", "theta", 0.0))
            if ("wheels" in e) == ("motion" in e):
                self.fail(f"{k}.wheels", "give exactly one of 'wheels' (wheel speeds) or 'motion' (speed and yaw rate)")
            wheels = self.wheels(e["wheels"], f"{k}.wheels") if "wheels" in e else self.motion(e["motion"], f"{k}.motion")
            out.append(TrafficCar(name, pose, wheels))
        return tuple(out)

    def target(self, data, key) -> TargetSpec:
        self.mapping(data, key, {"kind", "id", "size_m"}, ("kind",))
        kind = data["kind"]
        if kind not in ("hood", "marker"):
            self.fail(f"{key}.kind", f"expected 'hood' or 'marker', got {kind!r}")
        mid = data.get("id", 0)
        if isinstance(mid, bool) or not isinstance(mid, int):
            self.fail(f"{key}.id", f"expected an integer, got {mid!r}")
        size = self.number(data, key, "size_m", TargetSpec.size_m, positive=True)
        try:
            return TargetSpec(kind, mid, size)
        except ValueError as exc:
            self.fail(key, str(exc))


VEHICLE_KEYS = {"name", "quad_initial", "car_initial", "wheels", "motion", "altitude", "camera", "controller"}
"""What a `vehicles:` entry may set for its quadrotor (and the car it follows); the rest is the file's."""
VEHICLE_NAME = r"[A-Za-z][A-Za-z0-9_]*"

TOP_KEYS = {"vehicles", "name", "description", "model", "duration", "altitude", "quad_initial", "car_initial",
            "wheels", "motion", "wind", "occluders", "camera", "evaluation", "target", "traffic"}


def parse_scenario(data, source: str = "<scenario>") -> Scenario:
    """A scenario file's content -> Scenario. With `vehicles: [{name, quad_initial, car_initial, wheels |
    motion, altitude, camera, controller}, ...]` (at least two, names unique, ROS names): each vehicle is
    the file's scenario with its own entries, in `vehicles` ((name, Scenario, controller or None), ...),
    and the returned Scenario is the first vehicle's."""
    if isinstance(data, dict) and data.get("vehicles") is not None:
        return _parse_vehicles(data, source)
    r = _Reader(source)
    r.mapping(data, "", TOP_KEYS, ("name", "model", "duration", "altitude", "quad_initial", "car_initial"))
    name = data["name"]
    if not isinstance(name, str) or not name:
        r.fail("name", "expected a non-empty string")
    model = data["model"]
    if model not in ("dynamic", "kinematic"):
        r.fail("model", f"expected 'dynamic' or 'kinematic', got {model!r}")
    duration = r.number(data, "", "duration", positive=True)
    alt = r.sinsum(data["altitude"], "altitude")
    why = check_profile(alt, duration, altitude_floor())  # the geofence's floor: the envelope's 2 m, the car's roof + clearance
    if why:
        r.fail("altitude", why)
    q = r.mapping(data["quad_initial"], "quad_initial", {"x", "y", "z", "psi"}, ("x", "y", "z"))
    quad0 = (r.number(q, "quad_initial", "x"), r.number(q, "quad_initial", "y"),
             r.number(q, "quad_initial", "z", nonneg=True), r.number(q, "quad_initial", "psi", 0.0))
    c = r.mapping(data["car_initial"], "car_initial", {"x", "y", "theta"}, ("x", "y"))
    car0 = (r.number(c, "car_initial", "x"), r.number(c, "car_initial", "y"), r.number(c, "car_initial", "theta", 0.0))
    if ("wheels" in data) == ("motion" in data):
        r.fail("wheels", "give exactly one of 'wheels' (wheel speeds) or 'motion' (speed and yaw rate)")
    wheels = r.wheels(data["wheels"], "wheels") if "wheels" in data else r.motion(data["motion"], "motion")
    occluders = r.occluders(data["occluders"], "occluders") if data.get("occluders") is not None else ()
    latency, faults, cam_model, noise = (r.camera(data["camera"], "camera") if data.get("camera") is not None
                                         else (None, CameraFaults(), {}, 0.0))
    wind = WindParams()
    if "wind" in data and data["wind"] is not None:
        w = r.mapping(data["wind"], "wind", {"speed", "direction_deg", "gusts", "sigma_h", "sigma_w", "tau"})
        gusts = w.get("gusts", True)
        if not isinstance(gusts, bool):
            r.fail("wind.gusts", f"expected true or false, got {gusts!r}")
        base = WindParams.from_speed(r.number(w, "wind", "speed", 0.0, nonneg=True),
                                     r.number(w, "wind", "direction_deg", 0.0), gusts)
        wind = replace(base, tau=r.number(w, "wind", "tau", 2.0, positive=True),
                       sigma_h=r.number(w, "wind", "sigma_h", nonneg=True) if "sigma_h" in w else None,
                       sigma_w=r.number(w, "wind", "sigma_w", nonneg=True) if "sigma_w" in w else None)
    settle, targets = 20.0, []
    if "evaluation" in data and data["evaluation"] is not None:
        e = r.mapping(data["evaluation"], "evaluation", {"settle_s", "targets"})
        settle = r.number(e, "evaluation", "settle_s", 20.0, nonneg=True)
        for metric, text in r.mapping(e.get("targets") or {}, "evaluation.targets", TARGET_METRICS).items():
            parts = str(text).split()
            try:
                op, bound = parts
                bound = float(bound)
                assert op in ("<=", ">=") and math.isfinite(bound)
            except (ValueError, AssertionError):
                r.fail(f"evaluation.targets.{metric}", f'expected "<= NUMBER" or ">= NUMBER", got {text!r}')
            targets.append((str(metric), op, bound))
    desc = data.get("description", "")
    target = r.target(data["target"], "target") if data.get("target") is not None else TargetSpec()
    traffic = r.traffic(data["traffic"], "traffic") if data.get("traffic") is not None else ()
    return Scenario(name, model, duration, alt, quad0, car0, wheels, wind, settle, str(desc), source,
                    occluders, faults, latency, tuple(targets), tuple(sorted(cam_model.items())), target=target,
                    traffic=traffic, point_noise_px=noise)


def _parse_vehicles(data: dict, source: str) -> Scenario:
    import re

    r = _Reader(source)
    entries = data["vehicles"]
    if not isinstance(entries, list) or len(entries) < 2:
        r.fail("vehicles", "expected a list of at least two vehicles (one vehicle: leave 'vehicles' out)")
    if data.get("traffic") is not None:
        r.fail("traffic", "look-alike traffic is for a single-vehicle scenario (leave out 'vehicles' or 'traffic')")
    base = {k: v for k, v in data.items() if k != "vehicles"}
    out, names = [], set()
    for i, e in enumerate(entries):
        key = f"vehicles[{i}]"
        r.mapping(e, key, VEHICLE_KEYS, ("name",))
        name = e["name"]
        if not isinstance(name, str) or not re.fullmatch(VEHICLE_NAME, name):
            r.fail(f"{key}.name", f"expected a ROS name (letters, digits, _; a letter first), got {name!r}")
        if name in names:
            r.fail(f"{key}.name", f"{name!r} is used twice")
        names.add(name)
        controller = e.get("controller")
        if controller is not None and not isinstance(controller, str):
            r.fail(f"{key}.controller", f"expected a controller mode name, got {controller!r}")
        d = dict(base)
        if "wheels" in e or "motion" in e:
            d.pop("wheels", None)
            d.pop("motion", None)
        d.update({k: v for k, v in e.items() if k not in ("name", "controller")})
        sc = parse_scenario(d, f"{source}: {key} ({name})")
        out.append((name, replace(sc, vehicle=name, source=source), controller))
    first = out[0][1]
    return replace(first, vehicles=tuple(out))


GENERATED_PREFIX = "generated:"


def generated_name(difficulty: str, seed: int) -> str:
    """The scenario name of a generated world: generated:DIFFICULTY:SEED."""
    return f"{GENERATED_PREFIX}{difficulty}:{int(seed)}"


def parse_generated_name(name: str) -> tuple[str, int]:
    """"generated:DIFFICULTY:SEED" -> (difficulty, seed); ScenarioError if malformed (checked without generating)."""
    from .generate import DIFFICULTIES

    parts = str(name).split(":")
    if len(parts) != 3 or parts[0] + ":" != GENERATED_PREFIX or not parts[2].isdigit():
        raise ScenarioError(f"{name!r}: a generated world is named generated:DIFFICULTY:SEED (e.g. generated:default:7)")
    if parts[1] not in DIFFICULTIES:
        raise ScenarioError(f"{name!r}: difficulty must be one of {', '.join(DIFFICULTIES)}, got {parts[1]!r}")
    return parts[1], int(parts[2])


def load_generated(name: str) -> Scenario:
    """"generated:DIFFICULTY:SEED" -> that generated world (ScenarioError on a malformed name or a bad difficulty)."""
    from .generate import WorldError, generate_world

    difficulty, seed = parse_generated_name(name)
    try:
        return parse_scenario(generate_world(seed, difficulty), name)
    except WorldError as exc:
        raise ScenarioError(str(exc)) from None


def list_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path: str) -> Scenario:
    """A scenario by name (scenarios/<name>.yaml), by path to a YAML file, or a generated world
    ("generated:DIFFICULTY:SEED", generate.py)."""
    if str(name_or_path).startswith(GENERATED_PREFIX):
        return load_generated(str(name_or_path))
    p = Path(name_or_path)
    if not (p.suffix in (".yaml", ".yml") or p.exists()):
        p = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not p.exists():
            raise ScenarioError(f"unknown scenario {name_or_path!r}: not a file, and not one of "
                                f"{', '.join(list_scenarios())}")
    if not p.is_file():
        raise ScenarioError(f"{p}: no such scenario file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{p}: not valid YAML: {exc}") from None
    return parse_scenario(data, str(p))
