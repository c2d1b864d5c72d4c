"""Gain sets of the three loops and their validation (Hurwitz checks). No ROS imports."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class GainError(ValueError):
    """A gain set that does not give asymptotically stable error dynamics."""


def _binomial(p: float, n: int) -> tuple:
    """Coefficients (k_{n-1}, ..., k_0) of (s + p)^n without the leading 1."""
    c = np.poly(np.full(n, -p))[1:]
    return tuple(float(a) for a in c)


def check_hurwitz(name: str, coeffs) -> None:
    """Refuse a characteristic polynomial s^n + c1 s^(n-1) + ... + cn that is not Hurwitz."""
    coeffs = [float(c) for c in coeffs]
    if not all(math.isfinite(c) for c in coeffs):
        raise GainError(f"{name}: gains must be finite numbers, got {coeffs}")
    roots = np.roots([1.0] + coeffs)
    worst = max(r.real for r in roots)
    if worst >= 0.0:
        poly = " + ".join([f"s^{len(coeffs)}"] + [f"{c:g} s^{len(coeffs) - i - 1}" if len(coeffs) - i - 1 > 0
                                                   else f"{c:g}" for i, c in enumerate(coeffs)])
        raise GainError(
            f"{name}: gains {tuple(coeffs)} are refused: the error dynamics {poly} = 0 are not "
            f"asymptotically stable (root with real part {worst:+.3g}); choose gains whose "
            f"polynomial has all roots in the open left half-plane, e.g. (s+p)^{len(coeffs)}"
        )


@dataclass(frozen=True)
class AltitudeGains:
    """eq. 5: p^2 + k11 p + k12 must be Hurwitz. Paper (Sec. 4.2): k11 = 10, k12 = 25."""

    k11: float = 10.0
    k12: float = 25.0

    def __post_init__(self):
        check_hurwitz("altitude gains (k11, k12)", (self.k11, self.k12))


@dataclass(frozen=True)
class IBVSGains:
    """eq. 17: k1 > 0, k2 > 0. Paper (Sec. 4.2): k1 = k2 = 28."""

    k1: float = 28.0
    k2: float = 28.0

    def __post_init__(self):
        for n in ("k1", "k2"):
            v = getattr(self, n)
            if not (math.isfinite(v) and v > 0):
                raise GainError(f"IBVS gain {n} = {v!r} is refused: eq. 17 needs {n} > 0 for "
                                f"asymptotically stable image-error dynamics")


@dataclass(frozen=True)
class FlatnessGains:
    """eq. 35 gains: x (k21..k24), y (k31..k34), psi (k41, k42).

    Table 1: (4, 6, 4, 1), (4, 6, 4, 1), (2, 1): all error poles at s = -1, i.e. the
    binomial coefficients of (s+1)^4 and (s+1)^2. They act on the flat outputs' 4th
    (resp. 2nd) derivative (see flatness.py for the interpretation).
    """

    kx: tuple = (4.0, 6.0, 4.0, 1.0)
    ky: tuple = (4.0, 6.0, 4.0, 1.0)
    kpsi: tuple = (2.0, 1.0)

    def __post_init__(self):
        if len(self.kx) != 4 or len(self.ky) != 4 or len(self.kpsi) != 2:
            raise GainError("flatness gains need 4 x-gains, 4 y-gains and 2 psi-gains")
        check_hurwitz("x-channel gains (k21, k22, k23, k24)", self.kx)
        check_hurwitz("y-channel gains (k31, k32, k33, k34)", self.ky)
        check_hurwitz("yaw gains (k41, k42)", self.kpsi)

    @staticmethod
    def poles(p_xy: float, p_psi: float) -> "FlatnessGains":
        """All x/y error poles at -p_xy, yaw poles at -p_psi."""
        kxy = _binomial(p_xy, 4)
        return FlatnessGains(kx=kxy, ky=kxy, kpsi=_binomial(p_psi, 2))


TABLE1 = FlatnessGains()


@dataclass(frozen=True)
class ClassicGains:
    """The classic IBVS cascade (classic.py): lam, the image-error rate of C&H 2006 eq. 5 [1/s]; kv, the
    velocity loop [1/s]; w_att [rad/s] and zeta_att, the attitude PD loop; k_psi, the yaw-rate loop [1/s].
    A cascade needs each loop slower than the one inside it: lam < kv < w_att (refused otherwise).
    Defaults: the best of the gain sweep in docs/results.md (lam, kv, w_att: the highest success rate, then
    the lowest mean pixel RMS, over paper-4.2 with wind 0-10 m/s); yaw loop 4 /s like the improved
    controller's yaw poles."""

    lam: float = 4.0
    kv: float = 14.0
    w_att: float = 25.0
    zeta_att: float = 0.9
    k_psi: float = 4.0

    def __post_init__(self):
        for n in ("lam", "kv", "w_att", "zeta_att", "k_psi"):
            v = getattr(self, n)
            if not (math.isfinite(v) and v > 0):
                raise GainError(f"classic gain {n} = {v!r} is refused: must be finite and > 0")
        if not self.lam < self.kv < self.w_att:
            raise GainError(f"classic gains refused: a cascade needs lam < kv < w_att, got {self.lam:g}, {self.kv:g}, "
                            f"{self.w_att:g}")
