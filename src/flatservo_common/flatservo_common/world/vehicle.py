"""The vehicle description every package shares (no ROS imports): the quadrotor's airframe
parameters of eq. 1-2 -- the plant integrates with them, the controllers take g and the thrust
limit u1_max from them."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from flatservo_common.jit import kernel

G = 9.81


@dataclass(frozen=True)
class QuadrotorParams:
    """Airframe parameters (symbols of eq. 1-2).

    Defaults: a 1.5 kg, 450 mm-class quadrotor (F450-type frame, 10" props), values of the
    order reported for such frames (e.g. the F450 identifications in the literature and the
    X4 data of Bouabdallah's thesis scaled to mass). They are documented in docs/conventions.md.

    mass m [kg], arm l [m] (effective moment arm of eq. 2), inertia (I1, I2, I3) [kg m^2],
    C [m] force-to-moment factor of eq. 2, per-rotor thrust limits [N] (thrust-to-weight 2.2),
    drag (K1..K6) of eq. 1 (default 0 as in the paper).
    """

    mass: float = 1.5
    arm: float = 0.225
    inertia: tuple = (0.029, 0.029, 0.055)
    moment_factor: float = 0.016
    thrust_min: float = 0.0
    thrust_max: float = 8.1
    drag: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    g: float = G

    def __post_init__(self) -> None:
        if not (self.mass > 0 and self.arm > 0 and self.moment_factor > 0):
            raise ValueError("mass, arm and moment_factor must be > 0")
        if len(self.inertia) != 3 or min(self.inertia) <= 0:
            raise ValueError(f"inertia must be three positive numbers, got {self.inertia}")
        if len(self.drag) != 6 or min(self.drag) < 0:
            raise ValueError(f"drag must be six non-negative numbers (K1..K6), got {self.drag}")
        if not (0 <= self.thrust_min < self.thrust_max):
            raise ValueError("need 0 <= thrust_min < thrust_max")
        if 4 * self.thrust_max <= self.mass * self.g:
            raise ValueError("4*thrust_max must exceed the weight, or the quadrotor cannot hover")

    @property
    def u1_max(self) -> float:
        return 4.0 * self.thrust_max / self.mass

    @cached_property
    def unmixer_rows(self) -> tuple:
        """The inverse of eq. 2 as rows: T_i = row_i . u (computed once per airframe)."""
        return tuple(tuple(float(a) for a in row) for row in np.linalg.inv(self.mixer()))

    def thrusts_for(self, u) -> tuple:
        """Inverse of eq. 2: the rotor thrusts T1..T4 that realise u = (u1, u2, u3, u4) (before clipping)."""
        u1, u2, u3, u4 = u
        return thrusts(self.unmixer_rows, float(u1), float(u2), float(u3), float(u4))

    def mixer(self) -> np.ndarray:
        """eq. 2 as a matrix: u = M @ T."""
        m, arm, C = self.mass, self.arm, self.moment_factor
        I1, I2, I3 = self.inertia
        return np.array([
            [1 / m, 1 / m, 1 / m, 1 / m],
            [-arm / I1, -arm / I1, arm / I1, arm / I1],
            [-arm / I2, arm / I2, arm / I2, -arm / I2],
            [C / I3, -C / I3, C / I3, -C / I3],
        ])


@kernel
def thrusts(rows, u1, u2, u3, u4):
    """Inverse of eq. 2 on the rows of the unmixer (QuadrotorParams.unmixer_rows): T_i = row_i . (u1, u2, u3, u4)."""
    r0, r1, r2, r3 = rows
    return (r0[0] * u1 + r0[1] * u2 + r0[2] * u3 + r0[3] * u4, r1[0] * u1 + r1[1] * u2 + r1[2] * u3 + r1[3] * u4,
            r2[0] * u1 + r2[1] * u2 + r2[2] * u3 + r2[3] * u4, r3[0] * u1 + r3[1] * u2 + r3[2] * u3 + r3[3] * u4)
