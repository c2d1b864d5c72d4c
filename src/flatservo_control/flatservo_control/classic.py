"""Classic IBVS baseline (`--controller classic`): the cascade the paper argues against. No ROS imports.

Image-based visual servoing as in Chaumette & Hutchinson, "Visual servo control, Part I: basic
approaches" (IEEE RAM 13(4), 2006), eq. 3-5 and 11, with the moving-target term of Part II
(IEEE RAM 14(1), 2007, Sec. "target tracking"), on the same single point P and known depth:

    e = s - s*,   s = (x_m, y_m) of eq. 8 (the measured image point),  Z = z - hood height (known depth)
    L_s: eq. 10, of which the gimbaled camera can realise only v_c = (v_x, v_y, v_z) and omega_z (its roll
         and pitch rates are held at zero by the gimbal), so its interaction matrix is eq. 10's columns
         1, 2, 3 and 6:   L = [[-1/Z, 0, x_m/Z,  y_m],
                               [0, -1/Z, y_m/Z, -x_m]]
    v_z is the altitude loop's (the same z_d(t) as the other controllers); the image law solves for the
    rest:  (v_x, v_y, omega_z) = L3^+ (-lambda e - L_z v_z)          (C&H 2006 eq. 5, L^+ Moore-Penrose)
    plus the target's estimated velocity as feed-forward (C&H 2007: -L^+ de/dt of the target's own
    motion; for a point on the ground moving at v_P that is +v_P for the camera), from the same
    constant-acceleration estimator and target-loss state machine as Dynamic IBVS (target_loss.py).

That velocity screw is what a standard velocity-tracking quadrotor controller then follows
(`VelocityController`): a_des = a_P + K_v (v_des - v) (horizontal, |a| <= g tan 30 deg as the improved
reference), attitude from the desired acceleration through eq. 29 (exact, any psi), attitude by a PD
loop (theta_dd = w^2 (theta_d - theta) - 2 zeta w theta_dot), yaw rate by a P loop, thrust by the
same altitude loop (eq. 3, 5) and the same rotor limits (the plant's). What it lacks by design is what
the paper adds: the reference is a velocity, not a flat trajectory with its derivatives, so attitude
lags the demanded acceleration (no jerk/snap feed-forward) and the screw is not shaped to be
realisable by the under-actuated airframe.

The screw and the image error are computed once per accepted frame (from the pose that frame was
taken at) and held until the next one, as an image-rate IBVS does.
"""
from __future__ import annotations

import math

from flatservo_common.world.car_model import CarGeometry

from .flatness import G0, FlatReference, altitude_new_input, altitude_thrust
from .gains import ClassicGains
from .ibvs import IBVSOutput
from .target_loss import TRACKING


def interaction_matrix(x_m: float, y_m: float, depth: float):
    """Eq. 10's columns (v_x, v_y, v_z, omega_z) for the image point (x_m, y_m) at depth Z [m]:
    d(x_m, y_m)/dt = L @ (v_x, v_y, v_z, omega_z) for a still point and a camera moving with that screw
    (camera_optical_frame: x along the heading, y to its right, z down)."""
    iz = 1.0 / depth
    return ((-iz, 0.0, x_m * iz, y_m),
            (0.0, -iz, y_m * iz, -x_m))


def classic_screw(x_m: float, y_m: float, x_star: float, y_star: float, depth: float, lam: float, v_z: float = 0.0):
    """C&H 2006 eq. 5 on the gimbaled camera: (v_x, v_y, omega_z) = L3^+ (-lambda e - L_z v_z), with L3
    the columns (v_x, v_y, omega_z) of `interaction_matrix` and L_z its v_z column (v_z is given: the
    altitude loop's). L3 is 2x3 of full row rank (its first 2x2 block is -I/Z), so
    L3^+ = L3^T (L3 L3^T)^-1."""
    (a0, a1, az, a3), (b0, b1, bz, b3) = interaction_matrix(x_m, y_m, depth)
    r0 = -lam * (x_m - x_star) - az * v_z
    r1 = -lam * (y_m - y_star) - bz * v_z
    # M = L3 L3^T (2x2, symmetric positive definite)
    m00 = a0 * a0 + a1 * a1 + a3 * a3
    m01 = a0 * b0 + a1 * b1 + a3 * b3
    m11 = b0 * b0 + b1 * b1 + b3 * b3
    det = m00 * m11 - m01 * m01
    y0 = (m11 * r0 - m01 * r1) / det
    y1 = (m00 * r1 - m01 * r0) / det
    return a0 * y0 + b0 * y1, a1 * y0 + b1 * y1, a3 * y0 + b3 * y1


class ClassicLoop:
    """Loop 2 of the classic cascade, with the TrajectoryGenerator's interface (generator.py):
    measure(t, u, v, pose, area) per frame, step(t, dt, z_d derivatives) -> (FlatReference, IBVSOutput)
    per control step. The FlatReference carries the velocity screw in world coordinates: x[1], y[1] the
    desired horizontal velocity, x[2], y[2] the target's estimated acceleration (feed-forward), z the
    altitude chain, psi[1] the desired yaw rate; x[0], y[0], psi[0] the integral of that velocity (for
    plots only; VelocityController does not use positions).

    Measurement gating, the target estimator and the target-loss state machine are Dynamic IBVS's
    (`ibvs`: a generator.TrajectoryGenerator's DynamicIBVS, of which only measure() and the tracker run),
    so both controllers see the same detections and differ only in the servo law and the tracking controller."""

    def __init__(self, generator, gains: ClassicGains, hood_height: float = CarGeometry().hood_height):
        self.inner = generator               # a TrajectoryGenerator: its ibvs, climb, smoother, t_meas
        self.ibvs, self.climb, self.smoother = generator.ibvs, generator.climb, generator.smoother
        self.fence = generator.fence
        self.k = gains
        self.hood_height = hood_height
        self.screw = None                    # (v_x, v_y, omega_z) in the camera frame, psi of its frame
        self.e = (math.nan, math.nan)
        self.x, self.y, self.psi = generator.ibvs.x, generator.ibvs.y, generator.ibvs.psi
        self.vz_cmd = 0.0

    @property
    def t_meas(self) -> float:
        return self.inner.t_meas

    def measure(self, t, u, v, quad_pose, area=math.nan) -> bool:
        ok = self.inner.measure(t, u, v, quad_pose, area)
        if ok:
            x_m, y_m = self.ibvs.camera.pixel_to_metric(u, v)                 # eq. 8
            depth = quad_pose[2] - self.hood_height                          # known depth
            lam = self.k.lam
            vx, vy, wz = classic_screw(x_m, y_m, self.ibvs.x_star, self.ibvs.y_star, depth, lam, -self.vz_cmd)
            self.screw = (vx, vy, wz, quad_pose[3])
            self.e = (x_m - self.ibvs.x_star, y_m - self.ibvs.y_star)
        return ok

    def step(self, t: float, dt: float, zd):
        off = self.climb.step(dt, self.ibvs.tracker.climb_target(zd[0]))
        if off[0] or self.climb.active:
            zd = tuple(a + b for a, b in zip(zd, off))
        zd = self.fence.apply(zd)  # the geofence's floor and ceiling (flatservo_common.world.geofence)
        self.vz_cmd = zd[1]
        state, pva, sigma = self.ibvs.tracker.step(t)  # the target-loss state and estimate (P, v_P, a_P) at t
        vxw = vyw = axw = ayw = psi_dot = 0.0
        if pva is not None:
            _, vP, aP, *_ = pva
            vxw, vyw = vP[0], vP[1]                                          # target-motion feed-forward
            axw, ayw = aP[0], aP[1]
        if self.screw is not None and state == TRACKING:
            vx, vy, wz, psi_f = self.screw
            c, s = math.cos(psi_f), math.sin(psi_f)
            vxw += vx * c + vy * s                                           # camera x: heading, y: right
            vyw += vx * s - vy * c
            psi_dot = -wz                                                    # omega_z about the downward axis
        ref = FlatReference((self.x, vxw, axw, 0.0, 0.0), (self.y, vyw, ayw, 0.0, 0.0), tuple(zd),
                            (self.psi, psi_dot, 0.0))
        self.x += vxw * dt
        self.y += vyw * dt
        self.psi += psi_dot * dt
        out = IBVSOutput(t, self.x, self.y, self.psi, vxw, vyw, psi_dot, math.hypot(vxw, vyw), -psi_dot,
                         self.e[0], self.e[1], pva is not None, (axw, ayw), target_state=state, target_sigma=sigma)
        return ref, out


class VelocityController:
    """The standard velocity-tracking quadrotor controller the classic screw is handed to (module
    docstring): compute(state, ref, dt) -> (u1, u2, u3, u4) with the FlatnessController's interface."""

    def __init__(self, gains: ClassicGains, altitude_gains, a_max: float, g: float = G0, u1_max: float = math.inf):
        self.k, self.altitude_gains, self.a_max, self.g, self.u1_max = gains, altitude_gains, a_max, g, u1_max
        self.u1_clipped = 0

    def compute(self, state, ref: FlatReference, dt: float):
        x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = state
        k, g = self.k, self.g
        nu_z = altitude_new_input(ref.z, z, vz, self.altitude_gains)                    # eq. 5
        u1 = altitude_thrust(nu_z, th, ph, g)                                # eq. 3
        if u1 > self.u1_max:
            u1 = self.u1_max
            self.u1_clipped += 1
        ax = ref.x[2] + k.kv * (ref.x[1] - vx)
        ay = ref.y[2] + k.kv * (ref.y[1] - vy)
        a = math.hypot(ax, ay)
        if a > self.a_max:
            ax, ay = ax * self.a_max / a, ay * self.a_max / a
        G = nu_z + g
        c, s = math.cos(ps), math.sin(ps)
        w0, w1 = (c * ax + s * ay) / G, (s * ax - c * ay) / G               # eq. 29: w = M(psi) a / G
        th_d = math.atan(w0)
        ph_d = math.atan(w1 * math.cos(th_d))
        w2, zeta = k.w_att * k.w_att, 2.0 * k.zeta_att * k.w_att
        u2 = w2 * (th_d - th) - zeta * wth
        u3 = w2 * (ph_d - ph) - zeta * wph
        u4 = k.k_psi * (ref.psi[1] - wps)
        return u1, u2, u3, u4

