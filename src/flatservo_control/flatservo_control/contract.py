"""The controller contract: what the simulator, the controller node and the analysis need of a tracking
controller, whichever mode made it (modes.ModeConfig.controller). No ROS imports.

`paper` and `improved` (flatness.FlatnessController) and `classic` (classic.VelocityController) implement it;
tests/test_classic.py holds every mode's controller to it (the same checks for each: the types, a hover
that holds, a step that moves it the right way, the clip counter). A new controller (a plug-in) implements
`compute`, `u1_clipped` and `altitude_gains` and is held to the same test by adding its mode.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from .flatness import FlatReference
from .gains import AltitudeGains


@runtime_checkable
class Controller(Protocol):
    """compute(state, ref, dt) -> (u1, u2, u3, u4): the inputs of eq. 1 (u1 the mass-normalised thrust [m/s^2],
    u2..u4 the Euler accelerations [rad/s^2]) for the measured 12-state (eq. 1's order) and the flat-output
    reference (FlatReference: x, y, z with 4 derivatives, psi with 2) over a control period dt [s]. A controller
    keeps its own memory (observers, filters) between calls; it never changes `state` or `ref`.
    u1_clipped: how many steps the thrust was cut to its bound. altitude_gains: eq. 5's (k11, k12), read at every
    step (a live parameter set replaces them)."""

    u1_clipped: int
    altitude_gains: AltitudeGains

    def compute(self, state, ref: FlatReference, dt: float) -> tuple[float, float, float, float]:
        ...
