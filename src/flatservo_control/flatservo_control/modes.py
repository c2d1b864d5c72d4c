"""The two named controller modes used by every CLI and document. No ROS imports.

paper    — faithful: eq. 16-17 without target-motion compensation, reference smoothing without
           limits, the `paper` flatness controller (eq. 31 + eq. 35 with Table 1's gains).
classic  — the baseline the paper argues against (classic.py): classic IBVS (C&H 2006 eq. 5 on eq. 10's
           gimbal-realisable columns) giving a velocity screw, followed by a velocity-tracking
           quadrotor controller; the same detections, target estimator and target-loss handling,
           the same tilt limit and rotor limits as improved.
improved — exact feedback linearisation of the x/y chain, target-motion compensation,
           feasibility limits on the reference (tilt <= TILT_LIMIT_DEG, speed <= V_MAX_MPS), target loss as a
           designed mode (target_loss.py: gating, bounded prediction, search climb,
           confirmed re-acquisition), a disturbance observer, and
           faster tracking poles: Table 1 puts every x/y error pole at -1 rad/s, so any
           unmodelled acceleration d leaves a steady error k22/k24 * d = 6 d (3 m for a 5 m/s
           wind); improved places them at -5 (x, y) and -4 (yaw), with a disturbance observer
           whose double pole is at -20 rad/s.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .flatness import DisturbanceObserver, FlatnessController, G0
from .gains import AltitudeGains, ClassicGains, FlatnessGains, IBVSGains, TABLE1
from .ibvs import IBVSParams
from .reference import NoiseSchedule, SmootherParams
from .target_loss import LossPolicy

MODES = ("paper", "improved", "classic")
TILT_LIMIT_DEG = 30.0
"""improved: feasibility limit of the reference, tilt <= atan(a_max / g) (reference.py). 30 deg gives
a_max = 5.66 m/s^2: a car's lateral acceleration of 5 m/s^2 (slalom, U-turns) can be followed."""
PSI_DD_MAX = 2.0
"""improved: bound on the heading reference's acceleration [rad/s^2] (yaw authority about 4 rad/s^2,
reference.py: the rest is left to the attitude loop; 3 rad/s^2 saturated the rotors under noisy detections)."""
J_MAX, S_MAX = 30.0, 150.0
"""improved, noisy detections: bounds on the reference's jerk [m/s^3] and snap [m/s^4] per axis: attitude
rate <= ~3 rad/s and attitude acceleration <= ~15 rad/s^2 (x^(4) ~ g theta_dd). Chosen by the safety
fuzz test: 300 m/s^4 saturated the rotors on 1.2 % of the steps of a stream of noisy and jumping
detections; 150 never did in 200 streams."""
J_MAX_CLEAN, S_MAX_CLEAN = 80.0, 600.0
"""improved, clean detections (reference.NoiseSchedule): attitude rate <= ~8 rad/s, attitude acceleration
<= ~60 rad/s^2, about the rotors' ~68 rad/s^2 pitch authority at hover (eq. 2 with the default airframe);
what they cannot give is given up by the controller's desaturation (flatness.RotorBudget), yaw first,
and no tilt beyond TILT_CAP_DEG is asked (flatness._tilt_barrier)."""
REF_TILT_DEG = 33.0
"""improved: the reference's tilt limit (atan(a_max / (g + z_dd_d))); TILT_LIMIT_DEG stays the classic
baseline's and the safety envelope's reference (evaluation.SAFETY_ENVELOPE: TILT_LIMIT_DEG + 8)."""
IMM_Q = (0.1, 10.0, 1000.0)
"""improved: the target estimator's models (target_models.IMMTargetEstimator): white acceleration of the
constant-velocity model [m^2/s^3], white jerk of the constant-acceleration model [m^2/s^5], white snap of
the constant-jerk model [m^2/s^7]."""
IMM_P_STAY = 0.99
"""improved: probability that the target keeps its motion model from one frame to the next."""
MEAS_SIGMA_PX = 0.02
"""improved: the detections' nominal noise [px, 1 sigma] when they are exact projections of P (the
in-process simulator without --render); the estimator raises its own estimate from the innovations
(noisier detections are averaged), never below this."""
DETECTOR_SIGMA_PX = 0.15
"""improved: the nominal noise of the hood detector's centroid [px, 1 sigma] (docs/benchmarks.md 'vision':
its error against the exact projection, median about 0.12 px): what the ibvs node and simulate.py
--render assume. Its error is correlated from frame to frame (sub-pixel aliasing of a slowly moving
hood), so the innovations do not show it: it has to be stated."""
SMOOTHER_CLEAN = dict(omega=25.0, c_jerk=40.0, k_v=6.0, k_p=2.5)
"""improved: with clean detections (<= SIGMA_CLEAN_PX) the reference chain's gains (reference.
SmootherParams: poles about -4.4 +- 3.1j and -15.6 +- 8.8j, a fast acceleration stage); with noisy ones
(>= SIGMA_NOISY_PX) the chain of the paper mode (omega 12, k_v 4, k_p 2, critically damped acceleration
stage) and J_MAX, S_MAX; in between, interpolated (reference.NoiseSchedule)."""
SIGMA_CLEAN_PX, SIGMA_NOISY_PX = 0.1, 0.5
FLATNESS_POLES = (8.0, 4.0)
"""improved: the tracking controller's error poles (x, y at -8, yaw at -4; eq. 35 with exact
linearisation) and its disturbance observer's double pole (OBSERVER_POLE)."""
OBSERVER_POLE = 30.0
TILT_CAP_DEG = 36.0
"""improved: the tracking controller never asks for more tilt than this (flatness._tilt_barrier): a gust or a
transient that needs more costs position, not the safety envelope's tilt
bound (evaluation.SAFETY_ENVELOPE: 38 deg)."""
TILT_GUARD_DEG = 35.5
"""improved: from this tilt up to TILT_CAP_DEG the tilt barrier also allows for the motion of the vertical
thrust G (flatness._tilt_barrier), which a thrust easing off after a climb in strong
wind otherwise turns into tilt past the cap; with its own rate TILT_GUARD_RATE [1/s], stiffer than the
first barrier's 12 /s because it starts only 0.5 deg below the cap (a climb's thrust swinging by
+-2.5 m/s^2 under an impossible sideways demand: 37.4 deg at 12 /s, 36.5 deg at 30 /s; tests/test_flagship.py)."""
TILT_GUARD_RATE = 30.0
MIN_AREA_RATIO = 0.9
"""improved: a detection whose blob has less than this share of the hood's expected image area is
refused as partial (ibvs.IBVSParams.min_area_ratio; measured ratios of unoccluded hoods in docs/results.md)."""
AREA_TOLERANCE = 0.04
"""improved: ... and one whose share falls below what this track's whole hoods showed by more than this
(plus a half-pixel band: ibvs.DynamicIBVS.measure): 4 % of the hood cut biases its centroid by 2 % of the
hood's length (~1.5 px at 8 m); the whole hoods' shares of a rendered run vary by +-1 %."""
OMEGA_R_MAX = 5.0
"""improved: bound on the virtual robot's |omega_r| [rad/s] (ibvs.IBVSParams.omega_max): above any car
(eq. 37's spins at up to 4 rad/s; the library's cars <= 1.2 rad/s), far below what eq. 16's singularity asks."""
PSI_D_MAX = 2.0
"""improved: bound on the heading reference's rate [rad/s] (the quadrotor follows the car's heading
with it; the virtual robot may turn faster, the reference does not)."""
V_MAX_MPS = 12.0
"""improved: bound on the reference's horizontal speed [m/s] (the fastest car assumed, as
target_loss.LossPolicy.target_speed_max_mps): part of the safety envelope (docs/conventions.md)."""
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
    v_max: float = math.inf
    j_max: float = math.inf
    s_max: float = math.inf
    loss: LossPolicy = field(default_factory=lambda: LossPolicy(enabled=False))
    altitude_gains: AltitudeGains = field(default_factory=AltitudeGains)
    ibvs_gains: IBVSGains = field(default_factory=IBVSGains)
    classic_gains: ClassicGains = field(default_factory=ClassicGains)   # variant "classic" only
    adaptive: bool = False  # improved: IMM estimator, noise-scheduled reference, tilt budget, desaturation

    @property
    def a_scale_max(self) -> float:
        """improved: how far a climb may raise the reference's acceleration bound (g + z_dd) / g: up to
        tan(TILT_CAP_DEG) / tan(REF_TILT_DEG), so that if the climb ended at once the tilt would stay at
        the controller's cap."""
        return math.tan(math.radians(TILT_CAP_DEG)) / math.tan(math.radians(REF_TILT_DEG)) if self.adaptive else 1.0

    def ibvs_params(self, **overrides) -> IBVSParams:
        bounded = self.loss.enabled
        est = dict(target_model="imm", imm_q=IMM_Q, imm_p_stay=IMM_P_STAY, meas_sigma_px=MEAS_SIGMA_PX) if self.adaptive else {}
        return IBVSParams(gains=self.ibvs_gains, compensate=self.compensate,
                          hold_between_frames=not self.compensate, loss=self.loss,
                          omega_max=OMEGA_R_MAX if bounded else math.inf, v_r_max=2 * self.v_max if bounded else math.inf,
                          min_area_ratio=MIN_AREA_RATIO if bounded else 0.0,
                          area_tolerance=AREA_TOLERANCE if bounded else 0.0, **{**est, **overrides})

    def smoother_params(self) -> SmootherParams:
        return SmootherParams(a_max=self.a_max, psi_dd_max=self.psi_dd_max, v_max=self.v_max, j_max=self.j_max,
                              s_max=self.s_max, psi_d_max=PSI_D_MAX if self.loss.enabled else math.inf)

    def smoother_schedule(self) -> NoiseSchedule | None:
        """improved: the reference chain's bandwidth set by the detections' noise (reference.NoiseSchedule);
        None: fixed (smoother_params)."""
        if not self.adaptive:
            return None
        base = self.smoother_params()
        clean = dataclasses.replace(base, j_max=J_MAX_CLEAN, s_max=S_MAX_CLEAN, **SMOOTHER_CLEAN)
        return NoiseSchedule(clean, base, SIGMA_CLEAN_PX, SIGMA_NOISY_PX)

    def controller(self, u1_max: float = math.inf, g: float = G0, vehicle=None):
        """The tracking controller: compute(state, FlatReference, dt) -> (u1, u2, u3, u4). vehicle: the
        airframe (flatservo_common.world.vehicle.QuadrotorParams) whose rotor limits the improved controller
        desaturates against."""
        if self.variant == "classic":
            from .classic import VelocityController

            return VelocityController(self.classic_gains, self.altitude_gains, self.a_max, g=g, u1_max=u1_max)
        return FlatnessController(
            variant=self.variant, gains=self.flatness_gains, altitude_gains=self.altitude_gains,
            g=g, u1_max=u1_max, observer=DisturbanceObserver(omega=OBSERVER_POLE if self.adaptive else 20.0)
            if self.observer else None, vehicle=vehicle if self.adaptive else None,
            tilt_cap_deg=TILT_CAP_DEG if self.adaptive else math.inf,
            tilt_guard_deg=TILT_GUARD_DEG if self.adaptive else math.inf, guard_rate=TILT_GUARD_RATE,
        )


def mode_config(name: str) -> ModeConfig:
    if name == "paper":
        return ModeConfig("paper", "paper", TABLE1, compensate=False, a_max=math.inf, observer=False)
    if name == "improved":
        return ModeConfig("improved", "exact", FlatnessGains.poles(*FLATNESS_POLES), compensate=True,
                          a_max=G0 * math.tan(math.radians(REF_TILT_DEG)), observer=True, psi_dd_max=PSI_DD_MAX,
                          v_max=V_MAX_MPS, j_max=J_MAX, s_max=S_MAX, loss=LossPolicy(), adaptive=True)
    if name == "classic":
        return ModeConfig("classic", "classic", FlatnessGains.poles(5.0, 4.0), compensate=True,
                          a_max=G0 * math.tan(math.radians(TILT_LIMIT_DEG)), observer=False, v_max=V_MAX_MPS,
                          loss=LossPolicy())
    raise ValueError(f"unknown controller mode {name!r}; choose one of {', '.join(MODES)}")
