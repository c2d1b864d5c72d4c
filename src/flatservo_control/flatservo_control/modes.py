"""The two named controller modes used by every CLI and document. No ROS imports.

paper    — faithful: eq. 16-17 without target-motion compensation, reference smoothing without
           limits, the `paper` flatness controller (eq. 31 + eq. 35 with Table 1's gains).
improved — exact feedback linearisation of the x/y chain, target-motion compensation,
           feasibility limits on the reference (tilt <= 25 deg), a disturbance observer, and
           faster tracking poles: Table 1 puts every x/y error pole at -1 rad/s, so any
           unmodelled acceleration d leaves a steady error k22/k24 * d = 6 d (3 m for a 5 m/s
           wind); improved places them at -5 (x, y) and -4 (yaw), with a disturbance observer
           whose double pole is at -20 rad/s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .flatness import DisturbanceObserver, FlatnessController, G0
from .gains import AltitudeGains, FlatnessGains, IBVSGains, TABLE1
from .ibvs import IBVSParams
from .reference import SmootherParams

MODES = ("paper", "improved")
DEFAULT_MODE = "improved"


@dataclass(frozen=True)
class ModeConfig:
    name: str
    variant: str
    flatness_gains: FlatnessGains
    compensate: bool
    a_max: float
    observer: bool
    psi_dd_max: float = math.inf
    altitude_gains: AltitudeGains = field(default_factory=AltitudeGains)
    ibvs_gains: IBVSGains = field(default_factory=IBVSGains)

    def ibvs_params(self, **overrides) -> IBVSParams:
        return IBVSParams(gains=self.ibvs_gains, compensate=self.compensate,
                          hold_between_frames=not self.compensate, **overrides)

    def smoother_params(self) -> SmootherParams:
        return SmootherParams(a_max=self.a_max, psi_dd_max=self.psi_dd_max)

    def controller(self, u1_max: float = math.inf, g: float = G0) -> FlatnessController:
        return FlatnessController(
            variant=self.variant, gains=self.flatness_gains, altitude_gains=self.altitude_gains,
            g=g, u1_max=u1_max, observer=DisturbanceObserver() if self.observer else None,
        )


def mode_config(name: str) -> ModeConfig:
    if name == "paper":
        return ModeConfig("paper", "paper", TABLE1, compensate=False, a_max=math.inf, observer=False)
    if name == "improved":
        return ModeConfig("improved", "exact", FlatnessGains.poles(5.0, 4.0), compensate=True,
                          a_max=G0 * math.tan(math.radians(25.0)), observer=True, psi_dd_max=2.0)
    raise ValueError(f"unknown controller mode {name!r}; choose one of {', '.join(MODES)}")
