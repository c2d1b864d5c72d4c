"""Dynamic IBVS trajectory generation (paper Sec. 3.2, eq. 6-17). No ROS imports.

The camera is treated as a differential-drive robot (eq. 6) moving at the known depth; one
image point S = (x_m, y_m) (eq. 8) drives it through the inverse planar interaction matrix
(eq. 14) and the linearising law (eq. 16-17). Integrating eq. 6 gives (x_d, y_d, psi_d).

Sign convention (docs/conventions.md): omega_r is the rotation about the optical axis, which
points DOWN, so with a Z-up world psi_dot = -omega_r (eq. 6 writes psi_dot = omega_r).

Loop closure. eq. 12 assumes the camera moves exactly with (v_r, omega_r); the real camera is
carried by a quadrotor that lags the generated trajectory. Fed with the raw measurement, the
generator would see that lag as image error and the loop would run through the quadrotor's
dynamics. Instead each measurement is back-projected to the hood plane with the quadrotor's
*measured* pose at the image's time stamp (known depth, as the paper assumes), and the
generator runs a *virtual camera* at the generated pose: the virtual feature is the projection
of that point into the virtual camera. Between images the point is held (paper mode) or
predicted by the target-motion estimator (improved mode). The generator's own loop is then
exactly the one of eq. 12-17: e_dot = -k e with k1 = k2 = 28, independent of the vehicle.

Target-motion compensation (beyond the paper). With a moving target eq. 12 gains a term:
    x_m_dot = -v_r/Z + y_m omega_r + (v_P . h)/Z,     y_m_dot = -x_m omega_r + (v_P . r)/Z
(h: heading, r: right axis, v_P: velocity of P). A proportional law therefore trails by
about f |v_P| / (Z k) pixels. A constant-acceleration Kalman filter on the back-projected points
estimates v_P from the images and the quadrotor's measured state only; its contribution is
subtracted in the auxiliary inputs (eq. 17), which restores e_dot = -k e for a moving target.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flatservo_vision.camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry

from .gains import IBVSGains
from .taylor import trailer_feedforward
from .target_loss import SEARCHING, LossPolicy, TargetTracker

NOMINAL_DEPTH_M = 4.0
"""Depth [m] at which the measurement noise meas_sigma_px is converted to metres (the paper's
altitude, 5 m, less the hood height)."""
DESIRED_XM = 0.27
"""x* of the desired image point (eq. 8 metric coordinates; y* = 0): on the image's horizontal axis,
ahead of the principal point, which puts the camera above the car's axle at the nominal altitude.
With the default 640x480, fx = 400 camera: u* = 320 + 400 * 0.27 = 428 px, v* = 240 px."""


def desired_px(camera: PinholeCamera) -> tuple[float, float]:
    """The desired image point (u*, v*) [px] for `camera` (eq. 8 of (DESIRED_XM, 0)): the one source of
    it for the nodes, the simulator and the evaluation."""
    return camera.metric_to_pixel(DESIRED_XM, 0.0)


MIN_DEPTH_M = 0.1
"""A detection taken from less than this above the hood plane is refused (back-projection guard)."""


AREA_SHARE_ALPHA = 0.05
"""Weight of one accepted detection in the learnt share of the expected hood area (DynamicIBVS.measure):
about 20 frames, so a hood sliding under an edge over a few frames barely moves it."""


@dataclass(frozen=True)
class IBVSParams:
    """gains: eq. 17 (paper: k1 = k2 = 28). desired_px: the desired image of P (Fig. 5) [px]; None (the
    default): x* = DESIRED_XM = 0.27, y* = 0, i.e. on the horizontal axis through the principal point
    (v* = c_v), ahead of it (u* = c_u + 0.27 fx: 428 px for the default camera), which puts the camera
    above the car's axle (flatservo_common.world.car_model.CarGeometry).
    hood_height: known height of P above the ground [m]; depth = z - hood_height.
    compensate: target-motion compensation (improved mode).
    hold_between_frames: evaluate eq. 16 once per image and hold (v_r, omega_r) until the next one
    (paper mode: the law as a discrete-time controller at the camera rate; with k T = 28/30 the
    image error contracts by |1 - k T| = 0.07 per frame). Otherwise the law runs at every step on
    the virtual feature predicted by the target estimator (improved mode).
    xm_min: eq. 14 guard on |x_m|.
    loss: the target-loss policy (target_loss.py; improved mode enables it, paper holds the last
    detection forever as published).
    omega_max, v_r_max: bounds on the virtual robot's rates (improved mode). eq. 16 is singular at
    x_m = 0: a point far to the side (a jump, a re-acquisition, the search's held point) asks for
    omega_r = k2 y_m / x_m, hundreds of rad/s, and the yaw reference would spin the quadrotor until
    its rotors saturate. Beyond the bound the robot turns towards P at omega_max (sign of y_m: the
    turn that brings P ahead; no chattering as x_m crosses 0) with v_r from eq. 12's first row, so
    x_m still obeys eq. 17. Within the bounds (not reached while tracking a car) the law is exact."""

    gains: IBVSGains = field(default_factory=IBVSGains)
    desired_px: tuple | None = None  # None: (x*, y*) = (DESIRED_XM, 0) in the camera's pixels
    hood_height: float = 0.9
    compensate: bool = False
    hold_between_frames: bool = False
    xm_min: float = 0.02
    jerk_psd: float = 30.0      # Kalman filter process noise q [m^2/s^5]
    meas_sigma_px: float = 0.5   # Kalman filter measurement noise [px]
    loss: LossPolicy = field(default_factory=lambda: LossPolicy(enabled=False))  # target_loss.py
    target_model: str = "ca"     # "ca": TargetEstimator; "ct": target_models.TurnRateEstimator; "imm": IMMTargetEstimator
    imm_q: tuple = (0.5, 30.0, 400.0)  # imm: white acceleration / jerk / snap of its CV / CA / CJ models
    imm_p_stay: float = 0.97     # imm: probability that the model stays the same from one frame to the next
    accel_psd: float = 4.0       # ct: white acceleration [m^2/s^3]
    turn_psd: float = 2.0        # ct: white turn-rate acceleration [rad^2/s^3]
    hood_area: float = CarGeometry().hood_area  # hood area [m^2]
    min_area_ratio: float = 0.0  # improved: detections whose blob is smaller than this share of the hood's
    #                              expected image area are refused ('partial': occluded or clipped, biased)
    area_tolerance: float = 0.0  # improved: ... or smaller than the share whole hoods of this track have shown
    #                              by more than this (+ the half-pixel band 2/sqrt(area_px)); see measure
    omega_max: float = math.inf  # bound on |omega_r| [rad/s] (improved mode)
    v_r_max: float = math.inf    # bound on |v_r| [m/s] (improved mode)


class TargetEstimator:
    """Kalman filter of P's world (x, y), one decoupled filter per axis.

    improved mode: constant-acceleration model, state (p, v, a), white-jerk process noise of
    spectral density q [m^2/s^5]; paper mode (estimate_velocity=False): the last measurement is
    held (v = a = 0), which is exactly what the paper's law sees between images.
    The measurement noise adapts to the innovations (improved): while their normalised square,
    smoothed, stays below NIS_ABOVE (about 3x its expected value) r is the nominal one; above, r
    grows in proportion, so a detector far noisier than assumed is averaged rather than followed.
    """

    NIS_ALPHA = 0.1     # smoothing of the normalised innovation squared
    NIS_ABOVE = 3.0     # measurement noise inflated only when the mean NIS exceeds this (expected: 1 per axis)
    R_SCALE_MAX = 1e4   # at most 100x the nominal measurement std

    def __init__(self, jerk_psd: float, meas_sigma_m: float, estimate_velocity: bool):
        self.q, self.r2_nominal = jerk_psd, meas_sigma_m ** 2
        self.r2 = self.r2_nominal
        self.nis = 1.0
        self.estimate_velocity = estimate_velocity
        self.t = None
        self.x = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        self.P = [None, None]

    @property
    def ready(self) -> bool:
        return self.t is not None

    def continue_noise(self, prev) -> None:
        """As target_models.IMMTargetEstimator.continue_noise: a new track starts from the noise (the
        mean NIS) that the last track of the same detector learnt."""
        if isinstance(prev, TargetEstimator):
            self.nis, self.r2 = prev.nis, prev.r2

    def _predict(self, dt: float) -> None:
        F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        q = self.q
        Q = q * np.array([[dt ** 5 / 20, dt ** 4 / 8, dt ** 3 / 6],
                          [dt ** 4 / 8, dt ** 3 / 3, dt ** 2 / 2],
                          [dt ** 3 / 6, dt ** 2 / 2, dt]])
        for i in range(2):
            self.x[i] = list(F @ np.asarray(self.x[i]))
            self.P[i] = F @ self.P[i] @ F.T + Q

    def update(self, t: float, xy) -> None:
        if self.t is None or not self.estimate_velocity:
            self.t = t
            self.x = [[float(xy[0]), 0.0, 0.0], [float(xy[1]), 0.0, 0.0]]
            self.P = [np.diag([self.r2, 1.0, 1.0]) for _ in range(2)]
            return
        if t > self.t:
            self._predict(t - self.t)
            self.t = t
        nis = 0.0
        for i in range(2):
            P = self.P[i]
            S = P[0, 0] + self.r2
            K = P[:, 0] / S
            innov = xy[i] - self.x[i][0]
            nis += innov * innov / S / 2
            self.x[i] = [float(a + k * innov) for a, k in zip(self.x[i], K)]
            self.P[i] = P - np.outer(K, P[0, :])
        # innovation-based adaptation: detections much noisier than assumed (a poor detector, heavy
        # image noise) inflate the measurement noise instead of being followed into the reference
        self.nis += self.NIS_ALPHA * (nis - self.nis)
        self.r2 = self.r2_nominal * min(max(1.0, self.nis / self.NIS_ABOVE), self.R_SCALE_MAX)

    def position_var(self, t: float) -> tuple:
        """Predicted variance [m^2] of P's x and y at time t (no state change): grows as the filter
        coasts (target_loss uses it for the gate and reports its square root)."""
        dt = max(0.0, t - self.t)
        f = np.array([1.0, dt, dt * dt / 2])
        q = self.q * dt ** 5 / 20
        return tuple(float(f @ self.P[i] @ f) + q for i in range(2))

    def at(self, t: float):
        """Predicted position, velocity and acceleration of P at time t (no state change)."""
        dt = t - self.t
        p = tuple(a[0] + a[1] * dt + a[2] * dt * dt / 2 for a in self.x)
        v = tuple(a[1] + a[2] * dt for a in self.x)
        return p, v, (self.x[0][2], self.x[1][2])


@dataclass
class IBVSOutput:
    """Generated trajectory at one instant (the robot of eq. 6) and the law's internals."""

    t: float
    x: float
    y: float
    psi: float
    x_dot: float
    y_dot: float
    psi_dot: float
    v_r: float
    omega_r: float
    x_m: float
    y_m: float
    has_target: bool
    acc_ff: tuple = (0.0, 0.0)  # improved: the robot's acceleration, jerk and snap and psi's acceleration along the
    jerk_ff: tuple = (0.0, 0.0)  # converged law's trajectory (taylor.trailer), the reference smoother's feed-forward
    snap_ff: tuple = (0.0, 0.0)
    psi_dd_ff: float = 0.0
    target_state: int = SEARCHING  # target_loss.TRACKING / PREDICTING / SEARCHING
    target_sigma: float = math.inf  # 1-sigma position uncertainty of the estimate [m]


class DynamicIBVS:
    """The trajectory generator of Sec. 3.2 with the loop closure described above."""

    def __init__(self, camera: PinholeCamera, params: IBVSParams, pose0, latency_s: float = 0.0):
        self.camera, self.p = camera, params
        self.x, self.y, self.psi = (float(a) for a in pose0)
        if params.desired_px is None:
            self.desired_px = desired_px(camera)
            self.x_star, self.y_star = DESIRED_XM, 0.0
        else:
            self.desired_px = tuple(params.desired_px)
            self.x_star, self.y_star = camera.pixel_to_metric(*params.desired_px)  # eq. 8
        if abs(self.x_star) < params.xm_min:
            raise ValueError("the desired image point must not lie on the vertical axis through the "
                             "principal point (eq. 14 needs x* != 0)")
        sigma_m = params.meas_sigma_px / camera.fx * NOMINAL_DEPTH_M
        if params.target_model == "ct" and params.compensate:
            from .target_models import TurnRateEstimator

            def factory():
                return TurnRateEstimator(params.accel_psd, params.turn_psd, sigma_m)
        elif params.target_model == "imm" and params.compensate:
            from .target_models import IMMTargetEstimator

            def factory():
                return IMMTargetEstimator(sigma_m, *params.imm_q, p_stay=params.imm_p_stay)
        else:
            def factory():
                return TargetEstimator(params.jerk_psd, sigma_m, params.compensate)
        self.tracker = TargetTracker(params.loss, factory, latency_s)
        self.measurements = 0
        self.rejected = 0
        self.rejections = {"not_visible": 0, "off_image": 0, "geometry": 0, "partial": 0, "gated": 0}
        self.guard_hits = 0
        self.rate_limited = 0
        self._fresh = False
        self.area_share = None  # whole hoods' share of the expected image area, learnt (see measure)
        self._held = (0.0, 0.0, math.nan, math.nan)
        self._search_depth = None  # improved: the virtual camera's depth while SEARCHING (see step)

    def noise_px(self) -> float:
        """The target estimator's current measurement-noise estimate [px, 1 sigma, at the nominal
        depth]; the nominal one before the first detection."""
        est = self.tracker.est
        r2 = est.r2 if est is not None else (self.p.meas_sigma_px / self.camera.fx * NOMINAL_DEPTH_M) ** 2
        return math.sqrt(r2) * self.camera.fx / NOMINAL_DEPTH_M

    def measure(self, t: float, u: float, v: float, quad_pose, area: float = math.nan) -> bool:
        """Add the image point (u, v) [px] taken at time t from the measured pose (x, y, z, psi);
        area: the detector's blob area [px] (NaN: unknown, not checked).

        Rejected and counted (by reason in `rejections`): a NaN point (target not visible), a point
        off the sensor (improved mode), an impossible geometry (camera less than MIN_DEPTH_M above
        the hood plane), a blob smaller than min_area_ratio of the hood's expected image area
        (fx fy A / Z^2 at the known depth: partly occluded or clipped by the border, so its centroid is
        biased; improved mode), and a detection outside the tracker's gate. Returns True when
        accepted (a candidate of a tentative track counts as accepted input, not as a rejection).

        Partial blobs (improved, area_tolerance > 0): whole hoods show a steady share s of the expected
        area (rendered: 1.006-1.02, anti-aliased edges; projection: 1), learnt as `area_share`, a
        running mean (weight AREA_SHARE_ALPHA) over accepted detections. A blob is refused when its
        share is below max(min_area_ratio, s (1 - area_tolerance - 2 / sqrt(A_px))), A_px the
        expected area: 2 / sqrt(A_px) is a half-pixel band around a square blob of that area (what
        pixel noise and anti-aliasing move). A blob cut by 10 % (a bridge's edge) shifts its centroid
        by 5 % of the hood's length, 3.5 px at 8 m, which the filter reads as -9 m/s^2: before the
        learnt share, min_area_ratio (0.9 of the geometric area) let it through whenever s > 1.
        """
        why = None
        depth = quad_pose[2] - self.p.hood_height if math.isfinite(quad_pose[2]) else math.nan
        if not (math.isfinite(u) and math.isfinite(v)):
            why = "not_visible"
        elif self.p.loss.enabled and not self.camera.in_image(u, v):
            why = "off_image"
        elif not depth > MIN_DEPTH_M:
            why = "geometry"
        share = math.nan
        if why is None and self.p.min_area_ratio > 0 and math.isfinite(area):
            expected = self.camera.fx * self.camera.fy * self.p.hood_area / depth ** 2
            share = area / expected
            floor = self.p.min_area_ratio
            if self.area_share is not None and self.p.area_tolerance > 0:
                floor = max(floor, self.area_share * (1.0 - self.p.area_tolerance - 2.0 / math.sqrt(expected)))
            if share < floor:
                why = "partial"
        if why is None:
            xy = self.camera.backproject_to_height(u, v, quad_pose, self.p.hood_height)
            verdict = self.tracker.measure(t, xy)
            if verdict == "gated":
                why = "gated"
            else:
                if verdict == "accepted" and math.isfinite(share):
                    a = self.area_share
                    self.area_share = share if a is None else a + AREA_SHARE_ALPHA * (share - a)
                cam = self.camera
                self.tracker.image_position(t, (u - cam.cx) / (cam.width / 2), (v - cam.cy) / (cam.height / 2))
        if why is not None:
            self.rejected += 1
            self.rejections[why] += 1
            return False
        self.measurements += 1
        self._fresh = True
        return True

    def step(self, t: float, dt: float, z_d) -> IBVSOutput:
        """Law at time t (eq. 16-17) on the virtual camera at depth z_d - hood_height; then
        integrate eq. 6 over dt. Returns the generated pose and rates at t. z_d: the altitude
        reference, or (z_d, z_d', z_d'', ...) -- its derivatives enter the improved mode's feed-forward."""
        zd = tuple(z_d) if isinstance(z_d, (tuple, list)) else (z_d,)
        depth = zd[0] - self.p.hood_height
        v_r = omega_r = 0.0
        x_m = y_m = math.nan
        acc_ff = jerk_ff = snap_ff = (0.0, 0.0)
        psi_dd_ff = 0.0
        bounded = False
        state, pva, sigma = self.tracker.step(t)
        has = pva is not None
        if self.p.compensate and self.p.loss.enabled:
            # SEARCHING (improved): the virtual camera keeps the depth it had when the search began, so
            # the search's climb widens the view around the predicted P instead of backing the camera
            # away from it (at the desired x* the camera sits x* Z behind P: 1.1 m at 4.1 m, 2.4 m at 9 m)
            if state == SEARCHING and self._search_depth is None:
                self._search_depth = depth
            elif state != SEARCHING:
                self._search_depth = None
            if self._search_depth is not None:
                depth, zd = self._search_depth, (self._search_depth + self.p.hood_height,)
        if has and self.p.hold_between_frames and not self._fresh:
            v_r, omega_r, x_m, y_m = self._held
        elif has:
            P, vP, aP, *higher = pva  # higher: the jerk, from an estimator that has it
            c, s = math.cos(self.psi), math.sin(self.psi)
            dx, dy = P[0] - self.x, P[1] - self.y
            x_m, y_m = (dx * c + dy * s) / depth, (dx * s - dy * c) / depth   # eq. 8 in the virtual camera
            k = self.p.gains
            th_x = k.k1 * (self.x_star - x_m)                                 # eq. 17 (x* constant)
            th_y = k.k2 * (self.y_star - y_m)
            if self.p.compensate:
                th_x -= (vP[0] * c + vP[1] * s) / depth
                th_y -= (vP[0] * s - vP[1] * c) / depth
                if len(zd) > 1:  # the depth's own rate (a climb, a descent): d(X/Z)/dt = X_dot/Z - (X/Z) Z_dot/Z
                    th_x += x_m * zd[1] / depth
                    th_y += y_m * zd[1] / depth
            xm = x_m
            if abs(xm) < self.p.xm_min:
                xm = math.copysign(self.p.xm_min, xm if xm != 0 else self.x_star)
                self.guard_hits += 1
            v_r = -depth * th_x - depth * y_m / xm * th_y                      # eq. 16
            omega_r = -th_y / xm
            if abs(omega_r) > self.p.omega_max:   # improved: bounded robot (see IBVSParams)
                # turn towards P at the bound (the sign that moves P ahead: x_m_dot = y_m omega_r),
                # and keep the first row of eq. 12 exact: x_m_dot = -v_r/Z + y_m omega_r = th_x
                omega_r = math.copysign(self.p.omega_max, y_m)
                v_r = -depth * (th_x - y_m * omega_r)
                self.rate_limited += 1
                bounded = True
            if abs(v_r) > self.p.v_r_max:
                v_r = math.copysign(self.p.v_r_max, v_r)
                self.rate_limited += 1
                bounded = True
            if self.p.compensate and not bounded:  # the converged law's trajectory, differentiated (taylor.py)
                d_ders = [self.x_star * (zd[0] - self.p.hood_height)] + [self.x_star * a for a in zd[1:5]]
                acc_ff, jerk_ff, snap_ff, psi_dd_ff = trailer_feedforward((P, vP, aP, *higher), d_ders, self.psi)
            self._held, self._fresh = (v_r, omega_r, x_m, y_m), False
        psi_dot = -omega_r                      # omega_r turns about the downward optical axis
        out = IBVSOutput(t, self.x, self.y, self.psi, v_r * math.cos(self.psi), v_r * math.sin(self.psi),
                         psi_dot, v_r, omega_r, x_m, y_m, has, acc_ff, jerk_ff, snap_ff, psi_dd_ff, state, sigma)
        # eq. 6, integrated exactly for constant (v_r, psi_dot) over dt
        dpsi = psi_dot * dt
        if abs(dpsi) < 1e-9:
            self.x += v_r * dt * math.cos(self.psi + dpsi / 2)
            self.y += v_r * dt * math.sin(self.psi + dpsi / 2)
        else:
            rad = v_r / psi_dot
            self.x += rad * (math.sin(self.psi + dpsi) - math.sin(self.psi))
            self.y -= rad * (math.cos(self.psi + dpsi) - math.cos(self.psi))
        self.psi += dpsi
        return out
