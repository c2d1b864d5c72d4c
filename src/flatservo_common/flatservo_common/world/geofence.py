"""The altitude geofence: a floor and a ceiling under and over every altitude setpoint. No ROS.

The floor is the safety envelope's minimum altitude (MIN_ALTITUDE_M, 2 m above the ground:
flatservo_experiments.evaluation.SAFETY_ENVELOPE) or the followed car's roof plus ROOF_CLEARANCE_M,
whichever is higher: with the default car (roof 1.45 m, car_model.CarGeometry) 2.95 m. The
clearance (1.5 m) is ours: a 0.5 m rotor radius of downwash and prop guard above the roof plus 1 m
for the altitude loop's own overshoot (measured under 0.3 m in the library's scenarios) and a car
taller than the default one. The ceiling (120 m) is the usual legal limit for small unmanned
aircraft (EU open category, FAA part 107: 400 ft).

Two uses, one rule:
- check_profile: a desired altitude profile z_d(t) (profiles.SinusoidSum, eq. 3-5's reference)
  that leaves [floor, ceiling] anywhere in the run is refused -- by the scenario schema
  (scenario.py) and by the ibvs node's parameters (a user may drive it without a scenario);
- AltitudeFence.apply: at run time every commanded altitude (z_d(t) plus the target-loss search's
  climb) is clamped into [floor, ceiling] with its derivatives held at zero, and counted -- what a
  real vehicle needs whatever its setpoints' source.
"""
from __future__ import annotations

import math

from .car_model import CarGeometry
from .profiles import SinusoidSum

MIN_ALTITUDE_M = 2.0
"""The safety envelope's minimum altitude above the ground [m]."""
ROOF_CLEARANCE_M = 1.5
"""The stated clearance over the followed car's roof [m] (module docstring)."""
MAX_ALTITUDE_M = 120.0
"""The ceiling [m] (module docstring)."""


def altitude_floor(roof_height_m: float = CarGeometry().roof_height) -> float:
    """max(MIN_ALTITUDE_M, roof + ROOF_CLEARANCE_M) [m]: 2.95 m for the default car."""
    return max(MIN_ALTITUDE_M, float(roof_height_m) + ROOF_CLEARANCE_M)


def profile_extremes(z: SinusoidSum, duration_s: float | None) -> tuple[float, float, float, float]:
    """(z_min, t at z_min, z_max, t at z_max) of z_d(t) on [0, duration_s]. duration_s None: on
    t >= 0 unbounded -- a nonzero slope then leaves every bound (-inf/inf at t = inf), and the sinusoids
    are bounded by offset -/+ sum |amp| (reached for one term; approached for several).
    On a bounded run the profile is sampled at 1/50 of its fastest period (at most 10 ms) and the ends."""
    if duration_s is None:
        span = sum(abs(k.amp) for k in z.terms)
        lo, hi = z.offset - span, z.offset + span
        if z.slope < 0:
            lo = -math.inf
        if z.slope > 0:
            hi = math.inf
        return lo, math.inf if lo == -math.inf else 0.0, hi, math.inf if hi == math.inf else 0.0
    lo, tlo, hi, thi = math.inf, 0.0, -math.inf, 0.0
    for t in _grid(z, duration_s):
        v = z.value(t)
        if v < lo:
            lo, tlo = v, t
        if v > hi:
            hi, thi = v, t
    return lo, tlo, hi, thi


def _grid(z: SinusoidSum, duration_s: float):
    w = max((abs(k.w) for k in z.terms), default=0.0)
    dt = min(0.01, (2 * math.pi / w) / 50 if w > 0 else 0.01)
    n = max(1, math.ceil(duration_s / dt))
    return (min(duration_s, i * dt) for i in range(n + 1))


def check_profile(z: SinusoidSum, duration_s: float | None, floor_m: float, ceiling_m: float = MAX_ALTITUDE_M) -> str | None:
    """None if floor_m <= z_d(t) <= ceiling_m on the whole run, else why not: the first time it leaves
    the fence and its extreme."""
    lo, tlo, hi, thi = profile_extremes(z, duration_s)
    for bad, bound, word, ext, t_ext, sign in ((lo < floor_m, floor_m, "dips below the altitude floor", lo, tlo, -1),
                                               (hi > ceiling_m, ceiling_m, "rises above the altitude ceiling", hi, thi, 1)):
        if not bad:
            continue
        if math.isinf(ext):
            return f"z_d(t) {word} {bound:g} m as t grows ({'negative' if sign < 0 else 'positive'} slope, unbounded run)"
        if duration_s is None:
            return f"z_d(t) {word} {bound:g} m: it reaches {ext:.3g} m"
        first = next(t for t in _grid(z, duration_s) if sign * (z.value(t) - bound) > 0)
        return f"z_d(t) {word} {bound:g} m: first at t = {first:.3g} s, {ext:.3g} m at t = {t_ext:.3g} s"
    return None


class AltitudeFence:
    """apply(zd) -> zd clamped into [floor_m, ceiling_m]: a setpoint outside is replaced by the bound
    with zero derivatives (hold there); `clamped` counts the steps clamped, `last` is the last clamped
    altitude asked for (NaN: none)."""

    def __init__(self, floor_m: float | None = None, ceiling_m: float = MAX_ALTITUDE_M):
        self.floor = altitude_floor() if floor_m is None else float(floor_m)
        self.ceiling = float(ceiling_m)
        if not (math.isfinite(self.floor) and math.isfinite(self.ceiling) and 0.0 < self.floor < self.ceiling):
            raise ValueError(f"altitude fence: need 0 < floor < ceiling, got floor {self.floor!r}, ceiling {self.ceiling!r}")
        self.clamped = 0
        self.last = math.nan

    def apply(self, zd):
        z = zd[0]
        if self.floor <= z <= self.ceiling:
            return zd
        self.clamped += 1
        self.last = z
        bound = self.floor if not z > self.ceiling else self.ceiling  # (NaN: to the floor)
        return (bound,) + (0.0,) * (len(zd) - 1)
