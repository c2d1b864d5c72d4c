"""Loop 2 as one object: Dynamic IBVS (ibvs.py) + reference smoothing (reference.py), giving the
flat-output reference the controller tracks. Shared by the in-process simulator and the ibvs node.
Also the packing of that reference into named values (the /ibvs/reference message). No ROS."""
from __future__ import annotations

from typing import NamedTuple

from flatservo_vision.camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry
from flatservo_common.world.geofence import AltitudeFence

from .flatness import G0, FlatReference
from .ibvs import DynamicIBVS, IBVSOutput
from .modes import ModeConfig
from .reference import ReferenceSmoother
from .target_loss import TRACKING, AltitudeOffset


REFERENCE_NAMES = tuple(
    [f"{a}{s}" for a in ("x", "y", "z") for s in ("", "_d1", "_d2", "_d3", "_d4")]
    + ["psi", "psi_d1", "psi_d2", "gen_x", "gen_y", "gen_psi", "v_r", "omega_r", "x_m", "y_m", "t_meas",
       "target_state", "target_sigma"]
)
"""/ibvs/reference values: the flat outputs x, y, z with 4 derivatives and psi with 2 (eq. 28-31), the
virtual robot (x_r, y_r, psi_r, v_r, omega_r; eq. 6, 16), the image point in the virtual camera
(eq. 8), and t_meas: the stamp [s] of the newest frame whose detection the reference includes (NaN
before the first) -- what a latency measurement needs; target_state (0 tracking, 1 predicting, 2
searching: target_loss.py) and target_sigma, the estimate's 1-sigma position uncertainty [m] (inf: no
estimate)."""
_INDEX = {n: i for i, n in enumerate(REFERENCE_NAMES)}


def _span(first: str, n: int) -> slice:
    return slice(_INDEX[first], _INDEX[first] + n)


# where each part of the reference sits in REFERENCE_NAMES (derived from the names, not counted by hand)
_X, _Y, _Z, _PSI, _GEN = _span("x", 5), _span("y", 5), _span("z", 5), _span("psi", 3), _span("gen_x", 7)
_T_MEAS, _STATE, _SIGMA = _INDEX["t_meas"], _INDEX["target_state"], _INDEX["target_sigma"]


class TrajectoryGenerator:
    """step(t, dt, z_d derivatives) -> (FlatReference at t, IBVSOutput at t); then advances by dt.

    kinematic=True (Sec. 4.1): the reference is the raw generated pose (no smoothing).
    latency_s: the image pipeline's fixed latency, which the target-loss timeouts allow for.
    While the target is searched for, z_d(t) is raised by a smooth offset towards the search ceiling
    (target_loss.AltitudeOffset; exactly zero otherwise): the altitude reference the controller gets is
    the FlatReference's z, not z_d(t) alone. That z is then clamped into the altitude geofence (`fence`,
    flatservo_common.world.geofence.AltitudeFence: floor and ceiling, clamps counted)."""

    def __init__(self, camera: PinholeCamera, mode: ModeConfig, pose0, hood_height: float, kinematic: bool = False,
                 latency_s: float = 0.0, hood_area: float = CarGeometry().hood_area, meas_sigma_px: float | None = None,
                 fence: AltitudeFence | None = None):
        self.fence = AltitudeFence() if fence is None else fence
        extra = {"meas_sigma_px": meas_sigma_px} if meas_sigma_px is not None and mode.adaptive else {}
        self.ibvs = DynamicIBVS(camera, mode.ibvs_params(hood_height=hood_height, hood_area=hood_area, **extra), pose0,
                                latency_s)
        self.smoother = ReferenceSmoother(mode.smoother_params())
        self.smoother.reset(*pose0)
        self.schedule = mode.smoother_schedule()   # improved: the bandwidth follows the detections' noise
        self.tilt_budget = mode.adaptive           # improved: the acceleration bound is on the tilt (g + z_dd)
        self.a_scale_max = mode.a_scale_max
        self.g = G0
        self.kinematic = kinematic
        lp = self.ibvs.p.loss
        self.climb = AltitudeOffset(lp.climb_rate_mps, lp.descend_rate_mps)
        self.t_meas = float("nan")

    def measure(self, t, u, v, quad_pose, area=float("nan")) -> bool:
        """The detection (u, v) [px] of the frame stamped t (NaN: not seen), taken at quad_pose; area:
        its blob area [px] (NaN: unknown)."""
        self.t_meas = t
        return self.ibvs.measure(t, u, v, quad_pose, area)

    def step(self, t: float, dt: float, zd) -> tuple[FlatReference, IBVSOutput]:
        off = self.climb.step(dt, self.ibvs.tracker.climb_target(zd[0]))  # the state of the step before
        if off[0] or self.climb.active:
            zd = tuple(a + b for a, b in zip(zd, off))
        zd = self.fence.apply(zd)  # the geofence's floor and ceiling (flatservo_common.world.geofence)
        out = self.ibvs.step(t, dt, zd)
        if self.kinematic:
            rx, ry, rpsi = (out.x, out.x_dot, 0.0, 0.0, 0.0), (out.y, out.y_dot, 0.0, 0.0, 0.0), (out.psi, out.psi_dot, 0.0)
        else:
            jerk, snap, psi_dd = out.jerk_ff, out.snap_ff, out.psi_dd_ff
            if self.schedule is not None:
                self.smoother.params, w = self.schedule.settings(self.ibvs.noise_px())
                if w < 1.0:
                    jerk, snap, psi_dd = (w * jerk[0], w * jerk[1]), (w * snap[0], w * snap[1]), w * psi_dd
            a_scale = 1.0
            if self.tilt_budget:  # the bound is on the tilt, (g + z_dd) / g -- while tracking up to a_scale_max,
                # so that were the climb to stop at once the tilt would not pass the controller's cap
                top = self.a_scale_max if out.target_state == TRACKING else 1.0
                a_scale = min(top, max(0.0, (self.g + zd[2]) / self.g))
            rx, ry, rpsi = self.smoother.step(dt, (out.x, out.y), (out.x_dot, out.y_dot), out.psi, out.psi_dot, out.acc_ff,
                                              jerk, snap, psi_dd, a_scale)
        return FlatReference(tuple(rx), tuple(ry), tuple(zd), tuple(rpsi)), out


def make_generator(camera: PinholeCamera, mode: ModeConfig, pose0, hood_height: float, kinematic: bool = False,
                   latency_s: float = 0.0, hood_area: float = CarGeometry().hood_area, meas_sigma_px: float | None = None,
                   fence: AltitudeFence | None = None):
    """Loop 2 for `mode`: a TrajectoryGenerator, or for the classic baseline a classic.ClassicLoop around
    one (same interface: measure, step, ibvs, climb, smoother, t_meas). meas_sigma_px: the detections'
    nominal noise (improved; None: modes.MEAS_SIGMA_PX, exact projections). fence: the altitude geofence
    every commanded altitude is clamped into (None: flatservo_common.world.geofence's default floor and ceiling)."""
    gen = TrajectoryGenerator(camera, mode, pose0, hood_height, kinematic, latency_s, hood_area, meas_sigma_px, fence)
    if mode.variant == "classic":
        from .classic import ClassicLoop

        return ClassicLoop(gen, mode.classic_gains, hood_height)
    return gen


def pack_reference(ref: FlatReference, out: IBVSOutput, t_meas: float = float("nan")) -> list[float]:
    """Values in the order of REFERENCE_NAMES."""
    return [float(a) for a in (*ref.x, *ref.y, *ref.z, *ref.psi, out.x, out.y, out.psi, out.v_r, out.omega_r, out.x_m, out.y_m,
                               t_meas, out.target_state, out.target_sigma)]


class UnpackedReference(NamedTuple):
    flat: FlatReference
    gen: tuple           # (gen_x, gen_y, gen_psi, v_r, omega_r, x_m, y_m)
    t_meas: float
    target_state: int
    target_sigma: float


def unpack_reference(values) -> UnpackedReference:
    """Inverse of pack_reference."""
    v = [float(a) for a in values]
    if len(v) != len(REFERENCE_NAMES):
        raise ValueError(f"expected {len(REFERENCE_NAMES)} reference values, got {len(v)}")
    state = v[_STATE]
    if state not in (0.0, 1.0, 2.0):
        raise ValueError(f"target_state must be 0, 1 or 2, got {state!r}")
    return UnpackedReference(FlatReference(tuple(v[_X]), tuple(v[_Y]), tuple(v[_Z]), tuple(v[_PSI])),
                             tuple(v[_GEN]), v[_T_MEAS], int(state), v[_SIGMA])
