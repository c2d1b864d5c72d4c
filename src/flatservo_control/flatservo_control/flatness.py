"""Altitude loop (eq. 3-5) and flatness-based tracking control (eq. 28-35). No ROS imports.

Notation (paper's symbols): flat outputs F1 = z, F2 = x, F3 = y, F4 = psi; theta pitch,
phi roll (ZYX Euler). With u1 from the altitude loop the horizontal dynamics are eq. 28:

    [x_dd, y_dd] = G * M(psi) @ w,   G = Nu_z + g,   w = (tan(theta), tan(phi)/cos(theta)),
    M(psi) = [[cos psi, sin psi], [sin psi, -cos psi]]      (M is symmetric and M @ M = I)

so eq. 29 is w = M(psi) [x_dd, y_dd] / G. Differentiating twice makes (x^(4), y^(4)) affine in
(theta_dd, phi_dd) = (u2, u3) (and in psi_dd = u4): that is the exact flat map used both by
the open-loop inputs of eq. 31 and by the exact feedback-linearising controller.

Errata handled here (documented in docs/conventions.md):
* eq. 31 prints cos(psi_d) y_dd_d inside arctan; eq. 29 (and the derivation) give sin(psi_d).
* eq. 33-35 are small-angle with psi ~ 0: theta_dd ~ x^(4)/g but phi_dd ~ -y^(4)/g (roll tilts
  the thrust towards -y, first line of eq. 28). Our `paper` controller keeps eq. 35's
  structure but maps the correction through M(psi) (which is the psi ~ 0 sign fix for roll
  and restores psi), and divides it by g as eq. 34 does, so Table 1's binomial gains place
  the error poles where they were designed, (s+1)^4.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .gains import AltitudeGains, FlatnessGains, TABLE1

G0 = 9.81
COS_TILT_MIN = 0.25  # eq. 3 guard: cos(theta)cos(phi) is kept >= this (tilt <= 75.5 deg)


# ---------------------------------------------------------------------------------------
# Flat-output reference: what the IBVS trajectory generator hands to the controller
# ---------------------------------------------------------------------------------------
@dataclass
class FlatReference:
    """Desired flat outputs and derivatives at one instant.

    x[i], y[i] = i-th time derivative (i = 0..4) of x_d, y_d; z[i] of z_d (i = 0..4);
    psi[i] (i = 0..2) of psi_d.
    """

    x: tuple = (0.0,) * 5
    y: tuple = (0.0,) * 5
    z: tuple = (0.0,) * 5
    psi: tuple = (0.0,) * 3


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# ---------------------------------------------------------------------------------------
# eq. 3 and eq. 5: altitude loop
# ---------------------------------------------------------------------------------------
def altitude_new_input(zd, z: float, z_dot: float, gains: AltitudeGains) -> float:
    """eq. 5: Nu_z = z_dd_d + k11 (z_dot_d - z_dot) + k12 (z_d - z); zd = (z_d, z_dot_d, z_dd_d, ...)."""
    return zd[2] + gains.k11 * (zd[1] - z_dot) + gains.k12 * (zd[0] - z)


def altitude_thrust(nu_z: float, theta: float, phi: float, g: float = G0, disturbance_z: float = 0.0) -> float:
    """eq. 3: u1 = (Nu_z + g) / (cos theta cos phi), guarded so cos theta cos phi != 0.

    disturbance_z is an estimated external vertical acceleration to cancel (0 in the paper).
    """
    c = math.cos(theta) * math.cos(phi)
    c = max(c, COS_TILT_MIN)
    return (nu_z + g - disturbance_z) / c


# ---------------------------------------------------------------------------------------
# The exact flat map of the x/y chain
# ---------------------------------------------------------------------------------------
def _M(psi):
    c, s = math.cos(psi), math.sin(psi)
    return c, s  # M = [[c, s], [s, -c]]


def _Mv(c, s, v):
    return c * v[0] + s * v[1], s * v[0] - c * v[1]


def _Mpv(c, s, v):
    # M'(psi) = dM/dpsi = [[-s, c], [c, s]]
    return -s * v[0] + c * v[1], c * v[0] + s * v[1]


def w_and_rate(theta, phi, theta_d, phi_d):
    """w = (tan theta, tan phi / cos theta) and its time derivative from angles and rates."""
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    sec_t, sec2_p = 1.0 / ct, 1.0 / (cp * cp)
    w = (tt, tp * sec_t)
    wd = (sec_t * sec_t * theta_d, sec2_p * sec_t * phi_d + tp * sec_t * tt * theta_d)
    return w, wd


def translational_chain(theta, phi, psi, theta_d, phi_d, psi_d, G, G_d):
    """Model (x_dd, y_dd) and (x_ddd, y_ddd) from attitude, rates and G = Nu_z + g (eq. 28)."""
    c, s = _M(psi)
    w, wd = w_and_rate(theta, phi, theta_d, phi_d)
    Mw = _Mv(c, s, w)
    Mpw = _Mpv(c, s, w)
    Mwd = _Mv(c, s, wd)
    acc = (G * Mw[0], G * Mw[1])
    jerk = tuple(G_d * Mw[i] + G * (psi_d * Mpw[i] + Mwd[i]) for i in range(2))
    return acc, jerk


def angle_accels_for_snap(theta, phi, psi, theta_d, phi_d, psi_d, psi_dd, G, G_d, G_dd, snap):
    """Exact inverse: (theta_dd, phi_dd) that give (x^(4), y^(4)) = snap.

    From a = G M w:  a_dd = G_dd M w + 2 G_d (psi_d M' w + M w_d)
                          + G (psi_dd M' w - psi_d^2 M w + 2 psi_d M' w_d + M w_dd),
    solved for w_dd (M^-1 = M), then w_dd = J (theta_dd, phi_dd) + h solved for the angles.
    """
    c, s = _M(psi)
    w, wd = w_and_rate(theta, phi, theta_d, phi_d)
    Mw, Mpw, Mwd, Mpwd = _Mv(c, s, w), _Mpv(c, s, w), _Mv(c, s, wd), _Mpv(c, s, wd)
    rest = tuple(
        snap[i] - G_dd * Mw[i] - 2 * G_d * (psi_d * Mpw[i] + Mwd[i])
        - G * (psi_dd * Mpw[i] - psi_d * psi_d * Mw[i] + 2 * psi_d * Mpwd[i])
        for i in range(2)
    )
    wdd = _Mv(c, s, (rest[0] / G, rest[1] / G))
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    sec_t, sec2_p = 1.0 / ct, 1.0 / (cp * cp)
    # alpha = tan(theta): alpha_dd = sec^2(theta) theta_dd + 2 sec^2(theta) tan(theta) theta_d^2
    theta_dd = wdd[0] * ct * ct - 2.0 * tt * theta_d * theta_d
    # beta = tan(phi) sec(theta)
    h_beta = (2 * sec2_p * tp * sec_t * phi_d * phi_d + 2 * sec2_p * sec_t * tt * theta_d * phi_d
              + tp * (sec_t * tt * tt + sec_t ** 3) * theta_d * theta_d)
    phi_dd = (wdd[1] - tp * sec_t * tt * theta_dd - h_beta) / (sec2_p * sec_t)
    return theta_dd, phi_dd


def flat_map(ref: FlatReference, g: float = G0):
    """Flat outputs and derivatives -> full state and inputs (eq. 20-23 for this system).

    Returns (state12, (u1, u2, u3, u4)): eq. 29 for theta, phi; their rates; eq. 30/31 for
    u2, u3 (computed exactly, not by numeric differentiation); u4 = psi_dd; u1 from eq. 3.
    """
    G, G_d, G_dd = ref.z[2] + g, ref.z[3], ref.z[4]
    psi, psi_d, psi_dd = ref.psi
    a, j = (ref.x[2], ref.y[2]), (ref.x[3], ref.y[3])
    c, s = _M(psi)
    w = _Mv(c, s, (a[0] / G, a[1] / G))                         # eq. 29
    Mpa = _Mpv(c, s, a)
    Mj = _Mv(c, s, j)
    Ma = _Mv(c, s, a)
    wd = tuple(psi_d * Mpa[i] / G + Mj[i] / G - Ma[i] * G_d / (G * G) for i in range(2))
    theta = math.atan(w[0])
    phi = math.atan(w[1] * math.cos(theta))
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    theta_d = wd[0] * ct * ct
    phi_d = (wd[1] - tp / ct * tt * theta_d) / (1.0 / (cp * cp) / ct)
    theta_dd, phi_dd = angle_accels_for_snap(theta, phi, psi, theta_d, phi_d, psi_d, psi_dd,
                                             G, G_d, G_dd, (ref.x[4], ref.y[4]))
    u1 = G / (ct * cp)
    state = [ref.x[0], ref.y[0], ref.z[0], theta, phi, psi,
             ref.x[1], ref.y[1], ref.z[1], theta_d, phi_d, psi_d]
    return state, (u1, theta_dd, phi_dd, psi_dd)


# ---------------------------------------------------------------------------------------
# Disturbance observer (improved mode)
# ---------------------------------------------------------------------------------------
@dataclass
class DisturbanceObserver:
    """Estimates the unmodelled acceleration d (wind, drag, rotor saturation) from the measured
    velocity:  v_hat' = a_model + d_hat + l1 (v - v_hat),  d_hat' = l2 (v - v_hat),
    l1 = 2 w_o, l2 = w_o^2 (double pole at -w_o). a_model = u1 R e3 - g e3 (eq. 1, no drag)."""

    omega: float = 20.0
    v_hat: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    d_hat: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    initialised: bool = False

    def update(self, dt, velocity, a_model) -> None:
        if not self.initialised:
            self.v_hat = list(velocity)
            self.initialised = True
            return
        l1, l2 = 2 * self.omega, self.omega ** 2
        for i in range(3):
            e = velocity[i] - self.v_hat[i]
            self.v_hat[i] += dt * (a_model[i] + self.d_hat[i] + l1 * e)
            self.d_hat[i] += dt * l2 * e


def model_acceleration(state, u1, g: float = G0):
    th, ph, ps = state[3], state[4], state[5]
    cth, sth, cph, sph, cps, sps = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph), math.cos(ps), math.sin(ps)
    return (u1 * (cps * sth * cph + sps * sph), u1 * (sps * sth * cph - cps * sph), u1 * cth * cph - g)


# ---------------------------------------------------------------------------------------
# The two controllers
# ---------------------------------------------------------------------------------------
@dataclass
class FlatnessController:
    """Altitude loop + flatness tracking control.

    variant = "paper": u1 by eq. 3/5; (u2, u3, u4) = eq. 31 open loop (exact flat map of the
        reference, errata fixed) + eq. 35 correction computed on the flat outputs' derivatives
        and mapped to (theta_dd, phi_dd) by the small-angle eq. 33-34 (divided by g, through
        M(psi)).
    variant = "exact": same altitude loop; (u2, u3) from exact feedback linearisation of the
        4th-order x/y chain using the full state (no small angle, no psi ~ 0), so that
        e^(4) + k21 e^(3) + k22 e'' + k23 e' + k24 e = 0 holds exactly in the model.
    disturbance_observer: optional DisturbanceObserver whose estimate is cancelled (improved).

    The error derivatives e'' and e''' use the model's (x_dd, x_ddd) from the measured
    attitude and rates (eq. 28), since accelerations are not measured.
    """

    variant: str = "exact"
    gains: FlatnessGains = TABLE1
    altitude_gains: AltitudeGains = field(default_factory=AltitudeGains)
    g: float = G0
    u1_max: float = math.inf
    observer: DisturbanceObserver | None = None
    vehicle: object = None  # a flatservo_common.world.vehicle.QuadrotorParams: with it, commands are desaturated
    tilt_cap_deg: float = math.inf  # improved: the tilt the tracking never asks beyond (tilt_barrier)
    barrier_rate: float = 12.0      # [1/s] of the tilt barrier
    tilt_guard_deg: float = math.inf  # improved: from this tilt on the barrier accounts for G's motion (tilt_barrier)
    guard_rate: float = 12.0          # [1/s] of the tilt barrier above tilt_guard_deg

    def __post_init__(self):
        if self.variant not in ("paper", "exact"):
            raise ValueError(f"controller variant must be 'paper' or 'exact', got {self.variant!r}")
        self._last_u1 = self.g
        self.u1_clipped = 0
        self.desaturated = 0
        self.tilt_limited = 0
        self.tilt_bound_active = 0  # steps in which the tilt barrier was the tighter (tilt_barrier)
        self._tan_cap = math.tan(math.radians(self.tilt_cap_deg)) if self.tilt_cap_deg < 90 else math.inf
        self._tan_guard = math.tan(math.radians(self.tilt_guard_deg)) if self.tilt_guard_deg < 90 else math.inf
        self._desat = RotorBudget(self.vehicle) if self.vehicle is not None else None

    def compute(self, state, ref: FlatReference, dt: float):
        """Inputs (u1, u2, u3, u4) for the measured 12-state `state` and the reference."""
        x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = state
        g = self.g
        d = (0.0, 0.0, 0.0)
        if self.observer is not None:
            self.observer.update(dt, (vx, vy, vz), model_acceleration(state, self._last_u1, g))
            d = tuple(self.observer.d_hat)
        kg = self.altitude_gains
        # --- loop 1: eq. 5, eq. 3 ---------------------------------------------------------
        nu_z = altitude_new_input(ref.z, z, vz, kg)
        u1 = altitude_thrust(nu_z, th, ph, g, d[2])
        if u1 > self.u1_max:
            u1 = self.u1_max
            self.u1_clipped += 1
        # G = u1 cos(theta)cos(phi) and its derivatives along the closed altitude loop
        # (z_dd = Nu_z once the estimated vertical disturbance is cancelled):
        G = nu_z + g - d[2]
        nu_z_d = ref.z[3] + kg.k11 * (ref.z[2] - nu_z) + kg.k12 * (ref.z[1] - vz)
        nu_z_dd = ref.z[4] + kg.k11 * (ref.z[3] - nu_z_d) + kg.k12 * (ref.z[2] - nu_z)
        # --- yaw: eq. 35 third line -------------------------------------------------------
        k41, k42 = self.gains.kpsi
        u4 = ref.psi[2] + k41 * (ref.psi[1] - wps) + k42 * wrap_angle(ref.psi[0] - ps)
        # --- x/y chain --------------------------------------------------------------------
        acc_thrust, jerk = translational_chain(th, ph, ps, wth, wph, wps, G, nu_z_d)
        acc = (acc_thrust[0] + d[0], acc_thrust[1] + d[1])
        kx, ky = self.gains.kx, self.gains.ky
        corr = (
            kx[0] * (ref.x[3] - jerk[0]) + kx[1] * (ref.x[2] - acc[0]) + kx[2] * (ref.x[1] - vx) + kx[3] * (ref.x[0] - x),
            ky[0] * (ref.y[3] - jerk[1]) + ky[1] * (ref.y[2] - acc[1]) + ky[2] * (ref.y[1] - vy) + ky[3] * (ref.y[0] - y),
        )
        if self.variant == "exact":
            snap = (ref.x[4] + corr[0], ref.y[4] + corr[1])
            if self._tan_cap < math.inf:
                snap = self.tilt_barrier(acc_thrust, jerk, snap, G, nu_z_d, nu_z_dd)
            u2, u3 = angle_accels_for_snap(th, ph, ps, wth, wph, wps, u4, G, nu_z_d, nu_z_dd, snap)
        else:
            _, (_, u2d, u3d, _) = flat_map(ref, g)                     # eq. 31 (sin fixed)
            c, s = math.cos(ps), math.sin(ps)
            u2 = u2d + (c * corr[0] + s * corr[1]) / g                 # eq. 34-35, psi restored
            u3 = u3d + (s * corr[0] - c * corr[1]) / g                 # roll sign fixed
        if self._desat is not None:
            u1, u2, u3, u4 = self._desat.fit(u1, u2, u3, u4)
            self.desaturated += self._desat.last_scaled
        self._last_u1 = u1
        return u1, u2, u3, u4

    def tilt_barrier(self, r, rd, snap, G: float, G_d: float = 0.0, G_dd: float = 0.0):
        """The tilt never beyond tilt_cap_deg, whatever the reference or the wind asks (improved mode).
        r = G M w is the thrust's horizontal acceleration (eq. 28 without the disturbance), rd its
        derivative, snap its second derivative as commanded, G = u1 cos(theta) cos(phi) with its
        derivatives G_d, G_dd along the closed altitude loop (eq. 5); tan(tilt) = |r| / G. Two
        second-order control barrier functions (h'' + 2 l h' + l^2 h >= 0, l = barrier_rate), both met by
        cutting the snap's component along r (they bound the same scalar r . s; the tighter one acts):
        * horizontal acceleration, h = A^2 - |r|^2 with A = G tan(cap) at the present G (held constant):
          r . s <= l^2 h / 2 - |rd|^2 - 2 l r . rd. While G rises (a climb) it also keeps |r| from
          following G up at once.
        * from tilt_guard_deg on, the tilt itself, h = T^2 - |q|^2 with q = r / G, |q| = tan(tilt), T = tan(cap):
          q' = (r' - q G') / G, q'' = (s - 2 q' G' - q G'') / G, hence
          q . s <= G (l^2 h / 2 - |q'|^2 - 2 l q . q') + 2 (q . q') G' + |q|^2 G''.
          Without it the tilt passed the cap whenever G fell near it -- thrust easing off after a climb
          in strong wind: 39.5 deg in the wind Monte Carlo (wind 9.7 m/s, seed 1715426881). Only near the
          cap: lower down, in a fast altitude transient (G' = -24 m/s^3 at start-up), it cut the
          horizontal acceleration at 7 deg of tilt, for no safety the first barrier did not already give.
        What is cut is tracking: the quadrotor gives up position (and pixels) before tilt."""
        rr = r[0] * r[0] + r[1] * r[1]
        if rr <= 1e-12 or G <= 1e-6:
            return snap
        lam = self.barrier_rate
        A = G * self._tan_cap
        bound = lam * lam * (A * A - rr) / 2 - (rd[0] * rd[0] + rd[1] * rd[1]) - 2 * lam * (r[0] * rd[0] + r[1] * rd[1])
        qq = rr / (G * G)
        if qq >= self._tan_guard * self._tan_guard:
            q0, q1 = r[0] / G, r[1] / G
            qd0, qd1 = (rd[0] - q0 * G_d) / G, (rd[1] - q1 * G_d) / G
            q_qd = q0 * qd0 + q1 * qd1
            h = self._tan_cap * self._tan_cap - qq
            lq = self.guard_rate
            bound_q = G * (G * (lq * lq * h / 2 - (qd0 * qd0 + qd1 * qd1) - 2 * lq * q_qd) + 2 * q_qd * G_d + qq * G_dd)
            if bound_q < bound:
                bound = bound_q
                self.tilt_bound_active += 1
        rs = r[0] * snap[0] + r[1] * snap[1]
        if rs <= bound:
            return snap
        self.tilt_limited += 1
        k = (rs - bound) / rr
        return snap[0] - k * r[0], snap[1] - k * r[1]


class RotorBudget:
    """Desaturation (improved mode): a command (u1, u2, u3, u4) whose rotor thrusts (eq. 2 inverted)
    leave [T_min, T_max] is brought back inside by giving up, in this order, yaw acceleration u4, then
    roll and pitch acceleration (u2, u3 scaled together, so the tilt direction is kept), then
    thrust -- instead of letting the rotors clip each thrust independently, which turns an
    over-demand into an arbitrary torque and, held for a few steps, into a loss of attitude. Each
    stage keeps the largest fraction of its input that fits (the thrusts are linear in it)."""

    MARGIN = 0.005  # of the thrust range, kept free: a command on the limit stays inside it after rounding

    def __init__(self, vehicle):
        span = vehicle.thrust_max - vehicle.thrust_min
        self.lo, self.hi = vehicle.thrust_min + self.MARGIN * span, vehicle.thrust_max - self.MARGIN * span
        self._thrusts = vehicle.thrusts_for  # the inverse of eq. 2, the plant's own (flatservo_common.world.vehicle)
        self.last_scaled = 0

    def _largest(self, base, full) -> float:
        """The largest k in [0, 1] with base + k (full - base) inside the limits (0 if none)."""
        k = 1.0
        for b, f in zip(self._thrusts(base), self._thrusts(full)):
            d = f - b
            if f > self.hi and d > 0:
                k = min(k, max(0.0, (self.hi - b) / d))
            elif f < self.lo and d < 0:
                k = min(k, max(0.0, (self.lo - b) / d))
        return k

    def _inside(self, u) -> bool:
        T = self._thrusts(u)
        return min(T) >= self.lo and max(T) <= self.hi

    def fit(self, u1, u2, u3, u4):
        if self._inside((u1, u2, u3, u4)):
            self.last_scaled = 0
            return u1, u2, u3, u4
        self.last_scaled = 1
        if self._inside((u1, u2, u3, 0.0)):      # yaw acceleration first
            return u1, u2, u3, self._largest((u1, u2, u3, 0.0), (u1, u2, u3, u4)) * u4
        if self._inside((u1, 0.0, 0.0, 0.0)):    # then roll and pitch, together
            k = self._largest((u1, 0.0, 0.0, 0.0), (u1, u2, u3, 0.0))
            return u1, k * u2, k * u3, 0.0
        T0 = self._thrusts((u1, 0.0, 0.0, 0.0))[0]  # the bare thrust (equal on every rotor) does not fit
        return u1 * min(max(T0, self.lo), self.hi) / T0 if T0 else u1, 0.0, 0.0, 0.0
