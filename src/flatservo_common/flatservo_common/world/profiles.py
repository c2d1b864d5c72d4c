"""Time profiles used by scenarios: sums of sinusoids plus an offset (eq. 37, 38 and the
altitude profile of Sec. 4.2), with analytic derivatives; piecewise windows; sample tables.
No ROS imports.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import cached_property


@dataclass(frozen=True)
class SineTerm:
    """amp * sin(w * t + phase), w in rad/s."""

    amp: float
    w: float
    phase: float = 0.0


@dataclass(frozen=True)
class SinusoidSum:
    """f(t) = offset + slope * t + sum_i amp_i sin(w_i t + phase_i)."""

    offset: float = 0.0
    terms: tuple = ()
    slope: float = 0.0

    def value(self, t: float) -> float:
        v = self.offset + self.slope * t
        for k in self.terms:
            v += k.amp * math.sin(k.w * t + k.phase)
        return v

    def derivatives(self, t: float, order: int = 4) -> list[float]:
        """[f, f', ..., f^(order)] analytically: d^n/dt^n sin(a) = w^n sin(a + n pi/2), i.e. the
        cycle sin, cos, -sin, -cos (one sin and one cos per term)."""
        out = [self.offset + self.slope * t] + [0.0] * order
        if order >= 1:
            out[1] = self.slope
        for k in self.terms:
            a = k.w * t + k.phase
            s, c = math.sin(a), math.cos(a)
            cyc = (s, c, -s, -c)
            wn = k.amp
            for n in range(order + 1):
                out[n] += wn * cyc[n % 4]
                wn *= k.w
        return out


PROFILE_PARAM_FIELDS = ("offset", "slope", "amp", "w", "phase")
"""A SinusoidSum as flat parameters PREFIX_offset, PREFIX_slope [number] and PREFIX_amp, PREFIX_w,
PREFIX_phase [arrays of one length, a term each]: how the ibvs node takes z_d(t) (eq. 3-5's reference)."""


def sinsum_to_params(f: SinusoidSum, prefix: str) -> dict:
    """{PREFIX_offset: ..., PREFIX_amp: [...], ...} of f (inverse: sinsum_from_params)."""
    return {f"{prefix}_offset": float(f.offset), f"{prefix}_slope": float(f.slope),
            f"{prefix}_amp": [float(k.amp) for k in f.terms], f"{prefix}_w": [float(k.w) for k in f.terms],
            f"{prefix}_phase": [float(k.phase) for k in f.terms]}


def sinsum_from_params(offset: float, slope: float, amp, w, phase) -> SinusoidSum:
    """A SinusoidSum from sinsum_to_params' values; ValueError if the arrays differ in length or a
    value is not finite."""
    amp, w, phase = list(amp), list(w), list(phase)
    if not len(amp) == len(w) == len(phase):
        raise ValueError(f"amp, w and phase must have one value per term: got {len(amp)}, {len(w)} and {len(phase)}")
    vals = [offset, slope, *amp, *w, *phase]
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
        raise ValueError(f"every value must be a finite number, got {vals!r}")
    return SinusoidSum(float(offset), tuple(SineTerm(float(a), float(b), float(c)) for a, b, c in zip(amp, w, phase)), float(slope))


@dataclass(frozen=True)
class Window:
    """Wheel speeds (omega1, omega2) [rad/s] on t_start <= t < t_end."""

    t_start: float
    t_end: float
    omega1: SinusoidSum
    omega2: SinusoidSum


@dataclass(frozen=True)
class WheelProfile:
    """Car wheel speeds (omega1(t), omega2(t)): windows of sinusoid sums (eq. 37, eq. 38) or a
    table of (t, omega1, omega2) samples, linearly interpolated (ends held). Outside every
    window the wheels are still."""

    windows: tuple = ()
    table: tuple = ()

    @cached_property
    def _times(self) -> list:
        """The table's sample times (once: a lookup is a bisection, not a pass over the table)."""
        return [row[0] for row in self.table]

    def __call__(self, t: float) -> tuple[float, float]:
        if self.table:
            ts = self._times
            if t <= ts[0]:
                return self.table[0][1], self.table[0][2]
            if t >= ts[-1]:
                return self.table[-1][1], self.table[-1][2]
            i = bisect.bisect_right(ts, t)
            (t0, a0, b0), (t1, a1, b1) = self.table[i - 1], self.table[i]
            a = (t - t0) / (t1 - t0)
            return a0 + a * (a1 - a0), b0 + a * (b1 - b0)
        for w in self.windows:
            if w.t_start <= t < w.t_end:
                return w.omega1.value(t), w.omega2.value(t)
        return 0.0, 0.0

    def scaled(self, k: float) -> "WheelProfile":
        """Both wheel speeds times k at every instant (speed and yaw rate times k: the same path, k times faster)."""
        def sc(f: SinusoidSum) -> SinusoidSum:
            return SinusoidSum(k * f.offset, tuple(SineTerm(k * a.amp, a.w, a.phase) for a in f.terms), k * f.slope)

        if self.table:
            return WheelProfile(table=tuple((t, k * a, k * b) for t, a, b in self.table))
        return WheelProfile(windows=tuple(Window(w.t_start, w.t_end, sc(w.omega1), sc(w.omega2)) for w in self.windows))

    def first_motion_time(self) -> float:
        """Earliest time at which a wheel turns (start of the evaluation clock)."""
        if self.table:  # the samples are interpolated: a wheel turns from the still sample before the first moving one
            for i, (t, a, b) in enumerate(self.table):
                if abs(a) > 1e-9 or abs(b) > 1e-9:
                    return float(self.table[i - 1][0]) if i > 0 else float(t)
            return math.inf
        starts = [w.t_start for w in self.windows]
        return min(starts) if starts else math.inf
